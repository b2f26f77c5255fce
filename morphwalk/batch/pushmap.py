r"""Push survival over direction × Δv × gait phase, for standing, stepping in place and walking.

Every (gait, direction, Δv, phase) is one robot of a batch. Directions are relative to the robot's
heading at the push (0 = forward, +90° = left); phases are spread over one step, counted from a
touch-down of the unpushed run (phase 0 = the start of double support). A robot survives if it has
not fallen ``after_s`` seconds after the push.

The comparison line: the LIPM one-step capturability bound at the same step reach
---------------------------------------------------------------------------------

With ``ω = ζ = √(g/z)`` the LIPM ``ẍ = ω²(x − p)`` has the capture point ``ξ = x + ẋ/ω`` with
``ξ̇ = ω(ξ − p)``: ξ runs away from the ZMP p exponentially. A short push of impulse ``m Δv`` moves
ξ by ``Δv/ω`` in the push direction ``u``.

*0 steps.* The robot can stop without stepping iff ξ stays in the support polygon S; with ξ₀ at the
COM at rest and ``d₀(θ)`` the distance from ξ₀ to the boundary of S along u:
``Δv₀(θ) = ω d₀(θ)``.

*1 step.* Hold the ZMP on the boundary point ``p = ξ₀ + d₀ u`` (the best it can do); after a swing of
duration Δt, ``ξ − p = (Δv/ω − d₀) e^{ωΔt} u``. The new sole can put the ZMP at most ``r₁(θ)`` beyond
p (the step reach beyond S in that direction), so the push is capturable in one step iff
``(Δv/ω − d₀) e^{ωΔt} <= r₁``:

.. math:: Δv₁(θ) = ω \left(d₀(θ) + r₁(θ)\, e^{−ω Δt(θ)}\right)

Here ``r₁`` is the ray distance to the reach box (``max_step_forward_m`` / ``max_step_backward_m``
ahead / behind, ``max_step_width_m − foot_distance_m`` sideways) and ``Δt = r₁ / max_foot_speed_m_s``
(the foot-speed bound is the only limit on the swing). The bound is optimistic: the push is taken as
an impulse, the ZMP may sit at the edge of the two-foot polygon while a foot swings, and the step
direction is free. The derivation is in ``docs/pushmap.md``.
"""

from __future__ import annotations

import json
import math
import os
import textwrap
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from morphwalk.capturability import GaitState
from morphwalk.commands import Command
from morphwalk.errors import ParameterError
from morphwalk.parameters import Parameters
from morphwalk.pushes import Push
from morphwalk.results import atomic_write_text

from .simulator import BatchSimulator
from .spec import RobotSpec

if TYPE_CHECKING:
    from morphwalk.progress import Progress

GAITS = ("standing", "stepping", "walking")

#: Time before the first push [s]: the gait has settled on its limit cycle.
SETTLE_S = 4.0


def _gait_command(gait: str, speed_m_s: float, curvature_1_m: float) -> Command:
    if gait == "standing":
        return Command()
    if gait == "stepping":
        return Command(step=True)
    if gait == "walking":
        return Command(speed=speed_m_s, curvature=curvature_1_m)
    raise ParameterError(f"gait = {gait!r} is not known; choose among {', '.join(GAITS)}")


def one_step_capture_bound(directions_rad: np.ndarray, parameters: Parameters | None = None,
                           push_duration_s: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The LIPM 0-step and 1-step capturability bounds ``(Δv₀, Δv₁)`` [m/s] per direction (robot frame).

    Standing posture: ξ₀ at the COM, midway between parallel feet ``foot_distance_m`` apart. A push
    of duration ``T`` (constant force, ZMP held at the edge meanwhile) multiplies both bounds by
    ``g(ωT) = ωT e^{ωT} / (e^{ωT} − 1)`` (1 for an impulse; valid while ``T`` <= the swing time).

    Args:
        directions_rad: Push directions relative to the heading [rad].
        parameters: The robot (defaults: docs/spec-notes.md §8).
        push_duration_s: Push duration ``T`` [s] (0: an impulse).
    """
    p = parameters if parameters is not None else Parameters()
    r = p.robot
    omega = p.controller.zeta
    th = np.asarray(directions_rad, dtype=float)
    c, s = np.cos(th), np.sin(th)
    with np.errstate(divide="ignore"):
        # d0: ray from the COM to the rectangle hull of both soles (half extents L/2 and l/2 + W/2)
        d0 = np.minimum(np.where(c != 0, 0.5 * r.sole_length_m / np.abs(c), np.inf),
                        np.where(s != 0, (0.5 * r.foot_distance_m + 0.5 * r.sole_width_m) / np.abs(s), np.inf))
        ahead = np.where(c >= 0, r.max_step_forward_m, r.max_step_backward_m)
        r1 = np.minimum(np.where(c != 0, ahead / np.abs(c), np.inf),
                        np.where(s != 0, (r.max_step_width_m - r.foot_distance_m) / np.abs(s), np.inf))
    dt_swing = r1 / r.max_foot_speed_m_s
    x = omega * push_duration_s
    gain = 1.0 if x == 0.0 else x * math.exp(x) / math.expm1(x)
    return omega * gain * d0, omega * gain * (d0 + r1 * np.exp(-omega * dt_swing))


@dataclass
class PushMapResult:
    """Survival over (gait, direction, Δv, phase) and the largest survivable Δv per direction.

    Attributes:
        gaits: The gaits mapped.
        directions_rad: Push directions relative to the heading [rad], ``(D,)``.
        delta_v_m_s: Push magnitudes tried [m/s], increasing, ``(V,)``.
        phases: Fractions of a step at which the push starts, ``(P,)``.
        survived: Per gait, ``(D, V, P)`` booleans.
        speed_m_s: Walking speed [m/s]; curvature_1_m: walking curvature [1/m].
        push_duration_s: Duration of each push [s].
        bound_zero_step_m_s, bound_one_step_m_s: LIPM capturability bounds per direction [m/s].
    """

    gaits: tuple[str, ...]
    directions_rad: np.ndarray
    delta_v_m_s: np.ndarray
    phases: np.ndarray
    survived: dict[str, np.ndarray]
    speed_m_s: float
    curvature_1_m: float
    push_duration_s: float
    bound_zero_step_m_s: np.ndarray
    bound_one_step_m_s: np.ndarray
    wall_time_s: float = 0.0
    meta: dict[str, Any] = field(default_factory=dict)
    parameters: Parameters | None = None

    def largest_survivable(self, gait: str) -> np.ndarray:
        """``(D, P)`` largest Δv [m/s] such that every tried Δv up to it survived (0 if the smallest fails)."""
        ok = self.survived[gait]                                   # (D, V, P)
        upto = np.cumprod(ok, axis=1).astype(bool)                 # survived every Δv so far
        idx = upto.sum(axis=1)                                     # (D, P) count of leading survivals
        dv = np.concatenate([[0.0], self.delta_v_m_s])
        return dv[idx]

    def worst_phase(self, gait: str) -> np.ndarray:
        """``(D,)`` the largest Δv survived at every phase tried [m/s]."""
        return self.largest_survivable(gait).min(axis=1)

    def phase_mean(self, gait: str) -> np.ndarray:
        """``(D,)`` the largest survivable Δv averaged over the phases tried [m/s]."""
        return self.largest_survivable(gait).mean(axis=1)

    def survived_fraction(self, gait: str) -> float:
        """Fraction of the (direction, Δv, phase) grid survived: the size of the survivable region."""
        return float(self.survived[gait].mean())

    def summary(self) -> dict[str, Any]:
        """Per gait: the Δv survived in every direction and phase, and per direction (degrees)."""
        out: dict[str, Any] = {}
        for g in self.gaits:
            worst = self.worst_phase(g)
            out[g] = {"every_direction_m_s": float(worst.min()),
                      "per_direction_m_s": {f"{math.degrees(d):.0f}": float(v)
                                            for d, v in zip(self.directions_rad, worst, strict=True)},
                      "phase_mean_m_s": {f"{math.degrees(d):.0f}": round(float(v), 4)
                                         for d, v in zip(self.directions_rad, self.phase_mean(g), strict=True)},
                      "survived_fraction": round(self.survived_fraction(g), 4)}
        return out

    @classmethod
    def load(cls, directory: str | Path) -> PushMapResult:
        """Read back what :meth:`save` wrote (default parameters for the bound lines)."""
        d = Path(directory)
        data = np.load(d / "pushmap.npz")
        meta = json.loads((d / "pushmap.json").read_text(encoding="utf-8"))
        gaits = tuple(k.removeprefix("survived_") for k in data.files if k.startswith("survived_"))
        extra = {k: v for k, v in meta.items() if k not in ("speed_m_s", "curvature_1_m", "push_duration_s",
                                                            "largest_survivable")}
        return cls(gaits, data["directions_rad"], data["delta_v_m_s"], data["phases"],
                   {g: data[f"survived_{g}"] for g in gaits}, meta["speed_m_s"], meta["curvature_1_m"],
                   meta["push_duration_s"], data["bound_zero_step_m_s"], data["bound_one_step_m_s"], meta=extra)

    def save(self, directory: str | Path, *, figure: bool = True) -> list[Path]:
        """Write ``pushmap.npz``, ``pushmap.json`` (summary) and ``pushmap.png`` into ``directory``."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        written = [out / "pushmap.npz", out / "pushmap.json"]
        tmp = out / ".pushmap.npz.tmp.npz"                 # each file appears whole or not at all
        np.savez_compressed(tmp, directions_rad=self.directions_rad, delta_v_m_s=self.delta_v_m_s,
                            phases=self.phases, **{f"survived_{g}": v for g, v in self.survived.items()},
                            bound_zero_step_m_s=self.bound_zero_step_m_s, bound_one_step_m_s=self.bound_one_step_m_s)
        os.replace(tmp, written[0])
        atomic_write_text(written[1], json.dumps({"speed_m_s": self.speed_m_s, "curvature_1_m": self.curvature_1_m,
                                                  "push_duration_s": self.push_duration_s, **self.meta,
                                                  "largest_survivable": self.summary()}, indent=1))
        if figure:
            written.append(self.figure(out / "pushmap.png"))
        return written

    def figure(self, path: str | Path) -> Path:
        """Polar figure: largest survivable Δv per direction (worst and best phase) and the LIPM bounds."""
        plt, fig, axes, closed, fine, (b0, b1), top = _polar_panels(self)
        for ax, g in zip(axes, self.gaits, strict=True):
            lv = self.largest_survivable(g)
            worst, best = lv.min(axis=1), lv.max(axis=1)
            ax.fill_between(closed, np.append(worst, worst[0]), np.append(best, best[0]), color="tab:orange",
                            alpha=0.3, label="survived at some phase")
            ax.plot(closed, np.append(worst, worst[0]), color="tab:red", lw=2, marker="o", ms=3,
                    label="survived at every phase")
            ax.plot(fine, b1, color="k", lw=1.2, ls="--", label="LIPM 1-step bound (same reach)")
            ax.plot(fine, b0, color="0.5", lw=1.0, ls=":", label="LIPM 0-step bound")
        return _finish_panels(plt, fig, axes, self, top, path,
                              f"Largest survivable Δv [m/s] by push direction (0° = forward, 90° = left); "
                              f"push {self.push_duration_s:g} s, {len(self.phases)} phases per step")


def _reference_run(gait: str, command: Command, parameters: Parameters, phases: np.ndarray,
                   settle_s: float) -> tuple[list[float], list[float], Any]:
    """Push times (from a touch-down after ``settle_s``), the heading there, and the unpushed run."""
    from morphwalk.simulator import Simulator

    period = parameters.controller.lateral_period_s / 2          # one step
    run = Simulator(parameters, command).run(settle_s + 2 * period + 0.1)
    touch = [e.time_s for e in run.events if e.kind == "touch-down" and e.time_s >= settle_s]
    t0 = touch[0] if (gait != "standing" and touch) else settle_s
    times = [t0 + float(ph) * period for ph in phases]
    dt = parameters.simulation.dt_s
    heading = []
    for t in times:
        i = min(round(t / dt), run.n - 1)
        heading.append(float(run.reference_pose_in_world[i, 2]))
    return times, heading, run


def _reference_times(gait: str, command: Command, parameters: Parameters, phases: np.ndarray,
                     settle_s: float) -> tuple[list[float], list[float]]:
    """Push times (from a touch-down after ``settle_s``) and the heading there, from an unpushed run."""
    times, heading, _ = _reference_run(gait, command, parameters, phases, settle_s)
    return times, heading


def gait_states(gait: str, parameters: Parameters | None = None, phases: int | np.ndarray = 8, *,
                speed_m_s: float = 0.15, curvature_1_m: float = 0.0,
                settle_s: float = SETTLE_S) -> list[GaitState]:
    """The robot at each push time of a push map (unpushed run), in its heading frame, COM at the origin.

    Feeds :func:`morphwalk.capturability.capture_bounds`: COM position and velocity, both feet's poses,
    which feet are down (the contact flags of the log) and how long the lifted foot has been swinging
    (since its last lift-off event).

    Args:
        gait: ``"standing"``, ``"stepping"`` or ``"walking"``.
        parameters: Robot and controller (defaults if ``None``).
        phases: Phases per step (or the phase fractions); standing has one.
        speed_m_s, curvature_1_m: The walking command.
        settle_s: As :func:`push_map`.
    """
    params = parameters if parameters is not None else Parameters()
    ph = np.arange(phases) / phases if np.ndim(phases) == 0 else np.asarray(phases, dtype=float)
    if gait == "standing":
        ph = ph[:1]
    times, headings, run = _reference_run(gait, _gait_command(gait, speed_m_s, curvature_1_m), params, ph, settle_s)
    dt = params.simulation.dt_s
    out = []
    for t, h in zip(times, headings, strict=True):
        i = min(round(t / dt), run.n - 1)
        c, s = math.cos(h), math.sin(h)
        ox, oy = (float(v) for v in run.com_position_in_world[i])

        vx, vy = (float(v) for v in run.com_velocity_in_world[i])
        feet = []
        for pose in (run.left_foot_pose_in_world[i], run.right_foot_pose_in_world[i]):
            dx, dy = float(pose[0]) - ox, float(pose[1]) - oy
            fx, fy = c * dx + s * dy, -s * dx + c * dy
            feet.append((fx, fy, math.atan2(math.sin(float(pose[2]) - h), math.cos(float(pose[2]) - h))))
        left_down, right_down = bool(run.left_contact[i]), bool(run.right_contact[i])
        elapsed = 0.0
        if not (left_down and right_down):
            side = "right" if left_down else "left"
            lifts = [e.time_s for e in run.events if e.kind == "lift-off" and e.foot == side and e.time_s <= t + 1e-9]
            elapsed = float(t - lifts[-1]) if lifts else 0.0
        out.append(GaitState(0.0, 0.0, c * vx + s * vy, -s * vx + c * vy, feet[0], feet[1], left_down, right_down,
                             elapsed))
    return out


#: Robots per chunk of a push map: each chunk is one :class:`BatchSimulator` call whose result (a
#: boolean per cell) is written to disk before the next one starts, so memory stays flat whatever the
#: map's size; a few thousand robots keep the cost of spawning the workers (about 1.5 s) small.
DEFAULT_CHUNK_CELLS = 2048


@dataclass(frozen=True)
class _Grid:
    """The cells of a push map in a fixed flat order: gait, then direction, Δv, phase."""

    gaits: tuple[str, ...]
    shapes: tuple[tuple[int, int, int], ...]             # per gait (directions, Δv, phases)

    @property
    def offsets(self) -> np.ndarray:
        return np.concatenate([[0], np.cumsum([d * v * p for d, v, p in self.shapes])])

    @property
    def cells(self) -> int:
        return int(self.offsets[-1])

    def cell(self, flat: int) -> tuple[int, int, int, int]:
        """``(gait index, direction, Δv, phase)`` of a flat cell index."""
        gi = int(np.searchsorted(self.offsets, flat, side="right") - 1)
        di, vi, pi = np.unravel_index(flat - int(self.offsets[gi]), self.shapes[gi])
        return gi, int(di), int(vi), int(pi)


class _ChunkStore:
    """Finished chunks of a push map on disk: ``grid.json`` (what the map is) and ``chunk-NNNNNN.npz``.

    Each chunk file is written atomically (a temporary file renamed), so after Ctrl-C or a crash the
    folder holds only whole chunks; a later call with the same folder and grid loads them instead of
    running them again. A folder holding another grid is refused.
    """

    def __init__(self, folder: Path | None, grid: dict[str, Any]) -> None:
        self.folder = folder
        if folder is None:
            return
        folder.mkdir(parents=True, exist_ok=True)
        manifest = folder / "grid.json"
        text = json.dumps(grid, indent=1, sort_keys=True)
        if manifest.exists():
            try:
                old = json.loads(manifest.read_text(encoding="utf-8"))
            except ValueError:
                old = None
            if old != json.loads(text):
                raise ParameterError(f"{folder} holds the chunks of another push map (its grid.json differs): "
                                     f"use another folder (--data) or delete it")
        else:
            atomic_write_text(manifest, text + "\n")

    def path(self, k: int) -> Path:
        assert self.folder is not None
        return self.folder / f"chunk-{k:06d}.npz"

    def load(self, k: int, size: int) -> tuple[np.ndarray, int] | None:
        """``(fell, robot-steps)`` of chunk ``k`` if it is on disk and whole, else ``None``."""
        if self.folder is None or not self.path(k).exists():
            return None
        try:
            with np.load(self.path(k)) as data:
                fell, steps = data["fell"], int(data["robot_steps"])
        except (OSError, ValueError, KeyError, zipfile.BadZipFile):
            return None
        return (fell, steps) if fell.shape == (size,) else None

    def save(self, k: int, fell: np.ndarray, robot_steps: int) -> None:
        if self.folder is None:
            return
        tmp = self.folder / f".chunk-{k:06d}.tmp.npz"
        np.savez(tmp, fell=fell, robot_steps=np.int64(robot_steps))
        os.replace(tmp, self.path(k))


def push_map(*, gaits: Sequence[str] = GAITS, speed_m_s: float = 0.15, curvature_1_m: float = 0.0,
             directions: int = 24, delta_v_m_s: Sequence[float] | None = None, phases: int = 4,
             push_duration_s: float = 0.1, after_s: float = 3.0, settle_s: float = SETTLE_S,
             parameters: Parameters | None = None, workers: int | None = None,
             reflex: bool | None = None, chunk_size: int = DEFAULT_CHUNK_CELLS,
             chunk_dir: str | Path | None = None, progress: bool | Progress = False,
             on_chunk: Callable[[int, int], None] | None = None, show_size: bool | None = None) -> PushMapResult:
    """Survival of single pushes over direction × Δv × phase for each gait, run in chunks.

    Args:
        gaits: Among ``"standing"``, ``"stepping"`` (in place) and ``"walking"``.
        speed_m_s, curvature_1_m: The walking gait's command.
        directions: Push directions, evenly spread from −180° (robot frame).
        delta_v_m_s: Push magnitudes Δv = J/m [m/s] (default 0.05 … 1.0 by 0.05).
        phases: Push times per step (standing: one).
        push_duration_s: Push duration [s].
        after_s: A robot still up this long after its push survived [s].
        settle_s: Time before the first push (the gait settles) [s].
        parameters: Robot and controller (defaults: docs/spec-notes.md §8).
        workers: Worker processes (default: every core).
        reflex: Override ``simulation.stepping_reflex`` of ``parameters`` (``None``: as given; the
            stepping reflex is beyond the paper, see docs/spec-notes.md).
        chunk_size: Robots per chunk (one :class:`BatchSimulator` call); memory grows with it, not
            with the map.
        chunk_dir: Folder for the finished chunks (``None``: kept in memory only). A call with the
            same folder and grid resumes: chunks already there are loaded, not run.
        progress: Draw a bar over the chunks on stderr (``True``), or report to this :class:`Progress`.
        on_chunk: Called as ``on_chunk(k, n_chunks)`` after chunk ``k`` is done (and on disk).
        show_size: Print the size of a big map first on stderr (robots, simulated seconds, estimated
            wall time and memory); ``None``: when ``progress`` is on.

    Returns:
        The :class:`PushMapResult` (``meta`` has ``robots``, ``robot_steps``, ``chunks`` and
        ``chunks_resumed``, the chunks loaded from ``chunk_dir``).

    Raises:
        ResourceError: A chunk would not fit in the available memory (lower ``chunk_size``).
    """
    from morphwalk import budget
    from morphwalk.progress import Progress as _Progress
    from morphwalk.progress import print_job_size

    params = parameters if parameters is not None else Parameters()
    if reflex is not None:
        params = params.with_overrides({"simulation.stepping_reflex": bool(reflex)})
    dvs = np.asarray(delta_v_m_s if delta_v_m_s is not None else np.round(np.arange(0.05, 1.0001, 0.05), 4),
                     dtype=float)
    if dvs.ndim != 1 or len(dvs) == 0 or np.any(dvs <= 0) or np.any(np.diff(dvs) <= 0):
        raise ParameterError("delta_v_m_s must be positive and increasing")
    if directions < 1 or phases < 1:
        raise ParameterError(f"directions = {directions} and phases = {phases} must be >= 1")
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise ParameterError(f"chunk_size = {chunk_size!r} must be a whole number >= 1")
    for g in gaits:
        _gait_command(g, speed_m_s, curvature_1_m)          # an unknown gait fails before any run
    dirs = -math.pi + 2 * math.pi * np.arange(directions) / directions
    phase_grid = np.arange(phases) / phases
    grid = _Grid(tuple(gaits), tuple((directions, len(dvs), phases if g != "standing" else 1) for g in gaits))
    dt = params.simulation.dt_s
    period = params.controller.lateral_period_s / 2
    end_guess = settle_s + 3 * period + 0.1 + after_s                # the largest push time, before running
    estimate = budget.pushmap_estimate(grid.cells, end_guess, dt, chunk_size=chunk_size).check()

    commands, times, headings = [], [], []
    end_s = 0.0
    for g in gaits:
        cmd = _gait_command(g, speed_m_s, curvature_1_m)
        ph = phase_grid if g != "standing" else phase_grid[:1]
        t, h = _reference_times(g, cmd, params, ph, settle_s)
        commands.append(cmd)
        times.append(t)
        headings.append(h)
        end_s = max(end_s, max(t) + after_s)
    store = _ChunkStore(None if chunk_dir is None else Path(chunk_dir),
                        {"gaits": list(gaits), "speed_m_s": speed_m_s, "curvature_1_m": curvature_1_m,
                         "directions": directions, "delta_v_m_s": dvs.tolist(), "phases": phases,
                         "push_duration_s": push_duration_s, "after_s": after_s, "settle_s": settle_s,
                         "chunk_size": chunk_size, "parameters": params.to_dict()})

    fell_flat = np.zeros(grid.cells, dtype=bool)
    n_chunks = math.ceil(grid.cells / chunk_size)
    robot_steps = 0
    resumed = 0
    wall = 0.0
    bar = progress if isinstance(progress, _Progress) else _Progress(
        n_chunks, desc="push map", unit="chunks", enabled=bool(progress))
    if (bool(progress) if show_size is None else show_size) and estimate.big:
        print_job_size(f"{estimate.describe()}; {n_chunks} chunks of {chunk_size} robots")
    with bar:
        for k in range(n_chunks):
            lo, hi = k * chunk_size, min(grid.cells, (k + 1) * chunk_size)
            done = store.load(k, hi - lo)
            if done is not None:
                resumed += 1
                fell, steps = done
            else:
                specs = []
                for flat in range(lo, hi):
                    gi, di, vi, pi = grid.cell(flat)
                    push = Push.from_velocity_change(times[gi][pi], float(dvs[vi]), headings[gi][pi] + float(dirs[di]),
                                                     params.robot.mass_kg, push_duration_s)
                    specs.append(RobotSpec(parameters=params, commands=commands[gi], pushes=[push]))
                result = BatchSimulator(specs, workers=workers).run(end_s)
                fell, steps = result.fell, result.robot_steps
                wall += result.wall_time_s
                store.save(k, fell, steps)
                del specs, result
            fell_flat[lo:hi] = fell
            robot_steps += steps
            bar.update(1)
            if on_chunk is not None:
                on_chunk(k, n_chunks)
    survived = {}
    for gi, g in enumerate(gaits):
        a, b = int(grid.offsets[gi]), int(grid.offsets[gi + 1])
        survived[g] = ~fell_flat[a:b].reshape(grid.shapes[gi])
    b0, b1 = one_step_capture_bound(dirs, params, push_duration_s)
    return PushMapResult(tuple(gaits), dirs, dvs, phase_grid, survived, speed_m_s, curvature_1_m, push_duration_s,
                         b0, b1, wall, {"robots": grid.cells, "robot_steps": robot_steps, "chunks": n_chunks,
                                        "chunks_resumed": resumed}, params)


def _polar_panels(result: PushMapResult) -> tuple[Any, Any, np.ndarray, np.ndarray, np.ndarray,
                                                   tuple[np.ndarray, np.ndarray], float]:
    """One polar panel per gait: ``(pyplot, figure, axes, closed directions, fine directions,
    (0-step bound, 1-step bound) on the fine directions, radial limit)``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(result.gaits)
    fig, axes = plt.subplots(1, n, subplot_kw={"projection": "polar"}, figsize=(max(4.2 * n, 8.0), 5.4), dpi=110)
    axes = np.atleast_1d(axes)
    closed = np.append(result.directions_rad, result.directions_rad[0])
    fine = np.linspace(-math.pi, math.pi, 361)
    bounds = one_step_capture_bound(fine, result.parameters, result.push_duration_s)
    top = max(float(bounds[1].max()), float(result.delta_v_m_s.max())) * 1.02
    return plt, fig, axes, closed, fine, bounds, top


def _finish_panels(plt: Any, fig: Any, axes: np.ndarray, result: PushMapResult, top: float, path: str | Path,
                   title: str) -> Path:
    """Orientation (0° = forward at the top, 90° = left), radial ticks, gait titles, one legend below."""
    titles = {"standing": "standing", "stepping": "stepping in place",
              "walking": f"walking {result.speed_m_s:g} m/s, κ = {result.curvature_1_m:g} 1/m"}
    ticks = [t for t in (0.25, 0.5, 0.75, 1.0, 1.25, 1.5) if t < top]
    for ax, g in zip(axes, result.gaits, strict=True):
        ax.set_theta_zero_location("N")
        ax.set_ylim(0, top)
        ax.set_rticks(ticks)
        ax.set_rlabel_position(112.5)
        ax.tick_params(labelsize=8)
        ax.set_title(titles[g], fontsize=10, pad=14)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 3), fontsize=8, frameon=False)
    width_chars = int(fig.get_figwidth() * 13)                 # about 13 characters per inch at 10 pt
    fig.suptitle(textwrap.fill(title + "; radius: Δv [m/s]", width_chars), fontsize=10)
    fig.tight_layout(rect=(0, 0.1, 1, 0.95))
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    fig.savefig(tmp)
    plt.close(fig)
    os.replace(tmp, path)
    return path


def reflex_comparison_figure(paper: PushMapResult, reflex: PushMapResult, path: str | Path) -> Path:
    """Polar figure per gait: Δv survived at every phase, the paper's rule alone against it with the
    stepping reflex (same grid), with the LIPM one-step bound."""
    plt, fig, axes, closed, fine, (_, b1), top = _polar_panels(paper)
    for ax, g in zip(axes, paper.gaits, strict=True):
        for res, color, label in ((paper, "tab:blue", "paper's rule"), (reflex, "tab:red", "with stepping reflex")):
            w, m = res.worst_phase(g), res.phase_mean(g)
            ax.plot(closed, np.append(w, w[0]), color=color, lw=2, marker="o", ms=3, label=f"{label}: every phase")
            ax.plot(closed, np.append(m, m[0]), color=color, lw=1.0, ls="-.", label=f"{label}: mean over phases")
        ax.plot(fine, b1, color="k", lw=1.0, ls="--", label="LIPM 1-step bound")
    return _finish_panels(plt, fig, axes, paper, top, path,
                          "Largest Δv [m/s] survived at every phase and on average over the phases, by push "
                          f"direction (0° = forward, 90° = left); {len(paper.phases)} phases per step")


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m morphwalk.batch pushmap``: compute the push map, print the summary, draw the figure.

    With ``--data DIR`` the finished chunks are kept in ``DIR/chunks/``: after Ctrl-C the same
    command resumes where it stopped. Returns the exit code (0, or 130 when interrupted).
    """
    import argparse
    import sys

    from morphwalk.progress import progress_enabled

    ap = argparse.ArgumentParser(description="Push survival map (direction × Δv × phase) for three gaits.")
    ap.add_argument("--speed", type=float, default=0.15, help="walking speed [m/s]")
    ap.add_argument("--curvature", type=float, default=0.0, help="walking curvature [1/m]")
    ap.add_argument("--directions", type=int, default=24)
    ap.add_argument("--phases", type=int, default=4)
    ap.add_argument("--dv-step", type=float, default=0.05, help="Δv grid step [m/s] (up to 1 m/s)")
    ap.add_argument("--gaits", default=",".join(GAITS), help=f"comma-separated, among {','.join(GAITS)}")
    ap.add_argument("--figure", type=Path, default=Path("docs/images/pushmap.png"))
    ap.add_argument("--data", type=Path, default=None,
                    help="also save() the result into this directory; its chunks/ folder keeps the finished "
                         "chunks, so the same command resumes after Ctrl-C")
    ap.add_argument("--chunk-size", type=int, default=DEFAULT_CHUNK_CELLS,
                    help=f"robots per chunk (memory grows with it; default {DEFAULT_CHUNK_CELLS})")
    ap.add_argument("--workers", type=int, default=None, help="worker processes (default: every core)")
    ap.add_argument("--compare-reflex", action="store_true",
                    help="run the map without and with simulation.stepping_reflex; --figure gets the comparison")
    ap.add_argument("--quiet", action="store_true", help="no progress bar and no job size")
    ap.add_argument("--progress", action="store_true", help="show the progress bar even if stderr is not a TTY")
    args = ap.parse_args(argv)
    if not args.dv_step > 0:
        raise ParameterError(f"--dv-step = {args.dv_step} must be > 0")
    dvs = np.round(np.arange(args.dv_step, 1.0 + 1e-9, args.dv_step), 4)
    gaits = tuple(g.strip() for g in args.gaits.split(",") if g.strip())
    show = progress_enabled(quiet=args.quiet, force=args.progress)

    def one_map(name: str, reflex: bool | None, folder: Path | None) -> PushMapResult:
        chunks = None if folder is None else folder / "chunks"
        if show and args.compare_reflex:
            print(f"# {name}", file=sys.stderr)
        return push_map(gaits=gaits, speed_m_s=args.speed, curvature_1_m=args.curvature,
                        directions=args.directions, phases=args.phases, delta_v_m_s=dvs, reflex=reflex,
                        workers=args.workers, chunk_size=args.chunk_size, chunk_dir=chunks, progress=show,
                        show_size=not args.quiet)

    try:
        if args.compare_reflex:
            runs = [one_map(name, flag, None if args.data is None else args.data / name)
                    for name, flag in (("paper", False), ("reflex", True))]
            for name, res in zip(("paper", "reflex"), runs, strict=True):
                print(f"# {name}: {res.meta['robots']} robots in {res.wall_time_s:.1f} s")
                for g, s in res.summary().items():
                    per = " ".join(f"{d}:{v:.2f}" for d, v in s["per_direction_m_s"].items())
                    mean = " ".join(f"{d}:{v:.3f}" for d, v in s["phase_mean_m_s"].items())
                    print(f"{name} {g}: every direction {s['every_direction_m_s']:.2f} m/s; survived "
                          f"{100 * s['survived_fraction']:.1f} % of the grid; every phase [deg:m/s] {per}; "
                          f"mean over phases {mean}")
                if args.data is not None:
                    res.save(args.data / name, figure=False)
            args.figure.parent.mkdir(parents=True, exist_ok=True)
            reflex_comparison_figure(runs[0], runs[1], args.figure)
            print(f"wrote {args.figure}")
            return 0
        res = one_map("push map", None, args.data)
    except KeyboardInterrupt:
        where = (f"the finished chunks are kept in {args.data}/: run the same command again to resume"
                 if args.data is not None else "nothing was kept (give --data DIR to keep the finished chunks)")
        print(f"interrupted: {where}", file=sys.stderr)
        return 130
    resumed = f", {res.meta['chunks_resumed']} of {res.meta['chunks']} chunks resumed" if res.meta["chunks_resumed"] \
        else ""
    print(f"# {res.meta['robots']} robots, {res.meta['robot_steps']:,} robot-steps in {res.wall_time_s:.1f} s"
          f"{resumed}")
    for g, s in res.summary().items():
        per = " ".join(f"{d}:{v:.2f}" for d, v in s["per_direction_m_s"].items())
        print(f"{g}: survived in every direction and phase up to {s['every_direction_m_s']:.2f} m/s; per direction "
              f"[deg:m/s] {per}")
    b1 = dict(zip((f"{math.degrees(d):.0f}" for d in res.directions_rad), res.bound_one_step_m_s, strict=True))
    print("LIPM 1-step bound [deg:m/s]: " + " ".join(f"{d}:{v:.2f}" for d, v in b1.items()))
    args.figure.parent.mkdir(parents=True, exist_ok=True)
    res.figure(args.figure)
    if args.data is not None:
        res.save(args.data, figure=False)
    print(f"wrote {args.figure}")
    return 0

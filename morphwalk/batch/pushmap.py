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

from morphwalk import capturability
from morphwalk.capturability import GaitState
from morphwalk.commands import Command
from morphwalk.errors import ParameterError
from morphwalk.parameters import PRESETS, Parameters
from morphwalk.pushes import Push
from morphwalk.results import atomic_write_text

from .simulator import BatchSimulator
from .spec import RobotSpec

if TYPE_CHECKING:
    from morphwalk.progress import Progress

GAITS = ("standing", "stepping", "walking")

#: Time before the first push [s]: the gait has settled on its limit cycle.
SETTLE_S = 4.0


def walking_gait(speed_m_s: float) -> str:
    """The gait key of walking at ``speed_m_s`` in a map of several walking speeds: ``"walking-0.3"``."""
    return f"walking-{speed_m_s:g}"


def gait_speed_m_s(gait: str, speed_m_s: float) -> float:
    """The walking speed of a gait key [m/s] (``"walking"``: ``speed_m_s``; ``"walking-0.3"``: 0.3)."""
    if gait.startswith("walking-"):
        try:
            return float(gait.removeprefix("walking-"))
        except ValueError:
            pass
        raise ParameterError(f"gait = {gait!r} is not known; walking at a given speed is written walking-0.3")
    return speed_m_s


def _gait_command(gait: str, speed_m_s: float, curvature_1_m: float) -> Command:
    if gait == "standing":
        return Command()
    if gait == "stepping":
        return Command(step=True)
    if gait == "walking" or gait.startswith("walking-"):
        return Command(speed=gait_speed_m_s(gait, speed_m_s), curvature=curvature_1_m)
    raise ParameterError(f"gait = {gait!r} is not known; choose among {', '.join(GAITS)} (or walking-<speed>)")


def gait_title(gait: str, speed_m_s: float, curvature_1_m: float) -> str:
    """How a gait is named in figures and tables: ``"walking 0.15 m/s"`` (with κ when curved)."""
    if gait == "standing":
        return "standing"
    if gait == "stepping":
        return "stepping in place"
    curve = f", κ = {curvature_1_m:g} 1/m" if curvature_1_m else ""
    return f"walking {gait_speed_m_s(gait, speed_m_s):g} m/s{curve}"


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
        bound_zero_step_m_s, bound_one_step_m_s: LIPM capturability bounds per direction [m/s] (standing
            posture, no swing time: the comparison line of earlier maps).
        time_aware_bound_m_s: Per gait, ``(K, D, P)`` time-aware capturability bounds [m/s] for
            ``bound_steps[k]`` steps (:mod:`morphwalk.capturability`); empty when not computed (maps saved
            before it existed).
        bound_steps: The step counts of ``time_aware_bound_m_s``.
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
    time_aware_bound_m_s: dict[str, np.ndarray] = field(default_factory=dict)
    bound_steps: tuple[int, ...] = ()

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

    def time_aware_bound(self, gait: str, steps: int | None = None) -> np.ndarray:
        """``(D, P)`` the time-aware ``steps``-step bound [m/s] (default: the most steps computed).

        Raises:
            ParameterError: The bound was not computed for this map or for that step count.
        """
        if gait not in self.time_aware_bound_m_s:
            raise ParameterError(f"this push map has no time-aware bound for gait {gait!r} (run push_map with "
                                 f"bound_steps, e.g. (0, 1, 2, 3, 4))")
        n = max(self.bound_steps) if steps is None else steps
        if n not in self.bound_steps:
            raise ParameterError(f"steps = {n} is not among the bound's step counts {list(self.bound_steps)}")
        return self.time_aware_bound_m_s[gait][self.bound_steps.index(n)]

    def bound_ratio(self, gait: str, steps: int | None = None) -> np.ndarray:
        """``(D, P)`` largest Δv survived over the time-aware bound, per direction and phase (1 where the
        bound is 0)."""
        bound = self.time_aware_bound(gait, steps)
        lv = self.largest_survivable(gait)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(bound > 0, lv / np.where(bound > 0, bound, 1.0), 1.0)

    def report(self, steps: int | None = None) -> dict[str, Any]:
        """The map as plain data (what ``pushmap --json`` prints): grid, parameters, and per gait and
        direction the Δv survived at every phase, the mean over phases and the time-aware bound."""
        degrees = [round(math.degrees(float(d)), 3) for d in self.directions_rad]
        n = (max(self.bound_steps) if self.bound_steps else None) if steps is None else steps
        p = self.parameters if self.parameters is not None else Parameters()
        out: dict[str, Any] = {
            "grid": {"directions_deg": degrees, "phases": [round(float(x), 6) for x in self.phases],
                     "delta_v_m_s": [round(float(x), 6) for x in self.delta_v_m_s]},
            "parameters": {"push_duration_s": self.push_duration_s, "after_s": self.meta.get("after_s"),
                           "speed_m_s": self.speed_m_s, "curvature_1_m": self.curvature_1_m,
                           "stepping_reflex": p.simulation.stepping_reflex, "zeta_1_s": p.controller.zeta,
                           "max_foot_speed_m_s": p.robot.max_foot_speed_m_s,
                           "min_swing_s": self.meta.get("min_swing_s", p.simulation.reflex_swing_s),
                           "max_step_forward_m": p.robot.max_step_forward_m,
                           "max_step_backward_m": p.robot.max_step_backward_m,
                           "min_step_width_m": p.robot.min_step_width_m, "max_step_width_m": p.robot.max_step_width_m,
                           "bound_steps": list(self.bound_steps), "ratio_steps": n,
                           "overrides": self.meta.get("overrides", {})},
            "gaits": {}}
        for g in self.gaits:
            lv = self.largest_survivable(g)
            rows = {}
            for di, deg in enumerate(degrees):
                row: dict[str, Any] = {"every_phase_m_s": float(lv[di].min()),
                                       "mean_m_s": round(float(lv[di].mean()), 4),
                                       "per_phase_m_s": [float(v) for v in lv[di]]}
                if n is not None and g in self.time_aware_bound_m_s:
                    bound = self.time_aware_bound(g, n)[di]
                    ratio = self.bound_ratio(g, n)[di]
                    row["bound_m_s"] = {str(k): round(float(self.time_aware_bound(g, k)[di].min()), 4)
                                        for k in self.bound_steps}
                    row["bound_per_phase_m_s"] = [round(float(v), 4) for v in bound]
                    row["ratio_every_phase"] = round(float(lv[di].min() / bound.min()), 4) if bound.min() > 0 \
                        else None
                    row["ratio_worst_phase"] = round(float(ratio.min()), 4)
                rows[f"{deg:g}"] = row
            out["gaits"][g] = {"title": gait_title(g, self.speed_m_s, self.curvature_1_m),
                               "every_direction_m_s": float(lv.min()),
                               "survived_fraction": round(self.survived_fraction(g), 4), "directions": rows}
        return out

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
                                                            "largest_survivable", "report")}
        steps = tuple(int(k) for k in data["time_aware_steps"]) if "time_aware_steps" in data.files else ()
        bounds = {g: data[f"time_aware_bound_{g}"] for g in gaits if f"time_aware_bound_{g}" in data.files}
        return cls(gaits, data["directions_rad"], data["delta_v_m_s"], data["phases"],
                   {g: data[f"survived_{g}"] for g in gaits}, meta["speed_m_s"], meta["curvature_1_m"],
                   meta["push_duration_s"], data["bound_zero_step_m_s"], data["bound_one_step_m_s"], meta=extra,
                   time_aware_bound_m_s=bounds, bound_steps=steps)

    def save(self, directory: str | Path, *, figure: bool = True) -> list[Path]:
        """Write ``pushmap.npz``, ``pushmap.json`` (summary) and ``pushmap.png`` into ``directory``."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        written = [out / "pushmap.npz", out / "pushmap.json"]
        tmp = out / ".pushmap.npz.tmp.npz"                 # each file appears whole or not at all
        np.savez_compressed(tmp, directions_rad=self.directions_rad, delta_v_m_s=self.delta_v_m_s,
                            phases=self.phases, **{f"survived_{g}": v for g, v in self.survived.items()},
                            bound_zero_step_m_s=self.bound_zero_step_m_s, bound_one_step_m_s=self.bound_one_step_m_s,
                            **({"time_aware_steps": np.asarray(self.bound_steps, dtype=int)}
                               if self.bound_steps else {}),
                            **{f"time_aware_bound_{g}": v for g, v in self.time_aware_bound_m_s.items()})
        os.replace(tmp, written[0])
        atomic_write_text(written[1], json.dumps({"speed_m_s": self.speed_m_s, "curvature_1_m": self.curvature_1_m,
                                                  "push_duration_s": self.push_duration_s, **self.meta,
                                                  "largest_survivable": self.summary(), "report": self.report()},
                                                 indent=1))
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
            ax.plot(fine, b1, color="k", lw=1.2, ls="--", label="LIPM 1-step bound, standing, no swing time")
            ax.plot(fine, b0, color="0.5", lw=1.0, ls=":", label="LIPM 0-step bound, standing")
            _plot_time_aware(ax, self, g, closed)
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
    return _states_at(run, times, headings, params)


def _states_at(run: Any, times: Sequence[float], headings: Sequence[float], params: Parameters) -> list[GaitState]:
    """:class:`GaitState` of a logged run at ``times`` in the frame of ``headings``, COM at the origin."""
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
             on_chunk: Callable[[int, int], None] | None = None, show_size: bool | None = None,
             speeds_m_s: Sequence[float] | None = None,
             bound_steps: Sequence[int] | None = capturability.STEPS,
             bound_min_swing_s: float | None = None) -> PushMapResult:
    """Survival of single pushes over direction × Δv × phase for each gait, run in chunks.

    Args:
        gaits: Among ``"standing"``, ``"stepping"`` (in place), ``"walking"`` (at ``speed_m_s``) and
            ``"walking-<speed>"`` (e.g. ``"walking-0.3"``).
        speed_m_s, curvature_1_m: The walking gait's command.
        speeds_m_s: Several walking speeds [m/s]: ``"walking"`` in ``gaits`` becomes one gait per speed,
            ``"walking-0.15"``, ``"walking-0.3"``, ... (``None``: just ``speed_m_s``).
        bound_steps: Step counts of the time-aware capturability bound computed for each gait and phase
            (:mod:`morphwalk.capturability`; ``None`` or empty: none).
        bound_min_swing_s: The bound's shortest swing [s] (``None``: ``simulation.reflex_swing_s``; 0: only
            the foot speed limits a swing).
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
    if bound_min_swing_s is not None and not bound_min_swing_s >= 0:
        raise ParameterError(f"bound_min_swing_s = {bound_min_swing_s} must be >= 0 s")
    if speeds_m_s is not None:
        if len(speeds_m_s) == 0 or any(not v > 0 for v in speeds_m_s):
            raise ParameterError(f"speeds_m_s = {list(speeds_m_s)} must be walking speeds > 0 m/s")
        gaits = [x for g in gaits for x in ([walking_gait(float(v)) for v in speeds_m_s] if g == "walking" else [g])]
    if len(set(gaits)) != len(gaits):
        raise ParameterError(f"gaits = {list(gaits)} names a gait twice")
    for g in gaits:
        _gait_command(g, speed_m_s, curvature_1_m)          # an unknown gait fails before any run
    dirs = -math.pi + 2 * math.pi * np.arange(directions) / directions
    phase_grid = np.arange(phases) / phases
    grid = _Grid(tuple(gaits), tuple((directions, len(dvs), phases if g != "standing" else 1) for g in gaits))
    dt = params.simulation.dt_s
    period = params.controller.lateral_period_s / 2
    end_guess = settle_s + 3 * period + 0.1 + after_s                # the largest push time, before running
    estimate = budget.pushmap_estimate(grid.cells, end_guess, dt, chunk_size=chunk_size).check()

    commands, times, headings, states = [], [], [], []
    end_s = 0.0
    for g in gaits:
        cmd = _gait_command(g, speed_m_s, curvature_1_m)
        ph = phase_grid if g != "standing" else phase_grid[:1]
        t, h, run = _reference_run(g, cmd, params, ph, settle_s)
        commands.append(cmd)
        times.append(t)
        headings.append(h)
        states.append(_states_at(run, t, h, params))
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
    steps = tuple(sorted({int(k) for k in bound_steps})) if bound_steps else ()
    limits = capturability.limits_from_parameters(params, min_swing_s=bound_min_swing_s)
    time_aware = {g: capturability.capture_bounds(states[gi], dirs, limits, steps=steps,
                                                  push_duration_s=push_duration_s)
                  for gi, g in enumerate(gaits)} if steps else {}
    return PushMapResult(tuple(gaits), dirs, dvs, phase_grid, survived, speed_m_s, curvature_1_m, push_duration_s,
                         b0, b1, wall, {"robots": grid.cells, "robot_steps": robot_steps, "chunks": n_chunks,
                                        "chunks_resumed": resumed, "after_s": after_s,
                                        "min_swing_s": limits.min_swing_s}, params,
                         time_aware, steps)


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
    aware = [float(result.time_aware_bound(g).min(axis=1).max()) for g in result.gaits
             if g in result.time_aware_bound_m_s]
    top = max(float(bounds[1].max()), float(result.delta_v_m_s.max()), *aware) * 1.02
    return plt, fig, axes, closed, fine, bounds, top


def _plot_time_aware(ax: Any, result: PushMapResult, gait: str, closed: np.ndarray) -> None:
    """The time-aware bound (most steps computed) at every phase, per direction, if the map has it."""
    if gait not in result.time_aware_bound_m_s:
        return
    n = max(result.bound_steps)
    b = result.time_aware_bound(gait, n).min(axis=1)
    ax.plot(closed, np.append(b, b[0]), color="tab:green", lw=1.8, ls="-", marker="s", ms=2.5,
            label=f"time-aware {n}-step bound, every phase")


def _finish_panels(plt: Any, fig: Any, axes: np.ndarray, result: PushMapResult, top: float, path: str | Path,
                   title: str) -> Path:
    """Orientation (0° = forward at the top, 90° = left), radial ticks, gait titles, one legend below."""
    ticks = [t for t in np.arange(0.25, top, 0.25) if t < top]
    for ax, g in zip(axes, result.gaits, strict=True):
        ax.set_theta_zero_location("N")
        ax.set_ylim(0, top)
        ax.set_rticks(ticks)
        ax.set_rlabel_position(112.5)
        ax.tick_params(labelsize=8)
        ax.set_title(gait_title(g, result.speed_m_s, result.curvature_1_m), fontsize=10, pad=14)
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
    """Polar figure per gait: Δv survived at every phase, the ``paper`` preset (the paper's rule alone)
    against the default controller (stepping reflex, steps from standing; same grid), with the bounds."""
    plt, fig, axes, closed, fine, (_, b1), top = _polar_panels(paper)
    for ax, g in zip(axes, paper.gaits, strict=True):
        for res, color, label in ((paper, "tab:blue", "paper preset"),
                                  (reflex, "tab:red", "default (reflex, steps from standing)")):
            w, m = res.worst_phase(g), res.phase_mean(g)
            ax.plot(closed, np.append(w, w[0]), color=color, lw=2, marker="o", ms=3, label=f"{label}: every phase")
            ax.plot(closed, np.append(m, m[0]), color=color, lw=1.0, ls="-.", label=f"{label}: mean over phases")
        ax.plot(fine, b1, color="k", lw=1.0, ls="--", label="LIPM 1-step bound, standing, no swing time")
        _plot_time_aware(ax, paper, g, closed)
    return _finish_panels(plt, fig, axes, paper, top, path,
                          "Largest Δv [m/s] survived at every phase and on average over the phases, by push "
                          f"direction (0° = forward, 90° = left); {len(paper.phases)} phases per step")


def parse_set_options(texts: Sequence[str]) -> dict[str, Any]:
    """``--set section.key=value`` options (TOML literals, as ``morphwalk run --set``) as parameter overrides.

    Raises:
        ParameterError: Not ``key=value`` with ``key`` a ``section.field`` parameter key.
    """
    from morphwalk.errors import ScenarioError
    from morphwalk.scenarios.loader import parse_override

    out: dict[str, Any] = {}
    for text in texts:
        try:
            ov = parse_override(text)
        except ScenarioError as exc:
            raise ParameterError(f"--set {text!r}: {exc}") from exc
        if not ov.key.startswith("parameters."):
            raise ParameterError(f"--set {text!r}: the push map takes parameter keys only (section.field with a "
                                 f"section among controller, robot, limits, simulation)")
        out[ov.key.removeprefix("parameters.")] = ov.value
    return out


def _int_list(text: str) -> tuple[int, ...]:
    return tuple(int(x) for x in text.split(",") if x.strip())


def _float_list(text: str) -> tuple[float, ...]:
    return tuple(float(x) for x in text.split(",") if x.strip())


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m morphwalk.batch pushmap``: compute the push map, print the summary, draw the figure.

    With ``--data DIR`` the finished chunks are kept in ``DIR/chunks/``: after Ctrl-C the same
    command resumes where it stopped. With ``--json`` stdout is one JSON object
    (:meth:`PushMapResult.report`; ``{"paper": ..., "reflex": ...}`` with ``--compare-paper``) and
    every other line goes to stderr. Returns the exit code (0, or 130 when interrupted).
    """
    import argparse
    import sys

    from morphwalk.progress import progress_enabled

    ap = argparse.ArgumentParser(description="Push survival map (direction × Δv × phase) for three gaits.")
    ap.add_argument("--speed", type=float, default=0.15, help="walking speed [m/s]")
    ap.add_argument("--speeds", type=_float_list, default=None,
                    help="several walking speeds [m/s], e.g. 0.15,0.3: one walking gait per speed (replaces --speed)")
    ap.add_argument("--curvature", type=float, default=0.0, help="walking curvature [1/m]")
    ap.add_argument("--directions", type=int, default=24)
    ap.add_argument("--phases", type=int, default=4)
    ap.add_argument("--dv-step", type=float, default=0.05, help="Δv grid step [m/s]")
    ap.add_argument("--dv-max", type=float, default=1.0,
                    help="largest Δv of the grid [m/s] (default 1; above the bound's largest cell, no cell of the "
                         "map is cut off by the grid)")
    ap.add_argument("--gaits", default=",".join(GAITS),
                    help=f"comma-separated, among {','.join(GAITS)} (and walking-<speed>)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="change a parameter, e.g. --set simulation.stepping_reflex=true (repeatable)")
    ap.add_argument("--bound-steps", type=_int_list, default=capturability.STEPS,
                    help="step counts of the time-aware capturability bound (default 0,1,2,3,4; '' for none)")
    ap.add_argument("--bound-min-swing", type=float, default=None, metavar="S",
                    help="shortest swing of the time-aware bound [s] (default simulation.reflex_swing_s; 0: the "
                         "foot speed alone)")
    ap.add_argument("--figure", type=Path, default=Path("docs/images/pushmap.png"))
    ap.add_argument("--data", type=Path, default=None,
                    help="also save() the result into this directory; its chunks/ folder keeps the finished "
                         "chunks, so the same command resumes after Ctrl-C")
    ap.add_argument("--chunk-size", type=int, default=DEFAULT_CHUNK_CELLS,
                    help=f"robots per chunk (memory grows with it; default {DEFAULT_CHUNK_CELLS})")
    ap.add_argument("--workers", type=int, default=None, help="worker processes (default: every core)")
    ap.add_argument("--preset", default="default", choices=sorted(PRESETS),
                    help="parameter preset the --set options apply to: default (stepping reflex, steps from "
                         "standing) or paper (the paper's rule alone)")
    ap.add_argument("--compare-paper", "--compare-reflex", dest="compare_paper", action="store_true",
                    help="run the map with the paper preset and with the given parameters; --figure gets the "
                         "comparison")
    ap.add_argument("--json", action="store_true",
                    help="print the result as one JSON object on stdout (everything else on stderr)")
    ap.add_argument("--quiet", action="store_true", help="no progress bar and no job size")
    ap.add_argument("--progress", action="store_true", help="show the progress bar even if stderr is not a TTY")
    args = ap.parse_args(argv)
    if not args.dv_step > 0:
        raise ParameterError(f"--dv-step = {args.dv_step} must be > 0")
    if not args.dv_max >= args.dv_step or not math.isfinite(args.dv_max):
        raise ParameterError(f"--dv-max = {args.dv_max} must be finite and at least --dv-step ({args.dv_step})")
    dvs = np.round(np.arange(args.dv_step, args.dv_max + 1e-9, args.dv_step), 4)
    gaits = tuple(g.strip() for g in args.gaits.split(",") if g.strip())
    show = progress_enabled(quiet=args.quiet, force=args.progress)
    overrides = parse_set_options(args.set)
    params = Parameters.preset(args.preset).with_overrides(overrides)
    out = sys.stderr if args.json else sys.stdout

    def say(text: str) -> None:
        print(text, file=out)

    def one_map(name: str, parameters: Parameters, folder: Path | None) -> PushMapResult:
        chunks = None if folder is None else folder / "chunks"
        if show and args.compare_paper:
            print(f"# {name}", file=sys.stderr)
        res = push_map(gaits=gaits, speed_m_s=args.speed, curvature_1_m=args.curvature, speeds_m_s=args.speeds,
                       directions=args.directions, phases=args.phases, delta_v_m_s=dvs,
                       parameters=parameters, workers=args.workers, chunk_size=args.chunk_size, chunk_dir=chunks,
                       progress=show, show_size=not args.quiet, bound_steps=args.bound_steps,
                       bound_min_swing_s=args.bound_min_swing)
        res.meta["overrides"] = overrides
        return res

    def bound_line(res: PushMapResult, g: str) -> str:
        if g not in res.time_aware_bound_m_s:
            return ""
        n = max(res.bound_steps)
        b = res.time_aware_bound(g, n).min(axis=1)
        ratio = res.bound_ratio(g, n).min(axis=1)
        return (f"\n  time-aware {n}-step bound at every phase [deg:m/s] "
                + " ".join(f"{math.degrees(d):.0f}:{v:.2f}" for d, v in zip(res.directions_rad, b, strict=True))
                + f"\n  survived/bound, worst phase: {100 * ratio.min():.0f} % (every direction)")

    try:
        if args.compare_paper:
            paper = Parameters.preset("paper").with_overrides(overrides)
            runs = [one_map(name, chosen, None if args.data is None else args.data / name)
                    for name, chosen in (("paper", paper), ("reflex", params))]
            for name, res in zip(("paper", "reflex"), runs, strict=True):
                say(f"# {name}: {res.meta['robots']} robots in {res.wall_time_s:.1f} s")
                for g, s in res.summary().items():
                    per = " ".join(f"{d}:{v:.2f}" for d, v in s["per_direction_m_s"].items())
                    mean = " ".join(f"{d}:{v:.3f}" for d, v in s["phase_mean_m_s"].items())
                    say(f"{name} {g}: every direction {s['every_direction_m_s']:.2f} m/s; survived "
                        f"{100 * s['survived_fraction']:.1f} % of the grid; every phase [deg:m/s] {per}; "
                        f"mean over phases {mean}{bound_line(res, g)}")
                if args.data is not None:
                    res.save(args.data / name, figure=False)
            args.figure.parent.mkdir(parents=True, exist_ok=True)
            reflex_comparison_figure(runs[0], runs[1], args.figure)
            say(f"wrote {args.figure}")
            if args.json:
                print(json.dumps({"paper": runs[0].report(), "reflex": runs[1].report()}, indent=1))
            return 0
        res = one_map("push map", params, args.data)
    except KeyboardInterrupt:
        where = (f"the finished chunks are kept in {args.data}/: run the same command again to resume"
                 if args.data is not None else "nothing was kept (give --data DIR to keep the finished chunks)")
        print(f"interrupted: {where}", file=sys.stderr)
        return 130
    resumed = f", {res.meta['chunks_resumed']} of {res.meta['chunks']} chunks resumed" if res.meta["chunks_resumed"] \
        else ""
    say(f"# {res.meta['robots']} robots, {res.meta['robot_steps']:,} robot-steps in {res.wall_time_s:.1f} s"
        f"{resumed}")
    for g, s in res.summary().items():
        per = " ".join(f"{d}:{v:.2f}" for d, v in s["per_direction_m_s"].items())
        say(f"{g}: survived in every direction and phase up to {s['every_direction_m_s']:.2f} m/s; per direction "
            f"[deg:m/s] {per}{bound_line(res, g)}")
    b1 = dict(zip((f"{math.degrees(d):.0f}" for d in res.directions_rad), res.bound_one_step_m_s, strict=True))
    say("LIPM 1-step bound, standing, no swing time [deg:m/s]: " + " ".join(f"{d}:{v:.2f}" for d, v in b1.items()))
    args.figure.parent.mkdir(parents=True, exist_ok=True)
    res.figure(args.figure)
    if args.data is not None:
        res.save(args.data, figure=False)
    say(f"wrote {args.figure}")
    if args.json:
        print(json.dumps(res.report(), indent=1))
    return 0

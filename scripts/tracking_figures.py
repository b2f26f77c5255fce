"""Speed and path tracking figures: a speed × curvature grid and speed-command step responses.

Writes ``docs/images/tracking-grid.png``, ``docs/images/tracking-step.png`` and the numbers of
``docs/tracking.md`` (printed too). Every robot of the grid and of the steps runs in one
:class:`morphwalk.batch.BatchSimulator` batch.

Run from the repository root::

    nice -n 10 python scripts/tracking_figures.py
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Rectangle

from morphwalk import Command, CommandSchedule, Parameters, SimulationResult
from morphwalk.batch import RobotSpec
from morphwalk.batch.chunked import run_in_chunks
from morphwalk.progress import progress_enabled

ROOT = Path(__file__).resolve().parent.parent
IMAGES = ROOT / "docs" / "images"
LOG_EVERY = 5

SPEEDS_M_S = np.round(np.arange(-0.3, 0.3001, 0.05), 3)
CURVATURES_1_M = np.round(np.arange(-3.0, 3.001, 0.5), 3)
GRID_DURATION_S = 25.0
GRID_SETTLE_S = 8.0

#: (label, speed before, speed after) of the step responses.
STEPS: tuple[tuple[float, float], ...] = ((0.0, 0.2), (0.1, 0.3), (0.2, 0.0))
STEP_AT_S = 8.0
STEP_DURATION_S = 16.0


@dataclass
class StepResponse:
    """One speed-command step: signals and rise times."""

    before: float
    after: float
    time_s: np.ndarray
    raw: np.ndarray
    applied: np.ndarray
    speed: np.ndarray
    speed_avg_time_s: np.ndarray
    speed_avg: np.ndarray
    rise_applied_s: float
    rise_applied_avg_s: float
    rise_speed_s: float
    delay_speed_s: float
    rise_speed_raw_s: float
    delay_speed_raw_s: float


def grid_specs(parameters: Parameters) -> list[RobotSpec]:
    """One robot per (speed, curvature) cell, walking first-person commands (steps even at v = 0)."""
    return [RobotSpec(parameters, Command(speed=float(v), curvature=float(k), step=True), label=f"v={v:g} k={k:g}")
            for v in SPEEDS_M_S for k in CURVATURES_1_M]


def step_specs(parameters: Parameters) -> list[RobotSpec]:
    """One robot per step: ``before`` until :data:`STEP_AT_S`, then ``after`` (stepping throughout)."""
    specs = []
    for before, after in STEPS:
        schedule = CommandSchedule([(0.0, Command(speed=before, step=True)),
                                    (STEP_AT_S, Command(speed=after, step=True))])
        specs.append(RobotSpec(parameters, schedule, label=f"{before:g}->{after:g} m/s"))
    return specs


def crossing_s(t: np.ndarray, y: np.ndarray, level: float, rising: bool, after_s: float) -> float:
    """First time at or after ``after_s`` at which ``y`` crosses ``level`` (linear interpolation) [s]."""
    mask = t >= after_s
    tt, yy = t[mask], y[mask]
    hit = np.nonzero(yy >= level if rising else yy <= level)[0]
    if len(hit) == 0:
        return math.nan
    j = hit[0]
    if j == 0:
        return float(tt[0])
    y0, y1 = yy[j - 1], yy[j]
    frac = (level - y0) / (y1 - y0) if y1 != y0 else 0.0
    return float(tt[j - 1] + frac * (tt[j] - tt[j - 1]))


def rise_time_s(t: np.ndarray, y: np.ndarray, before: float, after: float, lead_s: float = 0.0) -> tuple[float, float]:
    """10–90 % rise (or fall) time of ``y`` around the step, and the time from the step to 10 % [s].

    Crossings are searched from ``lead_s`` before the step on (a centred average moves before it).
    """
    rising = after > before
    lo = crossing_s(t, y, before + 0.1 * (after - before), rising, STEP_AT_S - lead_s)
    hi = crossing_s(t, y, before + 0.9 * (after - before), rising, STEP_AT_S - lead_s)
    return hi - lo, lo - STEP_AT_S


def step_response(res: SimulationResult, before: float, after: float) -> StepResponse:
    """Signals and rise times of one step run.

    The achieved speed is averaged over one lateral period, centred (so the average starts moving
    half a period before the step). As a reference for what that filter alone does, the applied
    command is averaged the same way: the difference of the two rise times is the controller's lag.
    """
    t = res.time_s
    speed = res.speed_along_path()
    avg = res.cycle_average(speed)
    window = len(speed) - len(avg) + 1
    t_avg = t[(window - 1) // 2: (window - 1) // 2 + len(avg)] + (0.5 * (t[1] - t[0]) if window % 2 == 0 else 0.0)
    applied = res.command_applied[:, 0]
    lead = res.parameters.controller.lateral_period_s
    rise_applied, _ = rise_time_s(t, applied, before, after)
    rise_applied_avg, _ = rise_time_s(t_avg, res.cycle_average(applied), before, after, lead)
    rise_speed, delay = rise_time_s(t_avg, avg, before, after, lead)
    rise_raw, delay_raw = rise_time_s(t, speed, before, after)
    return StepResponse(before, after, t, res.command_raw[:, 0], applied, speed, t_avg, avg,
                        rise_applied, rise_applied_avg, rise_speed, delay, rise_raw, delay_raw)


def grid_metrics(batch: object, n_v: int, n_k: int, settle_s: float) -> dict[str, np.ndarray]:
    """Speed error, lateral error and whether the turn-rate limit changed the command, per cell."""
    speed_err = np.full((n_v, n_k), np.nan)
    lateral = np.full((n_v, n_k), np.nan)
    limited = np.zeros((n_v, n_k), bool)
    fell = np.zeros((n_v, n_k), bool)
    applied_k = np.full((n_v, n_k), np.nan)
    for i in range(n_v * n_k):
        a, b = divmod(i, n_k)
        res = batch.result(i)  # type: ignore[attr-defined]
        fell[a, b] = res.fell
        keep = res.time_s >= settle_s
        raw = res.command_raw[keep]
        applied = res.command_applied[keep]
        speed = res.speed_along_path()[keep]
        speed_err[a, b] = float(np.mean(speed - raw[:, 0]))
        lat = res.cycle_average(res.lateral_offset_m()[keep])
        lateral[a, b] = float(np.sqrt(np.mean(lat ** 2)))
        applied_k[a, b] = float(np.mean(applied[:, 1]))
        limited[a, b] = bool(np.any(np.abs(applied[:, 1] - raw[:, 1]) > 1e-9))
    return {"speed_error_m_s": speed_err, "lateral_rms_m": lateral, "limited": limited, "fell": fell,
            "applied_curvature_1_m": applied_k}


def _heat(ax: plt.Axes, z: np.ndarray, limited: np.ndarray, title: str, unit: str, cmap: str,
          diverging: bool, fmt: str) -> None:
    """A heat map over curvature (x) × speed (y), values written in cells, limited cells hatched."""
    dk = CURVATURES_1_M[1] - CURVATURES_1_M[0]
    dv = SPEEDS_M_S[1] - SPEEDS_M_S[0]
    extent = (CURVATURES_1_M[0] - dk / 2, CURVATURES_1_M[-1] + dk / 2, SPEEDS_M_S[0] - dv / 2, SPEEDS_M_S[-1] + dv / 2)
    if diverging:
        m = float(np.nanmax(np.abs(z))) or 1.0
        im = ax.imshow(z, origin="lower", extent=extent, aspect="auto", cmap=cmap, vmin=-m, vmax=m)
    else:
        im = ax.imshow(z, origin="lower", extent=extent, aspect="auto", cmap=cmap, vmin=0.0)
    cb = ax.figure.colorbar(im, ax=ax, pad=0.02)
    cb.set_label(unit)
    norm = im.norm
    for a, v in enumerate(SPEEDS_M_S):
        for b, k in enumerate(CURVATURES_1_M):
            val = z[a, b]
            shade = norm(val)
            dark = shade < 0.25 or shade > 0.75 if diverging else shade > 0.6
            ax.text(k, v, format(val, fmt), ha="center", va="center", fontsize=6.5,
                    color="white" if dark else "black")
            if limited[a, b]:
                ax.add_patch(Rectangle((k - dk / 2, v - dv / 2), dk, dv, fill=False, hatch="///",
                                       edgecolor="0.35", linewidth=0.0))
    kk = np.linspace(extent[0], extent[1], 400)
    for sign in (1, -1):
        with np.errstate(divide="ignore"):
            vv = sign * 0.8 / np.abs(kk)
        ax.plot(kk, vv, color="k", linestyle="--", linewidth=1.0)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_xlabel("commanded curvature κ [1/m]")
    ax.set_ylabel("commanded speed $v_u^d$ [m/s]")
    ax.set_title(title)


def plot_grid(g: dict[str, np.ndarray], out: Path) -> None:
    """The two heat maps side by side."""
    fig, axes = plt.subplots(1, 2, figsize=(15, 6.2), constrained_layout=True)
    _heat(axes[0], g["speed_error_m_s"] * 1000.0, g["limited"],
          "speed-tracking error: mean(achieved − commanded speed)", "speed error [mm/s]", "RdBu_r", True, ".1f")
    _heat(axes[1], g["lateral_rms_m"] * 1e6, g["limited"],
          "lateral error: RMS of cycle-averaged −Δw", "lateral error RMS [µm]", "viridis", False, ".1f")
    fig.suptitle(f"Tracking over commanded speed × curvature ({GRID_DURATION_S:g} s runs, figures after "
                 f"{GRID_SETTLE_S:g} s). Hatched: the turn-rate limit |κv| ≤ 0.8 rad/s (dashed) reduced κ.",
                 fontsize=11)
    fig.savefig(out, dpi=130)
    plt.close(fig)


def plot_steps(steps: list[StepResponse], out: Path) -> None:
    """Commanded (raw, applied) and achieved (raw, cycle-averaged) speed around each step."""
    fig, axes = plt.subplots(len(steps), 1, figsize=(11, 3.2 * len(steps)), constrained_layout=True, sharex=True)
    for ax, s in zip(axes, steps, strict=True):
        ax.plot(s.time_s, s.speed, color="C2", linewidth=1.0, label="achieved speed along the path")
        ax.plot(s.speed_avg_time_s, s.speed_avg, color="C0", linewidth=2.0, label="achieved, cycle-averaged")
        ax.plot(s.time_s, s.raw, color="k", linestyle=":", linewidth=1.5, label="commanded (raw)")
        ax.plot(s.time_s, s.applied, color="C3", linestyle="--", linewidth=1.5, label="commanded (applied)")
        for frac in (0.1, 0.9):
            ax.axhline(s.before + frac * (s.after - s.before), color="0.6", linewidth=0.6, linestyle="-.")
        ax.set_xlim(STEP_AT_S - 1.5, STEP_AT_S + 3.0)
        ax.set_ylabel("speed [m/s]")
        ax.set_title(f"step {s.before:g} → {s.after:g} m/s at t = {STEP_AT_S:g} s — 10–90 % rise time: applied command "
                     f"{s.rise_applied_s:.2f} s, achieved {s.rise_speed_raw_s:.2f} s (10 % reached "
                     f"{s.delay_speed_raw_s:.2f} s after the step)\ncycle-averaged (centred, one lateral period): "
                     f"applied {s.rise_applied_avg_s:.2f} s, achieved {s.rise_speed_s:.2f} s", fontsize=9.5)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left", fontsize=8, ncol=2)
    axes[-1].set_xlabel("time [s]")
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Run the batch, write the two figures, print the numbers."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=IMAGES, help="folder of the PNGs")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--progress", action="store_true", help="show the progress bar even if stderr is not a TTY")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    parameters = Parameters()
    grid = grid_specs(parameters)
    steps = step_specs(parameters)
    n_v, n_k = len(SPEEDS_M_S), len(CURVATURES_1_M)
    batch = run_in_chunks(grid + steps, GRID_DURATION_S, log_every=LOG_EVERY, desc="tracking grid",
                          show_size=not args.quiet, progress=progress_enabled(quiet=args.quiet, force=args.progress))
    print(f"{len(grid) + len(steps)} robots × {GRID_DURATION_S:g} s in {batch.wall_time_s:.1f} s wall")
    g = grid_metrics(batch, n_v, n_k, GRID_SETTLE_S)
    responses = [step_response(batch.result(len(grid) + j), b, a) for j, (b, a) in enumerate(STEPS)]
    plot_grid(g, args.out / "tracking-grid.png")
    plot_steps(responses, args.out / "tracking-step.png")

    se, la, lim = g["speed_error_m_s"], g["lateral_rms_m"], g["limited"]
    print(f"falls: {int(g['fell'].sum())} of {n_v * n_k}; turn-rate-limited cells: {int(lim.sum())}")
    for name, z, unit, scale in (("speed error", se, "mm/s", 1000.0), ("lateral RMS", la, "µm", 1e6)):
        for label, sel in (("all", np.ones_like(lim)), ("unlimited", ~lim)):
            zz = np.where(sel, z, np.nan)
            a, b = np.unravel_index(np.nanargmax(np.abs(zz)), zz.shape)
            print(f"{name} ({label} cells): max |.| = {abs(z[a, b]) * scale:.3f} {unit} at v = {SPEEDS_M_S[a]:g} m/s, "
                  f"κ = {CURVATURES_1_M[b]:g} 1/m; median |.| = {np.nanmedian(np.abs(zz)) * scale:.3f} {unit}")
    for s in responses:
        print(f"step {s.before:g} -> {s.after:g} m/s: rise 10-90 % applied {s.rise_applied_s:.3f} s; cycle-averaged: "
              f"applied {s.rise_applied_avg_s:.3f} s, achieved {s.rise_speed_s:.3f} s "
              f"(10 % at {s.delay_speed_s:+.3f} s from the step, centred average); achieved without averaging "
              f"{s.rise_speed_raw_s:.3f} s (10 % after {s.delay_speed_raw_s:.3f} s)")
    print(f"lateral period (cycle-average window): {parameters.controller.lateral_period_s:.3f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Figures of a comparison: top views side by side, tracking against time, footstep timing, push maps."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from morphwalk.plotting import _style
from morphwalk.plotting.topview import plot_top_view

from .metrics import achieved_speed_and_curvature, command_changes
from .runner import CONTROLLERS, Comparison

COLOURS = {"morphwalk": "tab:blue", "placo": "tab:orange", "placo-adjust": "tab:green"}
LABELS = {"morphwalk": "morphwalk (dynamics morphing)", "placo": "placo (planned footsteps + DCM feedback)"}


def _save(figure: Any, path: Path) -> Path:
    return _style.write_atomically(path, lambda p: figure.savefig(p, dpi=110))


def top_views(comparison: Comparison, path: str | Path) -> Path:
    """Both walks seen from above on the same axes limits: side by side, or stacked for a long, narrow walk."""
    res = comparison.results
    pts = np.vstack([res[c].com_position_in_world for c in CONTROLLERS])
    lo, hi = pts.min(axis=0) - 0.15, pts.max(axis=0) + 0.15
    centre, span = 0.5 * (lo + hi), hi - lo
    span[1] = max(span[1], 0.5)                       # at least 0.5 m across, so the soles are legible
    lo, hi = centre - 0.5 * span, centre + 0.5 * span
    aspect = float(span[1] / span[0])
    width = 13.0
    stacked = aspect < 0.35
    if stacked:
        height = min(max(2 * width * aspect + 2.2, 4.0), 9.0)
        fig = _style.new_figure((width, height), layout="constrained")
        axes = fig.subplots(2, 1)
    else:
        height = min(max(width / 2 * aspect + 1.6, 3.8), 9.0)
        fig = _style.new_figure((width, height), layout="constrained")
        axes = fig.subplots(1, 2)
    for ax, name in zip(axes, CONTROLLERS, strict=True):
        m = comparison.metrics[name]
        fell = f", fell at {m['fall_time_s']:.2f} s" if m["fell"] else ""
        plot_top_view(res[name], ax=ax, title=f"{LABELS[name]}{fell}", time_shade=True)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal", adjustable="box")
        ax.legend(fontsize=7, loc="upper left", ncol=5 if stacked else 1)
    fig.suptitle(f"{comparison.scenario.name}: top views (axes in m; soles to scale, blue left, red right, "
                 "darker = later)")
    return _save(fig, Path(path))


def _command_lines(ax: Any, comparison: Comparison) -> None:
    for _, t, _ in command_changes(comparison.scenario.commands, comparison.scenario.duration_s):
        ax.axvline(t, color="0.6", lw=0.8, ls=":")
    for t, cmd in zip(comparison.scenario.commands.times_s, comparison.scenario.commands.commands, strict=True):
        if not cmd.wants_to_walk and t > 0:
            ax.axvline(t, color="k", lw=0.8, ls="--")


def time_series(comparison: Comparison, path: str | Path) -> Path:
    """Speed, curvature and lateral error against time for both controllers."""
    fig = _style.new_figure((11.0, 8.0), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for name in CONTROLLERS:
        r = comparison.results[name]
        speed, curvature = achieved_speed_and_curvature(r)
        c = COLOURS[name]
        axes[0].plot(r.time_s, r.speed_along_path(), color=c, lw=0.4, alpha=0.35)
        axes[0].plot(r.time_s, speed, color=c, lw=1.6, label=f"{name}: achieved (cycle average)")
        axes[1].plot(r.time_s, curvature, color=c, lw=1.6, label=f"{name}: achieved (cycle average)")
        axes[2].plot(r.time_s, 1e3 * r.lateral_offset_m(), color=c, lw=0.6, alpha=0.5)
        axes[2].plot(r.time_s, 1e3 * _centred(r, r.lateral_offset_m()), color=c, lw=1.6,
                     label=f"{name} (cycle average)")
    r0 = comparison.results["morphwalk"]
    axes[0].plot(r0.time_s, r0.command_applied[:, 0], color="k", lw=1.0, ls="--", label="command (rate-limited)")
    axes[1].plot(r0.time_s, r0.reference_curvature_1_m, color="k", lw=1.0, ls="--", label="path curvature")
    axes[0].set_ylabel("speed along the path [m/s]")
    axes[1].set_ylabel("curvature [1/m]")
    axes[2].set_ylabel("lateral offset from the path [mm]")
    axes[2].set_xlabel("time [s]")
    lim = float(np.nanmax(np.abs(r0.reference_curvature_1_m))) if r0.n else 1.0
    axes[1].set_ylim(-1.5 * lim - 0.3, 1.5 * lim + 0.3)
    for ax in axes:
        _command_lines(ax, comparison)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(f"{comparison.scenario.name}: tracking (thin: raw, thick: mean over one lateral period; "
                 "dotted: command changes, dashed: stop)")
    return _save(fig, Path(path))


def _centred(result: Any, signal: np.ndarray) -> np.ndarray:
    from .metrics import centred_average

    dt = float(result.time_s[1] - result.time_s[0]) if result.n > 1 else 1.0
    return centred_average(signal, round(result.parameters.controller.lateral_period_s / dt))


def footstep_timing(comparison: Comparison, path: str | Path) -> Path:
    """Touch-down times and step lengths of both controllers against time, with the command changes."""
    fig = _style.new_figure((11.0, 5.5), layout="constrained")
    ax_t, ax_l = fig.subplots(2, 1, sharex=True, height_ratios=(1, 2))
    for row, name in enumerate(CONTROLLERS):
        r = comparison.results[name]
        c = COLOURS[name]
        for side, marker in (("left", "^"), ("right", "v")):
            times = [e.time_s for e in r.events if e.kind == "touch-down" and e.foot == side]
            ax_t.plot(times, np.full(len(times), row), ls="none", marker=marker, color=c, ms=5,
                      label=f"{name}: {side} touch-down")
        prints = [f for f in r.footprints if f.time_s > 0]
        prev = {f.side: f for f in r.footprints if f.time_s == 0}
        t_s, length = [], []
        for f in prints:
            other = "right" if f.side == "left" else "left"
            if other in prev:
                a = prev[other]
                h = math.atan2(math.sin(a.yaw) + math.sin(f.yaw), math.cos(a.yaw) + math.cos(f.yaw))
                t_s.append(f.time_s)
                length.append((f.x - a.x) * math.cos(h) + (f.y - a.y) * math.sin(h))
            prev[f.side] = f
        ax_l.plot(t_s, 1e3 * np.asarray(length), color=c, marker="o", ms=3, lw=1.0, label=f"{name}")
    ax_t.set_yticks([0, 1], list(CONTROLLERS))
    ax_t.set_ylim(-0.6, 1.6)
    ax_t.set_title("touch-downs (▲ left, ▼ right)")
    ax_l.set_ylabel("step length along the heading [mm]")
    ax_l.set_xlabel("time [s]")
    for ax in (ax_t, ax_l):
        _command_lines(ax, comparison)
        ax.grid(alpha=0.3)
    ax_l.legend(fontsize=8, loc="upper right")
    fig.suptitle(f"{comparison.scenario.name}: footstep timing (dotted: command changes, dashed: stop)")
    return _save(fig, Path(path))


def comparison_figures(comparison: Comparison, out_dir: str | Path, prefix: str = "comparison") -> list[Path]:
    """Write ``{prefix}-top-<name>.png``, ``{prefix}-series-<name>.png``, ``{prefix}-steps-<name>.png``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    name = comparison.scenario.name
    return [top_views(comparison, out / f"{prefix}-top-{name}.png"),
            time_series(comparison, out / f"{prefix}-series-{name}.png"),
            footstep_timing(comparison, out / f"{prefix}-steps-{name}.png")]


def push_maps_figure(maps: dict[str, Any], path: str | Path) -> Path:
    """Largest survivable Δv per direction for both controllers (worst phase and phase mean), polar."""
    fig = _style.new_figure((7.5, 7.0), layout="constrained")
    ax = fig.add_subplot(projection="polar")
    first = next(iter(maps.values()))
    dirs = first.directions_rad
    closed = np.append(dirs, dirs[0])
    for name, pm in maps.items():
        lv = pm.largest_survivable("walking")
        worst, mean = lv.min(axis=1), lv.mean(axis=1)
        c = COLOURS[name]
        ax.plot(closed, np.append(worst, worst[0]), color=c, lw=2, marker="o", ms=4, label=f"{name}: every phase")
        ax.plot(closed, np.append(mean, mean[0]), color=c, lw=1.2, ls="--", label=f"{name}: mean over phases")
    fine = np.linspace(-math.pi, math.pi, 361)
    from morphwalk.batch.pushmap import one_step_capture_bound

    _, b1 = one_step_capture_bound(fine, first.parameters, first.push_duration_s)
    ax.plot(fine, b1, color="k", lw=1.0, ls=":", label="LIPM 1-step bound (same reach)")
    top = max(float(pm.largest_survivable("walking").max()) for pm in maps.values())
    ax.set_rlim(0.0, 1.3 * top + 0.1)                  # the bound may run off the plot: the maps matter here
    ax.set_theta_zero_location("N")
    ax.set_thetagrids(range(0, 360, 45), [f"{(a + 180) % 360 - 180}°" for a in range(0, 360, 45)])
    ax.set_rlabel_position(157.5)
    ax.set_title(f"Largest survivable Δv [m/s] by push direction (0° = forward, 90° = left)\n"
                 f"walking {first.speed_m_s:g} m/s, push {first.push_duration_s:g} s, {len(first.phases)} phases")
    fig.legend(loc="outside lower center", ncol=2, fontsize=8, frameon=False)
    return _save(fig, Path(path))

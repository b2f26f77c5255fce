"""Time series of a walk: commands, speed, lateral offset, foot heights, ZMP phase."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from morphwalk.plotting import _style
from morphwalk.results import speed_along_heading

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


def gait_period_s(result: Any) -> float | None:
    """Period [s] of the lateral oscillation, ``2π / (ζ √q_w)``, or None if it cannot be told.

    Uses the controller parameters when present, else twice the median interval between
    touch-downs.
    """
    controller = _style.field(_style.field(result, "parameters"), "controller")
    height_m = _style.field(controller, "com_height_m")
    q_w = _style.field(controller, "q_w")
    gravity_m_s2 = _style.field(controller, "gravity_m_s2", 9.80665)
    if height_m and q_w and q_w > 0:
        zeta_1_s = math.sqrt(gravity_m_s2 / height_m)
        return 2.0 * math.pi / (zeta_1_s * math.sqrt(q_w))
    landings_s = [mark.time_s for mark in _style.footprints(result)[2:]]
    if len(landings_s) >= 3:
        return 2.0 * float(np.median(np.diff(landings_s)))
    return None


def moving_average(values: np.ndarray, window_samples: int) -> np.ndarray:
    """Centred moving average; the window shrinks at both ends (no zero padding)."""
    values = np.asarray(values, dtype=float)
    window_samples = max(1, min(int(window_samples), values.size))
    cumulative = np.concatenate(([0.0], np.cumsum(values)))
    half = window_samples // 2
    index = np.arange(values.size)
    low = np.clip(index - half, 0, values.size)
    high = np.clip(index - half + window_samples, 0, values.size)
    return (cumulative[high] - cumulative[low]) / (high - low)


def speed_along_path_m_s(result: Any) -> np.ndarray:
    """COM velocity projected on the reference heading, ``v · (cos h, sin h)`` [m/s]."""
    return speed_along_heading(np.asarray(result.com_velocity_in_world, dtype=float),
                               np.asarray(result.reference_pose_in_world, dtype=float)[:, 2])


#: Most support-phase changes a time series shades (about 17 min of walking).
MAX_SUPPORT_BANDS = 5_000


def draw_support_bands(ax: Axes, time_s: np.ndarray, support_phase: np.ndarray) -> bool:
    """Shade the background of ``ax`` by support phase: left, right, double support.

    Each phase is one ``PolyCollection`` (gid ``support-left`` / ``support-right`` /
    ``support-double``) spanning the full height of the axes. Beyond :data:`MAX_SUPPORT_BANDS` phase
    changes (hours of walking: bands far narrower than a pixel, and a polygon each) nothing is drawn.
    Returns whether the bands were drawn.
    """
    if np.count_nonzero(np.diff(support_phase)) > MAX_SUPPORT_BANDS:
        return False
    transform = ax.get_xaxis_transform()
    # Extend each sample to the next one so that bands tile the time axis without gaps.
    edges_s = np.append(time_s, time_s[-1] + (time_s[-1] - time_s[-2] if time_s.size > 1 else 0.0))
    step_t = np.repeat(edges_s, 2)[1:-1]
    for value, gid, _label, colour in _style.SUPPORT_BANDS:
        mask = np.repeat(support_phase == value, 2)
        if not mask.any():
            continue
        band = ax.fill_between(
            step_t, 0.0, 1.0, where=mask, transform=transform, color=colour, linewidth=0.0, zorder=0
        )
        band.set_gid(gid)
    return True


#: Most points a line of the time series is drawn with: about two per pixel column of the figure at
#: 150 dpi (:func:`line_points`); longer logs are drawn by their envelope.
MAX_LINE_POINTS = 4_000


def line_points(time_s: np.ndarray, values: np.ndarray, max_points: int = MAX_LINE_POINTS, *,
                steps: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The points to draw a logged signal with, no more than about ``max_points`` of them.

    A signal up to ``max_points`` samples long, or one with NaN (a line broken on purpose), is drawn
    as it is. A longer one keeps, of every bucket of consecutive samples, its smallest and its largest
    value in time order, so the line's envelope (every peak of the sway) is drawn exactly and the
    figure looks the same at a fraction of the rendering cost. A piecewise-constant signal drawn as
    steps (``steps=True``, the raw commands) keeps only the samples where it changes, and the last.

    Args:
        time_s: Sample times [s].
        values: The signal, one value per sample.
        max_points: Largest number of points to draw.
        steps: The signal is drawn with ``drawstyle="steps-post"``.

    Returns:
        Times [s] and values to draw.
    """
    t = np.asarray(time_s, dtype=float)
    v = np.asarray(values, dtype=float)
    n = len(v)
    if n <= max_points or np.isnan(v).any():
        return t, v
    if steps:
        keep = np.flatnonzero(np.diff(v) != 0.0) + 1
        keep = np.concatenate(([0], keep, [n - 1]))
        return t[keep], v[keep]
    bucket = -(-2 * n // max_points)
    whole = n // bucket * bucket
    blocks = v[:whole].reshape(-1, bucket)
    lo, hi = blocks.argmin(axis=1), blocks.argmax(axis=1)
    first, second = np.minimum(lo, hi), np.maximum(lo, hi)
    starts = np.arange(0, whole, bucket)
    keep = np.stack([starts + first, starts + second], axis=1).ravel()
    keep = np.unique(np.concatenate(([0], keep, np.arange(whole, n), [n - 1])))
    return t[keep], v[keep]


def _mark_events(ax: Axes, result: Any) -> None:
    """Vertical lines at the pushes (purple) and at the fall (black, dashed)."""
    for mark in _style.pushes(result):
        ax.axvline(mark.time_s, color=_style.PUSH_COLOUR, linewidth=1.3, zorder=3).set_gid("push-line")
    fall = _style.fall_point_m(result)
    if fall is not None:
        ax.axvline(fall[0], color=_style.FALL_COLOUR, linestyle="--", linewidth=1.3, zorder=3).set_gid("fall-line")


def plot_time_series(result: Any) -> Figure:
    """Plot the walk over time in five stacked panels that share the time axis [s].

    1. Speed [m/s]: raw and applied (rate-limited) commanded speed, and the achieved COM speed
       along the path ``v · (cos h, sin h)`` with ``h`` the reference heading (thin), with its
       mean over one gait cycle (thick).
    2. Curvature [1/m]: raw and applied curvature (and the path's when it differs).
    3. Lateral offset of the COM from the path ``−Δw`` [mm].
    4. Foot heights [mm], left and right (like Fig. 11(c) of the paper).
    5. ZMP phase φ [-] of the support sole (NaN, so blank, in double support).

    Every panel has its background shaded by support phase (left, right, double support) and
    vertical lines at the pushes and at a fall.

    Args:
        result: A ``SimulationResult`` (or any object with the same attributes).

    Returns:
        The figure.
    """
    _style.require_matplotlib()
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    time_s = np.asarray(result.time_s, dtype=float)
    support_phase = np.asarray(result.support_phase)
    command_raw = np.asarray(result.command_raw, dtype=float)
    command_applied = np.asarray(result.command_applied, dtype=float)

    figure = _style.new_figure((11.0, 11.0), layout="constrained")
    axes = figure.subplots(5, 1, sharex=True)
    for ax in axes:
        shaded = draw_support_bands(ax, time_s, support_phase)
        _mark_events(ax, result)
        ax.grid(True, linewidth=0.4, alpha=0.6)

    def finish(ax: Axes) -> None:
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=8, frameon=False)

    # (1) Speed.
    ax = axes[0]
    speed_m_s = speed_along_path_m_s(result)
    ax.plot(*line_points(time_s, command_raw[:, 0], steps=True), color=_style.RAW_COMMAND_COLOUR, linewidth=1.6,
            drawstyle="steps-post", label="commanded (raw)")
    ax.plot(*line_points(time_s, command_applied[:, 0]), color=_style.APPLIED_COMMAND_COLOUR, linewidth=1.4,
            label="commanded (applied)")
    ax.plot(*line_points(time_s, speed_m_s), color=_style.ACHIEVED_COLOUR, linewidth=0.5, alpha=0.45,
            label="achieved along path")
    period_s = gait_period_s(result)
    if period_s and time_s.size > 2:
        window = round(period_s / float(np.median(np.diff(time_s))))
        ax.plot(*line_points(time_s, moving_average(speed_m_s, window)), color=_style.ACHIEVED_COLOUR, linewidth=1.4,
                label=f"achieved, mean over {period_s:.2f} s")
    ax.set_ylabel("speed [m/s]")
    finish(ax)

    # (2) Curvature.
    ax = axes[1]
    ax.plot(*line_points(time_s, command_raw[:, 1], steps=True), color=_style.RAW_COMMAND_COLOUR, linewidth=1.6,
            drawstyle="steps-post", label="commanded (raw)")
    ax.plot(*line_points(time_s, command_applied[:, 1]), color=_style.APPLIED_COMMAND_COLOUR, linewidth=1.4,
            label="commanded (applied)")
    path_curvature = getattr(result, "reference_curvature_1_m", None)
    if path_curvature is not None:
        path_curvature = np.asarray(path_curvature, dtype=float)
        if not np.allclose(path_curvature, command_applied[:, 1], atol=1e-6, equal_nan=True):
            ax.plot(*line_points(time_s, path_curvature), color=_style.REFERENCE_COLOUR, linestyle="--", linewidth=1.2,
                    label="reference path")
    ax.set_ylabel("curvature [1/m]")
    finish(ax)

    # (3) Lateral offset of the COM from the path.
    ax = axes[2]
    lateral_offset_mm = -1000.0 * np.asarray(result.state_in_moving_frame, dtype=float)[:, 1]
    ax.axhline(0.0, color=_style.REFERENCE_COLOUR, linestyle="--", linewidth=1.0, label="path")
    ax.plot(*line_points(time_s, lateral_offset_mm), color=_style.COM_COLOUR, linewidth=1.0,
            label="COM offset −Δw (left +)")
    ax.set_ylabel("lateral offset [mm]")
    finish(ax)

    # (4) Foot heights.
    ax = axes[3]
    ax.plot(*line_points(time_s, 1000.0 * np.asarray(result.left_foot_height_m)), color=_style.LEFT_COLOUR,
            linewidth=1.2, label="left foot")
    ax.plot(*line_points(time_s, 1000.0 * np.asarray(result.right_foot_height_m)), color=_style.RIGHT_COLOUR,
            linewidth=1.2, label="right foot")
    ax.set_ylabel("foot height [mm]")
    finish(ax)

    # (5) ZMP phase of the support sole.
    ax = axes[4]
    phase = np.asarray(result.zmp_phase, dtype=float)
    for value, colour, label in ((_style.LEFT_SUPPORT, _style.LEFT_COLOUR, "φ, left sole supports"),
                                 (_style.RIGHT_SUPPORT, _style.RIGHT_COLOUR, "φ, right sole supports")):
        ax.plot(time_s, np.where(support_phase == value, phase, np.nan), color=colour, linewidth=1.2, label=label)
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("ZMP phase φ [-]")
    ax.set_xlabel("time [s]")
    finish(ax)
    axes[0].set_xlim(time_s[0], time_s[-1])

    # One legend for the background bands and the event lines.
    handles: list[Any] = [Patch(facecolor=colour, label=label) for _value, _gid, label, colour in _style.SUPPORT_BANDS
                          if shaded]
    if not shaded:
        handles.append(Patch(facecolor="none", edgecolor="none",
                             label=f"support phases not shaded (more than {MAX_SUPPORT_BANDS:,} changes)"))
    if _style.pushes(result):
        handles.append(Line2D([], [], color=_style.PUSH_COLOUR, linewidth=1.3, label="push"))
    if _style.fall_point_m(result) is not None:
        handles.append(Line2D([], [], color=_style.FALL_COLOUR, linestyle="--", linewidth=1.3, label="fall"))
    figure.legend(handles=handles, loc="outside upper center", ncol=len(handles), fontsize=9, frameon=False)
    return figure

"""Magnified footprints and foot heights around a push, against the unpushed run (paper Fig. 11b, c)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from morphwalk.plotting import _style
from morphwalk.plotting.topview import draw_footprints, draw_push_arrows

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def footprints_in_window(result: Any, start_s: float, stop_s: float) -> list[_style.FootprintMark]:
    """Footprints on which a foot stands at some time between ``start_s`` and ``stop_s`` [s].

    A footprint is occupied from its touch-down until the next touch-down of the same foot.
    """
    marks = _style.footprints(result)
    selected = []
    for index, mark in enumerate(marks):
        later = [other.time_s for other in marks[index + 1 :] if other.side == mark.side]
        left_at_s = later[0] if later else np.inf
        if mark.time_s <= stop_s and left_at_s > start_s:
            selected.append(mark)
    return selected


def plot_push_comparison(pushed: Any, unpushed: Any, *, window_s: tuple[float, float] = (-0.5, 2.0)) -> Figure:
    """Compare the steps around the first push of ``pushed`` with the same walk without pushes.

    Top panel (like Fig. 11(b)): a magnified top view of the footprints occupied during
    ``[t_push + window_s[0], t_push + window_s[1]]``, filled and labelled with their touch-down
    time [s] for the pushed run, dotted outlines for the unpushed run; the COM trajectories of
    both runs over the window; the push arrow (head at the COM, length ∝ impulse).
    Bottom panel (like Fig. 11(c)): the foot heights [mm] of both runs over the window, the push
    shaded.

    Args:
        pushed: Result of the run with pushes.
        unpushed: Result of the same run without pushes.
        window_s: Time window relative to the start of the first push [s].

    Returns:
        The figure.

    Raises:
        ValueError: ``pushed`` has no push, or the window is empty.
    """
    _style.require_matplotlib()
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    push_marks = _style.pushes(pushed)
    if not push_marks:
        raise ValueError("plot_push_comparison needs a pushed run: `pushed` has no event of kind 'push'")
    if not window_s[1] > window_s[0]:
        raise ValueError(f"window_s must be (before, after) with before < after, got {window_s!r}")
    push = push_marks[0]
    start_s, stop_s = push.time_s + window_s[0], push.time_s + window_s[1]
    sole_length_m, sole_width_m = _style.sole_size_m(pushed)

    figure = _style.new_figure((9.0, 9.0), layout="constrained")
    top, bottom = figure.subplots(2, 1, height_ratios=(1.7, 1.0))

    # Top: magnified footprints.
    reference_marks = footprints_in_window(unpushed, start_s, stop_s)
    pushed_marks = footprints_in_window(pushed, start_s, stop_s)
    draw_footprints(top, reference_marks, sole_length_m, sole_width_m, filled=False, linestyle=":",
                    linewidth=1.4, gid_prefix="unpushed-footprint")
    draw_footprints(top, pushed_marks, sole_length_m, sole_width_m, time_shade=False, linewidth=1.2)
    for mark in pushed_marks:
        top.text(mark.x_m, mark.y_m, f"{mark.time_s:.2f}", ha="center", va="center", fontsize=7, zorder=6,
                 color="0.15")
    handles: list[Any] = [
        Patch(facecolor=_style.LEFT_COLOUR, edgecolor=_style.LEFT_COLOUR, alpha=0.4, label="left, pushed"),
        Patch(facecolor=_style.RIGHT_COLOUR, edgecolor=_style.RIGHT_COLOUR, alpha=0.4, label="right, pushed"),
        Patch(facecolor="none", edgecolor=_style.LEFT_COLOUR, linestyle=":", linewidth=1.4, label="left, no push"),
        Patch(facecolor="none", edgecolor=_style.RIGHT_COLOUR, linestyle=":", linewidth=1.4, label="right, no push"),
    ]
    for run, style, label in ((pushed, "-", "COM, pushed"), (unpushed, ":", "COM, no push")):
        time_s = np.asarray(run.time_s, dtype=float)
        inside = (time_s >= start_s) & (time_s <= stop_s)
        (line,) = top.plot(*np.asarray(run.com_position_in_world, dtype=float)[inside].T, color=_style.COM_COLOUR,
                           linestyle=style, linewidth=1.3, zorder=4, label=label)
        handles.append(line)
    draw_push_arrows(top, [push])
    handles.append(Line2D([], [], color=_style.PUSH_COLOUR, marker=">", linewidth=1.8, label="push"))
    fall = _style.fall_point_m(pushed)
    fall_in_window = fall is not None and fall[0] <= stop_s
    if fall_in_window:
        handles.append(_style.mark_fall(top, fall[0], fall[1], fall[2]))
    _style.finish_top_axes(top)
    top.set_title(
        f"Footprints around the push at {push.time_s:.2f} s ({push.label()}); "
        "numbers: touch-down time [s]"
    )
    top.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)

    # Bottom: foot heights of both runs.
    for run, style, suffix in ((pushed, "-", "pushed"), (unpushed, ":", "no push")):
        time_s = np.asarray(run.time_s, dtype=float)
        inside = (time_s >= start_s) & (time_s <= stop_s)
        for side, colour in (("left", _style.LEFT_COLOUR), ("right", _style.RIGHT_COLOUR)):
            height_mm = 1000.0 * np.asarray(getattr(run, f"{side}_foot_height_m"), dtype=float)
            bottom.plot(time_s[inside], height_mm[inside], color=colour, linestyle=style,
                        linewidth=1.5 if style == "-" else 1.3, label=f"{side}, {suffix}")
    duration_s = push.duration_s if np.isfinite(push.duration_s) else 0.0
    span = bottom.axvspan(push.time_s, push.time_s + max(duration_s, 1e-3), color=_style.PUSH_COLOUR, alpha=0.25,
                          linewidth=0.0, label=f"push {push.force_n:.0f} N")
    span.set_gid("push-span")
    if fall_in_window:
        bottom.axvline(fall[0], color=_style.FALL_COLOUR, linestyle="--", linewidth=1.3,
                       label="fall (pushed)").set_gid("fall-line")
    bottom.set_xlim(start_s, stop_s)
    bottom.set_xlabel("time [s]")
    bottom.set_ylabel("foot height [mm]")
    bottom.set_title("Height of the feet")
    bottom.grid(True, linewidth=0.4, alpha=0.6)
    bottom.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    return figure

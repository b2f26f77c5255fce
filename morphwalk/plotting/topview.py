"""Top view of a walk: footprints to scale, COM and ZMP trajectories, pushes (paper Fig. 10, 11a)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from morphwalk.plotting import _style

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

# Fill opacity of the oldest and of the newest footprint when shading by time.
_FOOTPRINT_ALPHA_RANGE = (0.08, 0.55)
_FOOTPRINT_ALPHA_FLAT = 0.3


def root_figure(ax: Axes) -> Figure:
    """The top-level Figure that holds ``ax`` (also when ``ax`` lives in a SubFigure)."""
    try:
        return ax.get_figure(root=True)
    except TypeError:  # matplotlib < 3.10
        figure = ax.figure
        while hasattr(figure, "figure") and figure.figure is not figure:
            figure = figure.figure
        return figure


def draw_footprints(
    ax: Axes,
    marks: Sequence[_style.FootprintMark],
    sole_length_m: float,
    sole_width_m: float,
    *,
    time_shade: bool = True,
    filled: bool = True,
    linestyle: str = "-",
    linewidth: float = 0.9,
    gid_prefix: str = "footprint",
) -> list[Any]:
    """Draw footprints as rectangles to scale, left and right in their own colours.

    Args:
        ax: Axes with metres on both axes.
        marks: Footprints to draw.
        sole_length_m: Sole length along the foot's yaw direction [m].
        sole_width_m: Sole width [m].
        time_shade: Fill older footprints lighter than newer ones.
        filled: Fill the soles; outlines only when False.
        linestyle: Line style of the outlines (``":"`` for a reference run).
        linewidth: Line width of the outlines [pt].
        gid_prefix: Each rectangle gets the gid ``f"{gid_prefix}-{side}"``.

    Returns:
        The ``matplotlib.patches.Rectangle`` patches, in the order of ``marks``.
    """
    from matplotlib.colors import to_rgba
    from matplotlib.patches import Rectangle

    if marks:
        first_s = marks[0].time_s
        span_s = max(marks[-1].time_s - first_s, 1e-9)
    rectangles = []
    for mark in marks:
        colour = _style.SIDE_COLOURS.get(mark.side, "0.5")
        if not filled:
            face = "none"
        elif time_shade:
            low, high = _FOOTPRINT_ALPHA_RANGE
            face = to_rgba(colour, low + (high - low) * (mark.time_s - first_s) / span_s)
        else:
            face = to_rgba(colour, _FOOTPRINT_ALPHA_FLAT)
        rectangle = Rectangle(
            (mark.x_m - 0.5 * sole_length_m, mark.y_m - 0.5 * sole_width_m),
            sole_length_m,
            sole_width_m,
            angle=math.degrees(mark.yaw_rad),
            rotation_point="center",
            facecolor=face,
            edgecolor=colour,
            linewidth=linewidth,
            linestyle=linestyle,
            zorder=1,
        )
        rectangle.set_gid(f"{gid_prefix}-{mark.side}")
        ax.add_patch(rectangle)
        rectangles.append(rectangle)
    return rectangles


def push_arrow_scale(marks: Sequence[_style.PushMark], extent_m: float) -> float:
    """One scale for all push arrows of a plot: the default, enlarged for a large plot.

    The longest arrow is at least 8 % of ``extent_m`` (the larger side of the plotted area [m]),
    so that pushes stay visible on a long walk; lengths stay proportional to the impulses.
    """
    longest_m = max((mark.arrow_length_m() for mark in marks), default=0.0)
    if longest_m <= 0.0 or not math.isfinite(extent_m):
        return 1.0
    return max(1.0, 0.08 * extent_m / longest_m)


def draw_push_arrows(
    ax: Axes, marks: Sequence[_style.PushMark], *, scale: float = 1.0, fontsize: float = 8
) -> list[Any]:
    """Draw each push as an arrow whose head is at the COM, pointing along the force.

    The arrow's length is proportional to the push's impulse (``scale * PUSH_ARROW_SCALE_S``
    metres per m/s of velocity change); the label at its tail gives the velocity change.

    Returns:
        The ``matplotlib.text.Annotation`` objects (``.xy`` = head, ``.xyann`` = tail).
    """
    arrows = []
    for mark in marks:
        length_m = mark.arrow_length_m(scale)
        cos_d, sin_d = math.cos(mark.direction_rad), math.sin(mark.direction_rad)
        head = (mark.com_x_m, mark.com_y_m)
        tail = (mark.com_x_m - length_m * cos_d, mark.com_y_m - length_m * sin_d)
        horizontal = "right" if cos_d > 0.3 else "left" if cos_d < -0.3 else "center"
        vertical = "top" if sin_d > 0.3 else "bottom" if sin_d < -0.3 else "center"
        arrow = ax.annotate(
            mark.label(),
            xy=head,
            xytext=tail,
            ha=horizontal,
            va=vertical,
            fontsize=fontsize,
            color=_style.PUSH_COLOUR,
            bbox={"boxstyle": "round,pad=0.15", "facecolor": "white", "edgecolor": "none", "alpha": 0.75},
            arrowprops={
                "arrowstyle": "-|>",
                "color": _style.PUSH_COLOUR,
                "linewidth": 1.8,
                "shrinkA": 0.0,
                "shrinkB": 0.0,
                "mutation_scale": 12,
            },
            zorder=5,
            annotation_clip=False,
        )
        arrow.set_gid("push-arrow")
        ax.update_datalim([head, tail])
        arrows.append(arrow)
    return arrows


def _figure_size_for_extent_in(points_m: np.ndarray) -> tuple[float, float]:
    """A figure size [inch] whose plotting area roughly matches the aspect of the data."""
    finite = points_m[np.isfinite(points_m).all(axis=1)]
    if finite.size == 0:
        return 8.0, 6.0
    span = np.ptp(finite, axis=0) + 0.15  # margin for the soles and labels [m]
    width_in = 9.0
    # Plotting area of the data's aspect, at least 2.2 in high; + title, labels and legend below.
    height_in = float(np.clip(0.9 * width_in * span[1] / span[0], 2.2, 9.0)) + 1.4
    return width_in, height_in


def plot_top_view(
    result: Any,
    ax: Axes | None = None,
    *,
    title: str | None = None,
    show_zmp: bool = True,
    show_pushes: bool = True,
    time_shade: bool = True,
) -> Figure:
    """Plot the walk seen from above, like Fig. 10 and Fig. 11(a) of the paper.

    Draws every footprint as a rectangle to scale (sole length x width of
    ``result.parameters.robot``, turned by the foot's yaw, centred on the footprint), left soles in
    blue and right soles in red; the COM trajectory; the applied ZMP trajectory (thin); the
    reference path (dashed; the given path dotted when ``result.path_points`` holds one); each
    push as an arrow whose head is at the COM at the push and whose length is proportional to the
    impulse (``0.5 m`` per ``1 m/s`` of velocity change, more on a large plot so that the longest
    arrow is 8 % of it; the legend gives the scale), labelled with the velocity change Δv; and an
    X where the robot fell. Both axes are in metres, with equal aspect.

    Args:
        result: A ``SimulationResult`` (or any object with the same attributes).
        ax: Axes to draw into; a new figure is created when None.
        title: Axes title; a default one is used when None.
        show_zmp: Draw the applied ZMP trajectory.
        show_pushes: Draw the push arrows.
        time_shade: Fill older footprints lighter than newer ones (darker = later).

    Returns:
        The figure that holds the plot. The legend is a figure legend below the axes when the
        figure is created here, an axes legend when ``ax`` is given.
    """
    _style.require_matplotlib()
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    com_m = np.asarray(result.com_position_in_world, dtype=float)
    zmp_m = np.asarray(result.zmp_in_world, dtype=float)
    reference_m = np.asarray(result.reference_pose_in_world, dtype=float)[:, :2]
    marks = _style.footprints(result)
    push_marks = _style.pushes(result) if show_pushes else []
    sole_length_m, sole_width_m = _style.sole_size_m(result)

    own_figure = ax is None
    if ax is None:
        extent = np.vstack([com_m, reference_m] + [[[m.x_m, m.y_m]] for m in marks])
        figure = _style.new_figure(_figure_size_for_extent_in(extent), layout="constrained")
        ax = figure.add_subplot()
    else:
        figure = root_figure(ax)

    draw_footprints(ax, marks, sole_length_m, sole_width_m, time_shade=time_shade)
    given_path = _style.given_path_m(result)
    if given_path is not None:
        (given_line,) = ax.plot(*given_path.T, linestyle=":", color=_style.REFERENCE_COLOUR, linewidth=1.0,
                                zorder=2, label="given path")
    handles: list[Any] = [
        Patch(facecolor=_style.LEFT_COLOUR, edgecolor=_style.LEFT_COLOUR, alpha=0.45, label="left footprint"),
        Patch(facecolor=_style.RIGHT_COLOUR, edgecolor=_style.RIGHT_COLOUR, alpha=0.45, label="right footprint"),
    ]
    (reference_line,) = ax.plot(
        *reference_m.T, linestyle="--", color=_style.REFERENCE_COLOUR, linewidth=1.0, zorder=2,
        label="reference path",
    )
    (com_line,) = ax.plot(*com_m.T, color=_style.COM_COLOUR, linewidth=1.3, zorder=4, label="COM")
    handles += [com_line]
    if show_zmp:
        (zmp_line,) = ax.plot(
            *zmp_m.T, color=_style.ZMP_COLOUR, linewidth=0.6, alpha=0.9, zorder=3, label="ZMP (applied)"
        )
        handles.append(zmp_line)
    handles.append(reference_line)
    if given_path is not None:
        handles.append(given_line)
    if push_marks:
        drawn = np.vstack([com_m, reference_m] + [[[m.x_m, m.y_m]] for m in marks])
        drawn = drawn[np.isfinite(drawn).all(axis=1)]
        scale = push_arrow_scale(push_marks, float(np.max(np.ptp(drawn, axis=0))) if drawn.size else math.nan)
        draw_push_arrows(ax, push_marks, scale=scale)
        if push_marks[0].delta_v_m_s is not None:
            label = f"push (arrow {scale * _style.PUSH_ARROW_SCALE_S:.2g} m per m/s of Δv)"
        else:
            label = "push (length ∝ impulse)"
        handles.append(Line2D([], [], color=_style.PUSH_COLOUR, marker=">", linewidth=1.8, label=label))
    fall = _style.fall_point_m(result)
    if fall is not None:
        handles.append(_style.mark_fall(ax, *fall))

    _style.finish_top_axes(ax)
    if title is None:
        title = "Top view: footprints, COM and ZMP"
        if time_shade and marks:
            title += " (footprints darken with time)"
    ax.set_title(title)
    if own_figure:
        figure.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 4), fontsize=8,
                      frameon=False)
    else:
        ax.legend(handles=handles, loc="best", fontsize=8)
    return figure

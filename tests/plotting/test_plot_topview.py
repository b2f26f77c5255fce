"""Tests of the top view (paper Fig. 10 / 11a): footprints to scale, trajectories, pushes, falls."""

from __future__ import annotations

import copy
import math
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.colors import to_rgba
from matplotlib.patches import Rectangle

from morphwalk.plotting import plot_top_view
from morphwalk.plotting._style import PUSH_ARROW_SCALE_S


def _footprint_rectangles(ax, prefix="footprint"):
    return [p for p in ax.patches if isinstance(p, Rectangle) and (p.get_gid() or "").startswith(prefix + "-")]


def _line(ax, label):
    matches = [line for line in ax.get_lines() if line.get_label() == label]
    assert len(matches) == 1, f"expected one line labelled {label!r}, got {[l.get_label() for l in ax.get_lines()]}"
    return matches[0]


def test_one_rectangle_per_footprint_to_scale(synthetic_result):
    """Every footprint is one rectangle of the sole's size, centred on it and turned by its yaw."""
    ax = plot_top_view(synthetic_result).axes[0]
    rectangles = _footprint_rectangles(ax)
    footprints = sorted(synthetic_result.footprints, key=lambda f: f.time_s)
    assert len(rectangles) == len(footprints) > 10
    robot = synthetic_result.parameters.robot
    for rectangle, footprint in zip(rectangles, footprints, strict=True):
        assert rectangle.get_width() == pytest.approx(robot.sole_length_m)
        assert rectangle.get_height() == pytest.approx(robot.sole_width_m)
        assert rectangle.get_angle() == pytest.approx(math.degrees(footprint.yaw))
        np.testing.assert_allclose(rectangle.get_corners().mean(axis=0), (footprint.x, footprint.y), atol=1e-12)
        assert rectangle.get_gid() == f"footprint-{footprint.side}"


def test_sole_size_comes_from_the_parameters(synthetic_result):
    """A longer sole in the parameters gives longer rectangles."""
    result = copy.copy(synthetic_result)
    result.parameters = copy.deepcopy(synthetic_result.parameters)
    result.parameters.robot.sole_length_m = 0.15
    result.parameters.robot.sole_width_m = 0.05
    rectangles = _footprint_rectangles(plot_top_view(result).axes[0])
    assert {(r.get_width(), r.get_height()) for r in rectangles} == {(0.15, 0.05)}


def test_left_and_right_have_distinct_colours_and_shading_follows_time(synthetic_result):
    """Left soles are blue, right soles red; later footprints are filled more opaquely."""
    rectangles = _footprint_rectangles(plot_top_view(synthetic_result).axes[0])
    for side, colour in (("left", "tab:blue"), ("right", "tab:red")):
        same_side = [r for r in rectangles if r.get_gid() == f"footprint-{side}"]
        assert same_side
        assert all(r.get_edgecolor()[:3] == pytest.approx(to_rgba(colour)[:3]) for r in same_side)
        alphas = [r.get_facecolor()[3] for r in same_side]
        assert alphas == sorted(alphas) and alphas[-1] > alphas[0]
    flat = _footprint_rectangles(plot_top_view(synthetic_result, time_shade=False).axes[0])
    assert len({round(r.get_facecolor()[3], 9) for r in flat}) == 1


def test_axes_equal_aspect_units_and_legend(synthetic_result):
    """Metres on both axes with equal aspect; the legend names left, right, COM, ZMP and the path."""
    figure = plot_top_view(synthetic_result)
    ax = figure.axes[0]
    assert ax.get_aspect() == 1.0
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
    labels = [text.get_text() for text in figure.legends[0].get_texts()]
    for expected in ("left footprint", "right footprint", "COM", "ZMP (applied)", "reference path"):
        assert expected in labels
    assert not any("push" in label for label in labels)  # the synthetic result has no push
    assert ax.get_title()


def test_trajectories_are_the_logged_ones(synthetic_result):
    """The COM, ZMP and reference lines carry the logged positions unchanged."""
    ax = plot_top_view(synthetic_result).axes[0]
    np.testing.assert_array_equal(_line(ax, "COM").get_xydata(), synthetic_result.com_position_in_world)
    np.testing.assert_array_equal(_line(ax, "ZMP (applied)").get_xydata(), synthetic_result.zmp_in_world)
    reference = _line(ax, "reference path")
    np.testing.assert_array_equal(reference.get_xydata(), synthetic_result.reference_pose_in_world[:, :2])
    assert reference.get_linestyle() == "--"
    ax = plot_top_view(synthetic_result, show_zmp=False).axes[0]
    assert "ZMP (applied)" not in [line.get_label() for line in ax.get_lines()]


def test_push_arrow_ends_at_the_com_and_scales_with_impulse(pushed_pair):
    """One arrow per push: head at the COM at the push, length ∝ Δv, pointing along the force."""
    pushed, _ = pushed_pair
    figure = plot_top_view(pushed)
    ax = figure.axes[0]
    arrows = [child for child in ax.texts if child.get_gid() == "push-arrow"]
    assert len(arrows) == 1
    arrow = arrows[0]
    push = next(event for event in pushed.events if event.kind == "push")
    index = int(np.searchsorted(pushed.time_s, push.time_s))
    np.testing.assert_allclose(arrow.xy, pushed.com_position_in_world[index], atol=1e-9)
    delta_v = push.data["force_n"] * push.data["duration_s"] / pushed.parameters.robot.mass_kg
    vector = np.subtract(arrow.xy, arrow.xyann)
    assert np.hypot(*vector) == pytest.approx(PUSH_ARROW_SCALE_S * delta_v)
    assert math.atan2(vector[1], vector[0]) == pytest.approx(push.data["direction_rad"])
    assert arrow.get_text() == f"Δv {delta_v:.2f} m/s"
    assert any("push" in t.get_text() for t in figure.legends[0].get_texts())
    assert not [c for c in plot_top_view(pushed, show_pushes=False).axes[0].texts if c.get_gid() == "push-arrow"]


def test_push_uses_the_com_and_delta_v_of_the_event(pushed_pair):
    """When the push event gives the COM position and Δv (as the simulator does), they are used."""
    pushed, _ = pushed_pair
    result = copy.copy(pushed)
    result.events = [copy.deepcopy(event) for event in pushed.events]
    push = next(event for event in result.events if event.kind == "push")
    push.data.update({"com_x": 1.0, "com_y": 2.0, "delta_v_m_s": 0.3})
    arrow = next(c for c in plot_top_view(result).axes[0].texts if c.get_gid() == "push-arrow")
    assert arrow.xy == (1.0, 2.0)
    assert np.hypot(*np.subtract(arrow.xy, arrow.xyann)) == pytest.approx(PUSH_ARROW_SCALE_S * 0.3)


def test_fall_is_marked_with_an_x(fallen_result, synthetic_result):
    """A fallen run gets an X at the COM at the fall time; a run that did not fall has none."""
    ax = plot_top_view(fallen_result).axes[0]
    marks = [line for line in ax.get_lines() if line.get_gid() == "fall"]
    assert len(marks) == 1 and marks[0].get_marker() == "X"
    np.testing.assert_allclose(marks[0].get_xydata()[0], fallen_result.com_position_in_world[-1])
    assert not [line for line in plot_top_view(synthetic_result).axes[0].get_lines() if line.get_gid() == "fall"]


def test_draws_into_a_given_axes(synthetic_result):
    """With ``ax`` given, the plot goes into it and its figure is returned, with an axes legend."""
    from matplotlib.figure import Figure

    figure = Figure()
    ax = figure.add_subplot(1, 2, 2)
    assert plot_top_view(synthetic_result, ax=ax, title="walk") is figure
    assert ax.get_title() == "walk"
    assert len(_footprint_rectangles(ax)) == len(synthetic_result.footprints)
    assert ax.get_legend() is not None


def test_no_pyplot_figure_is_left_open(synthetic_result, pushed_pair):
    """The plots never register figures with pyplot (no global state, nothing to close)."""
    import matplotlib.pyplot as plt

    from morphwalk.plotting import plot_push_comparison, plot_time_series

    before = plt.get_fignums()
    plot_top_view(synthetic_result)
    plot_time_series(synthetic_result)
    plot_push_comparison(*pushed_pair)
    assert plt.get_fignums() == before


def test_push_arrows_share_one_scale_that_grows_on_large_plots(make_result):
    """On a long walk the arrows are lengthened (longest = 8 % of the plot) but stay ∝ Δv."""
    walk = make_result(duration_s=30.0, dt_s=0.01, curvature_1_m=0.0, push=(5.0, 6.0, math.pi / 2, 0.1))
    second_push = SimpleNamespace(time_s=12.0, kind="push", foot=None,
                                  data={"force_n": 3.0, "direction_rad": 0.0, "duration_s": 0.1})
    walk.events = [*walk.events, second_push]
    figure = plot_top_view(walk)
    arrows = [t for t in figure.axes[0].texts if t.get_gid() == "push-arrow"]
    lengths = np.array([np.hypot(*np.subtract(a.xy, a.xyann)) for a in arrows])
    delta_v = np.array([0.2, 0.1])  # 6 N and 3 N for 0.1 s on 3 kg
    scale = lengths / delta_v
    assert scale[0] == pytest.approx(scale[1])
    extent_m = np.ptp(walk.com_position_in_world[:, 0])
    assert lengths.max() == pytest.approx(0.08 * extent_m, rel=0.05)
    assert scale[0] > PUSH_ARROW_SCALE_S
    legend = [t.get_text() for t in figure.legends[0].get_texts()]
    assert f"push (arrow {scale[0]:.2g} m per m/s of Δv)" in legend


def test_given_path_is_drawn_when_present(synthetic_result):
    """``result.path_points`` (a given path) is drawn dotted and named in the legend."""
    result = copy.copy(synthetic_result)
    result.path_points = ([0.0, 1.0, 2.0], [0.0, 0.5, 0.0])
    figure = plot_top_view(result)
    line = _line(figure.axes[0], "given path")
    np.testing.assert_array_equal(line.get_xydata(), [[0.0, 0.0], [1.0, 0.5], [2.0, 0.0]])
    assert line.get_linestyle() == ":"
    assert "given path" in [t.get_text() for t in figure.legends[0].get_texts()]

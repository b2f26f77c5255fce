"""Tests of the time-series figure: five panels on one time axis, support bands, push lines."""

from __future__ import annotations

import numpy as np
import pytest

from morphwalk.plotting import plot_time_series
from morphwalk.plotting._style import runs
from morphwalk.plotting.timeseries import moving_average, speed_along_path_m_s


def _line(ax, label):
    matches = [line for line in ax.get_lines() if line.get_label() == label]
    assert len(matches) == 1, [line.get_label() for line in ax.get_lines()]
    return matches[0]


@pytest.fixture(scope="module")
def figure(pushed_pair):
    return plot_time_series(pushed_pair[0])


def test_five_panels_share_the_time_axis_with_units(figure):
    """Five stacked panels share x; every axis is labelled with its unit."""
    axes = figure.axes
    assert len(axes) == 5
    for ax in axes[1:]:
        assert axes[0].get_shared_x_axes().joined(axes[0], ax)
    assert [ax.get_ylabel() for ax in axes] == [
        "speed [m/s]", "curvature [1/m]", "lateral offset [mm]", "foot height [mm]", "ZMP phase φ [-]",
    ]
    assert axes[-1].get_xlabel() == "time [s]"


def test_speed_panel_shows_raw_applied_and_achieved_speed(figure, pushed_pair):
    """Raw and applied commanded speed, and the COM speed along the reference heading."""
    result = pushed_pair[0]
    ax = figure.axes[0]
    np.testing.assert_array_equal(_line(ax, "commanded (raw)").get_ydata(), result.command_raw[:, 0])
    np.testing.assert_array_equal(_line(ax, "commanded (applied)").get_ydata(), result.command_applied[:, 0])
    heading = result.reference_pose_in_world[:, 2]
    velocity = result.com_velocity_in_world
    expected = velocity[:, 0] * np.cos(heading) + velocity[:, 1] * np.sin(heading)
    np.testing.assert_allclose(_line(ax, "achieved along path").get_ydata(), expected)
    mean_line = next(line for line in ax.get_lines() if line.get_label().startswith("achieved, mean over"))
    assert abs(np.nanmean(mean_line.get_ydata()) - np.mean(expected)) < 0.01


def test_curvature_offset_height_and_phase_panels_carry_the_logs(figure, pushed_pair):
    """Curvature in 1/m, lateral offset −Δw and foot heights in mm, φ split by support sole."""
    result = pushed_pair[0]
    axes = figure.axes
    np.testing.assert_array_equal(_line(axes[1], "commanded (raw)").get_ydata(), result.command_raw[:, 1])
    np.testing.assert_array_equal(_line(axes[1], "commanded (applied)").get_ydata(), result.command_applied[:, 1])
    np.testing.assert_allclose(_line(axes[2], "COM offset −Δw (left +)").get_ydata(),
                               -1000.0 * result.state_in_moving_frame[:, 1])
    np.testing.assert_allclose(_line(axes[3], "left foot").get_ydata(), 1000.0 * result.left_foot_height_m)
    np.testing.assert_allclose(_line(axes[3], "right foot").get_ydata(), 1000.0 * result.right_foot_height_m)
    assert _line(axes[3], "left foot").get_color() == "tab:blue"
    assert _line(axes[3], "right foot").get_color() == "tab:red"
    left_phase = _line(axes[4], "φ, left sole supports").get_ydata()
    assert np.all(np.isnan(left_phase[result.support_phase != 1]))
    np.testing.assert_array_equal(left_phase[result.support_phase == 1], result.zmp_phase[result.support_phase == 1])


def test_support_bands_cover_each_phase_in_every_panel(figure, pushed_pair):
    """Each panel has left/right/double support bands whose total width is the phase's duration."""
    result = pushed_pair[0]
    dt_s = float(np.median(np.diff(result.time_s)))
    for ax in figure.axes:
        for value, gid in ((1, "support-left"), (2, "support-right"), (0, "support-double")):
            bands = [c for c in ax.collections if c.get_gid() == gid]
            assert len(bands) == 1, gid
            width_s = sum(np.ptp(path.vertices[:, 0]) for path in bands[0].get_paths())
            assert width_s == pytest.approx(np.count_nonzero(result.support_phase == value) * dt_s, rel=1e-6)
            pieces = [run for run in runs(result.support_phase) if run[2] == value]
            assert len(bands[0].get_paths()) == len(pieces)


def test_push_lines_and_figure_legend(figure, pushed_pair):
    """A vertical line at each push in every panel; a figure legend names the bands and the push."""
    push_time_s = next(event.time_s for event in pushed_pair[0].events if event.kind == "push")
    for ax in figure.axes:
        lines = [line for line in ax.get_lines() if line.get_gid() == "push-line"]
        assert len(lines) == 1 and lines[0].get_xdata()[0] == push_time_s
    labels = [text.get_text() for text in figure.legends[0].get_texts()]
    assert labels == ["left support", "right support", "double support", "push"]


def test_fall_line(fallen_result):
    """A fallen run gets a dashed vertical line at the fall time in every panel."""
    figure = plot_time_series(fallen_result)
    for ax in figure.axes:
        lines = [line for line in ax.get_lines() if line.get_gid() == "fall-line"]
        assert len(lines) == 1 and lines[0].get_xdata()[0] == fallen_result.fall_time_s
    assert "fall" in [text.get_text() for text in figure.legends[0].get_texts()]


def test_moving_average_and_speed_along_path():
    """The moving average keeps a constant and averages a sine out; speed projects on the heading."""
    np.testing.assert_allclose(moving_average(np.full(50, 2.0), 7), 2.0)
    t = np.linspace(0.0, 10.0, 1001)
    assert np.max(np.abs(moving_average(np.sin(2 * np.pi * t), 100)[100:-100])) < 1e-2
    result = type("R", (), {})()
    result.com_velocity_in_world = np.array([[1.0, 0.0], [0.0, 2.0]])
    result.reference_pose_in_world = np.array([[0.0, 0.0, np.pi / 2], [0.0, 0.0, np.pi / 2]])
    np.testing.assert_allclose(speed_along_path_m_s(result), [0.0, 2.0], atol=1e-12)


def test_long_lines_are_drawn_by_their_envelope():
    """line_points: a long signal keeps its min and max of every bucket in time order (every peak drawn
    exactly, at most about max_points points); steps keep their change points; NaN lines and short
    ones are drawn as they are."""
    from morphwalk.plotting.timeseries import line_points

    t = np.arange(36_001) * 1e-3
    v = 0.02 * np.sin(2 * np.pi * t / 0.84) + 1e-4 * np.sin(2 * np.pi * t * 37.0)
    tt, vv = line_points(t, v, 4000)
    assert len(tt) <= 4000 + 2 and np.all(np.diff(tt) > 0)
    assert (tt[0], tt[-1]) == (t[0], t[-1]) and vv.max() == v.max() and vv.min() == v.min()
    assert np.array_equal(vv, v[np.searchsorted(t, tt)])                # only samples of the signal
    bucket = -(-2 * len(v) // 4000)                                      # every bucket's extremes are there
    for lo in range(0, len(v) - bucket, 977 * bucket):
        block = v[lo: lo + bucket]
        assert block.max() in vv[(tt >= t[lo]) & (tt <= t[lo + bucket - 1])]
    steps = np.where(t < 15.0, 0.2, 0.0)
    ts, vs = line_points(t, steps, 4000, steps=True)
    assert list(zip(ts, vs, strict=True)) == [(0.0, 0.2), (15.0, 0.0), (36.0, 0.0)]
    gapped = v.copy()
    gapped[100:200] = np.nan
    assert line_points(t, gapped, 4000)[1] is not None and len(line_points(t, gapped, 4000)[0]) == len(t)
    assert len(line_points(t[:3000], v[:3000], 4000)[0]) == 3000


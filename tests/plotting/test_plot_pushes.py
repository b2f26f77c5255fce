"""Tests of the push comparison (paper Fig. 11b, c): magnified footprints and foot heights."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.patches import Rectangle

from morphwalk.plotting import plot_push_comparison
from morphwalk.plotting.pushes import footprints_in_window


def _rectangles(ax, prefix):
    return [p for p in ax.patches if isinstance(p, Rectangle) and (p.get_gid() or "").startswith(prefix + "-")]


def test_footprints_in_window_keeps_the_soles_stood_on_during_it():
    """A footprint counts from its touch-down until the same foot lands again."""
    steps = [(0.0, "left"), (0.0, "right"), (1.0, "right"), (2.0, "left"), (3.0, "right"), (4.0, "left")]
    result = SimpleNamespace(footprints=[SimpleNamespace(time_s=t, side=s, x=t, y=0.0, yaw=0.0) for t, s in steps])
    selected = [(m.time_s, m.side) for m in footprints_in_window(result, 1.5, 3.2)]
    # left@0 is stood on until 2.0, right@1 until 3.0, left@2 and right@3 inside; left@4 too late.
    assert selected == [(0.0, "left"), (1.0, "right"), (2.0, "left"), (3.0, "right")]


def test_magnified_view_overlays_the_unpushed_footprints(pushed_pair):
    """Pushed footprints filled, unpushed ones as dotted outlines, both from the window."""
    pushed, unpushed = pushed_pair
    figure = plot_push_comparison(pushed, unpushed, window_s=(-0.5, 2.0))
    top, _bottom = figure.axes
    push_s = next(e.time_s for e in pushed.events if e.kind == "push")
    window = (push_s - 0.5, push_s + 2.0)
    filled = _rectangles(top, "footprint")
    dotted = _rectangles(top, "unpushed-footprint")
    assert len(filled) == len(footprints_in_window(pushed, *window)) >= 4
    assert len(dotted) == len(footprints_in_window(unpushed, *window)) >= 4
    assert all(r.get_linestyle() == ":" and r.get_facecolor()[3] == 0.0 for r in dotted)
    assert all(r.get_linestyle() == "-" and r.get_facecolor()[3] > 0.0 for r in filled)
    assert top.get_aspect() == 1.0
    assert (top.get_xlabel(), top.get_ylabel()) == ("x [m]", "y [m]")
    assert len([t for t in top.texts if t.get_gid() == "push-arrow"]) == 1
    labels = [t.get_text() for t in top.get_legend().get_texts()]
    assert {"left, pushed", "right, pushed", "left, no push", "right, no push", "COM, pushed", "push"} <= set(labels)
    # The magnified view is much smaller than the whole walk.
    assert np.ptp(top.get_xlim()) < 0.5 * np.ptp(pushed.com_position_in_world[:, 0]) + 0.3


def test_foot_heights_of_both_runs_over_the_window(pushed_pair):
    """Foot heights in mm of both runs, only over the window, with the push shaded."""
    pushed, unpushed = pushed_pair
    _, bottom = plot_push_comparison(pushed, unpushed, window_s=(-0.5, 2.0)).axes
    push_s = next(e.time_s for e in pushed.events if e.kind == "push")
    assert bottom.get_xlim() == pytest.approx((push_s - 0.5, push_s + 2.0))
    assert (bottom.get_xlabel(), bottom.get_ylabel()) == ("time [s]", "foot height [mm]")
    lines = {line.get_label(): line for line in bottom.get_lines()}
    assert {"left, pushed", "right, pushed", "left, no push", "right, no push"} <= set(lines)
    assert lines["left, no push"].get_linestyle() == ":"
    inside = (pushed.time_s >= push_s - 0.5) & (pushed.time_s <= push_s + 2.0)
    np.testing.assert_allclose(lines["left, pushed"].get_ydata(), 1000.0 * pushed.left_foot_height_m[inside])
    spans = [p for p in bottom.patches if p.get_gid() == "push-span"]
    assert len(spans) == 1


def test_needs_a_push(synthetic_result):
    """Without a push there is nothing to compare: a clear ValueError."""
    with pytest.raises(ValueError, match="`pushed` has no event of kind 'push'"):
        plot_push_comparison(synthetic_result, synthetic_result)


def test_rejects_an_empty_window(pushed_pair):
    """A window that ends before it starts is refused."""
    with pytest.raises(ValueError, match=r"window_s must be \(before, after\) with before < after, got \(1.0, 0.0\)"):
        plot_push_comparison(*pushed_pair, window_s=(1.0, 0.0))

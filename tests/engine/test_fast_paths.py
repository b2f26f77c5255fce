"""The engine's shortcuts agree with the general rules they replace (the soles' overlap test, the
angle wrap, the ZMP phase's angle reduction)."""

from __future__ import annotations

import math

import numpy as np

from morphwalk.feet.phase import TWO_PI, ccw_angle
from morphwalk.feet.reach import wrap_angle
from morphwalk.support import polygons_overlap_xy, sole_xy, soles_overlap_xy

LENGTH, WIDTH = 0.1, 0.055


def test_the_soles_overlap_test_agrees_with_the_polygon_test():
    """Two soles at random poses, with and without a clearance: the rectangle form of the separating-axis
    test gives the polygon form's answer (pairs within 1e-12 m of touching are left out)."""
    rng = np.random.default_rng(7)
    agreed = overlapping = 0
    for _ in range(4000):
        ax, ay, bx, by = rng.uniform(-0.08, 0.08, 4)
        a_yaw, b_yaw = rng.uniform(-math.pi, math.pi, 2)
        clearance = float(rng.choice([0.0, 0.004, 0.02]))
        axs, ays = sole_xy(ax, ay, a_yaw, LENGTH, WIDTH)
        bxs, bys = sole_xy(bx, by, b_yaw, LENGTH, WIDTH)
        general = polygons_overlap_xy(np.array(axs), np.array(ays), 4, np.array(bxs), np.array(bys), 4, clearance)
        fast = soles_overlap_xy(ax, ay, math.cos(a_yaw), math.sin(a_yaw), bx, by, math.cos(b_yaw), math.sin(b_yaw),
                                LENGTH, WIDTH, clearance)
        nearly = polygons_overlap_xy(np.array(axs), np.array(ays), 4, np.array(bxs), np.array(bys), 4,
                                     clearance + 1e-12) != polygons_overlap_xy(
            np.array(axs), np.array(ays), 4, np.array(bxs), np.array(bys), 4, max(clearance - 1e-12, 0.0))
        if nearly:
            continue
        assert fast == general, (ax, ay, a_yaw, bx, by, b_yaw, clearance)
        agreed += 1
        overlapping += bool(general)
    assert agreed > 3900 and 200 < overlapping < agreed - 200     # both answers well represented


def test_two_soles_side_by_side_touch_at_their_gap():
    """Parallel soles 0.07 m apart (centres) leave a 0.015 m gap: apart with a 0.004 m clearance,
    overlapping with 0.02 m."""
    assert not soles_overlap_xy(0.0, 0.0, 1.0, 0.0, 0.0, 0.07, 1.0, 0.0, LENGTH, WIDTH, 0.004)
    assert soles_overlap_xy(0.0, 0.0, 1.0, 0.0, 0.0, 0.07, 1.0, 0.0, LENGTH, WIDTH, 0.02)


def test_the_angle_wrap_keeps_angles_in_range_and_wraps_the_others():
    for angle in (0.0, 0.3, -3.0, math.pi):
        assert wrap_angle(angle) == angle
    for angle in (3.5, -3.5, 7.0, -math.pi, 10 * math.pi + 0.1):
        got = wrap_angle(angle)
        assert -math.pi <= got <= math.pi
        assert math.isclose(math.cos(got), math.cos(angle), abs_tol=1e-12)
        assert math.isclose(math.sin(got), math.sin(angle), abs_tol=1e-12)


def test_the_counter_clockwise_angle_equals_the_remainder():
    """ccw_angle(x) == x % 2π on [−2π, 2π] (the sums and differences of two angles of [−π, π]), ends included."""
    xs = np.concatenate([np.linspace(-TWO_PI, TWO_PI, 20001), [-TWO_PI, -math.pi, -1e-300, 0.0, 1e-300, math.pi,
                                                                TWO_PI - 1e-15, TWO_PI, np.nextafter(-TWO_PI, 0.0)]])
    for x in xs.tolist():
        assert ccw_angle(x) == x % TWO_PI, x


def test_the_cache_stamp_changes_with_any_file_compiled_code_comes_from(tmp_path):
    """An edit of a callee's file (not only of the compiled function's own file) changes the stamp the
    package's cached functions are checked against, and the kernel's functions use those locators."""
    from morphwalk.engine import kernel
    from morphwalk.engine.jit import DISABLED, sources_stamp

    (tmp_path / "feet").mkdir()
    (tmp_path / "feet" / "reach.py").write_text("A = 1\n")
    (tmp_path / "support.py").write_text("B = 1\n")
    parts = ("feet", "support.py", "missing.py")
    before = sources_stamp(tmp_path, parts)
    assert [name for name, _, _ in before] == ["feet/reach.py", "support.py"]
    (tmp_path / "feet" / "reach.py").write_text("A = 22\n")
    assert sources_stamp(tmp_path, parts) != before
    if not DISABLED:
        assert getattr(type(kernel.step._cache._impl.locator), "morphwalk", False)

"""The step's cosines and sines computed once and passed down give the numbers of the functions that
compute them again (bit for bit where the same angle is used; to rounding where an identity is), and
the tests it skips on the way decide as the full tests do."""

from __future__ import annotations

import math

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.engine.jit import njit, recarray
from morphwalk.engine.layout import LEFT, RIGHT, initial_states, parameter_record
from morphwalk.feet.controller import foot_axes, hull_distance, sole_into
from morphwalk.feet.landing import landing_target_on_side
from morphwalk.feet.phase import inner_edge_offset, inner_edge_offset_cs
from morphwalk.feet.reach import limit_to_reach_cs, limit_to_reach_of
from morphwalk.feet.swing import lift_height, lift_height_of_cos, swing_fraction, swing_fraction_of_cos
from morphwalk.geometry.arc import arc_angle_and_offset, arc_axes_and_offset
from morphwalk.geometry.frames import (
    moving_frame_axes,
    moving_frame_coordinates,
    moving_to_world,
    moving_to_world_cs,
    small_atan2,
    world_to_moving,
    world_to_moving_cs,
)
from morphwalk.paths.arcs import advance_on_arc, advance_on_arc_cs
from morphwalk.support import contains_xy, convex_hull_xy, nearest_point_xy, sole_xy

LENGTH, WIDTH = 0.1, 0.055


def test_the_moving_frame_gives_the_cosine_and_sine_of_its_heading():
    """On straight paths (κ = 0, where φ = 0 and the reference's own cos/sin are reused, signed zero
    headings included) and for a COM abreast of the reference the frame's cos/sin are those of its
    heading bit for bit; on curved paths (the angle-sum identity with cos φ, sin φ from the sides of
    the triangle) to rounding: within 4 units of the last place. The reference's own cos/sin come
    back as computed."""
    rng = np.random.default_rng(3)
    exact = [(0.01, 0.02, 0.1, 0.0, 0.0, 0.0, heading, 0.0) for heading in (0.0, -0.0, 0.3, -2.0)]
    exact += [(0.0, 0.0, 0.1, 0.0, 0.0, 0.0, -0.0, 1.0), (0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.4, -1.5)]
    curved = [(*rng.uniform(-1, 1, 6).tolist(), float(rng.uniform(-math.pi, math.pi)), float(k))
              for k in rng.uniform(-2, 2, 300)]
    for case in exact + curved:
        out = moving_frame_axes(*case)
        assert out[:6] == moving_frame_coordinates(*case)
        heading, ref_heading = out[4], case[6]
        assert (out[8], out[9]) == (math.cos(ref_heading), math.sin(ref_heading))
        if case in exact:
            assert (out[6], out[7]) == (math.cos(heading), math.sin(heading))
            assert math.copysign(1.0, out[7]) == math.copysign(1.0, math.sin(heading))
        else:
            assert abs(out[6] - math.cos(heading)) <= 4 * math.ulp(1.0)
            assert abs(out[7] - math.sin(heading)) <= 4 * math.ulp(1.0)
            assert out[6] ** 2 + out[7] ** 2 == pytest.approx(1.0, abs=1e-15)


def test_the_small_angle_atan2_agrees_with_atan2_to_rounding():
    """The series within its range (|y| < 10⁻³ x, x > 0): within one unit of the last place of
    ``atan2``, signed zeros kept; outside it, ``atan2`` itself."""
    rng = np.random.default_rng(13)
    for x in rng.uniform(0.2, 3.0, 5000):
        y = x * float(rng.uniform(-1e-3, 1e-3))
        assert abs(small_atan2(y, x) - math.atan2(y, x)) <= math.ulp(math.atan2(y, x))
    for y, x in ((0.0, 1.0), (-0.0, 1.0), (0.0, -1.0), (-0.0, -1.0), (0.5, 1.0), (2e-3, 1.0), (1e-4, -1.0),
                 (1.0, 0.0), (-3.0, -2.0)):
        got = small_atan2(y, x)
        assert got == math.atan2(y, x) and math.copysign(1.0, got) == math.copysign(1.0, math.atan2(y, x))


def test_the_advance_on_the_arc_from_the_headings_cosine_equals_the_advance_from_its_angle():
    """Straight (κ = 0: the same numbers), the small half turns of one control period (the series)
    and large ones (the library's cos, sin): the pose of :func:`advance_on_arc` to rounding."""
    rng = np.random.default_rng(11)
    for heading in (0.0, -0.0, 1.2, -3.0):
        c, s = math.cos(heading), math.sin(heading)
        assert advance_on_arc_cs(0.3, -0.2, heading, c, s, 0.0, 0.0004) == advance_on_arc(0.3, -0.2, heading, 0.0,
                                                                                          0.0004)
    for _ in range(2000):
        x, y = rng.uniform(-5, 5, 2)
        heading = float(rng.uniform(-math.pi, math.pi))
        kappa = float(rng.uniform(-2, 2))
        ds = float(rng.choice([rng.uniform(-4e-4, 4e-4), rng.uniform(-1.0, 1.0)]))
        got = advance_on_arc_cs(x, y, heading, math.cos(heading), math.sin(heading), kappa, ds)
        expected = advance_on_arc(x, y, heading, kappa, ds)
        assert got[2] == expected[2]
        assert got[0] == pytest.approx(expected[0], abs=1e-15) and got[1] == pytest.approx(expected[1], abs=1e-15)


def test_the_arc_axes_are_the_cosine_and_sine_of_the_arc_angle():
    """:func:`arc_axes_and_offset` against :func:`arc_angle_and_offset`: the same offset, the cosine and
    sine of the angle to rounding, exactly 1 and 0 at κ = 0; and so the landing target to rounding."""
    rng = np.random.default_rng(12)
    for u, w, delta_w in rng.uniform(-0.3, 0.3, (10, 3)):
        assert arc_axes_and_offset(u, w, delta_w, 0.0) == (1.0, 0.0, arc_angle_and_offset(u, w, delta_w, 0.0)[1])
    for u, w, delta_w, kappa in rng.uniform(-0.3, 0.3, (2000, 4)) * (1, 1, 1, 8):
        cos_p, sin_p, dw = arc_axes_and_offset(u, w, delta_w, kappa)
        phi, dw_expected = arc_angle_and_offset(u, w, delta_w, kappa)
        assert dw == dw_expected
        assert abs(cos_p - math.cos(phi)) <= 4 * math.ulp(1.0) and abs(sin_p - math.sin(phi)) <= 4 * math.ulp(1.0)
        for sign in (1.0, -1.0):
            got = landing_target_on_side(sign, u, w, delta_w, kappa=kappa, foot_distance=0.1)
            delta_r = max(0.0, 0.05 + dw) if sign > 0 else min(0.0, -0.05 + dw)
            expected = (u - delta_r * math.sin(phi), w + delta_r * math.cos(phi))
            assert got == pytest.approx(expected, abs=4e-16)


def test_the_frame_maps_from_cosine_and_sine_equal_the_maps_from_the_heading():
    rng = np.random.default_rng(4)
    for u, w, cx, cy, heading in rng.uniform(-2, 2, (300, 5)):
        c, s = math.cos(heading), math.sin(heading)
        assert moving_to_world_cs(u, w, cx, cy, c, s) == moving_to_world(u, w, cx, cy, heading)
        assert world_to_moving_cs(u, w, cx, cy, c, s) == world_to_moving(u, w, cx, cy, heading)
        back = world_to_moving_cs(*moving_to_world_cs(u, w, cx, cy, c, s), cx, cy, c, s)
        assert back == pytest.approx((u, w), abs=1e-12)


def _contains_with_lengths(px, py, n, x, y, tolerance):
    """The containment test as it was: every edge's length computed."""
    for i in range(n):
        j = (i + 1) % n
        ex, ey = px[j] - px[i], py[j] - py[i]
        if ex * (y - py[i]) - ey * (x - px[i]) < -tolerance * math.hypot(ex, ey):
            return False
    return True


def test_containment_decides_as_with_every_edge_length():
    """Points inside, outside and within the tolerance of a sole's edges, tolerances 0, 1e-9, 1e-3 and a
    negative one: the test that skips the edge length where it cannot matter gives the same answer."""
    rng = np.random.default_rng(5)
    inside = outside = 0
    for _ in range(3000):
        yaw = float(rng.uniform(-math.pi, math.pi))
        xs, ys = (np.array(v) for v in sole_xy(0.0, 0.0, yaw, LENGTH, WIDTH))
        if rng.random() < 0.5:               # on an edge, nudged by about the tolerance
            k, t = int(rng.integers(4)), float(rng.random())
            x = xs[k] + t * (xs[(k + 1) % 4] - xs[k]) + float(rng.normal(0.0, 1e-9))
            y = ys[k] + t * (ys[(k + 1) % 4] - ys[k]) + float(rng.normal(0.0, 1e-9))
        else:
            x, y = rng.uniform(-0.08, 0.08, 2)
        tolerance = float(rng.choice([0.0, 1e-9, 1e-3, -1e-3]))
        got = contains_xy(xs, ys, 4, x, y, tolerance)
        assert got == _contains_with_lengths(xs, ys, 4, x, y, tolerance)
        inside += got
        outside += not got
    assert inside > 300 and outside > 300


def _hull_distance_built(work, n, x, y):
    xs, ys = work[0].copy(), work[1].copy()
    hx, hy = np.empty(17), np.empty(17)
    m = convex_hull_xy(xs, ys, n, hx, hy)
    return nearest_point_xy(hx, hy, m, x, y)


def test_the_distance_to_two_soles_hull_skips_the_hull_for_a_point_in_a_sole():
    """Two soles at random poses and points in them, between them and outside: the same nearest point
    and distance as with the hull built."""
    rng = np.random.default_rng(6)
    in_a_sole = 0
    for _ in range(2000):
        work = np.zeros((4, 17))
        for k in range(2):
            cx, cy = rng.uniform(-0.1, 0.1, 2)
            xs, ys = sole_xy(cx, cy, float(rng.uniform(-math.pi, math.pi)), LENGTH, WIDTH)
            work[0, 4 * k:4 * k + 4], work[1, 4 * k:4 * k + 4] = xs, ys
        x, y = rng.uniform(-0.15, 0.15, 2)
        expected = _hull_distance_built(work, 8, x, y)
        in_a_sole += any(contains_xy(work[0, k:k + 4].copy(), work[1, k:k + 4].copy(), 4, x, y, 0.0)
                         for k in (0, 4))
        assert hull_distance(work, 8, x, y) == expected
    assert in_a_sole > 100


@njit(cache=False)
def _set_yaw_and_read(states, params, yaw, xs, ys):
    """Set the left foot's yaw, then its kept cos/sin and its sole's corners (into ``xs, ys``)."""
    s = states[0]
    s.foot_yaw[LEFT] = yaw
    c, sn = foot_axes(s, LEFT)
    sole_into(s, params[0], LEFT, xs, ys, 0)
    return c, sn


def test_a_foots_kept_cosine_and_sine_follow_its_yaw():
    """``foot_axes`` computes them at the first use and again whenever the yaw changes (also from +0 to
    −0, whose sines differ in sign); the sole's corners are those of ``sole_xy``."""
    params = mw.Parameters()
    rec = recarray(parameter_record(params))
    states = initial_states(np.zeros(1), np.zeros(1), np.zeros(1), np.array([0.1]))
    assert np.isnan(states["foot_trig_yaw"]).all()          # not computed before the first use
    states = recarray(states)
    length, width = params.robot.sole_length_m, params.robot.sole_width_m
    for yaw in (0.0, 0.0, -0.0, 0.7, 0.7, -2.5, math.pi):
        xs, ys = np.zeros(4), np.zeros(4)
        c, sn = _set_yaw_and_read(states, rec, yaw, xs, ys)
        assert (c, sn) == (math.cos(yaw), math.sin(yaw))
        assert math.copysign(1.0, sn) == math.copysign(1.0, math.sin(yaw))
        expected = sole_xy(float(states["foot_x"][0, LEFT]), float(states["foot_y"][0, LEFT]), yaw, length, width)
        assert tuple(xs) == tuple(expected[0]) and tuple(ys) == tuple(expected[1])
    assert float(states["foot_trig_yaw"][0, LEFT]) == math.pi
    assert math.isnan(float(states["foot_trig_yaw"][0, RIGHT]))


def test_the_kept_constants_of_the_parameter_record():
    params = mw.Parameters()
    rec = parameter_record(params)[0]
    zeta, sim = params.controller.zeta, params.simulation
    assert rec["reflex_swing_growth"] == math.exp(zeta * sim.reflex_swing_s)
    bound = rec["max_foot_step_m"]
    assert rec["max_foot_step_m2"] < bound * bound
    # a squared distance at most the kept square is within the bound whatever hypot's rounding
    rng = np.random.default_rng(8)
    for angle in rng.uniform(0, 2 * math.pi, 2000):
        r = math.sqrt(rec["max_foot_step_m2"]) * (1.0 + float(rng.uniform(-1e-9, 1e-12)))
        dx, dy = r * math.cos(angle), r * math.sin(angle)
        if dx * dx + dy * dy <= rec["max_foot_step_m2"]:
            assert math.hypot(dx, dy) <= bound


def test_the_variants_from_cosines_equal_the_functions_of_angles():
    rng = np.random.default_rng(9)
    for _ in range(300):
        su, sw, zmp_u, delta_w = rng.uniform(-0.2, 0.2, 4)
        yaw = float(rng.uniform(-1.0, 1.0))
        for side in ("left", "right"):
            assert inner_edge_offset_cs(side, su, sw, math.cos(yaw), math.sin(yaw), WIDTH, zmp_u, delta_w) == \
                inner_edge_offset(side, su, sw, yaw, WIDTH, zmp_u, delta_w)
        phase = float(rng.random())
        c1 = math.cos(math.pi * phase)
        assert swing_fraction_of_cos(c1) == swing_fraction(phase)
        # cos 2πφ by the double-angle identity, as the swing computes it: equal to rounding
        assert lift_height_of_cos(2.0 * c1 * c1 - 1.0, 0.05, max_height=0.02, dbar=0.05) == pytest.approx(
            lift_height(phase, 0.05, max_height=0.02, dbar=0.05), abs=1e-17)
        sx, sy, tx, ty = rng.uniform(-0.3, 0.3, 4)
        syaw, tyaw = rng.uniform(-math.pi, math.pi, 2)
        reach = (0.05, 0.15, 0.07, 0.2, 0.4, LENGTH, WIDTH)
        assert limit_to_reach_cs(1.0, tx, ty, tyaw, sx, sy, syaw, math.cos(syaw), math.sin(syaw), *reach) == \
            limit_to_reach_of(1.0, tx, ty, tyaw, sx, sy, syaw, *reach)
    assert lift_height_of_cos(2.0 * math.cos(math.pi) ** 2 - 1.0, 0.05, max_height=0.02, dbar=0.05) == 0.0

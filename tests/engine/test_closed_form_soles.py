"""The closed forms the foot block uses instead of building polygons, against the polygon functions:
the nearest point of a sole and its distance, the gap test of two soles (never a point outside their
hull), the hull test of the planned support that builds the hull only when those cannot decide, and
the landing yaw's cosine and sine returned by the reach limit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from morphwalk.feet.reach import limit_to_reach_axes, limit_to_reach_cs
from morphwalk.geometry.arc import arc_angle_and_axes, arc_angle_and_offset
from morphwalk.support import (
    convex_hull_xy,
    in_gap,
    nearest_on_sole,
    nearest_point_xy,
    sole_distance,
    sole_xy,
)

LENGTH, WIDTH = 0.1, 0.055


def _sole(x: float, y: float, yaw: float) -> tuple[np.ndarray, np.ndarray]:
    xs, ys = sole_xy(x, y, yaw, LENGTH, WIDTH)
    return np.array(xs), np.array(ys)


def _hull_distance(soles: list[tuple[float, float, float]], x: float, y: float) -> float:
    xs = np.concatenate([_sole(*s)[0] for s in soles])
    ys = np.concatenate([_sole(*s)[1] for s in soles])
    out_x, out_y = np.empty(2 * len(xs) + 1), np.empty(2 * len(xs) + 1)
    m = convex_hull_xy(xs, ys, len(xs), out_x, out_y)
    return float(nearest_point_xy(out_x, out_y, m, x, y)[2])


def test_the_nearest_point_of_a_sole_in_closed_form_is_the_polygon_s():
    rng = np.random.default_rng(21)
    for _ in range(2000):
        cx, cy, x, y = rng.uniform(-0.2, 0.2, 4)
        yaw = float(rng.uniform(-math.pi, math.pi))
        xs, ys = _sole(cx, cy, yaw)
        want = nearest_point_xy(xs, ys, 4, x, y)
        got = nearest_on_sole(x, y, cx, cy, math.cos(yaw), math.sin(yaw), LENGTH, WIDTH)
        assert got == pytest.approx(want, abs=1e-15)
        assert sole_distance(x, y, cx, cy, math.cos(yaw), math.sin(yaw), LENGTH, WIDTH) == \
            pytest.approx(want[2], abs=1e-15)
    # a point inside comes back as it is, at distance 0
    assert nearest_on_sole(0.01, -0.02, 0.0, 0.0, 1.0, 0.0, LENGTH, WIDTH) == (0.01, -0.02, 0.0)
    assert sole_distance(0.01, -0.02, 0.0, 0.0, 1.0, 0.0, LENGTH, WIDTH) == 0.0
    # beyond a corner: the distance to the corner
    assert sole_distance(0.05 + 0.03, 0.0275 + 0.04, 0.0, 0.0, 1.0, 0.0, LENGTH, WIDTH) == pytest.approx(0.05)


def test_a_point_in_the_gap_between_the_soles_is_in_their_hull():
    """Feet side by side cover the gap; over random poses (turned, crossed, far apart) the gap test
    never accepts a point outside the hull of the two soles."""
    assert in_gap(0.0, 0.1, 1.0, 0.0, 0.0, -0.1, 1.0, 0.0, LENGTH, WIDTH, 0.01, 0.0)
    assert not in_gap(0.0, 0.1, 1.0, 0.0, 0.0, -0.1, 1.0, 0.0, LENGTH, WIDTH, 0.06, 0.0)   # ahead of the soles
    rng = np.random.default_rng(5)
    accepted = 0
    for _ in range(4000):
        lx, ly, rx, ry = rng.uniform(-0.15, 0.15, 4)
        lyaw, ryaw = rng.uniform(-math.pi, math.pi, 2) * rng.choice([0.1, 1.0])
        x, y = rng.uniform(-0.2, 0.2, 2)
        if in_gap(lx, ly, math.cos(lyaw), math.sin(lyaw), rx, ry, math.cos(ryaw), math.sin(ryaw), LENGTH, WIDTH,
                  x, y):
            accepted += 1
            assert _hull_distance([(lx, ly, lyaw), (rx, ry, ryaw)], x, y) <= 1e-12
    assert accepted > 50                       # the test is exercised (61 of 4,000 with this seed)


def test_the_landing_yaw_s_cosine_and_sine_come_with_the_reach_limit():
    """``limit_to_reach_axes`` gives the pose of ``limit_to_reach_cs`` and the cosine and sine of its
    yaw to rounding: the target's own when the yaw step is within its limit, the support's turned by
    the limit otherwise."""
    rng = np.random.default_rng(8)
    reach = (0.05, 0.15, 0.07, 0.2, 0.4)
    clipped = 0
    for _ in range(2000):
        sx, sy, tx, ty = rng.uniform(-0.3, 0.3, 4)
        syaw, tyaw = rng.uniform(-math.pi, math.pi, 2)
        side = float(rng.choice([-1.0, 1.0]))
        x, y, yaw, c, s = limit_to_reach_axes(side, tx, ty, tyaw, math.cos(tyaw), math.sin(tyaw), sx, sy, syaw,
                                              math.cos(syaw), math.sin(syaw), *reach, math.cos(0.4), math.sin(0.4),
                                              LENGTH, WIDTH)
        assert (x, y, yaw) == limit_to_reach_cs(side, tx, ty, tyaw, sx, sy, syaw, math.cos(syaw), math.sin(syaw),
                                                *reach, LENGTH, WIDTH)
        assert c == pytest.approx(math.cos(yaw), abs=2e-15) and s == pytest.approx(math.sin(yaw), abs=2e-15)
        clipped += abs(yaw - syaw) > 0.4 - 1e-12
    assert clipped > 100


def test_the_arc_angle_comes_with_its_cosine_and_sine():
    rng = np.random.default_rng(2)
    for u, w, dw, kappa in rng.uniform(-0.2, 0.2, (500, 4)) * [1, 1, 1, 10]:
        phi, c, s = arc_angle_and_axes(u, w, dw, kappa)
        assert phi == arc_angle_and_offset(u, w, dw, kappa)[0]
        assert c == pytest.approx(math.cos(phi), abs=3e-16) and s == pytest.approx(math.sin(phi), abs=3e-16)

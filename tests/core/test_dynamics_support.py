"""LIPM closed form (1)(2) and the support region (3)."""

import math

import pytest

from morphwalk.dynamics import lipm_advance, lipm_solution, lipm_step_coefficients
from morphwalk.support import contains, convex_hull, nearest_point, polygons_overlap, sole_corners

ZETA = math.sqrt(9.80665 / 0.26)


def test_lipm_step_matches_closed_form_and_is_dt_independent():
    """1000 steps of 1 ms = 100 steps of 10 ms = the exact solution at 1 s."""
    exact = lipm_solution(0.01, -0.02, 0.005, ZETA, 1.0)
    for dt, n in ((0.001, 1000), (0.01, 100)):
        step = lipm_step_coefficients(ZETA, dt)
        x, v = 0.01, -0.02
        for _ in range(n):
            x, v = lipm_advance(x, v, 0.005, 0.0, step)
        assert x == pytest.approx(exact[0], rel=1e-9)
        assert v == pytest.approx(exact[1], rel=1e-9)


def test_lipm_satisfies_the_equation_of_motion():
    """ẍ = ζ²(x − x_Z) + f/m checked by finite differences of the closed form."""
    step = lipm_step_coefficients(ZETA, 1e-4)
    x0, v0, zmp, acc = 0.02, 0.1, -0.01, 0.7
    _x1, v1 = lipm_advance(x0, v0, zmp, acc, step)
    assert (v1 - v0) / 1e-4 == pytest.approx(ZETA ** 2 * (x0 - zmp) + acc, rel=1e-3)


def test_external_force_gives_impulse():
    """A force F for T changes the velocity by F T / m (ZMP under the COM, short push)."""
    step = lipm_step_coefficients(ZETA, 0.001)
    x, v = 0.0, 0.0
    for _ in range(10):
        x, v = lipm_advance(x, v, x, 20.0 / 6.0, step)       # ZMP kept under the COM
    assert v == pytest.approx(20.0 * 0.01 / 6.0, rel=1e-3)


def test_sole_and_hull():
    sole = sole_corners(0.0, 0.0, 0.0, 0.1, 0.072)
    assert contains(sole, 0.05, 0.036) and contains(sole, 0.0, 0.0) and not contains(sole, 0.051, 0.0)
    left = sole_corners(0.0, 0.05, 0.0, 0.1, 0.072)
    right = sole_corners(0.0, -0.05, 0.0, 0.1, 0.072)
    hull = convex_hull(left + right)
    assert len(hull) == 4
    assert contains(hull, 0.0, 0.0)                       # the gap between the soles is in S
    x, y, d = nearest_point(hull, 0.2, 0.0)
    assert (x, y, d) == pytest.approx((0.05, 0.0, 0.15))
    assert nearest_point(hull, 0.0, 0.0)[2] == 0.0
    assert not polygons_overlap(left, right)
    assert polygons_overlap(left, sole_corners(0.0, 0.0, 0.3, 0.1, 0.072))
    assert polygons_overlap(left, right, clearance=0.03)    # the gap is 0.028 m

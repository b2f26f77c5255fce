"""The array kernels agree with the core's plain-float geometry, robot by robot (seeded random cases)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from morphwalk import support
from morphwalk.batch import kernels as K
from morphwalk.feet.reach import limit_to_reach
from morphwalk.geometry.frames import moving_frame_state
from morphwalk.parameters import RobotParameters
from morphwalk.paths.arcs import advance_on_arc

RNG = np.random.default_rng(7)


def _two_soles(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Random pairs of soles (poses near each other) and which of the 8 corners are in contact."""
    pose = RNG.uniform([-0.2, -0.2, -math.pi], [0.2, 0.2, math.pi], size=(n, 2, 3))
    corners = np.concatenate([K.sole_corners(pose[:, 0, 0], pose[:, 0, 1], pose[:, 0, 2], 0.1, 0.072),
                              K.sole_corners(pose[:, 1, 0], pose[:, 1, 1], pose[:, 1, 2], 0.1, 0.072)], axis=1)
    contact = RNG.integers(0, 3, size=n)          # 0: both, 1: left only, 2: right only
    valid = np.ones((n, 8), dtype=bool)
    valid[contact == 1, 4:] = False
    valid[contact == 2, :4] = False
    return corners, valid


def test_convex_hull_equals_support_convex_hull():
    """Same vertices in the same order (monotone chain, collinear points dropped), incl. aligned soles."""
    corners, valid = _two_soles(300)
    aligned = K.sole_corners(np.zeros(2), np.array([0.05, -0.05]), np.zeros(2), 0.1, 0.072).reshape(1, 8, 2)
    corners = np.concatenate([corners, aligned])
    valid = np.concatenate([valid, np.ones((1, 8), dtype=bool)])
    poly, count = K.convex_hull(corners, valid)
    for i in range(len(corners)):
        expected = support.convex_hull([tuple(map(float, p)) for p in corners[i][valid[i]]])
        assert count[i] == len(expected)
        assert np.array_equal(poly[i, : count[i]], np.array(expected))


def test_nearest_point_and_contains_equal_the_scalar_ones():
    corners, valid = _two_soles(300)
    poly, count = K.convex_hull(corners, valid)
    x, y = RNG.uniform(-0.4, 0.4, size=(2, 300))
    nx, ny, d = K.nearest_point(poly, count, x, y)
    for i in range(300):
        ring = [tuple(map(float, p)) for p in poly[i, : count[i]]]
        ex, ey, ed = support.nearest_point(ring, float(x[i]), float(y[i]))
        assert (nx[i], ny[i], d[i]) == pytest.approx((ex, ey, ed), abs=1e-15)
    assert np.any(d == 0.0) and np.any(d > 0.0)


def test_polygons_overlap_equals_the_scalar_test():
    corners, _ = _two_soles(400)
    got = K.polygons_overlap(corners[:, :4], corners[:, 4:], 0.004)
    want = [support.polygons_overlap([tuple(p) for p in corners[i, :4]], [tuple(p) for p in corners[i, 4:]], 0.004)
            for i in range(400)]
    assert got.tolist() == want
    assert 0 < sum(want) < 400


def test_moving_frame_state_and_arcs_equal_the_scalar_ones():
    n = 200
    com = RNG.uniform(-1, 1, size=(n, 4))
    ref = RNG.uniform(-1, 1, size=(n, 3))
    kappa = np.where(RNG.random(n) < 0.2, 0.0, RNG.uniform(-3, 3, size=n))
    got = K.moving_frame_state(*com.T, *ref.T, kappa)
    ds = RNG.uniform(-0.01, 0.01, size=n)
    arc = K.advance_on_arc(*ref.T, kappa, ds)
    for i in range(n):
        want = moving_frame_state(*map(float, com[i]), *map(float, ref[i]), float(kappa[i]))
        assert [g[i] for g in got] == pytest.approx(list(want), abs=1e-14)
        assert [a[i] for a in arc] == pytest.approx(advance_on_arc(*map(float, ref[i]), float(kappa[i]), float(ds[i])),
                                                     abs=1e-15)


def test_limit_to_reach_equals_the_scalar_one():
    """The reach box, the yaw bound and the push-out loop of feet.reach.limit_to_reach."""
    robot = RobotParameters()
    n = 300
    left = RNG.random(n) < 0.5
    target = RNG.uniform([-0.3, -0.3, -1.0], [0.3, 0.3, 1.0], size=(n, 3))
    sup = RNG.uniform([-0.05, -0.05, -0.5], [0.05, 0.05, 0.5], size=(n, 3))
    fields = ("max_step_backward_m", "max_step_forward_m", "min_step_width_m", "max_step_width_m",
              "max_step_yaw_rad", "sole_length_m", "sole_width_m")
    got = K.limit_to_reach(left, *target.T, *sup.T, {f: getattr(robot, f) for f in fields})
    for i in range(n):
        want = limit_to_reach("left" if left[i] else "right", *map(float, target[i]), *map(float, sup[i]), robot)
        assert [g[i] for g in got] == pytest.approx(list(want), abs=1e-14)

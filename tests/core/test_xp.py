"""The elementwise helpers: the two-argument arc tangent from the one-argument one, against
``math.atan2``, in Python and compiled."""

from __future__ import annotations

import math

import numpy as np
import pytest

from morphwalk import _xp as xp
from morphwalk._xp import atan2_from_atan
from morphwalk.engine.jit import njit

EDGES = [(0.0, 1.0), (-0.0, 1.0), (0.0, -1.0), (-0.0, -1.0), (1.0, 0.0), (1.0, -0.0), (-1.0, 0.0), (-1.0, -0.0),
         (0.0, 0.0), (-0.0, 0.0), (0.0, -0.0), (-0.0, -0.0), (1.0, 1.0), (-1.0, -1.0), (2.0, -2.0), (-3.0, 3.0),
         (math.inf, 1.0), (1.0, math.inf), (-math.inf, -math.inf), (1.0, -math.inf), (1e-320, 1.0),
         (1.0, 1e-320), (1e300, 1e-300)]

_compiled = njit(atan2_from_atan)


def _same(a: float, b: float) -> bool:
    return (a != a and b != b) or (a == b and math.copysign(1.0, a) == math.copysign(1.0, b))


@pytest.mark.parametrize("y, x", EDGES)
def test_edges_signed_zeros_and_infinities_are_those_of_math_atan2(y, x):
    assert _same(atan2_from_atan(y, x), math.atan2(y, x))
    assert _same(_compiled(y, x), math.atan2(y, x))


def test_not_a_number_stays_not_a_number():
    for y, x in ((math.nan, 1.0), (1.0, math.nan), (math.nan, math.nan)):
        assert math.isnan(atan2_from_atan(y, x)) and math.isnan(_compiled(y, x))


def test_within_one_unit_of_the_last_place_of_math_atan2_over_every_quadrant_and_scale():
    rng = np.random.default_rng(11)
    worst = 0.0
    for scale in (1e-300, 1e-8, 1.0, 1e8, 1e300):
        ys, xs = rng.normal(size=20_000) * scale, rng.normal(size=20_000)
        for y, x in zip(ys.tolist(), xs.tolist(), strict=True):
            want = math.atan2(y, x)
            got = atan2_from_atan(y, x)
            assert got == _compiled(y, x)                      # the compiled form is the same number
            worst = max(worst, abs(got - want) / math.ulp(want))
    assert worst <= 1.0


def test_the_helper_takes_it_for_floats_and_numpy_for_arrays():
    assert xp.atan2(0.3, -0.7) == atan2_from_atan(0.3, -0.7)
    ys, xs = np.array([0.3, -1.0]), np.array([-0.7, 2.0])
    assert np.array_equal(xp.atan2(ys, xs), np.arctan2(ys, xs))

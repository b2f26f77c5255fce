"""Work the step skips when its result is known (issue 12, sixth part) gives the numbers of the work
done: bit for bit, signed zeros included."""

from __future__ import annotations

import math

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.commands import filter_step
from morphwalk.control.morphing import EXP_FINITE_BELOW, morphing_gain
from morphwalk.engine import kernel
from morphwalk.engine.jit import DISABLED, njit, recarray, twin
from morphwalk.engine.layout import initial_states, parameter_record
from morphwalk.feet.reflex import predicted_capture_point
from morphwalk.geometry.frames import moving_frame_axes, moving_frame_axes_cs


def _bits(values) -> list[tuple[float, float]]:
    """Each number with the sign of its zero (``==`` alone says 0.0 == -0.0)."""
    return [(v, math.copysign(1.0, v)) for v in values]


def _overflows(call) -> None:
    """What an overflowed exponential gives: NaN compiled, OverflowError in plain Python."""
    if DISABLED:
        with pytest.raises(OverflowError):
            call()
    else:
        out = call()
        assert all(math.isnan(v) for v in (out if isinstance(out, tuple) else (out,)))


def _former_predicted(xi_x, xi_y, zmp_x, zmp_y, omega, horizon_s):
    gain = math.exp(omega * horizon_s)
    return zmp_x + (xi_x - zmp_x) * gain, zmp_y + (xi_y - zmp_y) * gain


def test_a_capture_point_at_the_held_zmp_stays_there_as_the_exponential_says():
    """ξ at p: p + 0 without the exponential, the very numbers of p + (ξ − p) e^{ωT} (zeros of both
    signs, any horizon whose e^{ωT} is finite); elsewhere, and for arrays, the formula itself."""
    compiled = twin(predicted_capture_point)
    zeros = (0.0, -0.0)
    points = [(x, y, px, py) for x in zeros for y in zeros for px in zeros for py in zeros]
    points += [(0.31, -0.07, 0.31, -0.07), (-1e-300, 2.5, -1e-300, 2.5)]
    for xi_x, xi_y, px, py in points:
        for horizon in (0.0, 0.15, 3.0, 60.0, -1.0):
            expected = _former_predicted(xi_x, xi_y, px, py, 6.26, horizon)
            for f in (lambda *a: predicted_capture_point(*a[:4], omega=a[4], horizon_s=a[5]), compiled):
                assert _bits(f(xi_x, xi_y, px, py, 6.26, horizon)) == _bits(expected)
    # e^{ωT} overflows: the formula's own outcome, not p (compiled 0 · inf is NaN; Python's exp raises)
    _overflows(lambda: compiled(0.1, 0.2, 0.1, 0.2, 10.0, 80.0))
    with pytest.raises(OverflowError):
        predicted_capture_point(0.1, 0.2, 0.1, 0.2, omega=10.0, horizon_s=80.0)
    rng = np.random.default_rng(5)
    for xi_x, xi_y, px, py, horizon in rng.uniform(-0.3, 0.3, (200, 5)):
        expected = _former_predicted(xi_x, xi_y, px, py, 6.26, abs(horizon))
        assert compiled(xi_x, xi_y, px, py, 6.26, abs(horizon)) == expected
    xs = rng.uniform(-0.3, 0.3, 8)
    got = predicted_capture_point(xs, xs, xs, xs, omega=6.26, horizon_s=0.15)
    assert np.array_equal(got[0], xs) and np.array_equal(got[1], xs)


def test_the_morphing_gain_of_a_standing_robot_is_one_without_the_exponential():
    """ρ = 0 (either sign): γ = 1 exactly, as 1 − ρ e^x is for a finite e^x; ρ ≠ 0, a NaN radius or an
    exponent beyond the finite range: the formula's own number."""
    compiled = twin(morphing_gain)
    for d in (0.0, 0.01, 0.05, 3.0, math.nan):
        for rho in (0.0, -0.0, 1.0, 0.4):
            ratio = 2.5 * d / 0.05
            expected = 1.0 - rho * math.exp(1.0 * (1.0 - ratio * ratio))
            got = morphing_gain(d, q_w=1.5, k=1.0, dbar=0.05, rho=rho)
            assert _bits([got]) == _bits([expected]) or (math.isnan(got) and math.isnan(expected))
            assert _bits([compiled(d, 1.5, 1.0, 0.05, rho)]) == _bits([got]) or math.isnan(got)
    # e^x overflows (x = 800 beyond EXP_FINITE_BELOW): the formula's own outcome (compiled 1 − 0 · inf
    # is NaN; Python's exp raises)
    assert EXP_FINITE_BELOW < 800.0
    _overflows(lambda: compiled(0.0, 1.5, 800.0, 0.05, 0.0))
    with pytest.raises(OverflowError):
        morphing_gain(0.0, q_w=1.5, k=800.0, dbar=0.05, rho=0.0)
    gains = morphing_gain(np.array([0.0, 0.02]), q_w=1.5, k=1.0, dbar=0.05, rho=np.array([0.0, 1.0]))
    assert gains[0] == 1.0 and gains[1] == 1.0 - math.exp(1.0 - (2.5 * 0.02 / 0.05) ** 2)


def test_the_moving_frame_from_kept_axes_is_the_moving_frame():
    rng = np.random.default_rng(7)
    for row in rng.uniform(-1, 1, (100, 8)):
        heading = float(row[6]) * math.pi
        args = (*row[:6].tolist(), heading)
        assert moving_frame_axes_cs(*args, math.cos(heading), math.sin(heading), float(row[7])) == \
            moving_frame_axes(*args, float(row[7]))


_frame_cs = twin(moving_frame_axes_cs)


@njit
def _kernel_frame(states, heading):
    c, sn = kernel.reference_axes(states[0], heading)
    return _frame_cs(0.01, 0.02, 0.2, 0.0, 0.0, 0.0, heading, c, sn, 0.5)


def test_the_kernel_keeps_the_reference_headings_axes_until_the_heading_changes():
    """The kept cosine and sine are refreshed whenever the heading is another number (−0 after +0
    included) and the frame is that of :func:`moving_frame_axes` throughout."""
    states = recarray(initial_states(np.zeros(1), np.zeros(1), np.zeros(1), np.full(1, 0.1)))
    for heading in (0.0, 0.0, -0.0, -0.0, 0.3, 0.3, -2.9, 0.0):
        got = _kernel_frame(states, heading)
        assert tuple(got) == moving_frame_axes(0.01, 0.02, 0.2, 0.0, 0.0, 0.0, heading, 0.5)
        kept = [states[0]["ref_cos"][0], states[0]["ref_sin"][0]]
        assert _bits(kept) == _bits([math.cos(heading), math.sin(heading)])


@njit
def _limit(states, params, speed, curvature, yaw_rate, lateral):
    kernel.limit_command(states[0], params[0], speed, curvature, yaw_rate, lateral)


def test_the_command_filter_at_its_fixed_point_gives_what_its_step_gives():
    """A random walk of targets, of Δw (within and beyond the feet's distance) and of writes to the
    filter's state from outside (as the speed re-synchronisation and a stop make): after every call the
    applied command is the one :func:`filter_step` computes from the same inputs, bit for bit."""
    params = recarray(parameter_record(mw.Parameters()))
    p = params[0]
    states = recarray(initial_states(np.zeros(1), np.zeros(1), np.zeros(1), np.full(1, p["foot_distance_m"])))
    s = states[0]
    rng = np.random.default_rng(9)
    targets = (0.2, 1.0, 0.0, 0.0)
    fixed = 0
    for i in range(3000):
        r = rng.uniform()
        if r < 0.002:
            targets = (float(rng.uniform(-0.1, 0.3)), float(rng.uniform(-2, 2)), 0.0, 0.0)
        elif r < 0.003:
            targets = (-0.0, 0.0, -0.0, 0.0)
        elif r < 0.004:
            targets = (0.1, 0.5, float(rng.uniform(-0.2, 0.2)), float(rng.uniform(-0.05, 0.05)))
        elif r < 0.005:
            s["filter_speed"] = float(rng.uniform(-0.1, 0.3))           # written from outside the filter
        elif r < 0.006:
            s["filter_speed"] = s["filter_curvature"] = s["filter_yaw_rate"] = s["filter_lateral"] = 0.0
        reach = 1.5 if rng.uniform() < 0.03 else 0.8                # now and then beyond the feet's distance
        s["delta_w"] = float(rng.uniform(-reach, reach) * p["foot_distance_m"])
        before = (s["filter_speed"], s["filter_curvature"], s["filter_yaw_rate"], s["filter_lateral"])
        expected = filter_step(*before, *targets, s["delta_w"], max_speed=p["max_speed_m_s"],
                               max_turn_rate=p["max_turn_rate_rad_s"], max_yaw_rate=p["max_yaw_rate_rad_s"],
                               max_lateral_speed=p["max_lateral_speed_m_s"], curvature_margin=p["curvature_margin"],
                               foot_distance=p["foot_distance_m"], dv=p["dv"], dk=p["dk"], dyaw=p["dyaw"],
                               dlat=p["dlat"])
        fixed += bool(s["filter_fixed"])
        _limit(states, params, *targets)
        got = (s["filter_speed"], s["filter_curvature"], s["filter_yaw_rate"], s["filter_lateral"])
        assert _bits(got) == _bits(expected), i
    assert fixed > 1000, fixed                 # the shortcut was taken, and often

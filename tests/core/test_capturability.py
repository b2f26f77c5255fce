"""The time-aware N-step capturability bound: closed forms, properties, and a brute force over plans."""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math

import numpy as np
import pytest

import morphwalk as mw
from morphwalk import capturability as cap

#: The closed forms below are written for a 0.25 s swing floor (longer than any foot-speed time here).
LIMITS = cap.limits_from_parameters(mw.Parameters().with_overrides({"simulation.reflex_swing_s": 0.25}))
OMEGA = LIMITS.omega
STANDING = cap.standing_state(LIMITS, mw.RobotParameters().foot_distance_m)
#: No swing time at all: infinite foot speed, no time floor.
INSTANT = dataclasses.replace(LIMITS, min_swing_s=0.0, max_foot_speed_m_s=1e9)


def _bisect(ok, hi: float = 3.0, tol: float = 1e-3) -> float:
    lo = 0.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def test_limits_come_from_the_parameters():
    """ω = ζ, the reach box of limit_to_reach, the foot speed bound, min swing = simulation.reflex_swing_s."""
    p = mw.Parameters()
    assert LIMITS.omega == pytest.approx(p.controller.zeta)
    assert (LIMITS.max_step_forward_m, LIMITS.min_step_width_m, LIMITS.max_step_width_m) == (0.16, 0.08, 0.24)
    assert cap.limits_from_parameters(p).min_swing_s == p.simulation.reflex_swing_s == 0.15
    assert LIMITS.min_swing_s == 0.25
    assert cap.limits_from_parameters(min_swing_s=0.1).min_swing_s == 0.1


@pytest.mark.parametrize("deg", [0, 30, 45, 90, 120, 180, -60])
def test_standing_zero_step_bound_is_the_sole_rectangle_formula(deg):
    """Δv₀ = ζ g(ζT) d₀(θ), d₀ the ray distance to the rectangle ±L/2 × ±(l+W)/2 (docs/pushmap.md): 0.41 forward."""
    th = math.radians(deg)
    d0 = min(0.05 / abs(math.cos(th)) if math.cos(th) else math.inf,
             0.086 / abs(math.sin(th)) if math.sin(th) else math.inf)
    expected = OMEGA * cap.push_gain(OMEGA, 0.1) * d0
    assert cap.capture_bound_m_s(STANDING, th, LIMITS, steps=0) == pytest.approx(expected, abs=0.003)
    if deg == 0:
        assert expected == pytest.approx(0.411, abs=0.001)


def test_one_step_forward_bound_without_swing_time():
    """No swing time: the foot lands at once as far ahead as the reach allows, so the support's front edge
    is ``reach + L/2`` ahead of ξ₀: Δv₁ = ζ (r + L/2) for an impulse, ζ g(ζT) (r + L/2) for a push of T."""
    edge = LIMITS.max_step_forward_m + 0.5 * LIMITS.sole_length_m
    impulse = cap.capture_bound_m_s(STANDING, 0.0, INSTANT, steps=1, push_duration_s=0.0)
    assert impulse == pytest.approx(OMEGA * edge, abs=0.003)                      # 1.29 m/s
    pushed = cap.capture_bound_m_s(STANDING, 0.0, INSTANT, steps=1, push_duration_s=0.1)
    assert pushed == pytest.approx(OMEGA * cap.push_gain(OMEGA, 0.1) * edge, abs=0.003)   # 1.73 m/s


def test_one_step_forward_bound_with_the_swing_time():
    """With the real swing (0.25 s, longer than the 0.1 s push) a foot lifts at once and lands at ξ's point
    at touch-down: with ``e(t)`` the distance of ξ beyond the stance sole's front edge (the ZMP held there),
    ``e(T) = −(L/2) e^{ζT} + Δv (e^{ζT} − 1)/(ζ²T)`` and ``e(T_s) = e(T) e^{ζ(T_s − T)} <= r`` (the landing sole
    reaches ``r`` beyond that edge), so Δv₁ = ζ²T (r e^{−ζ(T_s − T)} + (L/2) e^{ζT}) / (e^{ζT} − 1) = 0.69 m/s."""
    bound = cap.capture_bound_m_s(STANDING, 0.0, LIMITS, steps=1)
    swing = LIMITS.min_swing_s
    r = LIMITS.max_step_forward_m
    # ZMP on the stance sole's front edge from t = 0: e(T) = −d₀ e^{ωT} + Δv (e^{ωT} − 1)/(ω²T), then e^{ω(T_s − T)}.
    x = OMEGA * 0.1
    closed = (r * math.exp(-OMEGA * (swing - 0.1)) + 0.05 * math.exp(x)) * OMEGA ** 2 * 0.1 / math.expm1(x)
    assert bound == pytest.approx(closed, abs=0.01)
    assert cap.capture_bound_m_s(STANDING, 0.0, LIMITS, steps=0) < bound < 1.0


@functools.cache
def _walking_states():
    from morphwalk.batch.pushmap import gait_states

    return gait_states("walking", phases=4)


@pytest.mark.parametrize("deg", [0, 60, 90, 150, -90])
def test_more_steps_never_capture_less(deg):
    th = math.radians(deg)
    for state in (STANDING, *_walking_states()):
        b = cap.capture_bounds([state], [th], LIMITS)[:, 0, 0]
        assert np.all(np.diff(b) >= -1e-9), b


def test_mirrored_states_have_mirrored_bounds():
    """A state mirrored left ↔ right has the bound of the mirrored direction (standing: left = right)."""
    dirs = np.radians([0.0, 30.0, 75.0, 90.0, 135.0])
    for state in (STANDING, _walking_states()[2]):
        b = cap.capture_bounds([state], dirs, LIMITS)
        m = cap.capture_bounds([state.mirrored()], -dirs, LIMITS)
        assert b == pytest.approx(m, abs=0.003)
    b = cap.capture_bounds([STANDING], [math.pi / 2, -math.pi / 2], LIMITS)
    assert b[:, 0, 0] == pytest.approx(b[:, 1, 0], abs=0.003)


def test_three_steps_are_as_good_as_more():
    """The bound stops growing by the third step (∞ ≈ 3) on the standing and walking states."""
    for state, deg in ((STANDING, 0), (STANDING, 45), (_walking_states()[1], 0), (_walking_states()[2], -90)):
        b3 = cap.capture_bound_m_s(state, math.radians(deg), LIMITS, steps=3)
        b5 = cap.capture_bound_m_s(state, math.radians(deg), LIMITS, steps=5, start_m_s=b3)
        assert b5 - b3 < 0.03


def _brute_force_one_step(state: cap.GaitState, th: float, limits: cap.CaptureLimits) -> float:
    """Largest Δv for which some one-step plan on a grid (landing point × lift × touch-down time) captures."""
    lifted = None if (state.left_down and state.right_down) else ("right" if state.left_down else "left")
    sides = (lifted,) if lifted else ("left", "right")
    plans = []
    for side in sides:
        stance = state.right if side == "left" else state.left
        sign = 1.0 if side == "left" else -1.0
        for fwd, width in itertools.product(np.linspace(-0.16, 0.16, 9), np.linspace(0.08, 0.24, 5)):
            x, y = stance[0] + fwd, stance[1] + sign * width
            for lift in ((0.0,) if lifted else (0.0, 0.05, 0.1)):
                for td in np.arange(0.0, 0.6, 0.025):
                    plans.append((side, lift, lift + td, x, y))

    def ok(dv: float) -> bool:
        return any(cap.plan_captures(state, dv, th, limits, [plan]) for plan in plans) or \
            cap.plan_captures(state, dv, th, limits, [])

    return _bisect(ok, hi=1.6, tol=0.01)


@pytest.mark.parametrize("case", ["standing forward", "standing diagonal", "walking single support right",
                                  "walking double support forward"])
def test_the_greedy_search_is_close_to_a_brute_force(case):
    """One step: the greedy landing (nearest ξ at touch-down, as early as allowed, or at the push end) reaches
    the best plan of a grid of landing points and times to within the grid's resolution (0.03 m/s), and never
    claims more than a feasible plan achieves beyond it."""
    state, deg = {"standing forward": (STANDING, 0), "standing diagonal": (STANDING, 135),
                  "walking single support right": (_walking_states()[2], -90),
                  "walking double support forward": (_walking_states()[0], 15)}[case]
    th = math.radians(deg)
    greedy = cap.capture_bound_m_s(state, th, LIMITS, steps=1)
    brute = _brute_force_one_step(state, th, LIMITS)
    assert greedy >= brute - 0.03
    assert greedy <= brute + 0.06


def test_a_plan_out_of_reach_or_too_fast_is_refused():
    """plan_captures checks reach (no crossing) and the swing time floor."""
    fine = [("left", 0.0, 0.3, 0.10, 0.05)]
    assert cap.plan_captures(STANDING, 0.5, 0.0, LIMITS, fine)
    assert not cap.plan_captures(STANDING, 0.5, 0.0, LIMITS, [("left", 0.0, 0.2, 0.10, 0.05)])  # < 0.25 s swing
    assert not cap.plan_captures(STANDING, 0.1, 0.0, LIMITS, [("left", 0.0, 0.3, 0.0, -0.10)])  # crosses the right foot
    assert not cap.plan_captures(STANDING, 0.1, 0.0, LIMITS, [("left", 0.0, 0.3, 0.30, 0.05)])  # beyond the reach


def test_the_capture_points_of_a_plan_follow_the_lipm_with_the_zmp_at_the_nearest_support_point():
    """plan_capture_points: ξ at each touch-down of a plan in the bound's model. Standing, pushed forward
    by an impulse, the left foot lifting at once: ξ beyond the right sole's front edge runs on from the
    nearest point p of that sole (its front inner corner) as p + (ξ₀ − p) e^{ωT}; an infeasible step ends
    the list."""
    dv, t_td = 0.5, 0.3
    plan = [("left", 0.0, t_td, 0.10, 0.05)]
    (x, y), = cap.plan_capture_points(STANDING, dv, 0.0, LIMITS, plan, push_duration_s=0.0)
    right = STANDING.right
    xi0 = (STANDING.com_x + STANDING.com_vx / OMEGA + dv / OMEGA, STANDING.com_y + STANDING.com_vy / OMEGA)
    px = right[0] + 0.5 * LIMITS.sole_length_m                       # its front inner corner
    py = min(max(xi0[1], right[1] - 0.5 * LIMITS.sole_width_m), right[1] + 0.5 * LIMITS.sole_width_m)
    growth = math.exp(OMEGA * t_td)
    assert (x, y) == pytest.approx((px + (xi0[0] - px) * growth, py + (xi0[1] - py) * growth), abs=1e-12)
    too_fast = [*plan, ("right", t_td, t_td + 0.1, 0.12, -0.05)]      # a 0.1 s swing: below the floor
    assert len(cap.plan_capture_points(STANDING, dv, 0.0, LIMITS, too_fast, push_duration_s=0.0)) == 1
    assert not cap.plan_captures(STANDING, dv, 0.0, LIMITS, too_fast, push_duration_s=0.0)


def test_a_push_toward_the_stance_foot_is_bounded_by_the_stance_sole():
    """Single support on the left foot, pushed to the left: no uncrossed step extends the support beyond the
    stance sole's outer edge, so the N-step bound is the zero-step bound of that sole, ζ g(ζT) d with d the
    distance from ξ to the outer edge (scripts/stance_bound.py; docs/pushmap.md)."""
    state = _walking_states()[2]                                 # half a step after a left touch-down
    assert state.left_down and not state.right_down
    xi_y = state.com_y + state.com_vy / OMEGA
    d = state.left[1] + 0.5 * LIMITS.sole_width_m - xi_y
    expected = OMEGA * cap.push_gain(OMEGA, 0.1) * d
    for steps in (0, 1, 3):
        assert cap.capture_bound_m_s(state, math.pi / 2, LIMITS, steps=steps) == pytest.approx(expected, abs=0.003)


def test_a_fourth_step_captures_what_three_do_not_and_the_controller_takes_it():
    """Stepping in place, pushed forward-right (−15°) by 1.0 m/s late in a right swing (the push map's
    phase 6 of 8): no plan of 3 steps captures it (the 3-step bound is 0.98 m/s), one of 4 does, and
    the controller survives it with 4 reflex-timed steps, which is why the maps' bound counts 4 steps."""
    from morphwalk.batch.pushmap import SETTLE_S, _reference_times, gait_states

    params = mw.Parameters()
    limits = cap.limits_from_parameters(params)
    state = gait_states("stepping", params, 8)[6]
    th = math.radians(-15.0)
    assert not cap.is_capturable(state, 1.0, th, limits, steps=3)
    assert cap.is_capturable(state, 1.0, th, limits, steps=4)
    assert max(cap.STEPS) == 4
    assert cap.capture_bound_m_s(state, th, limits, steps=3) < 1.0 < cap.capture_bound_m_s(state, th, limits, steps=4)

    step = mw.Command(step=True)
    times, headings = _reference_times("stepping", step, params, np.arange(8) / 8, SETTLE_S)
    push = mw.Push.from_velocity_change(times[6], 1.0, headings[6] + th, params.robot.mass_kg, 0.1)
    run = mw.Simulator(params, step, pushes=[push]).run(times[6] + 3.0)
    landed = [e for e in run.events if e.kind == "touch-down" and times[6] < e.time_s < times[6] + 1.0]
    assert not run.fell and len(landed) >= 4

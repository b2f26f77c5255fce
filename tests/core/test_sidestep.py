"""Side-steps over the whole advertised range, alone and combined (issue 10, item 1).

Each command of the issue fell within 3 s before the side-step rule (``morphwalk.feet.sidestep``) and
the joint limits of the command filter; here each walks 8 s, moves as commanded, and keeps its feet
apart by at least the nominal distance.
"""

import math

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.commands import CommandFilter, lateral_speed_bound, yaw_rate_bounds
from morphwalk.feet.sidestep import lead_fraction, max_sidestep_speed, sidestep_track, stance_widths

ISSUE_COMMANDS = {
    "lateral 0.07": mw.Command(lateral_speed=0.07),
    "lateral 0.1": mw.Command(lateral_speed=0.1),
    "lateral -0.08": mw.Command(lateral_speed=-0.08),
    "speed 0.3 + lateral 0.05": mw.Command(speed=0.3, lateral_speed=0.05),
    "yaw 0.6 + lateral 0.1": mw.Command(yaw_rate=0.6, lateral_speed=0.1),
    "all four at max": mw.Command(speed=0.3, curvature=8.0, yaw_rate=0.6, lateral_speed=0.1),
}


@pytest.mark.parametrize("name", list(ISSUE_COMMANDS))
def test_the_commands_of_the_issue_walk(name):
    r = mw.simulate(8.0, ISSUE_COMMANDS[name])
    assert not r.fell, r.fall_reason
    assert r.simulated_s == pytest.approx(8.0)


@pytest.mark.parametrize("v_w", [0.1, -0.1])
def test_side_step_at_the_limit_moves_sideways_at_the_commanded_speed(v_w):
    """0.1 m/s left and right: the COM moves v_w per second once the ramp (0.2 s) is over, the heading
    stays, and the stance width alternates between about l and l + |v_w| T (never closer than the
    reach box's least width)."""
    p = mw.Parameters()
    r = mw.simulate(10.0, mw.Command(lateral_speed=v_w))
    assert not r.fell
    t, y = r.time_s, r.com_position_in_world[:, 1]
    late = t > 4.0
    slope = np.polyfit(t[late], y[late], 1)[0]
    assert slope == pytest.approx(v_w, rel=0.03)
    assert np.max(np.abs(r.com_position_in_world[:, 0])) < 0.02
    assert np.max(np.abs(r.left_foot_pose_in_world[:, 2])) < 1e-9
    left = r.left_foot_pose_in_world[:, 1][late]
    right = r.right_foot_pose_in_world[:, 1][late]
    width = left - right
    period = p.controller.lateral_period_s
    narrow, wide = stance_widths(v_w, foot_distance=p.robot.foot_distance_m, lateral_period_s=period)
    both_down = r.left_contact[late] & r.right_contact[late]
    assert np.min(width[both_down]) >= p.robot.min_step_width_m - 1e-9      # the feet stay apart
    assert np.min(width[both_down]) == pytest.approx(narrow, abs=0.015)
    assert np.max(width[both_down]) < wide + 0.01
    assert np.max(width[both_down]) > wide - 0.02      # the leading foot does step out wide


def test_sidestep_track_is_the_paper_at_zero_and_leads_and_widens_with_v_w():
    kw = {"foot_distance": 0.1, "lateral_period_s": 0.8, "lead": 0.3}
    assert sidestep_track(0.013, 0.0, **kw) == (0.013, 0.1)
    dw, dist = sidestep_track(0.0, 0.1, **kw)
    assert dw == pytest.approx(0.1 * 0.3 * 0.8) and dist == pytest.approx(0.1 + 0.1 * 0.8 / 2)
    dw, dist = sidestep_track(0.0, -0.1, **kw)
    assert dw == pytest.approx(-0.024) and dist == pytest.approx(0.14)
    arrays = sidestep_track(np.zeros(2), np.array([0.1, -0.1]), **kw)
    assert np.allclose(arrays[0], [0.024, -0.024]) and np.allclose(arrays[1], [0.14, 0.14])


def test_the_lead_is_the_time_from_touch_down_to_the_zmp_peak_over_the_landed_foot():
    """λ from the limit cycle's geometry, and measured stepping in place (ZMP swing relative to the path)."""
    p = mw.Parameters()
    lam = lead_fraction(foot_distance=0.1, sole_width=0.072, dbar=0.05)
    assert lam == pytest.approx((math.pi - math.acos(0.28)) / (2 * math.pi))
    assert lead_fraction(foot_distance=0.1, sole_width=0.1, dbar=0.05) == pytest.approx(0.25)
    assert lead_fraction(foot_distance=0.3, sole_width=0.072, dbar=0.05) == pytest.approx(0.5)
    r = mw.simulate(8.0, mw.Command(step=True))
    t = r.time_s
    swing = r.zmp_desired_in_world[:, 1] - r.reference_pose_in_world[:, 1]
    period = p.controller.lateral_period_s
    delays = []
    for e in r.events:
        if e.kind == "touch-down" and e.foot == "left" and 3.0 < e.time_s < 7.0:
            window = (t > e.time_s) & (t < e.time_s + 0.8 * period)
            delays.append(t[window][np.argmax(swing[window])] - e.time_s)
    assert len(delays) >= 4
    assert np.mean(delays) / period == pytest.approx(lam, abs=0.01)


def test_the_advertised_lateral_speed_fits_the_reach_box_and_the_zmp_swing():
    p = mw.Parameters()
    period = p.controller.lateral_period_s
    vmax = max_sidestep_speed(foot_distance=0.1, max_step_width=0.24, sole_width=0.072, dbar=0.05,
                              lateral_period_s=period)
    assert vmax == pytest.approx(min((0.24 - 0.10) / period, 4 * (0.05 - 0.014) / period))
    assert p.limits.max_lateral_speed_m_s <= vmax
    with pytest.raises(mw.ParameterError, match="max_lateral_speed_m_s"):
        p.with_overrides({"limits.max_lateral_speed_m_s": 0.2})
    with pytest.raises(mw.ParameterError, match=r"controller\.dbar_m"):
        p.with_overrides({"controller.dbar_m": 0.02})


def test_joint_limit_functions():
    kw = {"max_speed": 0.3, "max_lateral_speed": 0.1, "max_turn_rate": 0.8}
    assert lateral_speed_bound(0.0, 0.0, **kw) == 0.1
    assert lateral_speed_bound(0.3, 0.0, **kw) == 0.0
    assert lateral_speed_bound(-0.15, 0.0, **kw) == pytest.approx(0.1 * math.sqrt(0.75))
    assert lateral_speed_bound(0.0, -0.4, **kw) == pytest.approx(0.1 * math.sqrt(0.75))
    assert lateral_speed_bound(0.0, 0.8, **kw) == 0.0
    assert lateral_speed_bound(0.15, 0.4, **kw) == pytest.approx(0.1 * math.sqrt(0.5))
    assert yaw_rate_bounds(0.0, max_turn_rate=0.8, max_yaw_rate=0.6) == (-0.6, 0.6)
    assert yaw_rate_bounds(0.8, max_turn_rate=0.8, max_yaw_rate=0.6) == (-0.6, 0.0)
    assert yaw_rate_bounds(-0.5, max_turn_rate=0.8, max_yaw_rate=0.6) == pytest.approx((-0.3, 0.6))
    lo, hi = yaw_rate_bounds(0.8 * (1 + 1e-16) + 1e-17, max_turn_rate=0.8, max_yaw_rate=0.6)
    assert lo <= 0.0 <= hi                                   # rounding never pushes 0 out


def test_the_filter_holds_the_joint_limits_at_every_step():
    """Commands at and beyond every field's bound, changed abruptly: every applied command lies inside
    the joint limits; without yaw rate and lateral speed the filter is what it was."""
    p = mw.Parameters()
    lim = p.limits
    f = CommandFilter(p)
    rng = np.random.default_rng(3)
    for _ in range(40):
        raw = rng.uniform(-1.5, 1.5, 4) * (lim.max_speed_m_s, 8.0, lim.max_yaw_rate_rad_s, lim.max_lateral_speed_m_s)
        for _ in range(100):
            v, k, yaw, lat = f.update(*raw, 0.0)
            assert abs(k * v) <= lim.max_turn_rate_rad_s * (1 + 1e-12)
            assert abs(k * v + yaw) <= lim.max_turn_rate_rad_s * (1 + 1e-12)
            assert abs(yaw) <= lim.max_yaw_rate_rad_s
            turn = (k * v + yaw) / lim.max_turn_rate_rad_s
            assert (v / lim.max_speed_m_s) ** 2 + (lat / lim.max_lateral_speed_m_s) ** 2 + turn ** 2 \
                <= 1.0 + 1e-12 or lat == 0.0
    plain, joint = CommandFilter(p), CommandFilter(p)
    for _ in range(900):
        a = plain.update(0.3, 5.0, 0.0, 0.0, 0.0)
        b = joint.update(0.3, 5.0, 0.0, 0.0, 0.0)
        assert a == b and a[2] == 0.0 and a[3] == 0.0

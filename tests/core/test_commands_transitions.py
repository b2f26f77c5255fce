"""The command filter's transition rules (docs/sidestep.md, "Changing commands"), by their numbers."""

import math

import pytest

import morphwalk as mw
from morphwalk.commands import CommandFilter, heading_rate_cap, sidestep_ending, target_heading_rate, turn_rate_bound


def _settle(f: CommandFilter, command: tuple[float, float, float, float], steps: int) -> None:
    for _ in range(steps):
        f.update(*command, 0.0)


def test_the_heading_rate_bound_is_flat_to_the_knee_then_falls_to_a_quarter_at_full_speed():
    lim = mw.Parameters().limits
    bound = lim.turn_rate_bound
    assert bound(0.0) == bound(0.25) == bound(-0.25) == 0.8          # knee = 5/6 of 0.3 m/s
    assert bound(0.275) == pytest.approx(0.5) and bound(-0.275) == pytest.approx(0.5)
    assert bound(0.3) == pytest.approx(0.2) and bound(-0.3) == pytest.approx(0.2)
    assert bound(1.0) == pytest.approx(0.2)                            # a raw speed beyond the bound
    assert turn_rate_bound(0.19, max_speed=0.2, max_turn_rate=1.0) == pytest.approx(1 - 0.75 * 0.7)
    heading = lim.joint_limits()["heading_rate"]
    assert heading["at_max_speed_rad_s"] == pytest.approx(0.2)
    assert heading["knee"] == pytest.approx(5 / 6) and heading["full_speed_turn"] == 0.25


def test_the_heading_rate_cap_cuts_the_field_that_adds_to_the_excess():
    # κ v = 0.6 and yaw 0.2 turn the same way: κ is cut to leave 0.3 - 0.2
    k, y = heading_rate_cap(0.2, 3.0, 0.2, 0.3)
    assert (k, y) == (pytest.approx(0.5), 0.2)
    # the yaw rate alone is beyond the cap: κ to 0, the yaw rate to the cap
    assert heading_rate_cap(0.2, 1.0, 0.5, 0.3) == (0.0, 0.3)
    # κ v opposes: the yaw rate is cut
    k, y = heading_rate_cap(0.2, -1.0, 0.6, 0.3)
    assert k == -1.0 and y == pytest.approx(0.5)
    assert heading_rate_cap(0.1, 2.0, 0.1, 0.5) == (2.0, 0.1)          # inside: unchanged
    assert target_heading_rate(0.3, 8.0, 0.6, max_speed=0.3, max_turn_rate=0.8, max_yaw_rate=0.6) \
        == pytest.approx(0.2)


def test_a_large_curvature_left_from_walking_slowly_does_not_turn_the_robot_as_it_speeds_up():
    """The falls' first cause: κ = 7.65 1/m at 0.02 m/s (κ v = 0.15 rad/s, yaw −0.44 rad/s), then
    "0.3 m/s straight". The turn-rate limit alone let κ v reach 0.8 rad/s on the way (κ falls at
    4 1/(m s), the speed rises at 0.5 m/s²); now the heading rate stays between the applied one and
    the target's."""
    p = mw.Parameters()
    f = CommandFilter(p)
    _settle(f, (0.02, 7.65, -0.44, 0.034), 3000)
    turn0 = f.curvature * f.speed + f.yaw_rate
    assert turn0 == pytest.approx(0.153 - 0.44, abs=1e-9) and f.lateral_speed == pytest.approx(0.034)
    peak = 0.0
    for _ in range(3000):
        v, k, y, _ = f.update(0.3, 0.0, 0.0, 0.0, 0.0)
        peak = max(peak, abs(k * v + y))
    assert peak <= abs(turn0) + 1e-12
    assert (f.speed, f.curvature, f.yaw_rate, f.lateral_speed) == (pytest.approx(0.3), 0.0, 0.0, 0.0)


def test_while_a_side_step_ends_speed_and_turn_wait_for_it():
    """At rest side-stepping at 0.1 m/s, then "0.25 m/s, κ v = 0.8 rad/s": the lateral speed falls at its
    own rate (0.1 m/s² → 1 s), and speed and heading rate grow only as the ellipsoid leaves them room, so
    the applied values never leave it and the side-step is never cut faster than its rate."""
    p = mw.Parameters()
    lim = p.limits
    dlat = lim.max_lateral_acceleration_m_s2 * p.simulation.dt_s
    f = CommandFilter(p)
    _settle(f, (0.0, 0.0, 0.0, 0.1), 2000)
    assert f.lateral_speed == pytest.approx(0.1)
    lateral, steps = f.lateral_speed, 0
    while f.lateral_speed != 0.0:
        v, k, y, w = f.update(0.25, 3.2, 0.0, 0.0, 0.0)
        assert lateral - w <= dlat * (1 + 1e-9)
        room = 1.0 - (v / lim.max_speed_m_s) ** 2 - ((k * v + y) / lim.max_turn_rate_rad_s) ** 2
        assert (w / lim.max_lateral_speed_m_s) ** 2 <= room + 1e-9
        lateral, steps = w, steps + 1
    assert steps * p.simulation.dt_s == pytest.approx(0.1 / lim.max_lateral_acceleration_m_s2, abs=2e-3)
    _settle(f, (0.25, 3.2, 0.0, 0.0), 2000)
    assert f.speed == pytest.approx(0.25) and f.curvature * f.speed == pytest.approx(0.8)


def test_a_side_step_is_ending_when_its_target_is_smaller_or_reversed():
    assert not sidestep_ending(0.0, 0.0)            # no side-step applied
    assert not sidestep_ending(0.05, 0.1)           # growing
    assert not sidestep_ending(0.05, 0.05)          # held
    assert sidestep_ending(0.05, 0.04)              # smaller
    assert sidestep_ending(-0.05, 0.05)             # reversed
    assert sidestep_ending(-0.05, 0.0)              # stopped
    assert not sidestep_ending(2e-173, 2e-173)      # (a product of the two would underflow to 0)


def test_a_side_step_is_ending_also_when_the_target_ellipsoid_cuts_it():
    """A target of 0.24 m/s leaves 0.1·√(1 − 0.64) = 0.06 m/s of side-step: from 0.1 m/s sideways the
    side-step is cut back (the speed waits) down to 0.06 m/s, and then the speed grows."""
    p = mw.Parameters()
    f = CommandFilter(p)
    _settle(f, (0.0, 0.0, 0.0, 0.1), 2000)
    while f.lateral_speed > 0.06 + 1e-9:
        v, _, _, _ = f.update(0.24, 0.0, 0.0, 0.1, 0.0)
        assert v == 0.0
    _settle(f, (0.24, 0.0, 0.0, 0.1), 3000)
    assert f.speed == pytest.approx(0.24) and f.lateral_speed == pytest.approx(0.06)


def test_a_side_step_cut_back_holds_the_speed_until_it_has_ended():
    """Side-stepping at 0.1 m/s on the spot, then "0.3 m/s straight": the speed does not grow while the
    side-step winds down (1 s at 0.1 m/s²); it rose under the ellipsoid before, and 100 of 1000 such
    hand-overs fell (``scripts/sidestep_grid.py --handoff``); then it ramps at its acceleration limit."""
    p = mw.Parameters()
    dt, dv = p.simulation.dt_s, p.limits.max_acceleration_m_s2 * p.simulation.dt_s
    f = CommandFilter(p)
    _settle(f, (0.0, 0.0, 0.0, 0.1), 2000)
    steps = 0
    while f.lateral_speed != 0.0:
        v, _, _, _ = f.update(0.3, 0.0, 0.0, 0.0, 0.0)
        assert v == 0.0
        steps += 1
    assert steps * dt == pytest.approx(1.0, abs=2e-3)
    for i in range(1, 601):
        v, _, _, _ = f.update(0.3, 0.0, 0.0, 0.0, 0.0)
        assert v == pytest.approx(min(0.3, i * dv))
    # walking sideways at 0.05 m/s with 0.1 m/s forward, then 0.2 m/s forward: the speed waits too
    f = CommandFilter(p)
    _settle(f, (0.1, 0.0, 0.0, 0.05), 3000)
    assert (f.speed, f.lateral_speed) == (pytest.approx(0.1), pytest.approx(0.05))
    while f.lateral_speed != 0.0:
        v, _, _, _ = f.update(0.2, 0.0, 0.0, 0.0, 0.0)
        assert v == pytest.approx(0.1)
    _settle(f, (0.2, 0.0, 0.0, 0.0), 400)
    assert f.speed == pytest.approx(0.2)
    # slowing down is never held back
    f = CommandFilter(p)
    _settle(f, (0.1, 0.0, 0.0, 0.05), 3000)
    v, _, _, w = f.update(0.0, 0.0, 0.0, 0.0, 0.0)
    assert v == pytest.approx(0.1 - dv) and w == pytest.approx(0.05 - 0.1 * dt)


def test_commands_without_turn_or_side_step_keep_the_paper_limits():
    """Speed and curvature at paper values (|κ v| below the bound): only acceleration and curvature rate."""
    p = mw.Parameters()
    dt = p.simulation.dt_s
    f = CommandFilter(p)
    for i in range(1, 600):
        v, k, _, _ = f.update(0.2, 1.0, 0.0, 0.0, 0.0)
        assert v == pytest.approx(min(0.2, 0.5 * dt * i)) and k == pytest.approx(min(1.0, 4.0 * dt * i))
    assert math.isclose(f.speed * f.curvature, 0.2)

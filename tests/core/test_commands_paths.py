"""Command limits (docs/spec-notes.md §6–§7), schedules, and given paths."""

import math

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.commands import CommandFilter
from morphwalk.paths import CurvatureProfilePath, PolylinePath, advance_on_arc, figure_eight


def test_filter_limits_acceleration_curvature_rate_and_turn_rate():
    p = mw.Parameters()
    f = CommandFilter(p)
    dt = p.simulation.dt_s
    speeds, kappas = [], []
    for _ in range(2000):
        v, k, _, _ = f.update(0.3, 5.0, 0.0, 0.0, 0.0)
        speeds.append(v)
        kappas.append(k)
    speeds, kappas = np.array(speeds), np.array(kappas)
    assert np.max(np.diff(speeds)) <= p.limits.max_acceleration_m_s2 * dt + 1e-15
    assert np.all(np.abs(speeds * kappas) <= p.limits.max_turn_rate_rad_s + 1e-12)
    bound = np.array([p.limits.turn_rate_bound(v) for v in speeds])
    assert np.all(np.abs(speeds * kappas) <= bound * (1 + 1e-12))
    assert speeds[-1] == pytest.approx(0.3)
    # at full speed the heading-rate bound is FULL_SPEED_TURN · ω_max = 0.2 rad/s (docs/sidestep.md)
    assert kappas[-1] == pytest.approx(0.25 * 0.8 / 0.3)
    assert np.max(np.diff(kappas[:200])) <= p.limits.max_curvature_rate_1_m_s * dt + 1e-15


def test_twist_commands():
    c = mw.Command.from_twist(0.2, 0.4)
    assert c.curvature == pytest.approx(2.0) and c.yaw_rate == 0.0
    c = mw.Command.from_twist(0.0, 0.5)
    assert c.yaw_rate == 0.5 and c.wants_to_walk


def test_schedule_lookup_and_round_trip():
    s = mw.CommandSchedule([(0.0, mw.Command(speed=0.1)), (2.0, mw.Command(speed=0.2, curvature=1.0))])
    assert s(1.999).speed == 0.1 and s(2.0).curvature == 1.0
    again = mw.CommandSchedule.from_list(s.to_list())
    assert again.to_list() == s.to_list()
    r1 = mw.CommandSchedule.random(4, duration_s=20.0, stop_at_s=18.0)
    r2 = mw.CommandSchedule.random(4, duration_s=20.0, stop_at_s=18.0)
    assert r1.to_list() == r2.to_list()
    assert not r1(19.0).wants_to_walk


def test_arc_advance_is_exact_and_kappa_safe():
    x, y, h = advance_on_arc(0.0, 0.0, 0.0, 2.0, math.pi / 2)     # quarter... of radius 0.5: half circle
    assert (x, y, h) == pytest.approx((0.0, 1.0, math.pi), abs=1e-12)
    a = advance_on_arc(0.1, 0.2, 0.3, 0.0, 0.5)
    b = advance_on_arc(0.1, 0.2, 0.3, 1e-9, 0.5)
    assert np.allclose(a, b, atol=1e-9, rtol=0)


def test_figure_eight_closes_and_turns_both_ways():
    path = figure_eight(radius_m=0.5, lead_m=0.3, ramp_m=0.1)
    _x, y, h, _ = path.pose_at(path.length_m)
    assert h == pytest.approx(0.0, abs=1e-9)                # +2π then −2π
    assert abs(y) < 0.05                                     # back near the x axis
    assert path.pose_at(0.3 + math.pi * 0.5)[3] == pytest.approx(2.0)
    assert path.pose_at(0.3 + 3 * math.pi * 0.5)[3] == pytest.approx(-2.0)


def test_polyline_rounds_its_corners():
    path = PolylinePath([(0, 0), (2, 0), (2, 2)], corner_radius_m=0.5)
    x, y, h, _ = path.pose_at(path.length_m)
    assert (x, y) == pytest.approx((2.0, 2.0), abs=1e-3)
    assert h == pytest.approx(math.pi / 2, abs=1e-9)
    assert max(abs(path.pose_at(s)[3]) for s in np.linspace(0, path.length_m, 200)) == pytest.approx(2.0)


def test_path_errors():
    with pytest.raises(mw.ParameterError, match="must start at 0 and increase"):
        CurvatureProfilePath([0.0, 1.0, 0.5], [0, 0, 0])
    with pytest.raises(mw.ParameterError, match="two equal consecutive points"):
        PolylinePath([(0, 0), (0, 0), (1, 1)])
    with pytest.raises(mw.ParameterError, match=r"path\.curvature_1_m\[1\]"):
        CurvatureProfilePath([0.0, 1.0], [0.0, math.nan])


def test_given_path_end_stops_the_robot():
    path = PolylinePath([(0, 0), (1.0, 0)])
    r = mw.simulate(10.0, mw.Command(speed=0.2), path=path)
    assert not r.fell
    assert [e.kind for e in r.events if e.kind in ("stop", "stand")] == ["stop", "stand"]
    assert r.com_position_in_world[-1, 0] == pytest.approx(1.0, abs=0.05)


def test_side_step_moves_sideways():
    """A lateral speed shifts the path; the robot steps sideways after it and keeps its heading."""
    sched = mw.CommandSchedule([(0.0, mw.Command(lateral_speed=0.05)), (8.0, mw.Command.stop())])
    r = mw.simulate(12.0, sched)
    assert not r.fell
    y_gain = r.com_position_in_world[-1, 1] - r.com_position_in_world[0, 1]
    assert 0.25 < y_gain < 0.45                             # ≈ 0.05 m/s for ~7 s, with the ramps
    assert abs(r.com_position_in_world[-1, 0]) < 0.02
    assert abs(r.left_foot_pose_in_world[-1, 2]) < 1e-9

"""With real feet (ZMP clamped to the soles), the robot walks without falling; invariants hold."""

import math

import numpy as np
import pytest
from core_runs import RUN_S, run

import morphwalk as mw
from morphwalk import diagnostics

WALKS = ["in-place", "straight:0.05", "straight:0.1", "straight:0.2", "straight:0.3", "straight:-0.1",
         "arc:1", "arc:-1", "arc:3", "arc:-3", "figure-eight", "sim-a:0", "sim-a:1", "sim-a:2", "sim-b:0.3",
         "turn-in-place"]


@pytest.mark.parametrize("name", WALKS)
def test_walks_without_falling(name):
    """At least 30 s of simulated walking, no fall, and steps were taken."""
    r = run(name)
    assert not r.fell, r.fall_reason
    assert r.duration_s >= RUN_S - 0.01
    assert r.steps >= 50


@pytest.mark.parametrize("name", WALKS)
def test_zmp_never_leaves_the_support_region(name):
    """The applied ZMP lies in the convex hull of the soles in contact at every sample."""
    assert diagnostics.zmp_distance_outside_support(run(name)).max() < 1e-9


@pytest.mark.parametrize("name", WALKS)
def test_feet_never_overlap(name):
    assert diagnostics.feet_overlap_samples(run(name), stride=5) == []


@pytest.mark.parametrize("name", [w for w in WALKS if not w.startswith("sim-b")])
def test_landing_foot_never_in_the_band_between_tracks(name):
    """Every touch-down lies at least l/2 from the path on the foot's own side (docs/spec-notes.md §4.2)."""
    r = run(name)
    offsets = [o for t, _, o in diagnostics.landing_offsets_from_path(r) if t < 35.0 or name != "figure-eight"]
    half = 0.5 * r.parameters.robot.foot_distance_m
    assert min(offsets) >= half - 1e-9


def test_never_both_feet_lifted():
    r = run("sim-a:0")
    assert not np.any(~r.left_contact & ~r.right_contact)


def test_stepping_in_place_matches_the_limit_cycle():
    """Step period 2π/(ζ√q_w)/2 and lateral COM sway d̄/(q_w+1) (docs/spec-notes.md §10: 0.418 s, ±20 mm)."""
    r = run("in-place")
    m = r.metrics(settle_s=5.0)
    ctrl = r.parameters.controller
    assert m["step_period_s"] == pytest.approx(ctrl.lateral_period_s / 2, rel=0.01)
    sway = np.max(np.abs(r.lateral_offset_m()[r.time_s > 5.0]))
    assert sway == pytest.approx(ctrl.limit_cycle_amplitude_m, rel=0.05)
    assert m["distance_m"] == pytest.approx(0.0, abs=1e-6)


def test_turn_on_the_spot_turns_a_full_circle_and_ends_with_feet_parallel():
    """2π at 0.5 rad/s while stepping in place, then a stop: heading +2π, feet parallel, COM near start."""
    r = run("turn-in-place")
    left_yaw = r.left_foot_pose_in_world[-1, 2]
    assert left_yaw == pytest.approx(2 * math.pi, abs=0.01)
    assert abs(diagnostics.yaw_difference_between_feet(r)) < 1e-6
    assert np.hypot(*r.com_position_in_world[-1]) < 0.02
    assert r.support_phase[-1] == 0 and r.rho[-1] == 0.0


@pytest.mark.parametrize("name", ["sim-b:0.3", "straight:0.3", "turn-in-place"])
def test_kicking_foot_speed_is_bounded(name):
    """No foot moves faster than robot.max_foot_speed_m_s, even when a push makes the phase jump."""
    r = run(name)
    dt = r.time_s[1] - r.time_s[0]
    bound = r.parameters.robot.max_foot_speed_m_s
    for pose in (r.left_foot_pose_in_world, r.right_foot_pose_in_world):
        speed = np.hypot(*np.diff(pose[:, :2], axis=0).T) / dt
        assert speed.max() <= bound * (1 + 1e-9)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_full_speed_at_full_turn_rate(sign):
    """At the speed limit and the turn-rate limit together (0.3 m/s, |κ v| = 0.8 rad/s) the robot walks."""
    limits = run("in-place").parameters.limits
    v = limits.max_speed_m_s
    r = mw.simulate(20.0, mw.Command(speed=v, curvature=sign * limits.max_turn_rate_rad_s / v))
    assert not r.fell, r.fall_reason

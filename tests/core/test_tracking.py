"""Speed and path tracking after settling; the stop."""

import numpy as np
import pytest
from core_runs import run


@pytest.mark.parametrize("name", ["straight:0.05", "straight:0.1", "straight:0.2", "straight:0.3", "straight:-0.1",
                                  "arc:1", "arc:-1", "arc:3", "arc:-3"])
def test_speed_and_lateral_tracking(name):
    """Mean speed along the path within 2 % of the command; cycle-averaged lateral offset < 5 mm."""
    r = run(name)
    m = r.metrics(settle_s=5.0)
    commanded = m["mean_commanded_speed_m_s"]
    assert m["mean_speed_m_s"] == pytest.approx(commanded, rel=0.02)
    assert m["lateral_error_rms_m"] < 0.005
    settled = r.time_s > 5.0
    averaged = r.cycle_average(r.lateral_offset_m()[settled])
    assert np.max(np.abs(averaged)) < 0.005


def test_step_length_is_speed_times_half_period():
    """docs/spec-notes.md §10: step length = v·T/2 on straight lines."""
    for v in (0.1, 0.2):
        r = run(f"straight:{v}")
        m = r.metrics(settle_s=5.0)
        assert m["step_length_m"] == pytest.approx(v * m["step_period_s"], rel=0.02)


def test_figure_eight_follows_the_path():
    """The COM tracks the given κ(s) path: cycle-averaged lateral offset < 5 mm, speed within 2 %."""
    r = run("figure-eight")
    m = r.metrics(settle_s=3.0)
    assert m["lateral_error_rms_m"] < 0.005
    walking = (r.time_s > 3.0) & (r.rho > 0.5) & (r.command_applied[:, 0] > 0.19)
    assert np.mean(r.speed_along_path()[walking]) == pytest.approx(0.2, rel=0.02)
    assert [e.kind for e in r.events if e.kind in ("stop", "stand")] == ["stop", "stand"]


def test_stop_from_speed_comes_to_rest_between_the_feet():
    """From 0.3 m/s: at rest (|v| < 1 mm/s) in double support within 3 s, COM within 1 cm of the feet midpoint."""
    r = run("stop-from-speed")
    stop_t = next(e.time_s for e in r.events if e.kind == "stop")
    speed = np.hypot(*r.com_velocity_in_world.T)
    after = r.time_s >= stop_t + 3.0
    assert np.all(speed[after] < 1e-3)
    assert np.all(r.support_phase[after] == 0)
    assert np.all(r.left_contact[after] & r.right_contact[after])
    mid = 0.5 * (r.left_foot_pose_in_world[after, :2] + r.right_foot_pose_in_world[after, :2])
    assert np.max(np.hypot(*(r.com_position_in_world[after] - mid).T)) < 0.01


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_simulation_a_stops_at_rest(seed):
    """Random commands then a stop (paper's Simulation A): at rest, COM within 1 cm of the feet midpoint."""
    r = run(f"sim-a:{seed}")
    final_mid = 0.5 * (r.left_foot_pose_in_world[-1, :2] + r.right_foot_pose_in_world[-1, :2])
    assert np.hypot(*(r.com_position_in_world[-1] - final_mid)) < 0.01
    assert np.hypot(*r.com_velocity_in_world[-1]) < 1e-3


def test_raw_and_applied_commands_are_both_logged():
    """A speed step is rate-limited (0.5 m/s²) in the applied command, never in the raw one."""
    r = run("stop-from-speed")
    raw, applied = r.command_raw[:, 0], r.command_applied[:, 0]
    assert raw.max() == pytest.approx(0.3)
    dt = r.time_s[1] - r.time_s[0]
    assert np.max(np.abs(np.diff(applied))) <= r.parameters.limits.max_acceleration_m_s2 * dt + 1e-12
    assert np.max(np.abs(np.diff(raw))) == pytest.approx(0.3)


def test_stop_with_a_curvature_still_stands():
    """A stop command that keeps a curvature (joystick still turned) comes to rest all the same."""
    import morphwalk as mw

    r = mw.simulate(8.0, mw.CommandSchedule([(0.0, mw.Command(speed=0.2, curvature=2.0)),
                                             (3.0, mw.Command(step=False, curvature=2.0))]))
    assert [e.kind for e in r.events if e.kind in ("stop", "stand")] == ["stop", "stand"]
    assert r.rho[-1] == 0.0 and np.hypot(*r.com_velocity_in_world[-1]) < 1e-3

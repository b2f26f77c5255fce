"""The applied speed re-synchronised with the robot's own after a push from the front (beyond the paper;
docs/spec-notes.md §12, "the applied speed restarts from the robot's own"): the command filter's speed
is held at most at ``v_u`` while a reflex swing flies and at most ``RESYNC_LEAD_M_S`` ahead of it
otherwise, where the walking step is longer than half the reach."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.diagnostics import feet_overlap_samples, zmp_distance_outside_support
from morphwalk.engine.kernel import RESYNC_LEAD_M_S, RESYNC_REACH_FRACTION

#: Push map phase 6 of 8 (of one step, from the first touch-down after 4 s), straight back, 0.75 m/s:
#: the cell of the walking 0.3 m/s map that fell 1.8 s after its push (the regulator sped the robot up
#: to 0.59 m/s, every step a reflex step at the forward reach, and the lateral swing grew).
PHASE, DELTA_V = 6 / 8, 0.75


def _push_time(params: mw.Parameters, command: mw.Command) -> float:
    run = mw.Simulator(params, command).run(5.0)
    touch = next(e.time_s for e in run.events if e.kind == "touch-down" and e.time_s >= 4.0)
    return touch + PHASE * params.controller.lateral_period_s / 2


def _pushed_back(params: mw.Parameters, speed: float) -> tuple[mw.SimulationResult, float]:
    command = mw.Command(speed=speed)
    t_push = _push_time(params, command)
    push = [mw.Push.from_velocity_change(t_push, DELTA_V, math.pi, params.robot.mass_kg, 0.1)]
    return mw.Simulator(params, command, pushes=push).run(t_push + 3.0), t_push


def _speeds(run: mw.SimulationResult, t_from: float) -> tuple[np.ndarray, np.ndarray]:
    """Applied speed and the COM's v_u of the control step before it (what the rule read), from t_from."""
    i0 = int(np.searchsorted(run.time_s, t_from))
    return run.command_applied[i0 + 1:, 0], run.state_in_moving_frame[i0:-1, 2]


def test_the_walking_step_at_0_3_is_over_half_the_reach_and_at_0_15_below_it():
    """Where it acts: the step v T/2 against ``RESYNC_REACH_FRACTION`` of the forward reach (0.16 m)."""
    params = mw.Parameters()
    half_period = params.controller.lateral_period_s / 2
    limit = RESYNC_REACH_FRACTION * params.robot.max_step_forward_m
    assert 0.3 * half_period > limit > 0.15 * half_period


def test_pushed_from_the_front_at_0_3_m_s_the_applied_speed_restarts_from_the_robots_own():
    params = mw.Parameters()
    run, t_push = _pushed_back(params, 0.3)
    assert not run.fell
    assert float(np.max(zmp_distance_outside_support(run))) <= 1e-9 and feet_overlap_samples(run) == []
    applied, v_u = _speeds(run, t_push)
    dv = params.limits.max_acceleration_m_s2 * params.simulation.dt_s
    assert float(np.min(v_u)) < -0.2                        # the push stopped the COM and set it back
    assert float(np.min(applied)) == pytest.approx(dv)      # down to rest (then one ramp step), not beyond
    assert float(np.max(np.diff(applied))) <= dv + 1e-12    # and rose at the acceleration limit only
    assert np.all(applied <= np.maximum(v_u + RESYNC_LEAD_M_S, 0.0) + dv + 1e-12)
    ramp_s = 0.3 / params.limits.max_acceleration_m_s2     # 0.6 s from rest to 0.3 m/s
    back = run.time_s[int(np.searchsorted(run.time_s, t_push)) + 1 + int(np.argmax(applied >= 0.3))]
    assert back - t_push < ramp_s + 0.5
    assert float(np.max(v_u)) < 0.32                        # no overshoot (it reached 0.59 m/s)
    assert not any(e.data.get("reflex") for e in run.events if e.time_s > t_push)
    steps = [e for e in run.events if e.kind == "touch-down" and e.time_s > t_push]
    reach = params.robot.max_step_forward_m
    for before, after in itertools.pairwise(steps):
        assert after.data["x"] - before.data["x"] < reach   # no step at the forward reach


@pytest.mark.parametrize(("preset", "speed"), [("paper", 0.3), ("default", 0.15)])
def test_the_paper_preset_and_slow_walking_keep_the_commanded_speed(preset, speed):
    """The paper's rule has no re-synchronisation; at 0.15 m/s the step (0.063 m) is well inside the
    reach and the robot regains its speed at once, so the command is left as it is."""
    params = mw.Parameters.preset(preset)
    run, t_push = _pushed_back(params, speed)
    applied, _ = _speeds(run, t_push)
    assert np.all(applied == speed)


@pytest.mark.parametrize("schedule", [
    [(0.0, mw.Command(speed=0.3)), (4.0, mw.Command(speed=-0.3)), (8.0, mw.Command(speed=0.3))],
    [(0.0, mw.Command(speed=0.3, curvature=2.0)), (4.0, mw.Command(speed=-0.3, curvature=-2.0)),
     (8.0, mw.Command(speed=0.3))],
    [(0.0, mw.Command(speed=-0.3)), (4.0, mw.Command(speed=0.3)), (8.0, mw.Command.stop())],
])
def test_undisturbed_the_command_leads_the_com_by_far_less_than_the_resync_lead(schedule):
    """Nothing pushes, so no reflex swing flies and the applied speed leads v_u by the follower's lag
    only: the velocity loop of (28) has the time constant 1/(ζ(1 + q_u)), so a command ramping at the
    acceleration limit a leads by a/(ζ(1 + q_u)) = 0.054 m/s, far below ``RESYNC_LEAD_M_S``: the rule
    never acts, even when the command reverses at full speed."""
    params = mw.Parameters()
    run = mw.Simulator(params, mw.CommandSchedule(schedule)).run(12.0)
    assert not run.fell
    assert not any(e.data.get("reflex") for e in run.events)
    applied, v_u = _speeds(run, 0.0)
    lead = np.sign(applied) * (applied - v_u)
    ctrl = params.controller
    lag = params.limits.max_acceleration_m_s2 / (ctrl.zeta * (1.0 + ctrl.q_u))
    assert lag == pytest.approx(0.054, abs=1e-3)
    assert float(np.max(lead)) < lag + 0.01 < RESYNC_LEAD_M_S

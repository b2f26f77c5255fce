"""Every built-in scenario runs for its full duration without a fall and does what it says."""

from __future__ import annotations

import math

import numpy as np
import pytest

from morphwalk import SimulationResult
from morphwalk.scenarios import builtin_names, load_scenario, parse_override

_RESULTS: dict[str, SimulationResult] = {}


def _run(name: str) -> SimulationResult:
    if name not in _RESULTS:
        scenario = load_scenario(name)
        _RESULTS[name] = scenario.simulator().run(scenario.duration_s)
    return _RESULTS[name]


def _com_to_feet_midpoint_m(result: SimulationResult) -> float:
    mid = 0.5 * (result.left_foot_pose_in_world[-1, :2] + result.right_foot_pose_in_world[-1, :2])
    return float(np.hypot(*(result.com_position_in_world[-1] - mid)))


@pytest.mark.parametrize("name", builtin_names())
def test_builtin_runs_without_a_fall(name: str) -> None:
    """The full-length built-in ends without a fall and without an interruption."""
    result = _run(name)
    assert not result.fell, result.fall_reason
    assert result.duration_s == pytest.approx(load_scenario(name).duration_s, abs=0.01)


@pytest.mark.parametrize("name", ["straight", "backward", "arc-left", "arc-right", "side-step", "sim-a",
                                  "stop-from-speed", "figure-eight"])
def test_scenarios_with_a_stop_end_at_rest_between_the_feet(name: str) -> None:
    """After the stop the robot stands (ρ = 0), in double support, with its COM within 1 cm of the feet midpoint."""
    result = _run(name)
    assert result.events_of("stand"), "never came to a stand"
    assert result.rho[-1] == 0.0
    assert result.left_contact[-1] and result.right_contact[-1]
    assert _com_to_feet_midpoint_m(result) < 0.01
    assert float(np.hypot(*result.com_velocity_in_world[-1])) < 0.01


def test_stand_and_step_in_place() -> None:
    """stand never lifts a foot; step-in-place steps every ≈0.418 s without going anywhere."""
    assert _run("stand").steps == 0
    metrics = _run("step-in-place").metrics()
    assert metrics["step_period_s"] == pytest.approx(0.418, abs=0.01)
    assert abs(metrics["distance_m"]) < 0.02


def test_straight_backward_and_fast() -> None:
    """straight walks ≈0.2 m/s forward, backward ≈0.1 m/s backward, stop-from-speed reaches 0.3 m/s."""
    straight = _run("straight").metrics()
    assert straight["mean_speed_error"] == pytest.approx(0.0, abs=0.01)
    assert 2.5 < straight["distance_m"] < 3.2
    assert _run("backward").metrics()["distance_m"] < -1.2
    fast = _run("stop-from-speed")
    assert float(np.max(fast.command_applied[:, 0])) == pytest.approx(0.3)


def test_arcs_turn_the_right_way_and_close_the_circle() -> None:
    """arc-left turns left, arc-right turns right, each about a full circle of radius 1 m."""
    for name, sign in (("arc-left", 1.0), ("arc-right", -1.0)):
        result = _run(name)
        heading = np.unwrap(result.reference_pose_in_world[:, 2])
        assert sign * (heading[-1] - heading[0]) == pytest.approx(2 * math.pi, abs=0.6)
        y = result.com_position_in_world[:, 1]
        assert sign * float(np.max(sign * y)) == pytest.approx(sign * 2.0, abs=0.15)


def test_side_step_moves_left_then_right() -> None:
    """side-step goes about 0.5 m to the left (0.1 m/s for 5 s), then back (−0.1 m/s for 5 s), barely
    moving forward and keeping its heading. The lateral speed ramps in τ = 0.1 m/s / 0.1 m/s² = 1 s
    (docs/sidestep.md, "Changing commands"): the start and the stop each lose 0.05 τ, the reversal
    gains 0.2 τ on the way back, so the robot stops 0.1 τ = 0.1 m short of where it started."""
    result = _run("side-step")
    y = result.com_position_in_world[:, 1]
    tau = 0.1 / result.parameters.limits.max_lateral_acceleration_m_s2
    assert float(np.max(y)) == pytest.approx(0.5, abs=0.05)
    assert y[-1] == pytest.approx(0.1 * tau, abs=0.05)
    assert float(np.max(np.abs(result.com_position_in_world[:, 0]))) < 0.05
    assert float(np.max(np.abs(result.left_foot_pose_in_world[:, 2]))) < 1e-9


def test_given_paths_are_followed_to_their_end() -> None:
    """figure-eight and slalom follow the given path: the COM stays within 5 cm of it (cycle-averaged)."""
    for name in ("figure-eight", "slalom"):
        result = _run(name)
        metrics = result.metrics()
        assert metrics["lateral_error_rms_m"] < 0.05
    path = load_scenario("figure-eight").build_path()
    assert path is not None
    end_x, end_y, _, _ = path.pose_at(path.length_m)
    assert float(np.hypot(*(_run("figure-eight").com_position_in_world[-1] - (end_x, end_y)))) < 0.1


def test_sim_b_survives_its_pushes() -> None:
    """Simulation B: all seven pushes are applied and the robot keeps walking."""
    result = _run("sim-b")
    assert len(result.events_of("push")) == 7
    assert result.metrics()["distance_m"] > 4.0


def test_push_reflex_survives_with_the_reflex_and_falls_without_it() -> None:
    """push-reflex: the stepping reflex takes reflex steps and survives; the paper's rule alone falls."""
    result = _run("push-reflex")
    assert not result.fell
    assert any(e.kind == "touch-down" and e.data.get("reflex") for e in result.events)
    scenario = load_scenario("push-reflex", overrides=[parse_override("parameters.preset=paper")])
    assert scenario.simulator().run(scenario.duration_s).fell


def test_push_standing_steps_after_each_hard_push_and_stands_again_feet_abreast() -> None:
    """push-standing: pushed forward and backward beyond what the ankles hold, the standing robot steps
    (a "recover" event, reflex steps) and stands again with its feet abreast before the next push; the
    paper's rule alone never steps from standing and falls at the first push."""
    result = _run("push-standing")
    assert not result.fell
    pushes = [e.time_s for e in result.events_of("push")]
    assert len(pushes) == 4
    recoveries = [e.time_s for e in result.events_of("recover")]
    stands = [e.time_s for e in result.events_of("stand")]
    assert len(recoveries) >= 2
    for t in recoveries:                       # every recovery ends standing before the next push
        after = [s for s in stands if s > t]
        nxt = [p for p in pushes if p > t]
        assert after and (not nxt or after[0] < nxt[0])
    i = result.n - 1                           # at the end: standing, feet abreast and parallel
    left, right = result.left_foot_pose_in_world[i], result.right_foot_pose_in_world[i]
    heading = 0.5 * (left[2] + right[2])
    along = (left[0] - right[0]) * math.cos(heading) + (left[1] - right[1]) * math.sin(heading)
    assert abs(along) <= result.parameters.simulation.stand_alignment_m
    assert result.rho[i] == 0.0
    paper = load_scenario("push-standing", overrides=[parse_override("parameters.preset=paper")])
    fallen = paper.simulator().run(paper.duration_s)
    assert fallen.fell and fallen.fall_time_s < pushes[1]


@pytest.mark.parametrize("name", [n for n in builtin_names() if not load_scenario(n).pushes])
def test_recovery_beyond_the_paper_leaves_every_unpushed_builtin_unchanged(name: str) -> None:
    """The stepping reflex and the steps from standing (on by default) never act on an undisturbed run:
    every built-in scenario without pushes walks exactly as with the ``paper`` preset (docs/pushmap.md)."""
    ours = _run(name)
    paper = load_scenario(name, overrides=[parse_override("parameters.preset=paper")])
    theirs = paper.simulator().run(paper.duration_s)
    assert [(e.time_s, e.kind, e.foot) for e in ours.events] == [(e.time_s, e.kind, e.foot) for e in theirs.events]
    assert np.array_equal(ours.com_position_in_world, theirs.com_position_in_world)

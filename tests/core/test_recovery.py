"""Stepping from standing and the paper preset (beyond the paper; docs/spec-notes.md §13)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.diagnostics import feet_overlap_samples, zmp_distance_outside_support
from morphwalk.errors import ParameterError, ScenarioError

STAND = mw.Command()


def _push(delta_v: float, direction_deg: float, start_s: float = 1.0) -> list[mw.Push]:
    return [mw.Push.from_velocity_change(start_s, delta_v, math.radians(direction_deg), mw.Parameters().robot.mass_kg,
                                         0.1)]


def _run(parameters: mw.Parameters, pushes: list[mw.Push], duration_s: float = 4.0) -> mw.SimulationResult:
    return mw.Simulator(parameters, STAND, pushes=pushes).run(duration_s)


def test_the_paper_preset_is_the_papers_controller_and_presets_are_checked():
    paper = mw.Parameters.preset("paper")
    assert paper.simulation.stepping_reflex is False and paper.simulation.standing_steps is False
    assert mw.Parameters.preset("default") == mw.Parameters()
    assert mw.Parameters().simulation.standing_steps is True
    with pytest.raises(ParameterError, match="unknown parameter preset 'papr'; known: default, paper"):
        mw.Parameters.preset("papr")


def test_a_scenario_names_its_preset_and_an_unknown_one_names_the_key(tmp_path):
    from morphwalk.scenarios import load_scenario

    good = tmp_path / "good.toml"
    good.write_text('[parameters]\npreset = "paper"\n[parameters.simulation]\nreflex_margin_m = 0.03\n')
    p = load_scenario(good).parameters
    assert p.simulation.standing_steps is False and p.simulation.reflex_margin_m == 0.03
    bad = tmp_path / "bad.toml"
    bad.write_text('[parameters]\npreset = "fast"\n')
    with pytest.raises(ScenarioError, match=r"parameters\.preset.*unknown preset 'fast'; known: default, paper"):
        load_scenario(bad)


def test_standing_unpushed_or_pushed_within_the_soles_never_steps():
    for pushes in ([], _push(0.2, 0.0), _push(0.3, 90.0)):
        r = _run(mw.Parameters(), pushes)
        assert not r.fell
        assert not r.events_of("recover") and not r.events_of("lift-off")
        assert float(np.max(r.rho)) == 0.0


@pytest.mark.parametrize("direction_deg", [0.0, 180.0, 45.0, -135.0])
def test_a_hard_push_from_standing_is_caught_by_steps_the_paper_falls(direction_deg):
    """Δv = 0.6 m/s for 0.1 s is beyond the soles (zero-step bound 0.41 m/s forward); the robot steps,
    keeps the ZMP in the support region and the soles apart, and stands again with its feet abreast."""
    pushes = _push(0.6, direction_deg)
    assert _run(mw.Parameters.preset("paper"), pushes).fell
    r = _run(mw.Parameters(), pushes)
    assert not r.fell
    assert len(r.events_of("recover")) == 1
    steps = r.events_of("touch-down")
    assert 1 <= len(steps) <= 4 and steps[0].data.get("reflex")   # then the paper's steps bring the feet abreast
    stand = r.events_of("stand")
    assert stand and stand[-1].time_s > steps[-1].time_s
    assert float(np.max(zmp_distance_outside_support(r))) <= 1e-9
    assert feet_overlap_samples(r) == []
    i = r.n - 1
    left, right = r.left_foot_pose_in_world[i], r.right_foot_pose_in_world[i]
    along = (left[0] - right[0]) * math.cos(left[2]) + (left[1] - right[1]) * math.sin(left[2])
    assert abs(along) <= r.parameters.simulation.stand_alignment_m
    assert abs(left[2] - right[2]) <= 0.25 * r.parameters.robot.max_step_yaw_rad
    # the robot moved with the push: where it stands now lies in the push's direction
    moved = 0.5 * (left[:2] + right[:2])
    assert moved @ np.array([math.cos(math.radians(direction_deg)), math.sin(math.radians(direction_deg))]) > 0.05
    assert r.rho[i] == 0.0 and np.max(np.abs(r.com_velocity_in_world[i])) < 1e-3


def test_recovery_steps_mirror_left_and_right():
    """κ → −κ symmetry's counterpart for pushes: a push mirrored about the heading mirrors the footprints
    (left ↔ right, y → −y)."""
    a = _run(mw.Parameters(), _push(0.6, 45.0))
    b = _run(mw.Parameters(), _push(0.6, -45.0))
    fa = sorted((f.time_s, f.side, f.x, f.y, f.yaw) for f in a.footprints)
    fb = sorted((f.time_s, "left" if f.side == "right" else "right", f.x, -f.y, -f.yaw) for f in b.footprints)
    assert len(fa) == len(fb) >= 2
    for (ta, sa, xa, ya, wa), (tb, sb, xb, yb, wb) in zip(fa, fb, strict=True):
        assert (ta, sa) == (tb, sb)
        assert (xa, ya, wa) == pytest.approx((xb, yb, wb), abs=1e-9)


def test_a_command_to_walk_during_recovery_walks():
    p = mw.Parameters()
    schedule = mw.CommandSchedule([(0.0, STAND), (1.2, mw.Command(speed=0.15))])
    r = mw.Simulator(p, schedule, pushes=_push(0.6, 0.0)).run(6.0)
    assert not r.fell
    assert r.events_of("recover") and not r.events_of("stand")      # it walks on from its recovery steps
    assert r.com_position_in_world[-1, 0] > 0.6


@pytest.mark.parametrize("xi_o, edge_o, tau_s", [(0.02, 0.0, 0.3), (-0.01, 0.03, 0.1), (0.1, 0.05, 0.25)])
def test_the_lowest_holding_zmp_brings_the_capture_point_exactly_to_the_line(xi_o, edge_o, tau_s):
    """With the ZMP held at the bound, ξ(τ) = p + (ξ − p) e^{ζτ} ends on the line; further out, short of it."""
    from morphwalk.control.recovery import lowest_holding_zmp

    zeta = mw.Parameters().controller.zeta
    p = lowest_holding_zmp(xi_o, edge_o, zeta, tau_s)
    growth = math.exp(zeta * tau_s)
    assert p + (xi_o - p) * growth == pytest.approx(edge_o, abs=1e-12)
    assert (p + 0.01) + (xi_o - p - 0.01) * growth < edge_o
    assert lowest_holding_zmp(xi_o, edge_o, zeta, 0.0) == -math.inf


@pytest.mark.parametrize("direction_deg, phase", [(-60.0, 1), (-90.0, 0)])
def test_after_a_sideways_catch_step_the_bounded_return_keeps_walking(direction_deg, phase):
    """Walking 0.3 m/s pushed by 0.6 m/s toward −60° at phase 1/8 or −90° at phase 0/8 (push map cells):
    the right reflex step lands with the COM more than d̄ beside the path, the regulator's return is
    bounded for one lateral period, the left foot lands with ξ inboard of its centre, and the robot walks
    on (spec-notes §12). (At 0.4 m/s, the cells this test had before the seventh round, the right foot
    now lifts at the push, and at 0.5 m/s, its cells before the catch step held ξ, the step lands
    sooner: both land with the COM within d̄ of the path, and no bound is needed.)
    The `paper` preset has no reflex and no bound, and falls."""
    from morphwalk.batch.pushmap import SETTLE_S, _reference_times

    cmd = mw.Command(speed=0.3)
    for preset in ("default", "paper"):
        p = mw.Parameters.preset(preset)
        times, headings = _reference_times("walking", cmd, p, np.arange(8) / 8, SETTLE_S)
        push = mw.Push.from_velocity_change(times[phase], 0.6, headings[phase] + math.radians(direction_deg),
                                            p.robot.mass_kg, 0.1)
        r = mw.Simulator(p, cmd, pushes=[push]).run(times[phase] + 3.0)
        reflex_down = [e for e in r.events_of("touch-down") if e.data.get("reflex")]
        if preset == "paper":
            assert r.fell and not reflex_down
            continue
        assert not r.fell and reflex_down and reflex_down[0].foot == "right"
        dt = p.simulation.dt_s
        i = round(reflex_down[0].time_s / dt)
        assert abs(r.state_in_moving_frame[i, 1]) > p.controller.dbar_m      # the bound starts here
        left = next(e for e in r.events_of("touch-down") if e.foot == "left" and e.time_s > reflex_down[0].time_s)
        j = round(left.time_s / dt)
        xi_y = r.com_position_in_world[j, 1] + r.com_velocity_in_world[j, 1] / p.controller.zeta
        assert xi_y < r.left_foot_pose_in_world[j, 1]                         # heading 0: inboard = −y

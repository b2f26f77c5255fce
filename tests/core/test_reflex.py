"""The swing time floor and the optional stepping reflex (beyond the paper; docs/spec-notes.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.diagnostics import feet_overlap_samples, zmp_distance_outside_support

WALK = mw.Command(speed=0.15)


def _reflex_lifts(result: mw.SimulationResult) -> list[mw.Event]:
    return [e for e in result.events if e.kind == "lift-off" and e.data.get("reflex")]


def _reflex_steps(result: mw.SimulationResult) -> list[mw.Event]:
    """Touch-downs of reflex steps (lifted by the reflex or turned into one in the air)."""
    return [e for e in result.events if e.kind == "touch-down" and e.data.get("reflex")]


def _swings(result: mw.SimulationResult) -> list[float]:
    """Durations [s] from each lift-off to the next touch-down of the same foot."""
    out, lifted = [], {}
    for e in result.events:
        if e.kind == "lift-off":
            lifted[e.foot] = e.time_s
        elif e.kind == "touch-down" and e.foot in lifted:
            out.append(e.time_s - lifted.pop(e.foot))
    return out


def test_reflex_is_on_by_default_and_off_in_the_paper_preset_whose_reflex_settings_change_nothing():
    assert mw.Parameters().simulation.stepping_reflex is True
    assert mw.Parameters().simulation.reflex_swing_s == 0.15
    p = mw.Parameters.preset("paper")
    assert p.simulation.stepping_reflex is False and p.simulation.standing_steps is False
    assert p.robot.max_swing_s == 0.6
    other = p.with_overrides({"simulation.reflex_margin_m": 0.0, "simulation.reflex_swing_s": 0.05})
    push = [mw.Push.from_velocity_change(2.0, 0.4, -math.pi / 2, p.robot.mass_kg)]
    a = mw.Simulator(p, WALK, pushes=push).run(4.0)
    b = mw.Simulator(other, WALK, pushes=push).run(4.0)
    assert a.events == b.events
    assert np.array_equal(a.com_position_in_world, b.com_position_in_world)
    assert not _reflex_lifts(a)


@pytest.mark.parametrize("command", [mw.Command(step=True), WALK, mw.Command(speed=0.3)], ids=["step", "0.15", "0.3"])
def test_reflex_leaves_undisturbed_walking_alone(command):
    off = mw.Parameters.preset("paper")
    on = mw.Parameters()
    a, b = mw.Simulator(off, command).run(5.0), mw.Simulator(on, command).run(5.0)
    assert [(f.x, f.y, f.yaw) for f in a.footprints] == [(f.x, f.y, f.yaw) for f in b.footprints]
    assert not _reflex_lifts(b) and not _reflex_steps(b)


def test_swing_time_floor_ends_every_swing():
    """With a short max_swing_s every swing ends soon after it (the foot then only travels to its target)."""
    p = mw.Parameters().with_overrides({"robot.max_swing_s": 0.25})
    push = [mw.Push.from_velocity_change(2.0, 0.35, -math.pi / 2, p.robot.mass_kg)]
    r = mw.Simulator(p, WALK, pushes=push).run(5.0)
    swings = _swings(r)
    assert swings and max(swings) <= 0.25 + 0.3 / p.robot.max_foot_speed_m_s + 0.01


def test_reflex_steps_keep_the_zmp_inside_and_the_feet_apart():
    """A lateral push that triggers double-support reflex steps: ZMP in the support region, soles apart."""
    p = mw.Parameters().with_overrides({"simulation.stepping_reflex": True, "simulation.reflex_margin_m": 0.005,
                                        "simulation.reflex_swing_s": 0.15, "robot.max_swing_s": 0.5})
    push = [mw.Push.from_velocity_change(3.1, 0.4, -math.pi / 2, p.robot.mass_kg)]
    r = mw.Simulator(p, WALK, pushes=push).run(6.0)
    lifts = _reflex_lifts(r)
    assert lifts and all(e.data["reflex"] is True for e in lifts)
    assert float(np.max(zmp_distance_outside_support(r))) <= 1e-9
    assert feet_overlap_samples(r) == []


@pytest.mark.parametrize(("direction_rad", "time_s", "delta_v"),
                         [(-math.pi, 4.252, 0.4), (-math.pi / 2, 4.304, 0.4), (-math.pi / 2, 4.304, 0.45)],
                         ids=["backward", "right-0.40", "right-0.45"])
def test_reflex_survives_pushes_the_papers_rule_does_not(direction_rad, time_s, delta_v):
    """Walking 0.15 m/s, pushed for 0.1 s straight backward at a touch-down (push map phase 0) or to the
    right 52 ms after it (phase 1/8; docs/pushmap.md): the paper's rule falls, the reflex survives, with
    the ZMP in the support region and the soles apart."""
    off = mw.Parameters.preset("paper")
    on = mw.Parameters()
    push = [mw.Push.from_velocity_change(time_s, delta_v, direction_rad, off.robot.mass_kg, 0.1)]
    paper = mw.Simulator(off, WALK, pushes=push).run(time_s + 3.0)
    reflex = mw.Simulator(on, WALK, pushes=push).run(time_s + 3.0)
    assert paper.fell
    assert not reflex.fell
    assert _reflex_steps(reflex)
    assert float(np.max(zmp_distance_outside_support(reflex))) <= 1e-9
    assert feet_overlap_samples(reflex) == []


def test_reflex_step_lands_where_the_capture_point_will_be():
    """The reflex landing aims at the capture point predicted for its touch-down: ξ(T) = p + (ξ − p)e^{ωT}."""
    from morphwalk.feet.reflex import predicted_capture_point, reflex_horizon_s

    omega = mw.Parameters().controller.zeta
    x, y = predicted_capture_point(0.10, -0.02, 0.05, 0.0, omega=omega, horizon_s=0.2)
    assert (x, y) == pytest.approx((0.05 + 0.05 * math.exp(0.2 * omega), -0.02 * math.exp(0.2 * omega)), abs=1e-15)
    assert predicted_capture_point(0.1, 0.2, 0.1, 0.2, omega=omega, horizon_s=5.0) == (0.1, 0.2)   # ξ on p stays
    xs, ys = predicted_capture_point(np.array([0.1, 0.2]), np.zeros(2), 0.0, 0.0, omega=omega, horizon_s=np.zeros(2))
    assert xs.tolist() == [0.1, 0.2] and ys.tolist() == [0.0, 0.0]
    assert reflex_horizon_s(0.1, 0.05, swing_floor_s=0.25, max_foot_speed_m_s=1.0) == pytest.approx(0.15)
    assert reflex_horizon_s(0.1, 0.3, swing_floor_s=0.25, max_foot_speed_m_s=1.0) == pytest.approx(0.3)
    assert reflex_horizon_s(0.4, 0.0, swing_floor_s=0.25, max_foot_speed_m_s=1.0) == 0.0   # time is up

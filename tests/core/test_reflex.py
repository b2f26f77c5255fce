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


def _swings(result: mw.SimulationResult) -> list[float]:
    """Durations [s] from each lift-off to the next touch-down of the same foot."""
    out, lifted = [], {}
    for e in result.events:
        if e.kind == "lift-off":
            lifted[e.foot] = e.time_s
        elif e.kind == "touch-down" and e.foot in lifted:
            out.append(e.time_s - lifted.pop(e.foot))
    return out


def test_reflex_is_off_by_default_and_its_settings_then_change_nothing():
    p = mw.Parameters()
    assert p.simulation.stepping_reflex is False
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
    off = mw.Parameters()
    on = off.with_overrides({"simulation.stepping_reflex": True})
    a, b = mw.Simulator(off, command).run(5.0), mw.Simulator(on, command).run(5.0)
    assert [(f.x, f.y, f.yaw) for f in a.footprints] == [(f.x, f.y, f.yaw) for f in b.footprints]
    assert not _reflex_lifts(b)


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


def test_reflex_survives_a_push_the_papers_rule_does_not():
    """Walking 0.15 m/s, pushed straight backward by Δv = 0.4 m/s at a touch-down (push map phase 0,
    docs/pushmap.md): the paper's rule falls, the reflex lifts a foot at once and survives, with the
    ZMP in the support region and the soles apart. (No *lateral* push of the default push-map grid is
    survived only with the reflex; see docs/pushmap.md.)"""
    off = mw.Parameters()
    on = off.with_overrides({"simulation.stepping_reflex": True})
    push = [mw.Push.from_velocity_change(4.252, 0.4, -math.pi, off.robot.mass_kg, 0.1)]
    paper = mw.Simulator(off, WALK, pushes=push).run(7.3)
    reflex = mw.Simulator(on, WALK, pushes=push).run(7.3)
    assert paper.fell
    assert not reflex.fell
    assert _reflex_lifts(reflex)
    assert float(np.max(zmp_distance_outside_support(reflex))) <= 1e-9
    assert feet_overlap_samples(reflex) == []

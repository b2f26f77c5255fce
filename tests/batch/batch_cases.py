"""Shared batch runs for the tests of morphwalk.batch (each simulated once per session)."""

from __future__ import annotations

import functools
import math

import morphwalk as mw
from morphwalk.batch import BatchResult, BatchSimulator, RobotSpec

#: Simulated time of the equivalence runs [s].
EQUIVALENCE_S = 8.0


def mixed_specs() -> list[RobotSpec]:
    """The mixed set: stand, step in place, straight, arcs ±, backward, Simulation A with stops, pushes,
    a given figure-eight, a turn on the spot, a side-step, side-steps at 0.1 m/s
    alone and under the joint limits, a fall, robots with their own parameters, and one with the
    stepping reflex on, pushed sideways (double- and single-support reflexes), once recovering and once falling."""
    base = mw.Parameters()
    sim_a = [mw.CommandSchedule.random(seed, duration_s=EQUIVALENCE_S, interval_s=(0.5, 1.5), speed_range=(-0.1, 0.3),
                                       curvature_range=(-2.0, 2.0), stop_at_s=6.0) for seed in (0, 1)]
    pushes = [mw.Push.from_velocity_change(2.5, 0.3, 0.7, 6.0), mw.Push.from_velocity_change(5.0, 0.25, -2.0, 6.0)]
    turn = mw.CommandSchedule([(0.0, mw.Command(step=True)), (1.0, mw.Command(yaw_rate=0.5, step=True)),
                               (5.0, mw.Command(step=True)), (6.0, mw.Command.stop())])
    heavy = base.with_overrides({"robot.mass_kg": 9.0, "controller.q_w": 1.2, "robot.sole_length_m": 0.12,
                                 "robot.sole_width_m": 0.08, "controller.q_u": 0.8})
    light = base.with_overrides({"robot.mass_kg": 4.0, "controller.dbar_m": 0.04, "controller.k": 2.0})
    reflex = base.with_overrides({"simulation.stepping_reflex": True, "simulation.reflex_swing_s": 0.15,
                                  "simulation.reflex_margin_m": 0.005, "robot.max_swing_s": 0.5})
    return [
        RobotSpec(label="stand"),
        RobotSpec(commands=mw.Command(step=True), label="step-in-place"),
        RobotSpec(commands=mw.Command(speed=0.2), label="straight"),
        RobotSpec(commands=mw.Command(speed=0.2, curvature=2.0), label="arc-left"),
        RobotSpec(commands=mw.Command(speed=0.15, curvature=-3.0), label="arc-right"),
        RobotSpec(commands=mw.Command(speed=-0.1), label="backward"),
        RobotSpec(commands=sim_a[0], label="sim-a:0"),
        RobotSpec(commands=sim_a[1], label="sim-a:1"),
        RobotSpec(commands=mw.Command(speed=0.15), pushes=pushes, label="pushes"),
        RobotSpec(commands=mw.Command(speed=0.2), path=mw.figure_eight(), label="figure-eight"),
        RobotSpec(commands=turn, label="turn-on-the-spot"),
        RobotSpec(commands=mw.CommandSchedule([(0.0, mw.Command(lateral_speed=0.05)), (4.0, mw.Command.stop())]),
                  initial_pose=(1.0, -0.5, 0.3), label="side-step"),
        RobotSpec(commands=mw.CommandSchedule([(0.0, mw.Command(lateral_speed=0.1)),
                                               (3.0, mw.Command(speed=0.15, curvature=-3.0, lateral_speed=-0.1)),
                                               (5.5, mw.Command(speed=0.3, curvature=2.0, yaw_rate=0.6,
                                                                lateral_speed=0.1))]),
                  label="side-step-joint-limits"),
        RobotSpec(commands=mw.Command(speed=0.1), pushes=[mw.Push.from_velocity_change(3.0, 0.9, 1.0, 6.0)],
                  label="falls"),
        RobotSpec(parameters=heavy, commands=mw.Command(speed=0.2, curvature=1.0), pushes=pushes[:1],
                  label="heavy"),
        RobotSpec(parameters=light, commands=sim_a[1], initial_pose=(0.0, 0.0, math.pi / 2), label="light"),
        RobotSpec(parameters=reflex, commands=mw.Command(speed=0.15),
                  pushes=[mw.Push.from_velocity_change(3.1, 0.4, -math.pi / 2, 6.0)], label="reflex-recovers"),
        RobotSpec(parameters=reflex, commands=mw.Command(speed=0.15),
                  pushes=[mw.Push.from_velocity_change(3.1, 0.5, -math.pi / 2, 6.0)], label="reflex-falls"),
    ]


@functools.cache
def batch_run() -> BatchResult:
    """The mixed set in one batch, in this process, logged at every step."""
    return BatchSimulator(mixed_specs(), backend="serial").run(EQUIVALENCE_S, log_every=1)


@functools.cache
def single_run(i: int) -> mw.SimulationResult:
    """Robot ``i`` of the mixed set through the single-robot simulator."""
    s = mixed_specs()[i]
    return mw.Simulator(s.parameters, s.commands, s.path, s.pushes, s.initial_pose).run(EQUIVALENCE_S)

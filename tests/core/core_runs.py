"""Shared runs for the walking tests (each simulated once per session; imported as core_runs)."""

import functools
import math

import morphwalk as mw

RUN_S = 30.0


@functools.cache
def run(name: str) -> mw.SimulationResult:
    """The named reference runs of the core's acceptance checks."""
    if name == "in-place":
        return mw.simulate(RUN_S, mw.Command(step=True))
    if name.startswith("straight"):
        return mw.simulate(RUN_S, mw.Command(speed=float(name.split(":")[1])))
    if name.startswith("arc"):
        kappa = float(name.split(":")[1])
        return mw.simulate(RUN_S, mw.Command(speed=0.2, curvature=kappa))
    if name == "figure-eight":
        return mw.simulate(45.0, mw.Command(speed=0.2), path=mw.figure_eight())
    if name.startswith("sim-a"):
        seed = int(name.split(":")[1])
        schedule = mw.CommandSchedule.random(seed, duration_s=40.0, interval_s=(1.0, 3.0), speed_range=(-0.1, 0.3),
                                             curvature_range=(-2.0, 2.0), stop_at_s=36.0)
        return mw.simulate(40.0, schedule)
    if name.startswith("sim-b"):
        dv = float(name.split(":")[1])
        pushes = mw.random_pushes(7, duration_s=RUN_S + 5, every_s=5.0, first_s=5.0, delta_v_range_m_s=(dv, dv))
        return mw.simulate(RUN_S + 5, mw.Command(speed=0.15), pushes=pushes)
    if name == "turn-in-place":
        turn_s = 2 * math.pi / 0.5
        schedule = mw.CommandSchedule([(0.0, mw.Command(step=True)), (1.0, mw.Command(yaw_rate=0.5, step=True)),
                                       (1.0 + turn_s, mw.Command(step=True)), (RUN_S - 4.0, mw.Command.stop())])
        return mw.simulate(RUN_S, schedule)
    if name == "stop-from-speed":
        return mw.simulate(12.0, mw.CommandSchedule([(0.0, mw.Command(speed=0.3)), (6.0, mw.Command.stop())]))
    raise KeyError(name)

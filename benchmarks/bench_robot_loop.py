"""The physics loop of a real robot (``run_robot_physics``): real-time factor and where the time goes.

Run: python benchmarks/bench_robot_loop.py [--robot op3] [--case straight-0.2] [--seconds 10] [--repeat 3]
     [--profile 30]

Prints, for one case of ``scripts/robot_table.py`` shortened to ``--seconds``:

- the real-time factor, simulated time over the loop's wall time and over its CPU time (median of
  ``--repeat`` runs; the settling and model loading before the loop are not counted), with the load
  average before the runs;
- the per-stage breakdown of one more run whose stages are timed (the thread's CPU time,
  ``time.thread_time``, around each call; a wrapper costs about 1 µs per call, so that run is a
  little slower): physics (``mj_step``),
  sensing (foot forces), estimation (leg odometry), controller (``Simulator.step``, and the
  estimated state and footholds written into it), stabiliser
  (COM level and ankles), IK (targets and solve), feedforward (inverse dynamics), and the rest of the
  loop (logging, fall check, the glue), in µs per control period and as a share of the loop;
- the IK's mean solve time and its COM and sole residuals (mean and largest over the run);
- the run's outcome (fell, ZMP and COM RMS), to check that a faster loop still walks the same;
- the IK alone (``--ik-steps``, default 1000): the tracking motion of tests/robots (1 kHz, the COM
  swaying 1 cm and the left foot lifting 2 cm in 0.2 s), one differential step per millisecond, with
  :class:`~morphwalk.robots.ik.WholeBodyIK` and with mink (the same tasks and weights; skipped if
  mink is not installed): the median time per step (``time.thread_time``) and the largest COM and sole residuals;
- with ``--profile N``, cProfile's N functions of largest own time in one more run.

Never asserts on time (the machine may be shared: read the load average).
"""

from __future__ import annotations

import argparse
import cProfile
import math
import os
import platform
import pstats
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))

STAGES = ("physics", "sensing", "estimation", "controller", "stabiliser", "ik", "feedforward")


def _case(name: str, seconds: float) -> tuple[Any, Any, Any, Any, float, Any]:
    """(parameters, commands, path, pushes, duration, initial pose) of a robot_table case."""
    import robot_table

    from morphwalk.scenarios import load_scenario
    from morphwalk.scenarios.loader import loads_scenario

    table = robot_table.cases(seconds, 0.2)
    if name not in table:
        raise SystemExit(f"unknown case {name!r} (known: {', '.join(table)})")
    spec = table[name]
    scenario = load_scenario(spec[0], spec[1]) if isinstance(spec, tuple) else loads_scenario(str(spec), file=name)
    return (scenario.parameters, scenario.commands, scenario.build_path(), scenario.pushes,
            min(seconds, scenario.duration_s), scenario.resolved_initial_pose())


def _run(robot: Any, case: tuple, settings: Any) -> Any:
    from morphwalk.robots.physics import run_robot_physics

    parameters, commands, path, pushes, duration, pose = case
    return run_robot_physics(robot, parameters, commands, path=path, pushes=pushes, duration_s=duration,
                             initial_pose=pose, settings=settings)


class _StageClock:
    """Wraps the loop's stage functions with timers; armed from the first foot-force reading after settling."""

    def __init__(self) -> None:
        self.seconds = dict.fromkeys(STAGES, 0.0)
        self.calls = dict.fromkeys(STAGES, 0)
        self.armed = False
        self._undo: list[tuple[Any, str, Any]] = []

    def wrap(self, owner: Any, attribute: str, stage: str, arms: bool = False) -> None:
        original = getattr(owner, attribute)
        clock = self.seconds
        calls = self.calls
        counter = time.thread_time

        def timed(*args: Any, **kwargs: Any) -> Any:
            if arms:
                self.armed = True
            if not self.armed:
                return original(*args, **kwargs)
            t0 = counter()
            out = original(*args, **kwargs)
            clock[stage] += counter() - t0
            calls[stage] += 1
            return out

        self._undo.append((owner, attribute, original))
        setattr(owner, attribute, timed)

    def __enter__(self) -> _StageClock:
        import mujoco

        from morphwalk.body.stabilizer import StabilizerState
        from morphwalk.robots import estimation, feedforward, ik, physics, sensing
        from morphwalk.simulator import Simulator

        self.wrap(mujoco, "mj_step", "physics")
        self.wrap(sensing.FootForceSensor, "read", "sensing", arms=True)
        self.wrap(estimation.KinematicEstimator, "update", "estimation")
        self.wrap(estimation.GroundTruthEstimator, "update", "estimation")
        self.wrap(Simulator, "step", "controller")
        self.wrap(Simulator, "set_estimated_state", "controller")
        self.wrap(Simulator, "set_foothold", "controller")
        for name in ("filter", "estimate", "command"):
            self.wrap(StabilizerState, name, "stabiliser")
        self.wrap(physics.AnkleAdmittance, "update", "stabiliser")
        self.wrap(physics, "distribute_zmp", "stabiliser")
        self.wrap(physics, "cop_error_in_foot", "stabiliser")
        self.wrap(ik.WholeBodyIK, "set_targets", "ik")
        self.wrap(ik.WholeBodyIK, "step", "ik")
        self.wrap(feedforward.ServoFeedforward, "deflection", "feedforward")
        return self

    def __exit__(self, *exc: object) -> None:
        for owner, attribute, original in reversed(self._undo):
            setattr(owner, attribute, original)


def _outcome(result: Any) -> str:
    return (f"fell {result.fell} ({result.fall_reason or '-'}), steps {result.steps}, ZMP RMS "
            f"{result.zmp_rms_difference_m * 1e3:.1f} mm (outside impacts "
            f"{result.zmp_rms_excluding_impacts_m * 1e3:.1f} mm), COM RMS {result.com_rms_difference_m * 1e3:.2f} mm")


def _residuals(robot: Any, case: tuple, settings: Any) -> tuple[list[float], list[float], list[float]]:
    """IK COM and sole residuals [m] after every solve of one run, and the solve times [s]."""
    from morphwalk.robots import ik

    com: list[float] = []
    sole: list[float] = []
    times: list[float] = []
    original = ik.WholeBodyIK.step

    def step(self: Any, dt: float, iterations: int = 1) -> Any:
        t0 = time.perf_counter()
        out = original(self, dt, iterations)
        times.append(time.perf_counter() - t0)
        com.append(self.com_residual_m)
        sole.append(self.sole_residual_m)
        return out

    ik.WholeBodyIK.step = step
    try:
        _run(robot, case, settings)
    finally:
        ik.WholeBodyIK.step = original
    return com, sole, times


def _yaw_matrix(yaw: float) -> Any:
    import numpy as np

    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class _MinkIK:
    """mink with the tasks and weights of WholeBodyIK's defaults (the reference for the IK timing)."""

    def __init__(self, robot: Any) -> None:
        import mink
        import numpy as np

        from morphwalk.robots.derive import SOLE_SITES

        self.mink = mink
        m = robot.mj_model
        self.configuration = mink.Configuration(m, np.array(robot.stance_qpos))
        self.com = mink.ComTask(cost=10.0)
        self.soles = [mink.FrameTask(s, "site", position_cost=10.0, orientation_cost=5.0) for s in SOLE_SITES]
        self.torso = mink.FrameTask(robot.file.torso, "body", position_cost=0.0, orientation_cost=2.0)
        posture = mink.PostureTask(m, cost=1e-2)
        posture.set_target(np.array(robot.stance_qpos))
        self.tasks = [self.com, *self.soles, self.torso, posture]
        self.limits = [mink.ConfigurationLimit(m)]
        self.site_ids = [m.site(s).id for s in SOLE_SITES]

    def step(self, com: Any, feet: Any, torso_yaw: float, dt: float) -> None:
        import numpy as np

        mink = self.mink
        self.com.set_target(np.array(com))
        for task, (x, y, z, yaw) in zip(self.soles, feet, strict=True):
            task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(_yaw_matrix(yaw)),
                                                                   np.array([x, y, z])))
        self.torso.set_target(mink.SE3.from_rotation(mink.SO3.from_matrix(_yaw_matrix(torso_yaw))))
        velocity = mink.solve_ik(self.configuration, self.tasks, dt, "daqp", damping=1e-4, limits=self.limits)
        self.configuration.integrate_inplace(velocity, dt)

    def residuals(self, com: Any, feet: Any, torso_yaw: float) -> tuple[float, float]:
        """(COM, worst sole) distance to the targets in [m]."""
        import numpy as np

        d = self.configuration.data
        sole = max(float(np.linalg.norm(d.site_xpos[i] - np.array(f[:3]))) for i, f in zip(self.site_ids, feet,
                                                                                             strict=True))
        return float(np.linalg.norm(d.subtree_com[1] - np.array(com))), sole


def _ik_alone(robot: Any, steps: int) -> None:
    """Time the IK alone on the tracking motion of tests/robots, ours and mink's."""
    import importlib.util

    from morphwalk.robots.derive import SOLE_SITES
    from morphwalk.robots.ik import WholeBodyIK

    half, height = 0.5 * robot.foot_distance_m, robot.com_height_m

    def targets(k: int) -> tuple:
        s = math.sin(2 * math.pi * k / 200)
        return ((0.0, 0.01 * s, height), ((0.0, half, 0.02 * max(s, 0.0), 0.0), (0.0, -half, 0.0, 0.0)), 0.0)

    ik = WholeBodyIK(robot.mj_model, robot.file.torso, SOLE_SITES, robot.stance_qpos)
    times, com, sole = [], 0.0, 0.0
    for k in range(steps):
        t0 = time.thread_time()
        ik.set_targets(*targets(k))
        ik.step(0.001)
        times.append(time.thread_time() - t0)
        com, sole = max(com, ik.com_residual_m), max(sole, ik.sole_residual_m)
    print(f"\nIK alone, {steps} steps of the tracking motion (1 kHz), CPU time per step (targets + solve):")
    print(f"  WholeBodyIK: median {statistics.median(times) * 1e3:.3f} ms, mean {statistics.fmean(times) * 1e3:.3f} ms;"
          f" largest residuals COM {com * 1e3:.4f} mm, soles {sole * 1e3:.4f} mm")
    if importlib.util.find_spec("mink") is None:
        print("  mink: not installed (extra [robots])")
        return
    reference = _MinkIK(robot)
    times, com, sole = [], 0.0, 0.0
    for k in range(steps):
        t0 = time.thread_time()
        reference.step(*targets(k), 0.001)
        times.append(time.thread_time() - t0)
        c, s = reference.residuals(*targets(k))
        com, sole = max(com, c), max(sole, s)
    print(f"  mink + daqp: median {statistics.median(times) * 1e3:.3f} ms, mean {statistics.fmean(times) * 1e3:.3f} ms;"
          f" largest residuals COM {com * 1e3:.4f} mm, soles {sole * 1e3:.4f} mm")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="op3", help="built-in robot or robot TOML")
    parser.add_argument("--case", default="straight-0.2", help="a case of scripts/robot_table.py")
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated time per run [s]")
    parser.add_argument("--repeat", type=int, default=3, help="runs for the median real-time factor")
    parser.add_argument("--ik-steps", type=int, default=1000, help="steps of the IK-alone timing (0: skip)")
    parser.add_argument("--profile", type=int, default=0, help="print cProfile's top N functions of one more run")
    args = parser.parse_args(argv)

    import morphwalk as mw
    from morphwalk.robots import load_robot
    from morphwalk.robots.physics import RobotPhysicsSettings

    robot = load_robot(args.robot)
    settings = RobotPhysicsSettings(video_fps=0.0)
    case = _case(args.case, args.seconds)
    print(f"# morphwalk {mw.__version__} robot loop: {robot.name}, case {args.case}, {case[4]:g} s simulated, "
          f"Python {platform.python_version()}, {platform.machine()}, {os.cpu_count()} CPUs")
    print(f"# load average before the runs: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    _run(robot, case, settings)                           # warm-up: numba's cache, first-call costs
    wall, cpu = [], []
    for _ in range(max(1, args.repeat)):
        result = _run(robot, case, settings)
        wall.append(result.simulated_s / result.wall_time_s)
        cpu.append(result.simulated_s / result.cpu_time_s)
    print(f"real-time factor (median of {args.repeat}): wall {statistics.median(wall):.2f}x, "
          f"CPU {statistics.median(cpu):.2f}x   (runs: wall {' '.join(f'{x:.2f}' for x in wall)}; "
          f"CPU {' '.join(f'{x:.2f}' for x in cpu)})")
    print(f"outcome: {_outcome(result)}")
    print(f"IK: mean solve {result.ik_mean_solve_time_s * 1e3:.3f} ms (wall), every "
          f"{settings.ik_every} control periods")

    with _StageClock() as clock:
        timed = _run(robot, case, settings)
    periods = max(1, round(timed.simulated_s / timed.parameters.simulation.dt_s))
    loop = timed.cpu_time_s
    print(f"\nper-stage breakdown, CPU time (one timed run, {loop:.2f} s CPU, {periods} control periods; load average "
          f"{os.getloadavg()[0]:.2f})")
    print(f"{'stage':<12} {'µs / period':>12} {'share':>7} {'calls':>8} {'µs / call':>10}")
    accounted = 0.0
    for stage in STAGES:
        s, n = clock.seconds[stage], clock.calls[stage]
        accounted += s
        print(f"{stage:<12} {s / periods * 1e6:>12.1f} {s / loop:>7.1%} {n:>8d} {s / max(n, 1) * 1e6:>10.1f}")
    rest = loop - accounted
    print(f"{'rest':<12} {rest / periods * 1e6:>12.1f} {rest / loop:>7.1%}   (logging, fall check, glue)")
    print(f"{'loop':<12} {loop / periods * 1e6:>12.1f} {1.0:>7.1%}")

    com, sole, times = _residuals(robot, case, settings)
    print(f"\nIK residuals over {len(com)} solves: COM mean {statistics.fmean(com) * 1e3:.4f} mm, max "
          f"{max(com) * 1e3:.4f} mm; soles mean {statistics.fmean(sole) * 1e3:.4f} mm, max {max(sole) * 1e3:.4f} mm; "
          f"solve time median {statistics.median(times) * 1e3:.3f} ms")

    if args.ik_steps > 0:
        _ik_alone(robot, args.ik_steps)
    if args.profile:
        profile = cProfile.Profile()
        profile.runcall(_run, robot, case, settings)
        print()
        pstats.Stats(profile, stream=sys.stdout).sort_stats("tottime").print_stats(args.profile)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())


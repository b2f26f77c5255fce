"""Print the core's acceptance figures: limit cycle, tracking, stop, invariants, invariance.

Run: python scripts/core_figures.py
Every number in the core's closing note comes from this script (and scripts/push_survival.py,
benchmarks/bench_single.py).
"""

from __future__ import annotations

import math

import numpy as np

import morphwalk as mw
from morphwalk import diagnostics


def limit_cycle() -> None:
    params = mw.Parameters(simulation=mw.SimulationParameters(constrain_zmp=False))
    c = params.controller
    r = mw.simulate(15.0, mw.Command(step=True), parameters=params)
    t, y = r.time_s, r.state_in_moving_frame[:, 1]
    tail = t > 7.0
    up = np.where((y[:-1] < 0) & (y[1:] >= 0) & tail[:-1])[0]
    period = float(np.mean(np.diff(t[up])))
    amp = float(np.max(np.abs(y[tail])))
    print(f"limit cycle (ZMP unconstrained): amplitude {amp * 1000:.3f} mm vs d̄/(q_w+1) = "
          f"{c.limit_cycle_amplitude_m * 1000:.3f} mm ({100 * (amp / c.limit_cycle_amplitude_m - 1):+.2f} %), "
          f"period {period:.4f} s vs 2π/(ζ√q_w) = {c.lateral_period_s:.4f} s "
          f"({100 * (period / c.lateral_period_s - 1):+.2f} %)")


def tracking() -> None:
    print("run (30 s)              fell  speed [m/s]  cmd [m/s]  error [%]  lateral rms [mm]  max ZMP out [m]  "
          "overlaps  min landing offset [m]")
    cases = [("step in place", mw.Command(step=True), None)]
    cases += [(f"straight {v:+.2f}", mw.Command(speed=v), None) for v in (0.05, 0.1, 0.2, 0.3, -0.1)]
    cases += [(f"arc κ={k:+g} at 0.2", mw.Command(speed=0.2, curvature=k), None) for k in (1, -1, 3, -3)]
    cases += [("figure-eight path", mw.Command(speed=0.2), mw.figure_eight())]
    for name, cmd, path in cases:
        r = mw.simulate(30.0, cmd, path=path)
        m = r.metrics(settle_s=5.0)
        v, vc = m["mean_speed_m_s"], m["mean_commanded_speed_m_s"]
        err = 100 * (v / vc - 1) if vc else 0.0
        offs = [o for _, _, o in diagnostics.landing_offsets_from_path(r)]
        print(f"{name:<23} {r.fell!s:<5} {v:>11.4f} {vc:>10.3f} {err:>10.2f} "
              f"{1000 * m['lateral_error_rms_m']:>17.3f} {diagnostics.zmp_distance_outside_support(r).max():>16.1e} "
              f"{len(diagnostics.feet_overlap_samples(r, 5)):>9} {min(offs):>23.4f}")


def stop() -> None:
    r = mw.simulate(12.0, mw.CommandSchedule([(0.0, mw.Command(speed=0.3)), (6.0, mw.Command.stop())]))
    stop_t = next(e.time_s for e in r.events if e.kind == "stop")
    stand_t = next(e.time_s for e in r.events if e.kind == "stand")
    speed = np.hypot(*r.com_velocity_in_world.T)
    moving = np.where(speed > 1e-3)[0]
    rest_t = r.time_s[moving[-1] + 1]
    mid = 0.5 * (r.left_foot_pose_in_world[-1, :2] + r.right_foot_pose_in_world[-1, :2])
    print(f"stop from 0.3 m/s: double support and ρ = 0 after {stand_t - stop_t:.3f} s, |v| < 1 mm/s after "
          f"{rest_t - stop_t:.3f} s, final COM-to-feet-midpoint {np.hypot(*(r.com_position_in_world[-1] - mid)):.2e} m")


def invariance() -> None:
    sched = mw.CommandSchedule([(0.0, mw.Command(speed=0.15, curvature=1.5)), (6.0, mw.Command(speed=0.25)),
                                (10.0, mw.Command(speed=0.1, curvature=-2.0)), (16.0, mw.Command.stop())])
    a = mw.simulate(20.0, sched)
    pose = (3.0, -2.0, 1.1)
    b = mw.simulate(20.0, sched, initial_pose=pose)
    fa = np.array([(f.x, f.y) for f in a.footprints])
    fb = np.array([(f.x, f.y) for f in b.footprints])
    c, s = math.cos(pose[2]), math.sin(pose[2])
    moved = np.column_stack([pose[0] + c * fa[:, 0] - s * fa[:, 1], pose[1] + s * fa[:, 0] + c * fa[:, 1]])
    print(f"invariance: {len(fa)} footprints, largest difference after moving/rotating the world "
          f"{np.max(np.abs(fb - moved)):.1e} m")


def simulation_a(seeds: int = 10) -> None:
    worst = 0.0
    falls = 0
    for seed in range(seeds):
        sched = mw.CommandSchedule.random(seed, duration_s=40.0, stop_at_s=36.0)
        r = mw.simulate(40.0, sched)
        falls += r.fell
        mid = 0.5 * (r.left_foot_pose_in_world[-1, :2] + r.right_foot_pose_in_world[-1, :2])
        worst = max(worst, float(np.hypot(*(r.com_position_in_world[-1] - mid))))
    print(f"Simulation A ({seeds} seeds, 40 s, stop at 36 s): {falls} falls, final COM-to-feet-midpoint at most "
          f"{worst:.1e} m")


if __name__ == "__main__":
    limit_cycle()
    tracking()
    stop()
    invariance()
    simulation_a()

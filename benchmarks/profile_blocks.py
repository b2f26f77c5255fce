"""Where the step's time goes, block by block: CPU ns per robot-step of each block of the compiled step.

Run: nice -n 10 python benchmarks/profile_blocks.py [--n 10000] [--repeat 30] [--rounds 3]

Takes a snapshot of ``--n`` walking robots (those of ``bench_batch.py``: random Simulation-A commands,
after 0.3 s of walking, so in every phase of the gait) and times, from copies of that snapshot, one
step of every robot cut after each block of :func:`morphwalk.engine.kernel.step` (commands,
reference and estimate, COM controller, support before foot control and its clamp, foot control,
support after it, pushes, dynamics, fall check). The difference between two cuts is the cost of the
block between them, on the very states the engine meets while walking; the copy of the snapshot is
timed alone and taken off. Prints the medians over ``--rounds`` of CPU ns per robot-step. Its
functions are compiled at each run (not cached: they call the kernel from other files). Never
asserts on time.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import math  # noqa: E402

import bench_batch as bb  # noqa: E402
import numba  # noqa: E402

from morphwalk.engine import kernel  # noqa: E402
from morphwalk.engine.layout import DOUBLE_SUPPORT_PHASE, LEFT, LEFT_SUPPORT, RIGHT, STANDING  # noqa: E402
from morphwalk.feet import controller as fc  # noqa: E402

BLOCKS = ("copy", "commands", "reference and estimate", "COM controller", "support and clamp (before feet)",
          "foot control", "support (after feet)", "external force", "dynamics", "fall check")


@numba.njit(cache=False, _nrt=False, error_model="numpy")
def _step_upto(s, p, ev, work, paths, schedules, pushes, last: int) -> None:
    """:func:`kernel.step` (no log, no monitor) cut after block ``last`` (0: nothing)."""
    if last < 1:
        return
    t = s.step_index * p.dt
    kernel.read_schedule(s, p, schedules, t)
    kernel.commands(s, p, ev, t)
    if last < 2:
        return
    ok, delta_u = kernel.reference_and_estimate(s, p, paths, t)
    v_w = s.v_w - s.applied_lateral
    if last < 3 or not ok:
        return
    if not kernel.com_controller(s, p, delta_u, v_w, t) or last < 4:
        return
    kernel.update_support(s, p, work)
    zx, zy = kernel.clamp_zmp(s, p, s.zmp_desired_x, s.zmp_desired_y)
    if last < 5:
        return
    kernel.foot_control(s, p, ev, work, t, delta_u, v_w, zx, zy)
    if last < 6:
        return
    kernel.support_region(s, p, work, zx, zy)
    if last < 7:
        return
    kernel.external_force(s, p, ev, pushes, t)
    if last < 8:
        return
    kernel.dynamics(s, p)
    if last < 9:
        return
    if p.constrain_zmp:
        kernel.fall_check(s, p)


FOOT_BLOCKS = ("frame and c_Z", "double support (lift?)", "phase_in", "retarget", "reflex_retarget",
               "swing_progress", "move_swing_foot")


@numba.njit(cache=False, _nrt=False, error_model="numpy")
def _feet_upto(s, p, ev, work, time_s: float, delta_u: float, v_w: float, zmp_x: float, zmp_y: float,
               last: int) -> None:
    """:func:`morphwalk.feet.controller.foot_control` (the same calls in the same order) cut after
    part ``last`` of :data:`FOOT_BLOCKS` (counted from 1)."""
    zmp_u, zmp_w = fc._world_to_moving(zmp_x, zmp_y, s.com_x, s.com_y, s.frame_cos, s.frame_sin)
    re, im = fc._zmp_phase_coordinates(zmp_w, s.delta_w, v_w, p.zeta, p.q_w)
    s.zmp_phase = math.nan
    stepping = s.mode != STANDING
    reflex = (p.stepping_reflex or s.recovering) and stepping
    xi_x = s.com_x + s.com_vx / p.zeta
    xi_y = s.com_y + s.com_vy / p.zeta
    if last < 2:
        return
    if s.phase == DOUBLE_SUPPORT_PHASE:
        if not stepping:
            return
        if not fc.double_support(s, p, ev, work, time_s, re, im, zmp_u, zmp_x, zmp_y, reflex, xi_x, xi_y):
            return
    if last < 3:
        return
    support = LEFT if s.phase == LEFT_SUPPORT else RIGHT
    kick = RIGHT if support == LEFT else LEFT
    phi = fc.phase_in(s, p, support, re, im, zmp_u)
    if phi == phi:
        s.zmp_phase = phi
    if last < 4:
        return
    if not (s.reflex[kick] and s.progress[kick] >= 1.0):
        fc.retarget(s, p, kick, support, delta_u, v_w)
        if last < 5:
            return
        if reflex:
            fc.reflex_retarget(s, p, work, kick, support, time_s, xi_x, xi_y)
    if last < 6:
        return
    progress = fc.swing_progress(s, p, kick, phi, time_s)
    if last < 7:
        return
    fc.move_swing_foot(s, p, ev, kick, progress, math.hypot(re, im), time_s)


@numba.njit(cache=False, _nrt=False, error_model="numpy")
def _one_step(states, snapshot, params, events, paths, schedules, pushes, work, last: int, foot_last: int) -> None:
    for i in range(states.shape[0]):
        states[i] = snapshot[i]
        if foot_last > 0:
            s, p, ev = states[i], params[i], events[i]
            t = s.step_index * p.dt
            kernel.read_schedule(s, p, schedules, t)
            kernel.commands(s, p, ev, t)
            ok, delta_u = kernel.reference_and_estimate(s, p, paths, t)
            v_w = s.v_w - s.applied_lateral
            if ok and kernel.com_controller(s, p, delta_u, v_w, t):
                kernel.update_support(s, p, work)
                zx, zy = kernel.clamp_zmp(s, p, s.zmp_desired_x, s.zmp_desired_y)
                _feet_upto(s, p, ev, work, t, delta_u, v_w, zx, zy, foot_last)
        else:
            _step_upto(states[i], params[i], events[i], work, paths, schedules, pushes, last)
        states[i].n_events = 0


def _timed(args, states, snapshot, params, events, tables, work, last: int, foot_last: int) -> float:
    t0 = time.process_time()
    for _ in range(args.repeat):
        _one_step(states, snapshot, params, events, *tables, work, last, foot_last)
    return 1e9 * (time.process_time() - t0) / (args.repeat * args.n)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=10_000, help="robots")
    ap.add_argument("--repeat", type=int, default=30, help="steps timed per cut and round")
    ap.add_argument("--rounds", type=int, default=3, help="rounds (the medians are printed)")
    args = ap.parse_args()
    numba.set_num_threads(1)
    r = bb.robots(args.n)
    r.advance(300)
    snapshot = r.states.copy()
    states, params, events, _ = r.views()
    work = r.scratch[0]
    times: list[list[float]] = [[] for _ in BLOCKS]
    foot_times: list[list[float]] = [[] for _ in FOOT_BLOCKS]
    for _ in range(args.rounds):
        for last in range(len(BLOCKS)):
            times[last].append(_timed(args, states, snapshot, params, events, r.tables, work, last, 0))
        for part in range(len(FOOT_BLOCKS)):
            foot_times[part].append(_timed(args, states, snapshot, params, events, r.tables, work, 0, part + 1))
    cuts = [statistics.median(t) for t in times]
    foot_cuts = [cuts[4]] + [statistics.median(t) for t in foot_times]
    print(f"# CPU ns per robot-step by block, N = {args.n:,} walking robots, medians of {args.rounds} rounds "
          f"of {args.repeat} steps")
    print(f"{cuts[0]:7.1f}  (copy of the snapshot, taken off)")
    for last in range(1, len(BLOCKS)):
        print(f"{cuts[last] - cuts[last - 1]:7.1f}  {BLOCKS[last]}")
        if BLOCKS[last] == "foot control":
            for part in range(len(FOOT_BLOCKS)):
                print(f"        {foot_cuts[part + 1] - foot_cuts[part]:7.1f}  {FOOT_BLOCKS[part]}")
    print(f"{cuts[-1] - cuts[0]:7.1f}  the step (without log and monitor)")


if __name__ == "__main__":
    main()

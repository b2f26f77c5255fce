"""Fall rate over random command sequences inside the envelope, from the compiled engine (a batch).

Run: nice -n 10 python scripts/fall_rate.py [--sequences 1000] [--duration 60] [--seed0 0] [--preset paper] [--quiet]

Each sequence: speed v ∈ [−0.3, 0.3] m/s and curvature |κ| ≤ 3 1/m, a new command every 0.5–3 s,
then a stop 4 s before the end (``morphwalk.batch.robustness.sequence``). Prints the fall rate and,
for every fall, the seed, the time, the reason and the commands around it, so that a fall can be
replayed with the single simulator:

    Simulator(commands=morphwalk.batch.robustness.sequence(SEED, DURATION)).run(DURATION)
"""

from __future__ import annotations

import argparse
import time

from morphwalk.batch.chunked import run_in_chunks
from morphwalk.batch.robustness import check_invariants, sequence_specs
from morphwalk.parameters import PRESETS, Parameters
from morphwalk.progress import progress_enabled


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sequences", type=int, default=1000)
    ap.add_argument("--duration", type=float, default=60.0, help="simulated time per sequence [s]")
    ap.add_argument("--seed0", type=int, default=0, help="first seed (seeds seed0 .. seed0+sequences-1)")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--monitor-every", type=int, default=5, help="invariant checks every this many steps")
    ap.add_argument("--preset", default="default", choices=sorted(PRESETS),
                    help="parameter preset: default (stepping reflex and steps from standing) or paper")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument("--progress", action="store_true", help="show the progress bar even if stderr is not a TTY")
    args = ap.parse_args()
    seeds = list(range(args.seed0, args.seed0 + args.sequences))
    params = Parameters.preset(args.preset)
    specs = sequence_specs(seeds, args.duration, params)
    t0 = time.perf_counter()
    result = run_in_chunks(specs, args.duration, workers=args.workers, monitor_every=args.monitor_every,
                           progress=progress_enabled(quiet=args.quiet, force=args.progress), desc="fall rate",
                           show_size=not args.quiet)
    wall = time.perf_counter() - t0
    report = check_invariants(result)
    print(f"# {args.sequences} sequences × {args.duration:g} s (seeds {seeds[0]}–{seeds[-1]}), "
          f"v ∈ [−0.3, 0.3] m/s, |κ| ≤ 3 1/m, changes every 0.5–3 s, stop at {args.duration - 4:g} s"
          + f", preset {args.preset}")
    print(f"# {result.robot_steps:,} robot-steps in {wall:.1f} s ({result.robot_steps / wall:,.0f} robot-steps/s)")
    print(f"fall rate: {len(report.falls)}/{report.robots} = {report.fall_rate:.4f}")
    print(f"max ZMP outside the support region: {report.max_zmp_outside_support_m:.3g} m")
    print(f"robots with overlapping soles: {len(report.feet_overlap_robots)}; with both feet lifted: "
          f"{len(report.airborne_robots)}; not at rest at the end: {len(report.not_standing_at_end)}")
    period = specs[0].parameters.controller.lateral_period_s / 2
    print(f"longest single support: {report.longest_swing_s:.3f} s (seed {seeds[report.longest_swing_robot]}; "
          f"the nominal step period is {period:.3f} s)")
    for i, t_fall, reason in report.falls:
        schedule = specs[i].schedule
        k = max(j for j, t in enumerate(schedule.times_s) if t <= t_fall)
        around = ", ".join(f"t={schedule.times_s[j]:.2f}: v={c.speed:+.3f} κ={c.curvature:+.3f}"
                           for j, c in list(enumerate(schedule.commands))[max(0, k - 2): k + 1])
        steps = [e for e in result.records[i].events if e.kind == "touch-down"]
        last = f"last touch-down {steps[-1].time_s:.3f} s ({steps[-1].foot})" if steps else "no step"
        print(f"  seed {seeds[i]}: fell at {t_fall:.3f} s: {reason}; commands {around}; {last}")


if __name__ == "__main__":
    main()

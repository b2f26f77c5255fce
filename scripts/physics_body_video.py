"""Kinematic mode: a point-mass run played through the whole-body IK, its COM residuals and a video.

Run: nice -n 10 python scripts/physics_body_video.py [--scenario figure-eight] [--out body.mp4] [--speedup 2]

Scenarios: step-in-place, straight-0.2, arc-k1, figure-eight, sim-a (the point-mass runs of
scripts/physics_scenarios.py). Prints the largest and the RMS COM residual of the IK over the video
samples (the acceptance bound is 1 mm) and writes the MP4 unless ``--no-video``.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import morphwalk as mw
from morphwalk.body.render import body_trajectory, render_body_video

RUNS = {
    "step-in-place": lambda: mw.simulate(30.0, mw.Command(step=True)),
    "straight-0.2": lambda: mw.simulate(20.0, mw.Command(speed=0.2)),
    "arc-k1": lambda: mw.simulate(20.0, mw.Command(speed=0.2, curvature=1.0)),
    "figure-eight": lambda: mw.simulate(40.0, mw.Command(speed=0.2), path=mw.figure_eight()),
    "sim-a": lambda: mw.simulate(40.0, mw.CommandSchedule.random(0, duration_s=40.0, stop_at_s=36.0)),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="figure-eight", choices=sorted(RUNS))
    ap.add_argument("--out", default="body.mp4")
    ap.add_argument("--speedup", type=float, default=2.0)
    ap.add_argument("--fps", type=int, default=30)
    ap.add_argument("--no-video", action="store_true")
    args = ap.parse_args()
    result = RUNS[args.scenario]()
    trajectory = body_trajectory(result, fps=args.fps, speedup=args.speedup)
    residual = trajectory.com_residual_m
    print(f"{args.scenario}: {residual.size} IK samples, COM residual max {residual.max():.3g} m, "
          f"RMS {math.sqrt(float(np.mean(residual ** 2))):.3g} m (bound 1e-3 m)")
    if not args.no_video:
        path = render_body_video(result, args.out, speedup=args.speedup, fps=args.fps)
        print(f"video: {path}")


if __name__ == "__main__":
    main()

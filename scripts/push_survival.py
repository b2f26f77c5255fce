"""Largest single push (Δv = J/m) survived in every direction and gait phase tried (Simulation B).

Run: python scripts/push_survival.py [--directions 12] [--phases 3] [--speed 0.15] [--curvature 0]
For each direction and push time, bisects the largest Δv that does not make the robot fall within
4 s after the push (push of 0.1 s while walking).
"""

from __future__ import annotations

import argparse
import math

import morphwalk as mw


def survives(dv: float, direction: float, push_time: float, speed: float, curvature: float) -> bool:
    mass = mw.RobotParameters().mass_kg
    push = mw.Push.from_velocity_change(push_time, dv, direction, mass, 0.1)
    r = mw.Simulator(commands=mw.Command(speed=speed, curvature=curvature), pushes=[push]).run(push_time + 4.0,
                                                                                               log=False)
    return not r.fell


def largest(direction: float, push_time: float, speed: float, curvature: float, hi: float = 1.0,
            tol: float = 0.01) -> float:
    lo = 0.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if survives(mid, direction, push_time, speed, curvature):
            lo = mid
        else:
            hi = mid
    return lo


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--directions", type=int, default=12)
    ap.add_argument("--phases", type=int, default=3)
    ap.add_argument("--speed", type=float, default=0.15)
    ap.add_argument("--curvature", type=float, default=0.0)
    args = ap.parse_args()
    period = mw.ControllerParameters().lateral_period_s
    worst = math.inf
    print(f"# walking at {args.speed} m/s, κ = {args.curvature} 1/m; push 0.1 s; Δv resolution 0.01 m/s")
    for i in range(args.directions):
        direction = -math.pi + 2 * math.pi * i / args.directions
        row = []
        for j in range(args.phases):
            t = 6.0 + period / 2 * j / args.phases          # phases spread over one step
            row.append(largest(direction, t, args.speed, args.curvature))
        worst = min(worst, min(row))
        print(f"direction {math.degrees(direction):7.1f} deg: largest Δv per phase "
              + " ".join(f"{v:.2f}" for v in row) + " m/s")
    print(f"largest Δv survived in every direction and phase tried: {worst:.2f} m/s")


if __name__ == "__main__":
    main()

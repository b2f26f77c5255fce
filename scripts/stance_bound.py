"""The zero-step bound of the stance sole for pushes toward it, per push-map phase (docs/pushmap.md).

A push toward the side of the stance foot, while the other foot swings, cannot be caught by any step
that keeps the feet uncrossed: the support region never reaches beyond the stance sole's outer edge.
With the ZMP held at that edge from the push on, a constant push of duration T is survivable iff

    Δv <= ζ g(ζT) d,   g(x) = x eˣ / (eˣ − 1),

with d the distance from the capture point ξ at the push to the outer edge (docs/pushmap.md, "A push
of duration T"). This script reads ξ and the stance sole from the unpushed run at the push map's phases,
and prints beside it the time-aware 3-step bound of morphwalk.capturability for the same push (which
also lets the swing foot land early and the stance foot step out after it).

    python scripts/stance_bound.py [--phases 8] [--speed 0.15]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import morphwalk as mw
from morphwalk import capturability
from morphwalk.batch.pushmap import SETTLE_S, _reference_times, gait_states
from morphwalk.results import LEFT_SUPPORT


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--phases", type=int, default=8)
    ap.add_argument("--speed", type=float, default=0.15, help="walking speed [m/s]")
    ap.add_argument("--push-duration", type=float, default=0.1, help="push duration T [s]")
    args = ap.parse_args()
    p = mw.Parameters()
    zeta = p.controller.zeta
    x = zeta * args.push_duration
    gain = x * math.exp(x) / math.expm1(x)
    print(f"pushes to the left (+90°) while the left foot supports; ζ = {zeta:.3f} 1/s, g = {gain:.3f}")
    for gait, command in (("stepping", mw.Command(step=True)), ("walking", mw.Command(speed=args.speed))):
        times, _ = _reference_times(gait, command, p, np.arange(args.phases) / args.phases, SETTLE_S)
        run = mw.Simulator(p, command).run(max(times) + 0.1)
        states = gait_states(gait, p, args.phases, speed_m_s=args.speed)
        limits = capturability.limits_from_parameters(p)
        cells = []
        for k, t in enumerate(times):
            i = round(t / p.simulation.dt_s)
            if int(run.support_phase[i]) != LEFT_SUPPORT:
                cells.append(f"{k}/{args.phases}: -")
                continue
            xi_y = run.com_position_in_world[i, 1] + run.com_velocity_in_world[i, 1] / zeta
            edge_y = run.left_foot_pose_in_world[i, 1] + 0.5 * p.robot.sole_width_m   # straight, yaw 0
            d = edge_y - xi_y
            n3 = capturability.capture_bound_m_s(states[k], math.pi / 2, limits, steps=3,
                                                 push_duration_s=args.push_duration)
            cells.append(f"{k}/{args.phases}: d = {1000 * d:.1f} mm, Δv <= {zeta * gain * d:.2f} m/s "
                         f"(3-step bound {n3:.2f} m/s)")
        print(f"{gait}: " + "; ".join(cells))


if __name__ == "__main__":
    main()

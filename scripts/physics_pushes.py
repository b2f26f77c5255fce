"""Physics mode: single pushes, the top walking speed and Simulation A seeds (numbers of docs/physics.md).

Run: nice -n 10 python scripts/physics_pushes.py [--delta-v 0.5 0.7] [--speeds 0.25 0.3] [--sim-a-seeds 0 1 2]

Pushes: walking at 0.15 m/s, one push of 0.1 s at 4 s on the pelvis, to the left, forward, backward and
to the right; 8 s runs. Speeds: straight walking for 10 s with the physics speed cap lifted. Simulation
A: ``CommandSchedule.random(seed, duration_s=40, stop_at_s=36)`` with the default settings (``--no-cap``:
without the 0.2 m/s speed cap).
"""

from __future__ import annotations

import argparse
import math

import morphwalk as mw
from morphwalk.body.physics import PhysicsSettings, run_physics

MASS_KG = 6.0
DIRECTIONS_DEG = {"left": 90.0, "forward": 0.0, "backward": 180.0, "right": -90.0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--delta-v", type=float, nargs="*", default=[0.35, 0.5, 0.7], help="push sizes [m/s]")
    ap.add_argument("--speeds", type=float, nargs="*", default=[0.25, 0.3], help="uncapped straight speeds [m/s]")
    ap.add_argument("--sim-a-seeds", type=int, nargs="*", default=[], help="Simulation A seeds to run")
    ap.add_argument("--no-cap", action="store_true", help="run Simulation A without the physics speed cap")
    args = ap.parse_args()
    for dv in args.delta_v:
        for name, degrees in DIRECTIONS_DEG.items():
            push = mw.Push.from_velocity_change(4.0, dv, math.radians(degrees), MASS_KG, 0.1)
            r = run_physics(mw.Parameters(), mw.Command(speed=0.15), pushes=[push], duration_s=8.0)
            outcome = f"FELL at {r.fall_time_s:.2f} s ({r.fall_reason})" if r.fell else "survived"
            print(f"push dv = {dv:.2f} m/s {name:8s}: {outcome}", flush=True)
    for v in args.speeds:
        r = run_physics(mw.Parameters(), mw.Command(speed=v), duration_s=10.0,
                        settings=PhysicsSettings(max_speed_m_s=None))
        outcome = f"FELL at {r.fall_time_s:.2f} s ({r.fall_reason})" if r.fell else "no fall"
        print(f"straight {v:.2f} m/s, no speed cap: {outcome}", flush=True)
    for seed in args.sim_a_seeds:
        schedule = mw.CommandSchedule.random(seed, duration_s=40.0, stop_at_s=36.0)
        settings = PhysicsSettings(max_speed_m_s=None) if args.no_cap else PhysicsSettings()
        r = run_physics(mw.Parameters(), schedule, duration_s=40.0, settings=settings)
        print(f"Simulation A seed {seed}{' (no speed cap)' if args.no_cap else ''}: {r!r}", flush=True)


if __name__ == "__main__":
    main()

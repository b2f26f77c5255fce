"""Physics mode on the scenarios of issue 5: every number and figure of docs/physics.md.

Run: nice -n 10 python scripts/physics_scenarios.py [--out physics_runs] [--only NAME ...] [--video NAME ...]

For each scenario it runs the MuJoCo humanoid (morphwalk.body.run_physics) and the point-mass
Simulator on the same commands, and writes into ``--out/NAME/``: the physics logs (physics.csv,
physics_events.csv, physics_summary.json), the figure physics.png (COM paths, ZMP) and, with
``--video``, physics.mp4. It prints one table row per scenario: fall, steps, COM RMS difference to
the controller's point mass and to a separate point-mass run, ZMP RMS difference measured vs
desired, the real-time factors (wall clock and per CPU second) and the peak joint torques.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

import morphwalk as mw
from morphwalk.body.physics import PhysicsResult, plot_physics, run_physics
from morphwalk.body.render import render_body_video

MASS_KG = 6.0


def scenarios() -> dict[str, dict[str, Any]]:
    """Name -> keyword arguments of run_physics (commands, path, pushes, duration_s)."""
    def push(t: float, dv: float, direction_deg: float) -> mw.Push:
        return mw.Push.from_velocity_change(t, dv, math.radians(direction_deg), MASS_KG, 0.1)

    return {
        "step-in-place": {"commands": mw.Command(step=True), "duration_s": 30.0},
        "straight-0.1": {"commands": mw.Command(speed=0.1), "duration_s": 20.0},
        "straight-0.2": {"commands": mw.Command(speed=0.2), "duration_s": 20.0},
        "arc-k1": {"commands": mw.Command(speed=0.2, curvature=1.0), "duration_s": 20.0},
        "figure-eight": {"commands": mw.Command(speed=0.2), "path": mw.figure_eight(), "duration_s": 40.0},
        "sim-a": {"commands": mw.CommandSchedule.random(0, duration_s=40.0, stop_at_s=36.0), "duration_s": 40.0},
        "push": {"commands": mw.Command(speed=0.15), "duration_s": 20.0,
                 "pushes": [push(4.0, 0.35, 90.0), push(8.0, 0.35, -90.0), push(12.0, 0.35, 0.0),
                            push(16.0, 0.35, 180.0)]},
    }


def point_mass_run(result: PhysicsResult, kwargs: dict[str, Any]) -> tuple[mw.SimulationResult, float]:
    """A separate point-mass run of the scenario (same parameters and pushes) and the RMS horizontal
    distance [m] between its COM and the MuJoCo COM."""
    reference = mw.Simulator(result.parameters, kwargs["commands"], kwargs.get("path"), kwargs.get("pushes", ())).run(
        kwargs["duration_s"])
    n = min(result.n, reference.n)
    d = np.linalg.norm(result.com_measured_in_world[:n, :2] - reference.com_position_in_world[:n], axis=1)
    return reference, float(np.sqrt(np.mean(d * d)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="physics_runs", help="output folder")
    ap.add_argument("--only", nargs="*", help="scenario names (default: all)")
    ap.add_argument("--video", nargs="*", default=[], help="scenarios to render to physics.mp4")
    ap.add_argument("--speedup", type=float, default=2.0, help="video speed-up")
    args = ap.parse_args()
    out = Path(args.out)
    table = []
    for name, kwargs in scenarios().items():
        if args.only and name not in args.only:
            continue
        result = run_physics(mw.Parameters(), **kwargs)
        folder = result.save(out / name)
        reference, rms = point_mass_run(result, kwargs)
        plot_physics(result, folder / "physics.png", point_mass_run=reference)
        row = {"scenario": name, **result.summary(), "com_rms_vs_point_mass_run_m": rms}
        row.pop("settings")
        (folder / "physics_summary.json").write_text(json.dumps(row, indent=2, default=float) + "\n", encoding="utf-8")
        if name in args.video:
            render_body_video(result, folder / "physics.mp4", speedup=args.speedup)
        table.append(row)
        print(f"{name:14s} fell={row['fell']!s:5s} t={row['simulated_s']:5.1f} s steps={row['steps']:3d} "
              f"COM rms {row['com_rms_difference_m'] * 1e3:5.1f} mm (vs point-mass run "
              f"{row['com_rms_vs_point_mass_run_m'] * 1e3:6.1f} mm) "
              f"ZMP rms {row['zmp_rms_difference_m'] * 1e3:5.1f} mm "
              f"(raw desired {row['zmp_rms_difference_unclamped_m'] * 1e3:5.1f} mm) "
              f"RT {row['real_time_factor']:4.1f}x wall {row['real_time_factor_cpu']:4.1f}x CPU"
              + (f" FALL: {row['fall_reason']}" if row["fell"] else ""), flush=True)
    (out / "summary.json").write_text(json.dumps(table, indent=2, default=float) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()

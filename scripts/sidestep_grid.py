"""Side-steps combined with every other command field, up to and at the limits (batch engine).

Every robot starts at rest and gets one command for the whole run: a speed in ``--speeds`` (fractions
of ``limits.max_speed_m_s``), a lateral speed in ``--laterals`` (fractions of
``limits.max_lateral_speed_m_s``) and one of the turns below, where "at the limit" means the largest
raw value a command may carry (the filter then applies the joint limits):

    none         κ = 0, yaw rate 0
    κ±           κ = ±(1 − margin)/l (the geometric bound; the turn-rate limit cuts κ v to ±ω_max)
    yaw±         yaw rate ±max_yaw_rate
    κ+yaw±       both at once, same sign (the heading-rate limit cuts the yaw rate)

It prints, for each (speed, turn) row and lateral column, ``ok`` and the lateral speed the filter
applied at the end [m/s], or the fall time [s]; then the number of falls (0 expected).

Usage (from the repository root)::

    PYTHONPATH=. python scripts/sidestep_grid.py                  # the full grid, 30 s each
    PYTHONPATH=. python scripts/sidestep_grid.py --duration 4 --speeds -1,0,1 --laterals -1,1
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

import morphwalk as mw
from morphwalk.batch import BatchSimulator, RobotSpec

TURNS = ("none", "κ+", "κ-", "yaw+", "yaw-", "κ+yaw+", "κ-yaw-")


def grid_specs(parameters: mw.Parameters, speeds: Sequence[float], laterals: Sequence[float],
               turns: Sequence[str] = TURNS) -> list[RobotSpec]:
    """One robot per (speed fraction, turn, lateral fraction), labelled ``"v|turn|v_w"``."""
    lim = parameters.limits
    kmax = parameters.max_curvature_1_m
    specs = []
    for fv in speeds:
        for turn in turns:
            sign = -1.0 if turn.endswith("-") else 1.0
            kappa = sign * kmax if "κ" in turn else 0.0
            yaw = sign * lim.max_yaw_rate_rad_s if "yaw" in turn else 0.0
            for fw in laterals:
                command = mw.Command(speed=fv * lim.max_speed_m_s, curvature=kappa, yaw_rate=yaw,
                                     lateral_speed=fw * lim.max_lateral_speed_m_s, step=True)
                specs.append(RobotSpec(parameters=parameters, commands=command, label=f"{fv:g}|{turn}|{fw:g}"))
    return specs


def run_grid(speeds: Sequence[float], laterals: Sequence[float], turns: Sequence[str] = TURNS, *,
             duration_s: float = 30.0, parameters: mw.Parameters | None = None,
             backend: str = "auto") -> tuple[list[RobotSpec], mw.batch.BatchResult]:
    """Run the grid; returns the specs and the batch result (logged every 0.1 s)."""
    p = parameters if parameters is not None else mw.Parameters()
    specs = grid_specs(p, speeds, laterals, turns)
    every = max(1, round(0.1 / p.simulation.dt_s))
    return specs, BatchSimulator(specs, backend=backend).run(duration_s, log_every=every)


def table(specs: Sequence[RobotSpec], result: mw.batch.BatchResult, laterals: Sequence[float],
          parameters: mw.Parameters | None = None) -> str:
    """Markdown table: rows (speed, turn), columns lateral speed; cells ``ok v_w`` or ``fell t``."""
    p = parameters if parameters is not None else mw.Parameters()
    lim = p.limits
    head = "| v [m/s] | turn | " + " | ".join(f"v_w = {fw * lim.max_lateral_speed_m_s:+.3f}" for fw in laterals) + " |"
    lines = [head, "|" + "---|" * (2 + len(laterals))]
    fell = result.fell
    for row in range(0, len(specs), len(laterals)):
        fv, turn, _ = specs[row].label.split("|")
        cells = []
        for i in range(row, row + len(laterals)):
            if fell[i]:
                cells.append(f"**fell {result.fall_time_s[i]:.2f} s**")
            else:
                applied = result.result(i).command_applied[-1]
                cells.append(f"ok {applied[3]:+.3f}")
        lines.append(f"| {float(fv) * lim.max_speed_m_s:+.2f} | {turn} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _fractions(text: str) -> list[float]:
    return [float(x) for x in text.split(",")]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=30.0, help="simulated time per robot [s] (30)")
    parser.add_argument("--speeds", type=_fractions, default=[-1.0, -2 / 3, -1 / 3, 0.0, 1 / 3, 2 / 3, 1.0],
                        help="speed fractions of limits.max_speed_m_s (default -1,-2/3,...,1)")
    parser.add_argument("--laterals", type=_fractions, default=[-1.0, -0.5, 0.0, 0.5, 1.0],
                        help="lateral speed fractions of limits.max_lateral_speed_m_s (default -1,-0.5,0,0.5,1)")
    parser.add_argument("--backend", default="auto", help="batch backend (auto, serial, processes)")
    args = parser.parse_args(argv)
    wall = time.perf_counter()
    specs, result = run_grid(args.speeds, args.laterals, duration_s=args.duration, backend=args.backend)
    print(table(specs, result, args.laterals))
    falls = int(result.fell.sum())
    print(f"\n{len(specs)} robots x {args.duration:g} s: {falls} falls "
          f"(wall {time.perf_counter() - wall:.0f} s)")
    return 1 if falls else 0


if __name__ == "__main__":
    sys.exit(main())

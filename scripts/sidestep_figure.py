"""Top view of side-steps at the advertised limit, +0.1 and −0.1 m/s: ``docs/images/sidestep.png``.

Each panel: one lateral speed command for 6 s from rest, then a stop (9 s in all). It also prints, for
12 s of stepping in place and side-steps at 0.05 and ±0.1 m/s, the COM's lateral speed (fit over
t > 4 s), the stance widths in double support, the step period and the mean double-support time,
next to the rule's widths ``l`` and ``l + |v_w| T``.

Usage (from the repository root)::

    PYTHONPATH=. python scripts/sidestep_figure.py [--out docs/images/sidestep.png]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from collections.abc import Sequence

import numpy as np

import morphwalk as mw
from morphwalk.plotting import plot_top_view


def measure(v_w: float, duration_s: float = 12.0) -> str:
    """One line: COM lateral speed, stance widths and step period of a side-step at ``v_w`` [m/s]."""
    p = mw.Parameters()
    period = p.controller.lateral_period_s
    r = mw.simulate(duration_s, mw.Command(lateral_speed=v_w, step=True))
    late = r.time_s > 4.0
    slope = np.polyfit(r.time_s[late], r.com_position_in_world[late, 1], 1)[0]
    both = r.left_contact & r.right_contact & late
    width = (r.left_foot_pose_in_world[:, 1] - r.right_foot_pose_in_world[:, 1])[both]
    steps = [e.time_s for e in r.events if e.kind == "touch-down" and e.time_s > 4.0]
    lifts = [e.time_s for e in r.events if e.kind == "lift-off" and e.time_s > 4.0]
    double = [min(t for t in lifts if t > td) - td for td in steps if any(t > td for t in lifts)]
    l_m = p.robot.foot_distance_m
    return (f"v_w {v_w:+.2f} m/s: fell {r.fell}, COM lateral speed {slope:+.4f} m/s, stance width "
            f"{width.min():.4f}..{width.max():.4f} m (rule {l_m:.3f}..{l_m + abs(v_w) * period:.4f} m), "
            f"step period {np.mean(np.diff(steps)):.3f} s, double support {np.mean(double):.3f} s")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/images/sidestep.png")
    args = parser.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 10), gridspec_kw={"height_ratios": [1.3, 1]})
    for column, v_w in enumerate((0.1, -0.1)):
        schedule = mw.CommandSchedule([(0.0, mw.Command(lateral_speed=v_w)), (6.0, mw.Command.stop())])
        result = mw.simulate(9.0, schedule)
        y_end = result.com_position_in_world[-1, 1]
        print(f"v_w = {v_w:+.1f} m/s: fell = {result.fell}, COM y at the end {y_end:+.3f} m, "
              f"{len(result.footprints)} footprints")
        plot_top_view(result, axes[0, column], title=f"side-step at {v_w:+.1f} m/s for 6 s, then stop")
        ax = axes[1, column]
        t = result.time_s
        ax.plot(t, result.left_foot_pose_in_world[:, 1], color="tab:blue", label="left foot centre")
        ax.plot(t, result.right_foot_pose_in_world[:, 1], color="tab:red", label="right foot centre")
        ax.plot(t, result.zmp_in_world[:, 1], color="tab:green", lw=0.7, label="ZMP (applied)")
        ax.plot(t, result.com_position_in_world[:, 1], color="black", label="COM")
        ax.plot(t, result.reference_pose_in_world[:, 1], color="gray", ls="--", lw=0.8, label="reference path")
        ax.set_xlabel("time t [s]")
        ax.set_ylabel("lateral position y [m]")
        ax.set_title(f"lateral positions, {v_w:+.1f} m/s")
        ax.grid(True, alpha=0.4)
        ax.legend(fontsize=8, loc="upper left" if v_w > 0 else "lower left")
    for v_w in (0.0, 0.05, 0.1, -0.1):
        print(measure(v_w))
    fig.tight_layout()
    directory = os.path.dirname(os.path.abspath(args.out))
    os.makedirs(directory, exist_ok=True)
    with tempfile.NamedTemporaryFile(dir=directory, suffix=".png", delete=False) as tmp:
        fig.savefig(tmp.name, dpi=110)
    os.replace(tmp.name, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

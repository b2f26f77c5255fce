"""Top view of side-steps at the advertised limit, +0.1 and −0.1 m/s: ``docs/images/sidestep.png``.

Each panel: one lateral speed command for 6 s from rest, then a stop (9 s in all).

Usage (from the repository root)::

    PYTHONPATH=. python scripts/sidestep_figure.py [--out docs/images/sidestep.png]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from collections.abc import Sequence

import morphwalk as mw
from morphwalk.plotting import plot_top_view


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/images/sidestep.png")
    args = parser.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 5.5))
    for ax, v_w in zip(axes, (0.1, -0.1), strict=True):
        schedule = mw.CommandSchedule([(0.0, mw.Command(lateral_speed=v_w)), (6.0, mw.Command.stop())])
        result = mw.simulate(9.0, schedule)
        y_end = result.com_position_in_world[-1, 1]
        print(f"v_w = {v_w:+.1f} m/s: fell = {result.fell}, COM y at the end {y_end:+.3f} m, "
              f"{len(result.footprints)} footprints")
        plot_top_view(result, ax, title=f"side-step at {v_w:+.1f} m/s for 6 s, then stop")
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

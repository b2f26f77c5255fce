"""How far this tree's outputs are from an earlier revision's: every logged channel, event and footprint of
the golden runs (the batch equivalence set and every built-in scenario), channel by channel.

Run: python benchmarks/compare_outputs.py --before REV [--before-tree DIR] [--cases all|scenarios|equivalence]

Exports ``REV`` (``git archive``) into a temporary folder, runs the golden set in a fresh process per
tree (each compiling into its own empty numba cache), and prints, per channel, the largest absolute
difference over all runs and the runs where it is not zero; then whether the events (kind, foot,
time) and the footprints are the same. Bit for bit equal channels print 0. A tool for a change that
should not move results, or only by rounding; never asserts.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def child(out: Path, cases: str) -> None:
    """Run the golden set of the tree on ``sys.path`` and save every channel (``.npz``)."""
    sys.path.insert(0, str(Path.cwd() / "tests" / "batch"))
    import morphwalk as mw
    from morphwalk.results import CHANNELS
    from morphwalk.scenarios.loader import builtin_names, load_scenario

    runs = {}
    if cases in ("all", "equivalence"):
        from batch_cases import EQUIVALENCE_S, mixed_specs

        for i, s in enumerate(mixed_specs()):
            runs[f"{i:02d}-{s.label}"] = mw.Simulator(s.parameters, s.commands, s.path, s.pushes,
                                                      s.initial_pose).run(EQUIVALENCE_S)
    if cases in ("all", "scenarios"):
        for name in builtin_names():
            sc = load_scenario(name)
            runs[name] = sc.simulator().run(sc.duration_s)
    data = {}
    for name, r in runs.items():
        for channel in CHANNELS:
            data[f"{name}/{channel}"] = np.asarray(getattr(r, channel), dtype=float)
        data[f"{name}/events"] = np.array(json.dumps([(e.kind, e.foot, e.time_s) for e in r.events]))
        data[f"{name}/footprints"] = np.array([(f.x, f.y, f.yaw) for f in r.footprints], dtype=float).reshape(-1, 3)
    np.savez(out, **data)


def run_tree(tree: Path, out: Path, cases: str, cache: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(tree), "NUMBA_CACHE_DIR": str(cache)}
    subprocess.run([sys.executable, str(Path(__file__).resolve()), "--child", str(out), "--cases", cases],
                   cwd=tree, env=env, check=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--before", help="git revision to compare with")
    ap.add_argument("--before-tree", type=Path, help="a checkout of that revision to use (not exported again)")
    ap.add_argument("--cases", choices=("all", "scenarios", "equivalence"), default="all")
    ap.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.child, args.cases)
        return
    if not args.before:
        ap.error("--before REV is needed")
    with tempfile.TemporaryDirectory(prefix="morphwalk-compare-") as folder:
        base = Path(folder)
        before = args.before_tree.resolve() if args.before_tree else base / "before"
        if not args.before_tree:
            before.mkdir()
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.before], check=True,
                                     capture_output=True).stdout
            subprocess.run(["tar", "-x", "-C", str(before)], input=archive, check=True)
        run_tree(before, base / "before.npz", args.cases, base / "cache-before")
        run_tree(ROOT, base / "after.npz", args.cases, base / "cache-after")
        with np.load(base / "before.npz") as a, np.load(base / "after.npz") as b:
            worst: dict[str, tuple[float, list[str]]] = {}
            same_events = same_feet = True
            for key in a.files:
                run, _, channel = key.rpartition("/")
                if channel == "events":
                    same_events &= str(a[key]) == str(b[key])
                    continue
                x, y = a[key], b[key]
                if channel == "footprints":
                    same_feet &= x.shape == y.shape and bool(np.array_equal(x, y))
                    if x.shape == y.shape:
                        channel = "footprints (x, y, yaw)"
                    else:
                        continue
                if x.shape != y.shape:
                    worst[channel] = (float("inf"), [*worst.get(channel, (0.0, []))[1], run])
                    continue
                both_nan = np.isnan(x) & np.isnan(y)
                d = float(np.max(np.where(both_nan, 0.0, np.abs(x - y)), initial=0.0))
                if np.isnan(d):
                    d = float("inf")
                old, where = worst.get(channel, (0.0, []))
                worst[channel] = (max(old, d), [*where, run] if d > 0.0 else where)
    print(f"# this tree against {args.before}: the golden runs ({args.cases}), largest absolute difference")
    for channel, (d, where) in worst.items():
        print(f"{d:10.3g}  {channel}" + (f"  ({len(where)} runs)" if where else ""))
    print(f"events (kind, foot, time) {'the same' if same_events else 'DIFFER'}; footprints "
          f"{'bit for bit the same' if same_feet else 'differ (see above)'}")


if __name__ == "__main__":
    main()

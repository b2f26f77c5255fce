"""The garbage collector's share of ``python -m morphwalk run straight --no-video``, with and without
``gc.freeze`` after the imports (``morphwalk.cli._settle_gc``).

Run: nice -n 10 python benchmarks/gc_time.py [--repeat 5]

Runs the command in fresh processes, the two variants taking turns, and prints the medians of the
CPU time the collector's passes took (timed by ``gc.callbacks``), their number, and the process's
CPU time. The compiled code's cache must be warm (the script runs the command once first). Never
asserts on time.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def child(out: str, freeze: bool) -> None:
    spent = [0.0, 0]
    started = [0.0]

    def callback(phase: str, info: dict) -> None:
        if phase == "start":
            started[0] = time.process_time()
        else:
            spent[0] += time.process_time() - started[0]
            spent[1] += 1

    gc.callbacks.append(callback)
    sys.path.insert(0, str(ROOT))
    import morphwalk.cli as cli

    if not freeze:
        cli._settle_gc = lambda: None
    cli.main(["run", "straight", "--no-video", "--quiet", "--overwrite", "--out", out])
    print(json.dumps({"gc_s": spent[0], "passes": spent[1], "cpu_s": time.process_time()}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--no-freeze", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.child, not args.no_freeze)
        return
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    runs: dict[str, list[dict]] = {"with gc.freeze": [], "without": []}
    with tempfile.TemporaryDirectory(prefix="morphwalk-gc-") as folder:
        subprocess.run([sys.executable, __file__, "--child", f"{folder}/first"], env=env, check=True,
                       capture_output=True, cwd=ROOT)
        for k in range(args.repeat):
            for name, flag in (("with gc.freeze", []), ("without", ["--no-freeze"])):
                out = subprocess.run([sys.executable, __file__, "--child", f"{folder}/r{k}", *flag], env=env,
                                     check=True, capture_output=True, text=True, cwd=ROOT).stdout
                runs[name].append(json.loads(out.strip().splitlines()[-1]))
    print(f"# morphwalk run straight --no-video, medians of {args.repeat} (load average {os.getloadavg()[0]:.1f})")
    for name, r in runs.items():
        med = {key: statistics.median(x[key] for x in r) for key in ("gc_s", "passes", "cpu_s")}
        print(f"{name:15s}  gc passes {med['passes']:.0f}, {med['gc_s']:.2f} s of CPU; the process "
              f"{med['cpu_s']:.2f} s of CPU (up to the command's end)")


if __name__ == "__main__":
    main()

"""Calls per robot-step of the step's functions and of the maths library, counted in plain Python.

Run: python benchmarks/profile_calls.py [--robots 20] [--steps 1000] [--top 40]

Runs the kernel as plain Python (``NUMBA_DISABLE_JIT=1``, set here for a child process: the same code
the compiled engine runs) for robots walking random Simulation-A commands (as ``bench_batch.py``),
after 0.3 s of walking, and counts every call of a Python function and of ``math`` (sin, cos, atan2,
hypot, sqrt, exp, tan) per robot-step, and of each of those by the function calling it. Prints the
tables; the counts, not times, are the point: the
compiled step calls the same functions (inlined) and the same maths.
"""

from __future__ import annotations

import argparse
import collections
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MATHS = ("sin", "cos", "tan", "atan2", "hypot", "sqrt", "exp")


def count(robots: int, steps: int, top: int) -> None:
    sys.path.insert(0, str(ROOT))
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import numba

    assert numba.config.DISABLE_JIT
    import bench_batch as bb

    r = bb.robots(robots)
    r.advance(300)
    calls: collections.Counter[str] = collections.Counter()
    callers: collections.Counter[tuple[str, str]] = collections.Counter()

    def profile(frame, event, arg):
        if event == "call":
            calls[frame.f_code.co_name] += 1
        elif event == "c_call" and getattr(arg, "__name__", "") in MATHS and getattr(arg, "__module__", "") == "math":
            calls["math." + arg.__name__] += 1
            caller = frame.f_code.co_name
            if frame.f_code.co_filename.endswith("_xp.py"):      # the elementwise helpers: their caller
                caller = frame.f_back.f_code.co_name
            callers[(arg.__name__, caller)] += 1

    sys.setprofile(profile)
    r.advance(300 + steps)
    sys.setprofile(None)
    n = robots * steps
    skip = {"__getattribute__", "__setattr__", "_getfield_is_safe", "<lambda>"}   # numpy record access
    print(f"# calls per robot-step, {robots} robots x {steps} steps while walking (plain Python)")
    for name, c in [(k, v) for k, v in calls.most_common() if k not in skip][:top]:
        print(f"{c / n:8.2f}  {name}")
    maths = {k: v / n for k, v in calls.items() if k.startswith("math.")}
    print(f"# maths library per robot-step: {sum(maths.values()):.1f} "
          f"({', '.join(f'{k[5:]} {v:.1f}' for k, v in sorted(maths.items(), key=lambda kv: -kv[1]))})")
    print("# maths calls per robot-step by the function calling them")
    for (name, caller), c in callers.most_common():
        if c / n >= 0.01:
            print(f"{c / n:8.2f}  {name:6s} {caller}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", type=int, default=20)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--top", type=int, default=40)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        count(args.robots, args.steps, args.top)
        return
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "PYTHONPATH": str(ROOT)}
    subprocess.run([sys.executable, __file__, "--child", "--robots", str(args.robots), "--steps", str(args.steps),
                    "--top", str(args.top)], env=env, check=True)


if __name__ == "__main__":
    main()

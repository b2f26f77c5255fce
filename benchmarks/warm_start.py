"""Where the warm start of ``python -m morphwalk run straight --no-video`` goes, stage by stage.

Run: nice -n 10 python benchmarks/warm_start.py [--repeat 3]

With the compiled code already in the cache (this script runs the command once first), times in
fresh processes:

1. the command itself, as a user runs it (wall and CPU time of the process);
2. its stages, one after the other in one process, as the command runs them: the interpreter's own
   start-up (``python -c pass``), ``import morphwalk.cli``, numba's start-up on the first compiled
   call (its typing and lowering registries, which import ``numba.np.arraymath`` and with it
   ``scipy.linalg`` when SciPy is installed), loading the compiled code from the cache (the
   simulator's set-up, then the run loop), the 36 s run itself, the run directory's text files,
   the Parquet copy of the trajectory (pyarrow, when installed) and the figures (matplotlib).

Prints the medians over ``--repeat`` processes (wall seconds; CPU seconds for the whole command).
Never asserts on time.
"""

from __future__ import annotations

import argparse
import importlib.util
import itertools
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STAGES = ("import morphwalk.cli", "numba start-up (registries)", "cache: simulator set-up", "cache: run loop",
          "run (36 s simulated)", "run directory (text files)", "trajectory.parquet", "figures")


def child(out: Path) -> None:
    """The command's stages in this process; prints their wall times (JSON)."""
    t = [time.perf_counter()]

    def mark() -> None:
        t.append(time.perf_counter())

    import morphwalk.cli  # noqa: F401
    mark()
    from numba.core.registry import cpu_target
    cpu_target.target_context.refresh()
    mark()
    from morphwalk.scenarios.loader import load_scenario
    scenario = load_scenario("straight")
    simulator = scenario.simulator()
    mark()
    simulator.run(0.001)
    mark()
    result = scenario.simulator().run(scenario.duration_s)    # the whole run, the code loaded
    mark()
    result.save(out)
    mark()
    if importlib.util.find_spec("pyarrow") is not None:      # as morphwalk run: pyarrow alone, when there
        from morphwalk.streaming import write_trajectory
        write_trajectory(result, out / "trajectory.parquet")
    mark()
    from morphwalk import plotting
    plotting.save_figures(result, out)
    mark()
    print(json.dumps([b - a for a, b in itertools.pairwise(t)]))


def timed(cmd: list[str], env: dict[str, str]) -> tuple[float, float, str]:
    """Wall and CPU seconds of a child process, and its output."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, env=env).stdout
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        sys.path.insert(0, str(ROOT))
        child(args.child)
        return
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    run = [sys.executable, "-m", "morphwalk", "run", "straight", "--no-video", "--quiet", "--overwrite"]
    medians = statistics.median
    with tempfile.TemporaryDirectory(prefix="morphwalk-warm-") as folder:
        subprocess.run([*run, "--out", f"{folder}/first"], check=True, env=env, capture_output=True)
        command, command_cpu, python, stages = [], [], [], []
        for k in range(args.repeat):
            wall, cpu, _ = timed([*run, "--out", f"{folder}/r{k}"], env)
            command.append(wall)
            command_cpu.append(cpu)
            python.append(timed([sys.executable, "-c", "pass"], env)[0])
            stage_dir = Path(folder) / f"s{k}"
            stage_dir.mkdir()
            stages.append(json.loads(timed([sys.executable, __file__, "--child", str(stage_dir)],
                                           env)[2].strip().splitlines()[-1]))
    load = os.getloadavg()[0]
    print(f"# warm start of `python -m morphwalk run straight --no-video`, medians of {args.repeat} "
          f"(load average {load:.1f} on {os.cpu_count()} cores)")
    print(f"{medians(command):6.2f} s  the command (CPU {medians(command_cpu):.2f} s)")
    print(f"{medians(python):6.2f} s    python start-up")
    for j, name in enumerate(STAGES):
        print(f"{medians(s[j] for s in stages):6.2f} s    {name}")


if __name__ == "__main__":
    main()

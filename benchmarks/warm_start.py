"""Where the warm start of ``python -m morphwalk run straight --no-video`` goes, stage by stage.

Run: nice -n 10 python benchmarks/warm_start.py [--repeat 3] [--alternate DIR] [--bytecode]

With the compiled code already in the cache (this script runs the command once first), times in
fresh processes:

1. the command itself, as a user runs it (wall and CPU time of the process);
2. its stages, one after the other in one process, as the command runs them: the interpreter's own
   start-up (``python -c pass``), ``import morphwalk.cli``, numba's start-up on the first compiled
   call (its typing and lowering registries, loaded by ``engine.jit.start_numba`` as the command
   does it: without the ``scipy.linalg`` import ``numba.np.arraymath`` makes), loading the compiled
   code from the cache (the simulator's set-up, then the run loop), the 36 s run itself, the run directory's text files,
   the Parquet copy of the trajectory (pyarrow, when installed) and the figures (matplotlib).

``--tree DIR`` times another checkout (e.g. ``git archive REV | tar -x -C DIR``) instead of this one;
``--alternate DIR`` times this tree and that one in turns (fresh processes, the same load), for a
before/after table.

Prints the medians over ``--repeat`` processes (wall seconds, and CPU seconds: the fairer figure on a
shared machine, where a process waiting for a core does not count).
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
    cpu = [time.process_time()]

    def mark() -> None:
        t.append(time.perf_counter())
        cpu.append(time.process_time())

    import morphwalk.cli
    mark()
    from morphwalk.cli import _settle_gc
    morphwalk.cli._OWN_PROCESS = True                         # this stage child stands for the command's process
    from morphwalk.engine.jit import start_numba
    start_numba(with_scipy=False)                             # as morphwalk run does (no scipy.linalg)
    _settle_gc()                                              # and the objects alive kept out of gc passes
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
    plotting.load_matplotlib()
    _settle_gc()
    plotting.save_figures(result, out)
    mark()
    print(json.dumps([b - a for a, b in itertools.pairwise(t)] + [b - a for a, b in itertools.pairwise(cpu)]))


def timed(cmd: list[str], env: dict[str, str], cwd: Path | None = None) -> tuple[float, float, str]:
    """Wall and CPU seconds of a child process, and its output."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, env=env, cwd=cwd).stdout
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime), out


def measure(trees: list[Path], repeat: int, bytecode: bool) -> list[dict[str, list[float]]]:
    """Per tree: the command's wall and CPU times, python's start-up and the stages, ``repeat`` times,
    the trees taking turns (each warmed first: its cache filled; with ``bytecode``, Python's own cache of
    compiled modules too)."""
    run = [sys.executable, "-m", "morphwalk", "run", "straight", "--no-video", "--quiet", "--overwrite"]
    out: list[dict[str, list[float]]] = [{"command": [], "cpu": [], "python": [], "stages": []} for _ in trees]
    base = {k: v for k, v in os.environ.items() if not (bytecode and k == "PYTHONDONTWRITEBYTECODE")}
    with tempfile.TemporaryDirectory(prefix="morphwalk-warm-") as folder:
        envs = [{**base, "PYTHONPATH": str(tree)} for tree in trees]
        # each command runs in its tree's folder: ``python -m`` puts the working folder first on the path
        for j, (tree, env) in enumerate(zip(trees, envs, strict=True)):
            subprocess.run([*run, "--out", f"{folder}/first{j}"], check=True, env=env, capture_output=True, cwd=tree)
        for k in range(repeat):
            for j, (tree, env) in enumerate(zip(trees, envs, strict=True)):
                wall, cpu, _ = timed([*run, "--out", f"{folder}/r{j}-{k}"], env, tree)
                out[j]["command"].append(wall)
                out[j]["cpu"].append(cpu)
                out[j]["python"].append(timed([sys.executable, "-c", "pass"], env)[0])
                stage_dir = Path(folder) / f"s{j}-{k}"
                stage_dir.mkdir()
                script = tree / "benchmarks" / "warm_start.py"
                out[j]["stages"].append(json.loads(timed([sys.executable, str(script), "--child", str(stage_dir)],
                                                         env)[2].strip().splitlines()[-1]))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--tree", type=Path, help="time this checkout instead of the one of this script")
    ap.add_argument("--alternate", type=Path, help="also time this checkout, in turns with the first")
    ap.add_argument("--bytecode", action="store_true",
                    help="let Python keep its compiled modules (.pyc), as an installed package has them, even "
                         "when PYTHONDONTWRITEBYTECODE is set here")
    ap.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        sys.path.insert(0, str(ROOT))
        child(args.child)
        return
    trees = [(args.tree or ROOT).resolve()] + ([args.alternate.resolve()] if args.alternate else [])
    load0 = os.getloadavg()[0]
    results = measure(trees, args.repeat, args.bytecode)
    medians = statistics.median
    print(f"# warm start of `python -m morphwalk run straight --no-video`, medians of {args.repeat} "
          f"(load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end, on {os.cpu_count()} "
          f"cores)")
    if os.environ.get("PYTHONDONTWRITEBYTECODE") and not args.bytecode:
        print("# PYTHONDONTWRITEBYTECODE is set: every process compiles the package's modules from source "
              "(--bytecode: as installed, with .pyc files)")
    for tree, r in zip(trees, results, strict=True):
        print(f"## {tree}")
        print(f"{medians(r['command']):6.2f} s  the command (CPU {medians(r['cpu']):.2f} s; "
              f"all: {', '.join(f'{x:.2f}' for x in r['command'])})")
        print(f"{medians(r['python']):6.2f} s    python start-up")
        for j, name in enumerate(STAGES):
            cpu = [s[len(STAGES) + j] for s in r["stages"] if len(s) == 2 * len(STAGES)]
            print(f"{medians(s[j] for s in r['stages']):6.2f} s    {name}"
                  + (f" (CPU {medians(cpu):.2f} s)" if cpu else ""))


if __name__ == "__main__":
    main()

"""Before and after: the engine at one N, of an earlier revision and of this tree, against the C loop.

Run: nice -n 10 python benchmarks/bench_compare.py --before REV [--n 10000] [--steps 1000] [--repeat 3]
     [--rounds 1] [--one-core] [--write docs/performance.md]

Each measurement is a fresh process (one per tree and repetition, the two trees taking turns, so both
see the same load on a shared machine) that builds the C loop of ``benchmarks/limit.c`` and times it,
then times the engine of its tree with ``benchmarks/bench_batch.py``'s own ``engine_rate`` (random
Simulation-A commands, full foot logic, no logs, the robots timed while they walk) on one thread and on
every core. Every tree compiles into its own empty numba cache first (numba's cache notices a change of
a function's own file only, not of a function it calls from another file: a shared cache could run a
stale copy of the step), and the compile is not timed. Prints the medians over the repetitions: ns per
robot-step (wall and CPU), the one-core ratio to the C loop measured in the same process, and the
speed-up on every core; ``--write`` puts the table into the section "Before and after" of that file.
``--rounds K`` times the engine K times in each process, on one core and on every core in turns, and
keeps the fastest of each (in CPU time on one core, wall time on every core; a loaded machine only ever
adds time: the speed-up is then of the two fastest), and the table also gives the fastest over all
processes;
``--one-core`` skips the run on every core (a quicker A/B). Never asserts on time.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BEGIN, END = "<!-- bench_compare: begin -->", "<!-- bench_compare: end -->"


def worker(tree: Path, n: int, steps: int, rounds: int = 1, both_cores: bool = True) -> None:
    """In a fresh process: the C loop, then the engine of ``tree`` on one core and on every core, in turns
    ``rounds`` times, the fastest of each (JSON)."""
    sys.path.insert(0, str(tree))
    sys.path.insert(0, str(tree / "benchmarks"))
    import bench_batch as bb

    from morphwalk.batch.simulator import available_cores

    cores = available_cores()
    bb.engine_rate(10, 10, 0, 1)                      # compile (or load) both kernels
    bb.engine_rate(10, 10, 0, cores)
    c_ns, c_cpu_ns = bb.c_limit(n, 2000)
    ones, boths = [], []
    for _ in range(rounds):                           # one core and every core in turns, the fastest of each
        ones.append(bb.engine_rate(n, steps, 300, 1))
        if both_cores:
            boths.append(bb.engine_rate(n, steps, 300, cores))
    one = min(ones, key=lambda r: r["cpu_ns"])
    both = min(boths, key=lambda r: r["ns"]) if both_cores else one
    print(json.dumps({"c_ns": c_ns, "c_cpu_ns": c_cpu_ns, "one": one, "both": both, "cores": cores}))


def export(rev: str, folder: Path) -> Path:
    """The files of git revision ``rev`` in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder


def measure(tree: Path, cache: Path, n: int, steps: int, rounds: int = 1, both_cores: bool = True) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(tree)}
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--worker", str(tree), "--n", str(n),
                          "--steps", str(steps), "--rounds", str(rounds)] + ([] if both_cores else ["--one-core"]),
                         check=True, capture_output=True, text=True, env=env).stdout
    return json.loads(out.strip().splitlines()[-1])


def summary(runs: list[dict]) -> dict[str, float]:
    med = statistics.median
    return {"ns": med(r["one"]["ns"] for r in runs), "cpu_ns": med(r["one"]["cpu_ns"] for r in runs),
            "c_ns": med(r["c_ns"] for r in runs),
            "ratio": med(r["one"]["ns"] / r["c_ns"] for r in runs),
            "cpu_ratio": med(r["one"]["cpu_ns"] / r["c_cpu_ns"] for r in runs),
            "min_cpu_ns": min(r["one"]["cpu_ns"] for r in runs),
            "speedup": med(r["both"]["rate"] / r["one"]["rate"] for r in runs),
            "cores": runs[0]["cores"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--before", default="c6e8242", help="git revision to compare with (default: %(default)s)")
    ap.add_argument("--n", type=int, default=10_000, help="robots")
    ap.add_argument("--steps", type=int, default=1000, help="timed steps (while walking)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=1, help="one-core timings per process (the fastest is kept)")
    ap.add_argument("--one-core", action="store_true", help="skip the run on every core")
    ap.add_argument("--write", type=Path, default=None, help="file whose 'Before and after' section to replace")
    ap.add_argument("--worker", type=Path, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker is not None:
        worker(args.worker, args.n, args.steps, args.rounds, not args.one_core)
        return
    scratch = Path(tempfile.mkdtemp(prefix="morphwalk-compare-"))
    try:
        before = export(args.before, (scratch / "before").resolve())
        trees = {f"before ({args.before})": (before, scratch / "cache-before"),
                 "after (this tree)": (ROOT, scratch / "cache-after")}
        runs: dict[str, list[dict]] = {name: [] for name in trees}
        load = os.getloadavg()
        for rep in range(args.repeat):
            for name, (tree, cache) in trees.items():
                runs[name].append(measure(tree, cache, args.n, args.steps, args.rounds, not args.one_core))
                one = runs[name][-1]["one"]
                print(f"[{rep + 1}/{args.repeat}] {name}: {one['ns']:.0f} ns per robot-step ({one['cpu_ns']:.0f} CPU), "
                      f"C loop {runs[name][-1]['c_ns']:.0f} ns", flush=True)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    rows = {name: summary(r) for name, r in runs.items()}
    cores = next(iter(rows.values()))["cores"]
    options = (f" --rounds {args.rounds}" if args.rounds > 1 else "") + (" --one-core" if args.one_core else "")
    fastest = args.rounds > 1
    lines = [BEGIN, "## Before and after", "",
             f"Written by `benchmarks/bench_compare.py` ({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}); "
             f"reproduce with `nice -n 10 python benchmarks/bench_compare.py --before {args.before} --n {args.n} "
             f"--steps {args.steps} --repeat {args.repeat}{options} --write docs/performance.md`. N = {args.n:,} "
             f"walking robots, {args.steps:,} timed steps, medians of {args.repeat} fresh processes per tree taking "
             f"turns (load average {load[0]:.1f} on {os.cpu_count()} cores at the start; the machine is shared "
             "with other work, so the ratios measured in the "
             "same process are the figures to compare, and the CPU-time ratio the fairer one)"
             + (f"; each process keeps the fastest of {args.rounds} timings on one core and on every core, taken "
                "in turns, and the fastest over the processes is given too (load only ever adds time)"
                if fastest else "") + ".", "",
             "| tree | ns per robot-step (CPU ns) | C loop ns | one core / C loop (in CPU time) | "
             + ("fastest CPU ns | " if fastest else "")
             + ("speed-up |" if args.one_core else f"{cores} cores: speed-up |"),
             "|---|---:|---:|---:|" + ("---:|" if fastest else "") + "---:|"]
    for name, s in rows.items():
        lines.append(f"| {name} | {s['ns']:.0f} ({s['cpu_ns']:.0f}) | {s['c_ns']:.0f} | 1/{s['ratio']:.1f} "
                     f"(1/{s['cpu_ratio']:.1f}) | " + (f"{s['min_cpu_ns']:.0f} | " if fastest else "")
                     + ("– |" if args.one_core else f"{s['speedup']:.2f}× |"))
    lines.append(END)
    text = "\n".join(lines)
    print(text)
    if args.write is not None:
        doc = args.write.read_text(encoding="utf-8") if args.write.exists() else ""
        if BEGIN in doc and END in doc:
            doc = doc[: doc.index(BEGIN)] + text + doc[doc.index(END) + len(END):]
        else:
            doc = doc.rstrip("\n") + "\n\n" + text + "\n"
        tmp = args.write.with_suffix(".tmp")
        tmp.write_text(doc, encoding="utf-8")
        tmp.replace(args.write)
        print(f"wrote {args.write}")


if __name__ == "__main__":
    main()

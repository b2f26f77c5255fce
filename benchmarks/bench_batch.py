"""Batch speed: robot-steps per second against the number of robots N, simulated time and backend.

Run: nice -n 10 python benchmarks/bench_batch.py [--quick] [--out docs/performance.md]

Measures (dt = 1 ms, random Simulation-A commands with a stop, no logs):

1. robot-steps/s for N = 1, 10, 100, 1k, 10k, 100k (shorter simulated time for large N), serial
   (one process) and on all cores (spawned processes);
2. linearity in simulated time (N = 1000, 0.5 / 1 / 2 s);
3. backends at N = 2000: serial, threads, processes;
4. the single-robot simulator (``benchmarks/bench_single.py``) for comparison.

Writes the tables and the machine description to ``docs/performance.md``; never asserts on time.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import platform
import time
from pathlib import Path

import morphwalk as mw
from morphwalk.batch import BatchSimulator, RobotSpec, available_cores

ROOT = Path(__file__).resolve().parent.parent


def specs(n: int, seed0: int = 0) -> list[RobotSpec]:
    """``n`` robots with random Simulation-A commands (v in [-0.1, 0.3] m/s, |κ| <= 2 1/m), stop at 8 s."""
    return [RobotSpec(commands=mw.CommandSchedule.random(seed0 + i, duration_s=10.0, stop_at_s=8.0))
            for i in range(n)]


def measure(n: int, seconds: float, backend: str, workers: int | None = None, repeat: int = 1) -> dict[str, float]:
    """Best wall time of ``repeat`` runs; robot-steps/s and µs per robot-step."""
    robots = specs(n)
    best = float("inf")
    steps = 0
    for _ in range(repeat):
        sim = BatchSimulator(robots, backend=backend, workers=workers)
        t0 = time.perf_counter()
        result = sim.run(seconds)
        best = min(best, time.perf_counter() - t0)
        steps = result.robot_steps
    return {"n": n, "seconds": seconds, "wall_s": best, "robot_steps": steps, "rate": steps / best,
            "us_per_robot_step": 1e6 * best / steps}


def machine() -> list[str]:
    """Platform, cores, CPU model and load (the machine is shared: numbers are noisy)."""
    model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    import numpy as np

    return [f"- platform: `{platform.platform()}`", f"- Python {platform.python_version()}, numpy {np.__version__}",
            f"- nproc: {os.cpu_count()} (usable by this process: {available_cores()})", f"- CPU: {model}",
            f"- load average at the start: {load[0]:.2f}, {load[1]:.2f}, {load[2]:.2f} "
            f"(the machine is shared with other developers; figures are indicative)"]


def single_figures(seconds: float) -> dict[str, dict[str, float]]:
    """The single-robot figures, from ``benchmarks/bench_single.py``."""
    spec = importlib.util.spec_from_file_location("bench_single", ROOT / "benchmarks" / "bench_single.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    with_log = module.measure(seconds, 1, True)
    without = module.measure(seconds, 1, False)
    return {name: {"log": with_log[name] * 1000, "nolog": without[name] * 1000} for name in with_log}


def table(rows: list[dict[str, float]], label: str) -> list[str]:
    out = [f"| N | simulated s | {label} wall s | robot-steps/s | µs per robot-step |", "|---:|---:|---:|---:|---:|"]
    for r in rows:
        out.append(f"| {r['n']:,} | {r['seconds']:g} | {r['wall_s']:.2f} | {r['rate']:,.0f} | "
                   f"{r['us_per_robot_step']:.2f} |")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="smaller N and times (about a minute)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "performance.md")
    args = ap.parse_args()
    plan = {1: 0.5, 10: 0.5, 100: 0.5, 1_000: 0.5, 10_000: 0.5, 100_000: 0.2}
    if args.quick:
        plan = {1: 0.2, 10: 0.2, 100: 0.2, 1_000: 0.2, 10_000: 0.05}
    lines = ["# Performance", "", "Written by `benchmarks/bench_batch.py` "
             f"({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}). Reproduce with "
             "`nice -n 10 python benchmarks/bench_batch.py`.", "", "## Machine", "", *machine(), ""]

    print("# 1. N sweep")
    serial = []
    pooled = []
    for n, seconds in plan.items():
        serial.append(measure(n, seconds, "serial"))
        print(f"serial    N={n:>7}: {serial[-1]['rate']:>12,.0f} robot-steps/s")
        if n >= 1_000:
            pooled.append(measure(n, seconds, "processes"))
            print(f"processes N={n:>7}: {pooled[-1]['rate']:>12,.0f} robot-steps/s")
    lines += ["## Robot-steps per second against N", "",
              "Random Simulation-A commands (v ∈ [−0.1, 0.3] m/s, |κ| ≤ 2 1/m, changed every 1–3 s, stop "
              "at 8 s), dt = 1 ms, no logs, from rest. N = 100k simulates 0.2 s instead of 0.5 s; the first "
              "0.2 s (standing, the first lift-off at 0.19 s) cost a little less per step than walking, see the "
              "next table for the walking rate. The processes figures include spawning the workers and "
              "sending them the robots.", "",
              "### One process (`backend=\"serial\"`)", "", *table(serial, "serial"), "",
              f"### All cores (`backend=\"processes\"`, {available_cores()} spawned workers)", "",
              *table(pooled, "processes"), ""]

    print("# 2. simulated time")
    n_time = 200 if args.quick else 1_000
    times = [measure(n_time, s, "serial") for s in ((0.5, 1.0, 2.0) if args.quick else (1.0, 2.0, 4.0))]
    lines += [f"## Linear in simulated time (N = {n_time:,}, one process)", "",
              "| simulated s | wall s | wall s per simulated s | robot-steps/s |", "|---:|---:|---:|---:|"]
    for r in times:
        lines.append(f"| {r['seconds']:g} | {r['wall_s']:.2f} | {r['wall_s'] / r['seconds']:.2f} | {r['rate']:,.0f} |")
    lines.append("")

    print("# 3. backends")
    n_back, s_back = (500, 0.5) if args.quick else (2_000, 3.0)
    backs = {b: measure(n_back, s_back, b, workers=None if b == "serial" else available_cores())
             for b in ("serial", "threads", "processes")}
    lines += [f"## Threads or processes (N = {n_back:,}, {s_back:g} s simulated, {available_cores()} workers)", "",
              "| backend | wall s | robot-steps/s | speed-up over serial |", "|---|---:|---:|---:|"]
    for b, r in backs.items():
        lines.append(f"| {b} | {r['wall_s']:.2f} | {r['rate']:,.0f} | {r['rate'] / backs['serial']['rate']:.2f}× |")
    lines += ["", "The engine makes many small numpy calls per control step; numpy releases the GIL only "
              "inside each call, so threads mostly wait on each other. Spawned processes scale with the cores "
              "once the work pays for their start-up (spawning, importing numpy, sending the robots: about "
              "1.5 s); `backend=\"auto\"` uses them from 64 robots and 2 M robot-steps on.", ""]

    print("# 4. single robot")
    single = single_figures(2.0 if args.quick else 10.0)
    lines += ["## The single-robot simulator (`benchmarks/bench_single.py`)", "",
              "| case | steps/s (logged) | steps/s (no log) |", "|---|---:|---:|"]
    for name, r in single.items():
        lines.append(f"| {name} | {r['log']:,.0f} | {r['nolog']:,.0f} |")
    best_batch = max(r["rate"] for r in pooled) if pooled else max(r["rate"] for r in serial)
    ref = single["straight 0.2 m/s"]["nolog"]
    lines += ["", f"Best batch throughput: {best_batch:,.0f} robot-steps/s, {best_batch / ref:.1f}× the single "
              f"simulator without logs ({ref:,.0f} steps/s). For one robot the single simulator is the faster "
              "choice: the batch pays a fixed cost of about a millisecond of numpy calls per control step.", ""]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

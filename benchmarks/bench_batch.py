"""Engine speed: robot-steps per second against N, one core and both cores, against the C loop.

Run: nice -n 10 python benchmarks/bench_batch.py [--quick] [--out docs/performance.md]

Measures, in one run on one machine (dt = 1 ms, random Simulation-A commands with a stop, no logs):

1. the reference C loop (``benchmarks/limit.c``: the controller and the LIPM step without foot logic),
   built with ``cc -O2 -march=native`` and run as ``./limit N T``;
2. the compiled engine, full foot logic, for N = 1 … 1,000,000 robots on one thread and on every
   core (numba threads), the memory per robot, and the ratio to the C loop;
3. one robot: ``Simulator.run`` and ``Simulator.step()`` called from Python, as multiples of real time;
4. the cold start: ``python -m morphwalk run straight --no-video`` with an empty compilation cache
   (the one-off compile) and again with the cache.

Writes the tables and the machine description (with its load: the machine is shared) to
``docs/performance.md``; never asserts on time.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import morphwalk as mw  # noqa: E402
from morphwalk.batch.simulator import _inputs, available_cores  # noqa: E402
from morphwalk.batch.spec import RobotSpec  # noqa: E402
from morphwalk.engine.layout import EVENT, PARAMS, STATE  # noqa: E402
from morphwalk.engine.robots import Robots  # noqa: E402

#: Distinct random command schedules, shared round-robin by the robots (memory stays per robot).
SCHEDULES = 1000


def machine() -> list[str]:
    """Platform, cores, CPU model and load."""
    model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg()
    return [f"- platform: `{platform.platform()}`",
            f"- Python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__} "
            f"(threading layer: {numba.threading_layer()})",
            f"- cores: {os.cpu_count()} (usable: {available_cores()}); CPU: {model}",
            f"- load average at the start: {load[0]:.2f}, {load[1]:.2f}, {load[2]:.2f} on {os.cpu_count()} cores: "
            f"the machine is shared with other work, so every figure here is indicative (a loaded core runs "
            f"both the C loop and the engine slower; the ratios hold better than the absolute rates)"]


def c_limit(n: int, steps: int) -> tuple[float, float]:
    """ns per robot-step of the reference C loop (built here from ``benchmarks/limit.c``): as it
    measures it (wall clock) and in CPU time of the process."""
    folder = Path(tempfile.mkdtemp(prefix="morphwalk-limit-"))
    try:
        exe = folder / "limit"
        subprocess.run(["cc", "-O2", "-march=native", "-o", str(exe), str(ROOT / "benchmarks" / "limit.c"), "-lm"],
                       check=True)
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        out = subprocess.run([str(exe), str(n), str(steps)], check=True, capture_output=True, text=True).stdout
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    match = re.search(r"limit: ([0-9.]+) ns per robot-step", out)
    assert match, out
    return float(match.group(1)), 1e9 * cpu / (n * steps)


def robots(n: int) -> Robots:
    """``n`` robots with default parameters (one shared object) and random Simulation-A commands."""
    schedules = [mw.CommandSchedule.random(i, duration_s=10.0, stop_at_s=8.0) for i in range(min(n, SCHEDULES))]
    params = mw.Parameters()
    return Robots([_inputs(RobotSpec(parameters=params, commands=schedules[i % len(schedules)])) for i in range(n)],
                  keep_events=False)


def engine_rate(n: int, steps: int, warm: int, threads: int) -> dict[str, float]:
    """Robot-steps/s of the engine for ``n`` robots over ``steps`` steps after ``warm`` steps of walking."""
    numba.set_num_threads(threads)
    r = robots(n)
    r.advance(warm, parallel=threads > 1)
    t0, cpu0 = time.perf_counter(), time.process_time()
    r.advance(warm + steps, parallel=threads > 1)
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    done = int(r.states["step_index"].sum()) - warm * n
    return {"n": n, "steps": steps, "wall_s": wall, "rate": done / wall, "ns": 1e9 * wall / done,
            "cpu_ns": 1e9 * cpu / done}


def single_robot(seconds: float) -> dict[str, float]:
    """Real-time factors of one robot: ``run`` with and without logs, ``step()`` from Python."""
    out = {}
    for log in (True, False):
        sim = mw.Simulator(commands=mw.Command(speed=0.2))
        t0 = time.perf_counter()
        sim.run(seconds, log=log)
        out[f"run (logs {'on' if log else 'off'})"] = seconds / (time.perf_counter() - t0)
    sim = mw.Simulator(commands=mw.Command(speed=0.2))
    n = round(seconds / sim.parameters.simulation.dt_s)
    sim.step()
    t0 = time.perf_counter()
    for _ in range(n):
        sim.step()
    out["step() from Python"] = seconds / (time.perf_counter() - t0)
    command = mw.Command(speed=0.2)
    sim = mw.Simulator(commands=lambda t, s: command)
    t0 = time.perf_counter()
    sim.run(seconds / 4)
    out["run with a Python command callback"] = seconds / 4 / (time.perf_counter() - t0)
    return out


def cold_start() -> tuple[float, float]:
    """Wall time of ``python -m morphwalk run straight --no-video`` with an empty cache, then with it."""
    times = []
    cache = Path(tempfile.mkdtemp(prefix="morphwalk-numba-cache-"))
    out = Path(tempfile.mkdtemp(prefix="morphwalk-run-"))
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(ROOT)}
    try:
        for _ in range(2):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "morphwalk", "run", "straight", "--no-video", "--quiet", "--out",
                            str(out / f"r{len(times)}")], check=True, env=env, capture_output=True, cwd=ROOT)
            times.append(time.perf_counter() - t0)
    finally:
        shutil.rmtree(cache, ignore_errors=True)
        shutil.rmtree(out, ignore_errors=True)
    return times[0], times[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="smaller N and times")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "performance.md")
    args = ap.parse_args()
    cores = available_cores()
    budget = 2e6 if args.quick else 1e7                       # robot-steps per measurement
    sizes = [1, 10, 100, 1_000, 10_000, 100_000] + ([] if args.quick else [1_000_000])
    engine_rate(10, 10, 0, 1)                                  # compile (or load) both kernels first
    engine_rate(10, 10, 0, cores)
    lines = ["# Performance", "", "Written by `benchmarks/bench_batch.py` "
             f"({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}). Reproduce with "
             "`nice -n 10 python benchmarks/bench_batch.py`.", "", "## Machine", "", *machine(), ""]

    print("# C loop")
    c_ns, c_cpu_ns = c_limit(10_000, 1000 if args.quick else 3000)
    print(f"C loop N=10000: {c_ns:.1f} ns per robot-step ({c_cpu_ns:.1f} ns of CPU)")

    print("# engine")
    rows = []
    for n in sizes:
        steps = int(max(50, min(7_200, budget / n)))          # within the walking window 0.3 … 7.5 s
        warm = 300 if n <= 100_000 else 0
        one = engine_rate(n, steps, warm, 1)
        both = engine_rate(n, steps, warm, cores)
        rows.append((one, both))
        print(f"N={n:>9,}: one core {one['rate']:>12,.0f}/s ({one['ns']:.0f} ns), {cores} cores "
              f"{both['rate']:>12,.0f}/s ({both['rate'] / one['rate']:.2f}x)")
    per_robot = STATE.itemsize + PARAMS.itemsize + EVENT.itemsize * 12
    lines += ["## Robot-steps per second against N", "",
              "Random Simulation-A commands (v ∈ [−0.1, 0.3] m/s, |κ| ≤ 2 1/m, changed every 1–3 s, stop at "
              f"8 s; {SCHEDULES} distinct schedules shared round-robin), dt = 1 ms, full foot logic, no logs, "
              "events drained but not kept. Up to N = 100,000 the robots first walk 0.3 s and are timed while "
              "they walk (before the stop at 8 s); N = 1,000,000 is timed from rest over 50 steps, which are "
              "all standing (the first lift-off is at 0.19 s), the cheaper part of the step. The "
              "set-up of the robots is not timed. Memory per robot: state record "
              f"{STATE.itemsize} B + parameter record {PARAMS.itemsize} B + event buffer (8–256 events of "
              f"{EVENT.itemsize} B, 8–16 for large N): about {per_robot / 1024:.1f} KB for large N "
              "(parameters equal between robots could share one record; they are per robot so that any "
              "parameter may vary).", "",
              f"| N | steps | one core: robot-steps/s | ns per robot-step (CPU ns) | {cores} cores: robot-steps/s | "
              f"speed-up | one core / C loop (in CPU time) |", "|---:|---:|---:|---:|---:|---:|---:|"]
    c_rate = 1e9 / c_ns
    for one, both in rows:
        lines.append(f"| {one['n']:,} | {one['steps']:,} | {one['rate']:,.0f} | "
                     f"{one['ns']:.0f} ({one['cpu_ns']:.0f}) | {both['rate']:,.0f} | "
                     f"{both['rate'] / one['rate']:.2f}× | 1/{c_rate / one['rate']:.1f} "
                     f"(1/{one['cpu_ns'] / c_cpu_ns:.1f}) |")
    at10k = next(one for one, _ in rows if one["n"] == 10_000)
    lines += ["", f"The reference C loop (`benchmarks/limit.c`, the moving-frame state, the desired ZMP of "
              "(26)–(29), a box clamp of the ZMP and the closed-form LIPM step, no foot logic; "
              f"`cc -O2 -march=native`, `./limit 10000 T`) runs at {c_ns:.0f} ns per robot-step "
              f"({c_rate:,.0f} robot-steps/s; {c_cpu_ns:.0f} ns of CPU) in the same run; the engine, with the "
              "foot state machine, the "
              f"support hull, the clamp, the landing rule with its reach limits and the fall check, runs at "
              f"{at10k['ns']:.0f} ns per robot-step ({at10k['cpu_ns']:.0f} ns of CPU) at N = 10,000 on one core: "
              f"1/{c_rate / at10k['rate']:.1f} of the C loop (1/{at10k['cpu_ns'] / c_cpu_ns:.1f} in CPU time, "
              "the fairer figure on a shared machine: a process that waits for a core does not count).", ""]

    print("# one robot")
    single = single_robot(5.0 if args.quick else 20.0)
    lines += ["## One robot", "", "Straight walking at 0.2 m/s, dt = 1 ms (multiples of real time: simulated "
              "seconds per wall second).", "", "| | × real time |", "|---|---:|"]
    for name, factor in single.items():
        lines.append(f"| `Simulator.{name}` | {factor:,.0f}× |")
    lines += ["", "`Simulator.run` calls the compiled kernel in chunks of up to 4,096 steps; `step()` calls "
              "it once per control step (its arguments bound once); with a Python command callback (the live "
              "view, physics mode) the callback writes the command before each compiled step.", ""]

    print("# cold start")
    cold, warm = cold_start()
    lines += ["## Cold start", "", "`python -m morphwalk run straight --no-video` (36 s simulated, the figures "
              "drawn, the run directory written):", "",
              f"- with an empty compilation cache (the one-off compile of the kernel): {cold:.1f} s;",
              f"- again, with the cache: {warm:.1f} s.", "",
              "The compiled code is cached on disk next to the sources (`__pycache__`), or in "
              "`NUMBA_CACHE_DIR` (`~/.cache/morphwalk/numba` when the installed package folder is read-only).", ""]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    old = args.out.read_text(encoding="utf-8") if args.out.exists() else ""
    begin = "<!-- bench_compare: begin -->"
    if begin in old:                 # keep benchmarks/bench_compare.py's section and the notes after it
        lines += [old[old.index(begin):].rstrip("\n")]
    args.out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

"""Memory constants of morphwalk.budget, measured with tracemalloc.

Run: nice -n 10 python benchmarks/bench_memory.py
     nice -n 10 python benchmarks/bench_memory.py --stages 14400 csv,parquet   # peak RSS per stage

Prints what ``morphwalk/budget.py`` quotes: the bytes of an event or footprint and how many a walk
makes per simulated second; the batch engine's memory per robot; the extra memory per sample of
writing a run directory from memory (``SimulationResult.save`` and the Parquet copy); and the peak of
the chunked :class:`morphwalk.streaming.TrajectoryWriter` for the same samples; and the peak of a
streamed run (:class:`morphwalk.streaming.StreamingLog` as the sink of ``Simulator.run``) of 10 and
40 simulated minutes at 100 Hz, which should not grow with the duration.

``--stages DURATION FORMATS`` instead runs the ``straight`` scenario for DURATION simulated seconds as
``morphwalk run`` streams it (FORMATS: ``csv``, ``csv,parquet`` or ``none``) and prints the peak
resident memory (``ru_maxrss``) after each stage: compiled, run and written, figure samples, figures.
"""

from __future__ import annotations

import resource
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import numpy as np

import morphwalk as mw
from morphwalk.batch import BatchSimulator, RobotSpec
from morphwalk.results import CHANNELS, LogMetrics, SimulationResult
from morphwalk.streaming import StreamingLog, TrajectoryWriter, figure_decimation, result_chunks, write_trajectory


def traced(action: Callable[[], object]) -> tuple[object, int, int]:
    """``(result, bytes still held, peak bytes)`` of ``action`` under tracemalloc."""
    tracemalloc.start()
    try:
        out = action()
        current, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return out, current, peak


def tiled(result: SimulationResult, n: int) -> SimulationResult:
    """A result of ``n`` samples made of copies of ``result``'s logs (fast, the same kind of values)."""
    big = SimulationResult(result.parameters, 0)
    for name in CHANNELS:
        arr = getattr(result, name)
        setattr(big, name, np.concatenate([arr] * (-(-n // len(arr))))[:n])
    big.n = big._capacity = n
    big.events, big.footprints = list(result.events), list(result.footprints)
    return big


def main() -> None:
    held_by: dict[float, tuple[int, int]] = {}
    for duration_s in (20.0, 200.0):                 # two lengths: the difference is the cost per item
        simulator = mw.Simulator(None, mw.Command(speed=0.2))
        simulator.run(0.5, log=False)                # compiled and allocated before tracing
        walk, held, _ = traced(lambda s=simulator, d=duration_s: s.run(d, log=False))
        assert isinstance(walk, SimulationResult)
        held_by[duration_s] = (len(walk.events) + len(walk.footprints), held)
    (n20, h20), (n200, h200) = held_by[20.0], held_by[200.0]
    print(f"events + footprints of a walk at 0.2 m/s: {n20} in 20 s, {n200} in 200 s "
          f"({n200 / 200:.2f} per simulated second); {(h200 - h20) / (n200 - n20):.0f} B each "
          f"(the difference of the two; the 20 s run holds {h20 / n20:.0f} B per item with the fixed part)")

    specs = [RobotSpec(commands=mw.Command(speed=0.2)) for _ in range(500)]
    _, held, peak = traced(lambda: BatchSimulator(specs, backend="serial").run(2.0))
    print(f"batch of 500 robots walking 2 s, no logs: {held / 500:.0f} B held, {peak / 500:.0f} B peak per robot")

    n = 60_000
    big = tiled(mw.Simulator(None, mw.Command(speed=0.2)).run(2.0), n)
    with tempfile.TemporaryDirectory() as tmp:
        _, _, peak = traced(lambda: big.save(tmp))
        print(f"SimulationResult.save of {n:,} samples: peak {peak / n:.0f} B per sample "
              f"(the logs themselves: {sum(getattr(big, k).nbytes for k in CHANNELS) / n:.0f} B)")
        try:                          # morphwalk run's Parquet copy of an in-memory run
            _, _, peak = traced(lambda: write_trajectory(big, Path(tmp) / "t.parquet"))
            print(f"write_trajectory to trajectory.parquet: peak {peak / n:.0f} B per sample")
        except mw.MissingExtraError as exc:
            print(f"Parquet skipped: {exc}")

        def chunked() -> None:
            with TrajectoryWriter(Path(tmp) / "chunked.csv") as writer:
                for chunk in result_chunks(big, 8192):
                    writer(chunk)

        _, _, peak = traced(chunked)
        print(f"TrajectoryWriter in chunks of 8,192 rows: peak {peak / 1e6:.1f} MB")

    params = mw.Parameters().with_overrides({"simulation.log_every": 10})
    mw.Simulator(params, mw.Command(speed=0.2)).run(1.0, log=False)          # compile outside the trace
    for minutes in (10, 40):
        duration = 60.0 * minutes
        sim = mw.Simulator(params, mw.Command(speed=0.2))
        with tempfile.TemporaryDirectory() as tmp:
            samples = round(duration / 0.001) // 10 + 1

            def streamed(sim: mw.Simulator = sim, duration: float = duration, samples: int = samples,
                         tmp: str = tmp) -> None:
                with StreamingLog(tmp, figure_every=figure_decimation(samples), metrics=LogMetrics(params)) as log:
                    sim.run(duration, log=False, sink=log)

            _, _, peak = traced(streamed)
        print(f"streamed run of {minutes} min walking at 100 Hz ({samples:,} samples): peak {peak / 1e6:.1f} MB")


def stages(duration_s: float, formats: tuple[str, ...]) -> None:
    """Peak RSS after each stage of a streamed ``straight`` run of ``duration_s`` [s]."""
    from morphwalk import budget, plotting, streaming
    from morphwalk.scenarios.loader import Override, load_scenario

    def peak(stage: str) -> None:
        print(f"{stage}: peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB", flush=True)

    scenario = load_scenario("straight", [Override("duration_s", duration_s, "--stages")])
    scenario.simulator().run(1.0, log=False)
    peak("compiled")
    sim = scenario.simulator()
    samples = budget.logged_samples(duration_s, scenario.parameters.simulation.dt_s, scenario.log_decimation)
    with tempfile.TemporaryDirectory() as tmp:
        log = StreamingLog(tmp, formats=formats, figure_every=figure_decimation(samples),
                           metrics=LogMetrics(scenario.parameters))
        wall = time.perf_counter()
        with log:
            result = sim.run(duration_s, log=False, sink=log)
        peak(f"run, {log.received:,} rows streamed to {', '.join(formats) or 'no file'} "
             f"({time.perf_counter() - wall:.0f} s)")
        shown = streaming.reduced_result(scenario.parameters, log.figures.result(), template=result)
        peak(f"figure samples ({shown.n:,})")
        plotting.save_figures(shown, tmp)
        peak("figures")


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--stages":
        stages(float(sys.argv[2]), tuple(f for f in sys.argv[3].split(",") if f != "none"))
    else:
        main()

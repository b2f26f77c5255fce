"""The batch API: :class:`BatchSimulator`, the N-robot view of the compiled engine, on all cores.

The robots are records of :mod:`morphwalk.engine.layout`; the compiled kernel steps each robot on
its own (``prange`` over robots: numba's threads share the cores), so a batch computes exactly what
:class:`morphwalk.Simulator` computes for each robot.
"""

from __future__ import annotations

import itertools
import math
import os
import time as _time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np

from morphwalk.budget import check_batch
from morphwalk.engine.layout import LOG
from morphwalk.engine.robots import LogChunk, RobotInputs, Robots
from morphwalk.errors import CommandError, ParameterError
from morphwalk.results import CHANNELS

from .result import BatchResult, _Part
from .spec import RobotSpec

BACKENDS = ("auto", "serial", "threads", "processes")

#: Below this many robots per thread, "auto" runs on one thread (the thread start costs more).
MIN_ROBOTS_PER_THREAD = 8

#: Robots per kernel call: bounds the memory of the event and log buffers.
DEFAULT_CHUNK_ROBOTS = 1 << 20

#: Most control steps per kernel call (the log buffers hold that many samples per robot).
CHUNK_STEPS = 2048


def available_cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def check_schedules(specs: Sequence[RobotSpec]) -> None:
    """Refuse a command the geometry cannot accept (|κ| l >= 1 − margin), naming robot and entry.

    Raises:
        CommandError: the first such command.
    """
    seen: set[tuple[int, float]] = set()
    for i, s in enumerate(specs):
        kmax = s.parameters.max_curvature_1_m
        key = (id(s.schedule), kmax)
        if key in seen:
            continue
        seen.add(key)
        for j, c in enumerate(s.schedule.commands):
            if abs(c.curvature) > kmax:
                raise CommandError(f"robot {i}: schedule entry {j}: command curvature κ = {c.curvature:g} 1/m "
                                   f"is out of range: |κ| must be <= {kmax:g} 1/m")


def _inputs(spec: RobotSpec) -> RobotInputs:
    return RobotInputs(spec.parameters, spec.schedule, spec.path, tuple(spec.pushes), spec.initial_pose)


def run_chunk(specs: Sequence[RobotSpec], duration_s: float, log_every: int | None, monitor_every: int,
              chunk_robots: int = DEFAULT_CHUNK_ROBOTS, threads: int = 1, keep_events: bool = True) -> _Part:
    """Run robots in this process, ``chunk_robots`` at a time on ``threads`` threads (also the worker
    function of the process pool)."""
    n_all = len(specs)
    dt = specs[0].parameters.simulation.dt_s
    n_steps = round(duration_s / dt)
    samples = n_steps // log_every + 1 if log_every is not None else 0
    logs = None
    if log_every is not None:
        logs = {name: np.zeros((n_all, samples, *LOG[name].shape), dtype=LOG[name].base) for name in CHANNELS}
    n_logged = np.zeros(n_all, dtype=np.int64)
    records = []
    wall0 = _time.perf_counter()
    if threads > 1:
        import numba

        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    for lo in range(0, n_all, chunk_robots):
        part = specs[lo: lo + chunk_robots]
        robots = Robots([_inputs(s) for s in part], keep_events=keep_events)
        sink = None
        if logs is not None:
            robots.allocate_logs(min(CHUNK_STEPS, n_steps) // log_every + 1)

            def sink(c: LogChunk, lo: int = lo) -> None:
                rows = c.robots + lo
                cols = n_logged[rows] + (np.arange(len(rows)) - np.searchsorted(c.robots, c.robots))
                keep = cols < samples
                for name in CHANNELS:
                    logs[name][rows[keep], cols[keep]] = c.samples[name][keep]
                np.add.at(n_logged, rows[keep], 1)
        step = 0
        while step < n_steps:
            step = min(step + CHUNK_STEPS, n_steps)
            robots.advance(step, log_every=log_every or 0, monitor_every=monitor_every, parallel=threads > 1,
                           sink=sink)
            if not np.any(~robots.states["fell"]):
                break
        robots.finish()
        records += robots.records
    return _Part(records, logs, n_logged, _time.perf_counter() - wall0)


class BatchSimulator:
    """N independent robots, each with its own commands, pushes, path and parameters.

    Args:
        specs: The robots (:class:`RobotSpec`); all must share ``simulation.dt_s``.
        workers: Worker count (default: every core this process may use).
        backend: ``"auto"`` (threads when there are enough robots, else one thread), ``"serial"``
            (one thread), ``"threads"`` (numba's threads, robots spread over them) or ``"processes"``
            (spawned, one share of the robots per process; each process compiles nothing but loads
            the cached kernel).
        chunk_robots: Robots per kernel call (bounds the memory of the buffers).

    Example:
        >>> specs = [RobotSpec(commands=Command(speed=v)) for v in (0.1, 0.2)]
        >>> result = BatchSimulator(specs).run(5.0)
    """

    def __init__(self, specs: Sequence[RobotSpec], *, workers: int | None = None, backend: str = "auto",
                 chunk_robots: int = DEFAULT_CHUNK_ROBOTS) -> None:
        self.specs = list(specs)
        if not self.specs:
            raise ParameterError("BatchSimulator needs at least one RobotSpec")
        for i, s in enumerate(self.specs):
            if not isinstance(s, RobotSpec):
                raise ParameterError(f"specs[{i}] must be a RobotSpec, got {type(s).__name__}")
        dts = {s.parameters.simulation.dt_s for s in self.specs}
        if len(dts) != 1:
            raise ParameterError(f"robots of one batch must share simulation.dt_s; got {sorted(dts)} s")
        if backend not in BACKENDS:
            raise ParameterError(f"backend = {backend!r} is not known; choose one of {', '.join(BACKENDS)}")
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
            raise ParameterError(f"workers = {workers!r} must be a whole number >= 1")
        if isinstance(chunk_robots, bool) or not isinstance(chunk_robots, int) or chunk_robots < 1:
            raise ParameterError(f"chunk_robots = {chunk_robots!r} must be a whole number >= 1")
        self.workers = workers if workers is not None else available_cores()
        self.backend = backend
        self.chunk_robots = chunk_robots
        self.dt_s = dts.pop()

    def __repr__(self) -> str:
        return f"BatchSimulator({len(self.specs)} robots, workers={self.workers}, backend={self.backend!r})"

    def _plan(self, n_steps: int) -> tuple[str, int]:
        n = len(self.specs)
        backend = self.backend
        workers = min(self.workers, n)
        if backend == "auto":
            workers = min(workers, max(1, n // MIN_ROBOTS_PER_THREAD))
            backend = "threads" if workers > 1 else "serial"
        if workers == 1:
            backend = "serial"
        return backend, workers

    def run(self, duration_s: float, *, log_every: int | None = None, monitor_every: int = 0,
            keep_events: bool = True) -> BatchResult:
        """Simulate every robot for ``duration_s`` seconds (a fall ends that robot's run).

        Args:
            duration_s: Simulated time [s].
            log_every: Log one sample every this many control steps (``1``: every step, as the
                single simulator); ``None``: no logs (events, footprints and metrics only).
            monitor_every: Check the invariants online every this many steps (``0``: never).
            keep_events: ``False`` drops events and footprints (falls and monitors are kept): for
                very large batches.

        Returns:
            The :class:`BatchResult`.
        """
        if isinstance(duration_s, bool) or not isinstance(duration_s, (int, float)) \
                or not math.isfinite(duration_s) or duration_s <= 0:
            raise ParameterError(f"duration_s = {duration_s!r} is out of range: must be a finite number > 0 s")
        if log_every is not None and (isinstance(log_every, bool) or not isinstance(log_every, int) or log_every < 1):
            raise ParameterError(f"log_every = {log_every!r} must be a whole number >= 1 or None")
        if isinstance(monitor_every, bool) or not isinstance(monitor_every, int) or monitor_every < 0:
            raise ParameterError(f"monitor_every = {monitor_every!r} must be a whole number >= 0")
        check_batch(len(self.specs), duration_s, self.dt_s, log_every)       # before allocating
        check_schedules(self.specs)
        backend, workers = self._plan(round(duration_s / self.dt_s))
        wall0 = _time.perf_counter()
        if backend in ("serial", "threads"):
            parts = [run_chunk(self.specs, duration_s, log_every, monitor_every, self.chunk_robots,
                               workers if backend == "threads" else 1, keep_events)]
        else:
            bounds = [round(len(self.specs) * k / workers) for k in range(workers + 1)]
            chunks = [self.specs[a:b] for a, b in itertools.pairwise(bounds) if b > a]
            with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
                futures = [pool.submit(run_chunk, c, duration_s, log_every, monitor_every, self.chunk_robots, 1,
                                       keep_events) for c in chunks]
                parts = [f.result() for f in futures]
        wall = _time.perf_counter() - wall0
        return BatchResult(self.specs, parts, log_every=log_every, dt_s=self.dt_s, duration_s=duration_s,
                           wall_time_s=wall, n_steps=round(duration_s / self.dt_s))


def run_batch(specs: Sequence[RobotSpec], duration_s: float, **kwargs: object) -> BatchResult:
    """One call: ``BatchSimulator(specs).run(duration_s, ...)`` (keywords go to :meth:`BatchSimulator.run`)."""
    return BatchSimulator(specs).run(duration_s, **kwargs)  # type: ignore[arg-type]

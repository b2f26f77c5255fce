"""The batch API: :class:`BatchSimulator` splits robots into chunks and runs them on all cores."""

from __future__ import annotations

import itertools
import math
import os
import time as _time
from collections.abc import Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from multiprocessing import get_context

from morphwalk.budget import check_batch
from morphwalk.errors import ParameterError

from .engine import BatchEngine
from .result import BatchResult, _Part
from .spec import RobotSpec

BACKENDS = ("auto", "serial", "processes", "threads")

#: Below this many robots per worker, "auto" runs in this process.
MIN_ROBOTS_PER_PROCESS = 32

#: Below this much work (robots × control steps), "auto" runs in this process: spawning a worker,
#: importing numpy and sending it the robots costs about 1.5 s, which 2 M robot-steps pay back on two
#: cores (docs/performance.md).
AUTO_PROCESS_MIN_ROBOT_STEPS = 2_000_000

#: Robots per engine: larger arrays stop paying once they leave the cache (see docs/performance.md).
DEFAULT_CHUNK_ROBOTS = 4096


def available_cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def run_chunk(specs: Sequence[RobotSpec], duration_s: float, log_every: int | None, monitor_every: int,
              chunk_robots: int) -> _Part:
    """Run robots in this process, ``chunk_robots`` at a time (the worker function of the pools)."""
    parts = []
    for lo in range(0, len(specs), chunk_robots):
        engine = BatchEngine(specs[lo: lo + chunk_robots], log_every=log_every, monitor_every=monitor_every)
        wall = engine.run(duration_s)
        parts.append(_Part(engine.records, engine.logs, engine.n_logged, wall))
    if len(parts) == 1:
        return parts[0]
    logs = None
    if parts[0].logs is not None:
        import numpy as np

        logs = {k: np.concatenate([p.logs[k] for p in parts if p.logs is not None]) for k in parts[0].logs}
    import numpy as np

    return _Part([r for p in parts for r in p.records], logs, np.concatenate([p.n_logged for p in parts]),
                 sum(p.wall_time_s for p in parts))


class BatchSimulator:
    """N independent robots, each with its own commands, pushes, path and parameters.

    Args:
        specs: The robots (:class:`RobotSpec`); all must share ``simulation.dt_s``.
        workers: Worker count (default: every core this process may use).
        backend: ``"auto"`` (processes when there are enough robots, else this process),
            ``"serial"``, ``"processes"`` (spawned, one chunk per worker) or ``"threads"``. "auto"
            spawns processes from 64 robots and 2 M robot-steps on.
        chunk_robots: Robots per vectorised engine inside a worker.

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
            big = n >= 2 * MIN_ROBOTS_PER_PROCESS and n * n_steps >= AUTO_PROCESS_MIN_ROBOT_STEPS
            backend = "processes" if workers > 1 and big else "serial"
            workers = min(workers, max(1, n // MIN_ROBOTS_PER_PROCESS))
        if workers == 1:
            backend = "serial"
        return backend, workers

    def run(self, duration_s: float, *, log_every: int | None = None, monitor_every: int = 0) -> BatchResult:
        """Simulate every robot for ``duration_s`` seconds (a fall ends that robot's run).

        Args:
            duration_s: Simulated time [s].
            log_every: Log one sample every this many control steps (``1``: every step, as the
                single simulator); ``None``: no logs (events, footprints and metrics only).
            monitor_every: Check the invariants online every this many steps (``0``: never).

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
        backend, workers = self._plan(round(duration_s / self.dt_s))
        wall0 = _time.perf_counter()
        if backend == "serial":
            parts = [run_chunk(self.specs, duration_s, log_every, monitor_every, self.chunk_robots)]
        else:
            bounds = [round(len(self.specs) * k / workers) for k in range(workers + 1)]
            chunks = [self.specs[a:b] for a, b in itertools.pairwise(bounds) if b > a]
            pool: Executor
            if backend == "processes":
                pool = ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"))
            else:
                pool = ThreadPoolExecutor(max_workers=workers)
            with pool:
                futures = [pool.submit(run_chunk, c, duration_s, log_every, monitor_every, self.chunk_robots)
                           for c in chunks]
                parts = [f.result() for f in futures]
        wall = _time.perf_counter() - wall0
        return BatchResult(self.specs, parts, log_every=log_every, dt_s=self.dt_s, duration_s=duration_s,
                           wall_time_s=wall, n_steps=round(duration_s / self.dt_s))


def run_batch(specs: Sequence[RobotSpec], duration_s: float, **kwargs: object) -> BatchResult:
    """One call: ``BatchSimulator(specs).run(duration_s, ...)`` (keywords go to :meth:`BatchSimulator.run`)."""
    return BatchSimulator(specs).run(duration_s, **kwargs)  # type: ignore[arg-type]

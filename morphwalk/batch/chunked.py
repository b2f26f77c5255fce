"""A big batch as a sequence of smaller :class:`BatchSimulator` calls, with a progress bar over them.

:meth:`BatchSimulator.run` returns when every robot is done, so a long batch shows nothing while it
runs. :func:`run_in_chunks` runs the robots a chunk at a time (each chunk still on all cores),
advances a :class:`~morphwalk.progress.Progress` bar after each, prints the job's size first when it
is big, and joins the chunks into one :class:`BatchResult` equal to a single call's (the robots are
independent, so cutting the batch changes nothing but the wall time: each chunk pays the start of its
worker processes, about 1.5 s, hence the chunks of at least :data:`MIN_CHUNK_ROBOT_STEPS` robot-steps).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from morphwalk import budget
from morphwalk.errors import ParameterError
from morphwalk.progress import Progress, print_job_size

from .result import BatchResult, _Part
from .simulator import BatchSimulator
from .spec import RobotSpec

#: Least work per chunk (robots × control steps): below it, starting the workers would dominate.
MIN_CHUNK_ROBOT_STEPS = 4_000_000

#: Most chunks a batch is cut into by default (enough for a smooth bar and a useful ETA).
MAX_CHUNKS = 20


def default_chunk_robots(robots: int, steps_per_robot: int) -> int:
    """Robots per chunk: at most :data:`MAX_CHUNKS` chunks, each of at least :data:`MIN_CHUNK_ROBOT_STEPS`."""
    by_count = math.ceil(robots / MAX_CHUNKS)
    by_work = math.ceil(MIN_CHUNK_ROBOT_STEPS / max(1, steps_per_robot))
    return max(1, min(robots, max(by_count, by_work)))


def merge_results(specs: Sequence[RobotSpec], results: Sequence[BatchResult]) -> BatchResult:
    """One :class:`BatchResult` from the results of consecutive chunks of ``specs`` (same duration and logs)."""
    if not results:
        raise ParameterError("merge_results needs at least one result")
    first = results[0]
    parts = [_Part(r.records, r.logs, r.n_logged, r.wall_time_s) for r in results]
    return BatchResult(specs, parts, log_every=first.log_every, dt_s=first.dt_s, duration_s=first.duration_s,
                       wall_time_s=sum(r.wall_time_s for r in results), n_steps=first.n_steps)


def run_in_chunks(specs: Sequence[RobotSpec], duration_s: float, *, chunk_robots: int | None = None,
                  workers: int | None = None, progress: bool = False, desc: str = "batch",
                  log_every: int | None = None, monitor_every: int = 0, show_size: bool | None = None) -> BatchResult:
    """Run ``specs`` for ``duration_s`` seconds a chunk at a time, with a progress bar over the robots.

    Args:
        specs: The robots.
        duration_s: Simulated time per robot [s].
        chunk_robots: Robots per :class:`BatchSimulator` call (default :func:`default_chunk_robots`).
        workers: Worker processes per call (default: every core).
        progress: Draw the bar on stderr.
        desc: Name of the job on the bar.
        log_every: As :meth:`BatchSimulator.run`.
        monitor_every: As :meth:`BatchSimulator.run`.
        show_size: Print the size of a big job first on stderr (``None``: when ``progress`` is on).

    Returns:
        The joined :class:`BatchResult` (the same as ``BatchSimulator(specs).run(...)``).
    """
    specs = list(specs)
    if not specs:
        raise ParameterError("run_in_chunks needs at least one RobotSpec")
    dt = specs[0].parameters.simulation.dt_s
    steps = budget.control_steps(duration_s, dt)
    size = chunk_robots if chunk_robots is not None else default_chunk_robots(len(specs), steps)
    if isinstance(size, bool) or not isinstance(size, int) or size < 1:
        raise ParameterError(f"chunk_robots = {size!r} must be a whole number >= 1")
    estimate = budget.batch_estimate(len(specs), duration_s, dt, log_every, what=desc).check()   # all held
    results: list[BatchResult] = []
    with Progress(len(specs), desc=desc, unit="robots", enabled=progress) as bar:
        if (progress if show_size is None else show_size) and estimate.big:
            print_job_size(f"{estimate.describe()}; {math.ceil(len(specs) / size)} chunks of {size} robots")
        for lo in range(0, len(specs), size):
            chunk = specs[lo: lo + size]
            results.append(BatchSimulator(chunk, workers=workers).run(duration_s, log_every=log_every,
                                                                      monitor_every=monitor_every))
            bar.update(len(chunk))
    return merge_results(specs, results)

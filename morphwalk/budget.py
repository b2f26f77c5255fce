"""Estimates before allocating: the memory and wall time a run, a batch, a push map or a sweep needs.

A run's logs are preallocated (one row per logged sample, :data:`morphwalk.results.CHANNELS`), so
their size is known from the parameters before anything is allocated:

    samples = control steps / log decimation + 1,   bytes = samples × bytes per sample

plus the events and footprints, which grow with the number of steps the robot takes. The check
(:func:`check_memory`) compares the estimate with the memory the machine has available
(``MemAvailable`` of ``/proc/meminfo``) and raises :class:`~morphwalk.errors.ResourceError` naming the
estimate, what is available and the option that lowers it; it runs where runs enter (the CLI
``run``, ``sweep`` and ``pushmap``, :meth:`Simulator.run`, :func:`simulate`, :meth:`BatchSimulator.run`).

Wall times are *rough* estimates from throughput constants measured on the project's 2-core machine
(:data:`SINGLE_STEPS_PER_S`, :data:`BATCH_ROBOT_STEPS_PER_S`); another machine, a busy one, or a run
that falls early changes them several-fold. They only say whether a job takes seconds, hours or days.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from morphwalk.errors import ResourceError

#: Single simulator throughput, control steps per wall second with logs (docs/performance.md measures
#: 1,983× real time at dt = 1 ms with the compiled engine; rounded down for a shared machine).
SINGLE_STEPS_PER_S = 1_000_000.0

#: Batch engine throughput on two cores, robot-steps per wall second (docs/performance.md: 2.8 M at
#: N = 10,000 on an idle machine; the default push map ran 27.9 M robot-steps in 31 s under load;
#: rounded down).
BATCH_ROBOT_STEPS_PER_S = 900_000.0

#: Extra memory per logged sample while a run directory is written from memory [B]: ``trajectory.csv``
#: and ``trajectory.parquet`` are written by :func:`morphwalk.streaming.write_trajectory` in blocks of
#: 65,536 rows, each block as one float table (tracemalloc peaks on a 60,000-sample result, one block:
#: 815 B per sample for ``save``, 723 B for the Parquet file; 981 and 1,125 B when the CSV was one string
#: and the Parquet file a DataFrame copy; benchmarks/bench_memory.py). Kept at 1,200 B as a margin.
SAVE_BYTES_PER_SAMPLE = 1_200

#: Events and footprints per simulated second while walking (lift-off, touch-down and a footprint for
#: about 2.4 steps/s at the default gains; a 20 s walk at 0.2 m/s makes 145, benchmarks/bench_memory.py).
ITEMS_PER_SIMULATED_S = 7.5

#: Python memory of one event or footprint [B], as the simulator and its result both hold them
#: (tracemalloc, the difference between a 200 s and a 20 s walk: 271 B per item since events and
#: footprints have slots; 432 B before; kept at 450 as a margin; benchmarks/bench_memory.py).
BYTES_PER_ITEM = 450

#: Batch engine state per robot without logs [B] (tracemalloc peak of 500 robots walking 2 s: 9.4 kB
#: each, events and footprints included; benchmarks/bench_memory.py).
BATCH_STATE_BYTES_PER_ROBOT = 8_000

#: Memory of one :class:`~morphwalk.batch.RobotSpec` with its push and command schedule [B] (rounded up).
SPEC_BYTES = 2_000

#: Memory per cell of a push map [B]: the fall flags and the survival arrays (a byte each), and the
#: int64 running product the summary takes over the Δv axis.
PUSHMAP_BYTES_PER_CELL = 10

#: Share of the available memory a job may plan to use: the rest is left to Python, numpy temporaries,
#: figures and the other programs of the machine.
USABLE_FRACTION = 0.8

#: Fallback when the available memory cannot be read [B] (``None``: do not check).
FALLBACK_AVAILABLE_BYTES: int | None = None

#: Estimates up to this size are not checked (no need to read /proc/meminfo for a short run) [B].
ALWAYS_FITS_BYTES = 64_000_000

#: ``morphwalk run`` streams the trajectory of a run longer than this to disk [s] (simulated; ``--stream``
#: forces it for any run). It is where the default log rate drops to 100 Hz (one hour): beyond it a run
#: held in memory needs gigabytes (a day at 100 Hz: 13.2 GB to hold and write), streamed a few hundred MB.
STREAM_ABOVE_S = 3600.0

#: Environment variable overriding the available memory [B] (for tests and for capping a job).
MEMORY_ENV = "MORPHWALK_MEMORY_LIMIT"


def log_bytes_per_sample() -> int:
    """Bytes of one logged sample over every channel of :data:`morphwalk.results.CHANNELS`."""
    from morphwalk.results import _DTYPES, CHANNELS

    return int(sum(ncols * np.dtype(_DTYPES.get(name, float)).itemsize for name, ncols in CHANNELS.items()))


def control_steps(duration_s: float, dt_s: float) -> int:
    """Control steps of a run: ``round(duration / dt)``."""
    return round(duration_s / dt_s)


def logged_samples(duration_s: float, dt_s: float, log_every: int = 1) -> int:
    """Samples a run logs: one every ``log_every`` control steps, plus the first."""
    return control_steps(duration_s, dt_s) // max(1, int(log_every)) + 1


def events_bytes(duration_s: float) -> int:
    """Events and footprints of a walk of ``duration_s`` simulated seconds [B] (an upper estimate)."""
    return int(math.ceil(duration_s * ITEMS_PER_SIMULATED_S) * BYTES_PER_ITEM)


@dataclass(frozen=True)
class Estimate:
    """What a job needs, estimated before it starts.

    Attributes:
        what: The job, e.g. ``"run 'straight'"``.
        robots: Robots simulated.
        simulated_s: Simulated time per robot [s].
        robot_steps: Control steps over all robots.
        memory_bytes: Memory the job allocates at once [B].
        wall_s: Rough wall time [s] (from the throughput constants of this module).
        lower_with: The options that lower the memory, for the error message.
    """

    what: str
    robots: int
    simulated_s: float
    robot_steps: int
    memory_bytes: int
    wall_s: float
    lower_with: str = ""

    def describe(self) -> str:
        """One line: robots, simulated seconds, estimated wall time and memory."""
        from morphwalk.progress import format_bytes, format_duration

        robots = f"{self.robots:,} robot{'s' if self.robots != 1 else ''}"
        return (f"{self.what}: {robots} × {self.simulated_s:g} s simulated ({self.robot_steps:,} control steps); "
                f"about {format_duration(self.wall_s)} wall time (rough), {format_bytes(self.memory_bytes)} memory")

    @property
    def big(self) -> bool:
        """Worth printing the size first: more than a few seconds of wall time or 100 MB."""
        return self.wall_s > 5.0 or self.memory_bytes > 100e6

    def check(self, available_bytes: int | None = None) -> Estimate:
        """Raise :class:`ResourceError` if the job does not fit (see :func:`check_memory`); returns ``self``."""
        check_memory(self.memory_bytes, self.what, self.lower_with, available_bytes)
        return self


def run_estimate(duration_s: float, dt_s: float, log_every: int = 1, *, log: bool = True,
                 streaming_rows: int | None = None, kept_rows: int = 0, saving: bool = False,
                 what: str = "run") -> Estimate:
    """One run of the single simulator.

    Args:
        duration_s: Simulated time [s].
        dt_s: Control period [s].
        log_every: Control steps per logged sample (the log decimation).
        log: ``False``: no logs (events and footprints only).
        streaming_rows: Rows held in memory at once when the logs are streamed to disk in chunks
            (``None``: the whole log is preallocated).
        kept_rows: Rows a streamed run keeps besides, for its figures (:data:`log_bytes_per_sample` each).
        saving: Add the peak of writing the run directory (:data:`SAVE_BYTES_PER_SAMPLE` per sample in
            memory), as ``morphwalk run`` does at the end.
        what: Name of the job in messages.

    Returns:
        The :class:`Estimate`.
    """
    steps = control_steps(duration_s, dt_s)
    samples = logged_samples(duration_s, dt_s, log_every) if log else 0
    if streaming_rows is not None:
        samples = min(samples, int(streaming_rows))
    per_sample = log_bytes_per_sample() + (SAVE_BYTES_PER_SAMPLE if saving else 0)
    memory = samples * per_sample + int(kept_rows) * log_bytes_per_sample() + events_bytes(duration_s)
    return Estimate(what, 1, float(duration_s), steps, int(memory), steps / SINGLE_STEPS_PER_S,
                    "outputs.log_rate_hz (scenarios) or parameters.simulation.log_every (a lower log rate), a shorter "
                    "duration_s or a larger parameters.simulation.dt_s")


def should_stream(duration_s: float, forced: bool = False, choice: bool | None = None) -> bool:
    """Whether ``morphwalk run`` streams the run's trajectory to disk: ``forced`` (``--stream``), else the
    scenario's ``outputs.stream`` ``choice``, else when longer than :data:`STREAM_ABOVE_S` simulated."""
    if forced:
        return True
    return bool(choice) if choice is not None else duration_s > STREAM_ABOVE_S


def streamed_run_estimate(duration_s: float, dt_s: float, log_every: int = 1, *, what: str = "run") -> Estimate:
    """A run of ``morphwalk run`` whose trajectory is streamed to disk (:class:`morphwalk.streaming.StreamingLog`).

    In memory at once: one engine chunk (:data:`morphwalk.simulator.CHUNK_STEPS` steps of samples), the
    rows gathered for one write (:data:`morphwalk.streaming.WRITE_ROWS`) and their joined copy, each
    with the cost of writing it (:data:`SAVE_BYTES_PER_SAMPLE`); the every-n-th samples kept for the
    figures (at most :data:`morphwalk.streaming.FIGURE_MAX_SAMPLES`); the events and footprints.

    Args:
        duration_s: Simulated time [s].
        dt_s: Control period [s].
        log_every: Control steps per logged sample.
        what: Name of the job in messages.

    Returns:
        The :class:`Estimate`.
    """
    from morphwalk.simulator import CHUNK_STEPS
    from morphwalk.streaming import WRITE_ROWS, figure_decimation

    samples = logged_samples(duration_s, dt_s, log_every)
    every = max(1, int(log_every))
    held = 2 * WRITE_ROWS + min(CHUNK_STEPS, control_steps(duration_s, dt_s)) // every + 1
    kept = -(-samples // figure_decimation(samples))
    return run_estimate(duration_s, dt_s, log_every, streaming_rows=held, kept_rows=min(kept, samples), saving=True,
                        what=what)


def batch_estimate(robots: int, duration_s: float, dt_s: float, log_every: int | None = None, *,
                   chunk_robots: int | None = None, what: str = "batch") -> Estimate:
    """A batch of robots (:class:`~morphwalk.batch.BatchSimulator`).

    Args:
        robots: Robots in the batch.
        duration_s: Simulated time per robot [s].
        dt_s: Control period [s].
        log_every: Control steps per logged sample (``None``: no logs).
        chunk_robots: Robots in memory at once (``None``: all).
        what: Name of the job in messages.

    Returns:
        The :class:`Estimate` (memory of the robots in memory at once; wall time of all of them).
    """
    steps = control_steps(duration_s, dt_s)
    at_once = robots if chunk_robots is None else min(robots, int(chunk_robots))
    per_robot = BATCH_STATE_BYTES_PER_ROBOT + events_bytes(duration_s)
    if log_every is not None:
        per_robot += logged_samples(duration_s, dt_s, log_every) * log_bytes_per_sample()
    return Estimate(what, int(robots), float(duration_s), int(robots) * steps, int(at_once * per_robot),
                    int(robots) * steps / BATCH_ROBOT_STEPS_PER_S,
                    "fewer robots per call, a larger log_every or log_every=None (no logs), or a shorter duration")


def pushmap_estimate(cells: int, duration_s: float, dt_s: float, *, chunk_size: int) -> Estimate:
    """A push map of ``cells`` robots run ``chunk_size`` at a time.

    A chunk's robots (their specs, state, events) and :data:`PUSHMAP_BYTES_PER_CELL` for the whole
    map are the memory that counts.

    Args:
        cells: Robots of the map (gaits × directions × Δv × phases).
        duration_s: Simulated time per robot [s].
        dt_s: Control period [s].
        chunk_size: Robots per chunk.

    Returns:
        The :class:`Estimate`.
    """
    base = batch_estimate(cells, duration_s, dt_s, None, chunk_robots=chunk_size, what="push map")
    memory = base.memory_bytes + min(cells, chunk_size) * SPEC_BYTES + cells * PUSHMAP_BYTES_PER_CELL
    return Estimate("push map", cells, base.simulated_s, base.robot_steps, int(memory), base.wall_s,
                    "--chunk-size (robots per chunk), fewer --phases, --directions or a larger --dv-step")


def sweep_estimate(runs: int, duration_s: float, dt_s: float, *, chunk_runs: int, workers: int,
                   full_metrics: bool) -> Estimate:
    """A sweep of ``runs`` runs, ``chunk_runs`` per task, ``workers`` tasks at once.

    Args:
        runs: Runs still to do.
        duration_s: Simulated time per run [s].
        dt_s: Control period [s].
        chunk_runs: Runs per task (one engine).
        workers: Tasks running at once.
        full_metrics: Every step is logged (for the logged metrics).

    Returns:
        The :class:`Estimate`.
    """
    at_once = min(runs, chunk_runs * max(1, workers))
    base = batch_estimate(runs, duration_s, dt_s, 1 if full_metrics else None, chunk_robots=at_once, what="sweep")
    return Estimate("sweep", runs, base.simulated_s, base.robot_steps, base.memory_bytes, base.wall_s,
                    "chunk_runs in the sweep file, --workers, full_metrics = false or a shorter duration_s")


def available_memory_bytes() -> int | None:
    """Memory available to a new job [B]: ``MORPHWALK_MEMORY_LIMIT``, else ``MemAvailable`` of
    ``/proc/meminfo``, else the free physical pages, else :data:`FALLBACK_AVAILABLE_BYTES`."""
    override = os.environ.get(MEMORY_ENV, "").strip()
    if override:
        try:
            return int(float(override))
        except ValueError:
            pass
    try:
        for line in Path("/proc/meminfo").read_text(encoding="ascii").splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):
        return FALLBACK_AVAILABLE_BYTES


def check_memory(estimate_bytes: float, what: str, lower_with: str, available_bytes: int | None = None) -> None:
    """Raise :class:`ResourceError` if ``estimate_bytes`` exceeds the usable share of the available memory.

    Args:
        estimate_bytes: What the job would allocate [B].
        what: The job, for the message.
        lower_with: The options that lower the estimate, for the message.
        available_bytes: Available memory [B] (default: :func:`available_memory_bytes`; unknown: no check).
    """
    from morphwalk.progress import format_bytes

    if available_bytes is None and estimate_bytes <= ALWAYS_FITS_BYTES and not os.environ.get(MEMORY_ENV):
        return
    available = available_memory_bytes() if available_bytes is None else available_bytes
    if available is None:
        return
    usable = USABLE_FRACTION * available
    if estimate_bytes > usable:
        raise ResourceError(
            f"{what} needs about {format_bytes(estimate_bytes)} of memory, more than the "
            f"{format_bytes(usable)} it may use ({USABLE_FRACTION:.0%} of the {format_bytes(available)} available); "
            f"lower it with {lower_with}",
            estimate_bytes=int(estimate_bytes), available_bytes=int(available))


def _valid_duration(duration_s: object) -> bool:
    return (isinstance(duration_s, (int, float)) and not isinstance(duration_s, bool)
            and math.isfinite(duration_s) and duration_s > 0)


def check_run(parameters: object, duration_s: float, *, log: bool = True, streaming_rows: int | None = None,
              what: str = "run") -> Estimate | None:
    """The one-line memory check of a single run (:meth:`Simulator.run`, :func:`simulate`).

    Args:
        parameters: The run's :class:`~morphwalk.parameters.Parameters`.
        duration_s: Simulated time [s] (already validated finite and > 0).
        log: Whether the run logs.
        streaming_rows: Rows in memory at once when the logs are streamed (``None``: preallocated).
        what: Name of the job in messages.

    Returns:
        The :class:`Estimate` after the check passed (``None`` for a duration the caller's validation
        rejects: not a finite number > 0).
    """
    if not _valid_duration(duration_s):
        return None
    sim = parameters.simulation  # type: ignore[attr-defined]
    return run_estimate(duration_s, sim.dt_s, sim.log_every, log=log, streaming_rows=streaming_rows,
                        what=what).check()


def check_batch(robots: int, duration_s: float, dt_s: float, log_every: int | None, *,
                chunk_robots: int | None = None) -> Estimate | None:
    """The one-line memory check of :meth:`BatchSimulator.run` (every robot's logs are held at the end)."""
    if not _valid_duration(duration_s):
        return None
    return batch_estimate(robots, duration_s, dt_s, log_every, chunk_robots=chunk_robots).check()

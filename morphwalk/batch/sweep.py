"""Parameter sweeps: a TOML file in, a tidy table out (one row per run with its metrics), resumable.

Schema (every key optional unless noted)::

    name = "gains"
    duration_s = 10.0              # simulated time per run [s] (default 10)
    sampling = "grid"              # "grid" (every combination) or "random" (``samples`` draws)
    samples = 50                   # random sampling only
    seed = 0                       # seed of the random draws
    repeats = 1                    # runs per point (repeat r gets ``commands.seed + r`` if swept)
    monitor_every = 10             # online invariant checks every this many steps (0: none)
    full_metrics = false           # log every step for SimulationResult.metrics (slower, more memory)
    scenario = "straight"          # base: a built-in scenario name or a scenario file (default: stand)

    [grid]                         # key = [values...]  (sampling = "grid")
    "controller.q_w" = [1.2, 1.5, 2.0]
    "command.speed" = [0.1, 0.2]

    [random]                       # key = [low, high] (uniform) or {choices = [...]}  (sampling = "random")
    "robot.mass_kg" = [4.0, 8.0]

Keys:

- ``<section>.<field>``: a parameter (sections ``controller``, ``robot``, ``limits``, ``simulation``);
- ``command.speed``, ``command.curvature``, ``command.yaw_rate``, ``command.lateral_speed``,
  ``command.step``: a constant command replacing the base commands (``command.stop_at_s`` adds a stop);
- ``commands.seed``: random commands inside the envelope (:func:`morphwalk.batch.robustness.sequence`);
- ``push.delta_v_m_s``, ``push.direction_deg``, ``push.start_s`` (default 2 s), ``push.duration_s``
  (default 0.1 s): one push added to the base pushes.

The table has a fixed column order: ``run_id, repeat, <swept keys>, <metrics>``. Rows are appended as
chunks of runs finish; running the same sweep into the same file again keeps the finished rows and
runs only the missing ones. With ``scheduler="tcp://host:8786"`` the chunks go to a Dask cluster.
"""

from __future__ import annotations

import csv
import itertools
import math
import os
import random
import time
import tomllib
from collections.abc import Iterable, Iterator, Mapping, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from morphwalk.commands import Command, CommandSchedule
from morphwalk.errors import MorphwalkError, ParameterError, ScenarioError
from morphwalk.parameters import Parameters
from morphwalk.pushes import Push

from .result import BatchResult
from .robustness import sequence
from .simulator import available_cores, run_chunk
from .spec import RobotSpec

SECTIONS = ("controller", "robot", "limits", "simulation")
COMMAND_KEYS = ("speed", "curvature", "yaw_rate", "lateral_speed", "step", "stop_at_s")
PUSH_KEYS = ("delta_v_m_s", "direction_deg", "start_s", "duration_s")
TOP_KEYS = ("name", "description", "duration_s", "sampling", "samples", "seed", "repeats", "monitor_every",
            "full_metrics", "scenario", "grid", "random", "chunk_runs")

#: Metric columns, in table order (``full_metrics`` adds the logged ones).
METRIC_COLUMNS = ("fell", "fall_time_s", "fall_reason", "simulated_s", "steps", "step_period_s", "step_length_m",
                  "max_zmp_outside_support_m", "feet_overlap_checks", "both_feet_lifted_checks", "monitor_checks")
FULL_METRIC_COLUMNS = ("distance_m", "mean_speed_m_s", "mean_speed_error", "lateral_error_rms_m",
                       "lateral_sway_rms_m")


class SweepError(MorphwalkError, ValueError):
    """A sweep file is malformed; the message names the key and what is wrong."""


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep.

    Attributes:
        name: Name of the sweep.
        duration_s: Simulated time per run [s].
        points: The parameter points, each ``{key: value}``.
        keys: The swept keys, in column order.
        repeats: Runs per point.
        monitor_every: Online invariant checks every this many steps.
        full_metrics: Log every step and report :meth:`SimulationResult.metrics`.
        scenario: The base scenario (name or file), or ``None`` for a standing robot.
        chunk_runs: Runs per task (one vectorised engine).
    """

    name: str
    duration_s: float
    points: tuple[dict[str, Any], ...]
    keys: tuple[str, ...]
    repeats: int = 1
    monitor_every: int = 10
    full_metrics: bool = False
    scenario: str | None = None
    chunk_runs: int = 64
    base_dir: str = field(default=".", compare=False)

    @property
    def n_runs(self) -> int:
        return len(self.points) * self.repeats

    @property
    def columns(self) -> list[str]:
        metrics = list(METRIC_COLUMNS) + (list(FULL_METRIC_COLUMNS) if self.full_metrics else [])
        return ["run_id", "repeat", *self.keys, *metrics]

    def tasks(self) -> Iterator[tuple[int, int, dict[str, Any]]]:
        """``(run_id, repeat, point)`` for every run."""
        run_id = 0
        for point in self.points:
            for r in range(self.repeats):
                yield run_id, r, point
                run_id += 1


def _check_key(key: str) -> None:
    head, _, tail = key.partition(".")
    if head in SECTIONS:
        known = Parameters().to_dict()[head]
        if tail not in known:
            raise SweepError(f"sweep key '{key}': unknown parameter; known in '{head}': {', '.join(sorted(known))}")
    elif head == "command":
        if tail not in COMMAND_KEYS:
            raise SweepError(f"sweep key '{key}': unknown; use command.{{{', '.join(COMMAND_KEYS)}}}")
    elif head == "commands":
        if tail != "seed":
            raise SweepError(f"sweep key '{key}': unknown; use commands.seed")
    elif head == "push":
        if tail not in PUSH_KEYS:
            raise SweepError(f"sweep key '{key}': unknown; use push.{{{', '.join(PUSH_KEYS)}}}")
    else:
        raise SweepError(f"sweep key '{key}': unknown group '{head}'; use one of "
                         f"{', '.join((*SECTIONS, 'command', 'commands', 'push'))}")


def _number(data: Mapping[str, Any], key: str, default: float, *, lo: float, integer: bool = False) -> Any:
    value = data.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < lo \
            or (integer and not float(value).is_integer()):
        kind = "a whole number" if integer else "a finite number"
        raise SweepError(f"sweep key '{key}' = {value!r}: must be {kind} >= {lo:g}")
    return int(value) if integer else float(value)


def parse_sweep(data: Mapping[str, Any], *, base_dir: str = ".") -> SweepSpec:
    """Validate a sweep table (the parsed TOML) into a :class:`SweepSpec`."""
    unknown = set(data) - set(TOP_KEYS)
    if unknown:
        raise SweepError(f"unknown sweep key(s) {sorted(unknown)}; known: {', '.join(TOP_KEYS)}")
    sampling = data.get("sampling", "grid")
    if sampling not in ("grid", "random"):
        raise SweepError(f"sweep key 'sampling' = {sampling!r}: must be 'grid' or 'random'")
    table = data.get(sampling, {})
    if not isinstance(table, Mapping) or not table:
        raise SweepError(f"sampling = '{sampling}' needs a non-empty [{sampling}] table of keys to sweep")
    other = "random" if sampling == "grid" else "grid"
    if other in data:
        raise SweepError(f"sampling = '{sampling}' but the file has a [{other}] table; keep one")
    keys = tuple(table)
    for key in keys:
        _check_key(key)
    points: list[dict[str, Any]] = []
    if sampling == "grid":
        values = []
        for key in keys:
            v = table[key]
            if not isinstance(v, list) or not v:
                raise SweepError(f"grid key '{key}' = {v!r}: must be a non-empty list of values")
            values.append(v)
        points = [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*values)]
    else:
        n = _number(data, "samples", 10, lo=1, integer=True)
        rng = random.Random(_number(data, "seed", 0, lo=-math.inf, integer=True))
        draws: dict[str, list[Any]] = {}
        for key in keys:
            spec = table[key]
            choices = spec.get("choices") if isinstance(spec, Mapping) else None
            if isinstance(choices, list) and choices:
                draws[key] = [rng.choice(choices) for _ in range(n)]
            elif isinstance(spec, list) and len(spec) == 2 and all(isinstance(x, (int, float)) for x in spec) \
                    and spec[0] <= spec[1]:
                draws[key] = [rng.uniform(float(spec[0]), float(spec[1])) for _ in range(n)]
            else:
                raise SweepError(f"random key '{key}' = {spec!r}: must be [low, high] or {{choices = [...]}}")
        points = [{k: draws[k][i] for k in keys} for i in range(n)]
    scenario = data.get("scenario")
    if scenario is not None and not isinstance(scenario, str):
        raise SweepError(f"sweep key 'scenario' = {scenario!r}: must be a scenario name or file")
    spec = SweepSpec(name=str(data.get("name", "sweep")), duration_s=_number(data, "duration_s", 10.0, lo=0.001),
                     points=tuple(points), keys=keys, repeats=_number(data, "repeats", 1, lo=1, integer=True),
                     monitor_every=_number(data, "monitor_every", 10, lo=0, integer=True),
                     full_metrics=bool(data.get("full_metrics", False)), scenario=scenario,
                     chunk_runs=_number(data, "chunk_runs", 64, lo=1, integer=True), base_dir=base_dir)
    for _, r, point in itertools.islice(spec.tasks(), 0, None, max(1, spec.repeats)):
        build_spec(spec, point, r)          # every point must build: fail before running anything
    return spec


def load_sweep(source: str | Path | Mapping[str, Any] | SweepSpec) -> SweepSpec:
    """A :class:`SweepSpec` from a TOML file, a parsed table or a spec."""
    if isinstance(source, SweepSpec):
        return source
    if isinstance(source, Mapping):
        return parse_sweep(source)
    path = Path(source)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise SweepError(f"{path}: cannot read the sweep file ({exc.strerror})") from exc
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"{path}: not valid TOML ({exc})") from exc
    data.setdefault("name", path.stem)
    return parse_sweep(data, base_dir=str(path.parent))


_BASES: dict[tuple[str, str], tuple[Parameters, CommandSchedule, Any, tuple[Push, ...], Any]] = {}


def _base(spec: SweepSpec) -> tuple[Parameters, CommandSchedule, Any, tuple[Push, ...], Any]:
    """The base scenario's inputs (loaded once per process; a batch only reads the path)."""
    if spec.scenario is None:
        return Parameters(), CommandSchedule([(0.0, Command())]), None, (), None
    key = (spec.scenario, spec.base_dir)
    if key not in _BASES:
        _BASES[key] = _load_base(spec)
    return _BASES[key]


def _load_base(spec: SweepSpec) -> tuple[Parameters, CommandSchedule, Any, tuple[Push, ...], Any]:
    if spec.scenario is None:
        return Parameters(), CommandSchedule([(0.0, Command())]), None, (), None
    from morphwalk.scenarios.loader import builtin_names, load_scenario

    source: str | Path = spec.scenario
    if spec.scenario not in builtin_names():
        candidate = Path(spec.base_dir) / spec.scenario
        source = candidate if candidate.exists() else Path(spec.scenario)
    try:
        sc = load_scenario(source)
    except ScenarioError as exc:
        raise SweepError(f"sweep key 'scenario' = {spec.scenario!r}: {exc}") from exc
    return sc.parameters, sc.commands, sc.build_path(), tuple(sc.pushes), sc.initial_pose


def build_spec(spec: SweepSpec, point: Mapping[str, Any], repeat: int) -> RobotSpec:
    """The :class:`RobotSpec` of one run."""
    params, commands, path, pushes, pose = _base(spec)
    overrides = {k: v for k, v in point.items() if k.partition(".")[0] in SECTIONS}
    try:
        if overrides:
            params = params.with_overrides(overrides)
        cmd = {k.partition(".")[2]: v for k, v in point.items() if k.startswith("command.")}
        if "commands.seed" in point:
            commands = sequence(int(point["commands.seed"]) + repeat, spec.duration_s)
        if cmd:
            stop = cmd.pop("stop_at_s", None)
            entries = [(0.0, Command(**cmd))]
            if stop is not None:
                entries.append((float(stop), Command.stop()))
            commands = CommandSchedule(entries)
        push = {k.partition(".")[2]: v for k, v in point.items() if k.startswith("push.")}
        if push and float(push.get("delta_v_m_s", 0.0)) != 0.0:
            pushes = (*pushes, Push.from_velocity_change(
                float(push.get("start_s", 2.0)), float(push["delta_v_m_s"]),
                math.radians(float(push.get("direction_deg", 0.0))), params.robot.mass_kg,
                float(push.get("duration_s", 0.1))))
    except MorphwalkError as exc:
        raise SweepError(f"sweep point {dict(point)}: {exc}") from exc
    label = " ".join(f"{k}={v}" for k, v in point.items())
    return RobotSpec(parameters=params, commands=commands, path=path, pushes=pushes, initial_pose=pose, label=label)


def run_tasks(spec: SweepSpec, tasks: Sequence[tuple[int, int, dict[str, Any]]]) -> list[dict[str, Any]]:
    """Run some of a sweep's runs in this process (one vectorised engine); their table rows."""
    specs = [build_spec(spec, point, r) for _, r, point in tasks]
    log_every = 1 if spec.full_metrics else None
    part = run_chunk(specs, spec.duration_s, log_every, spec.monitor_every)
    dt_s = specs[0].parameters.simulation.dt_s
    result = BatchResult(specs, [part], log_every=log_every, dt_s=dt_s, duration_s=spec.duration_s,
                         wall_time_s=part.wall_time_s, n_steps=round(spec.duration_s / dt_s))
    rows = []
    for i, (run_id, r, point) in enumerate(tasks):
        metrics = result.metrics(i)
        row = {"run_id": run_id, "repeat": r, **point}
        row.update({c: metrics.get(c) for c in spec.columns if c not in row})
        rows.append(row)
    return rows


def _read_rows(path: Path, columns: list[str]) -> list[dict[str, str]]:
    """Finished rows of a previous run of the sweep (a torn last line is dropped)."""
    if not path.exists():
        return []
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None:
            return []
        if header != columns:
            raise SweepError(f"{path}: its columns {header} are not this sweep's {columns}; write to another file")
        rows = [dict(zip(header, line, strict=True)) for line in reader if len(line) == len(header)]
    return rows


def _format(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


@dataclass
class SweepResult:
    """Outcome of :func:`run_sweep`.

    Attributes:
        spec: The sweep.
        csv_path: The table (CSV, always written).
        parquet_path: The same table as Parquet (``None`` without pyarrow).
        rows: All rows (as read back from the CSV, values as strings).
        ran: Runs done by this call (the others were already in the table).
        wall_time_s: Wall time of this call [s].
    """

    spec: SweepSpec
    csv_path: Path
    parquet_path: Path | None
    rows: list[dict[str, str]]
    ran: int
    wall_time_s: float

    def __repr__(self) -> str:
        return (f"SweepResult({self.spec.name!r}: {len(self.rows)}/{self.spec.n_runs} rows in {self.csv_path}, "
                f"ran {self.ran} in {self.wall_time_s:.1f} s)")


def _chunks(items: list[Any], size: int) -> Iterable[list[Any]]:
    for lo in range(0, len(items), size):
        yield items[lo: lo + size]


def sweep_estimate(spec: SweepSpec, runs: int, workers: int) -> Any:
    """The :class:`morphwalk.budget.Estimate` of ``runs`` runs of ``spec`` (the smallest swept control period)."""
    from morphwalk import budget

    dt = _base(spec)[0].simulation.dt_s
    swept = [float(p["simulation.dt_s"]) for p in spec.points if "simulation.dt_s" in p]
    dt = min([dt, *swept])
    chunk = 8 if spec.full_metrics else spec.chunk_runs
    return budget.sweep_estimate(runs, spec.duration_s, dt, chunk_runs=chunk, workers=workers,
                                 full_metrics=spec.full_metrics)


def run_sweep(path_or_spec: str | Path | Mapping[str, Any] | SweepSpec, out_path: str | Path, *,
              scheduler: str | None = None, workers: int | None = None, progress: bool = False,
              show_size: bool | None = None) -> SweepResult:
    """Run a sweep into a tidy table, resuming from what ``out_path`` already holds.

    Args:
        path_or_spec: A sweep TOML file, its parsed table, or a :class:`SweepSpec`.
        out_path: The table: ``.csv`` (written as it goes) and, with pyarrow installed, a
            ``.parquet`` beside it (written at the end); a ``.parquet`` path gets its ``.csv`` beside it.
        scheduler: ``None`` runs here (spawned processes); ``"tcp://host:8786"`` sends the chunks to
            that Dask scheduler (needs ``pip install "dask[distributed]"``).
        workers: Local worker processes (default: every core). Ignored with a scheduler.
        progress: Draw a bar over the runs on stderr.
        show_size: Print the size of a big sweep first on stderr (``None``: when ``progress`` is on).

    Returns:
        The :class:`SweepResult`.

    Raises:
        ResourceError: The runs in memory at once would not fit (checked before any run starts).
    """
    from morphwalk.progress import Progress, print_job_size

    spec = load_sweep(path_or_spec)
    out = Path(out_path)
    csv_path = out.with_suffix(".csv")
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    columns = spec.columns
    done_rows = _read_rows(csv_path, columns)
    done = {int(r["run_id"]) for r in done_rows}
    # rewrite the finished rows cleanly (drops a torn last line), then append as chunks finish
    tmp = csv_path.with_name(f".{csv_path.name}.tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(columns)
        for r in done_rows:
            writer.writerow([r[c] for c in columns])
    os.replace(tmp, csv_path)
    todo = [t for t in spec.tasks() if t[0] not in done]
    estimate = sweep_estimate(spec, len(todo), 1 if scheduler else (workers or available_cores())).check()
    chunk = max(1, min(spec.chunk_runs, math.ceil(len(todo) / max(1, (workers or available_cores())))))
    if spec.full_metrics:
        chunk = min(chunk, 8)
    wall0 = time.perf_counter()
    ran = 0
    bar = Progress(len(todo), desc=spec.name, unit="runs", enabled=progress)
    if (progress if show_size is None else show_size) and todo and estimate.big:
        print_job_size(f"{estimate.describe()}; {len(done)} of {spec.n_runs} runs already in {csv_path}")
    with bar, open(csv_path, "a", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)

        def write(rows: list[dict[str, Any]]) -> None:
            nonlocal ran
            for row in rows:
                writer.writerow([_format(row.get(c)) for c in columns])
            fh.flush()
            os.fsync(fh.fileno())
            ran += len(rows)
            bar.update(len(rows))

        if todo:
            groups = list(_chunks(todo, chunk))
            if scheduler is not None:
                _run_dask(spec, groups, scheduler, write)
            elif (workers or available_cores()) == 1 or len(groups) == 1:
                for g in groups:
                    write(run_tasks(spec, g))
            else:
                with ProcessPoolExecutor(max_workers=workers or available_cores(),
                                         mp_context=get_context("spawn")) as pool:
                    futures: list[Future[list[dict[str, Any]]]] = [pool.submit(run_tasks, spec, g) for g in groups]
                    for f in as_completed(futures):
                        write(f.result())
    rows = sorted(_read_rows(csv_path, columns), key=lambda r: int(r["run_id"]))
    parquet = _write_parquet(rows, columns, out.with_suffix(".parquet"))
    return SweepResult(spec, csv_path, parquet, rows, ran, time.perf_counter() - wall0)


def _run_dask(spec: SweepSpec, groups: list[list[Any]], scheduler: str, write: Any) -> None:
    try:
        from distributed import Client
        from distributed import as_completed as dask_as_completed
    except ImportError as exc:
        from morphwalk.errors import MissingExtraError

        raise MissingExtraError('a Dask scheduler needs dask.distributed: pip install "morphwalk[dask]"') from exc
    if not isinstance(scheduler, str) or "://" not in scheduler:
        raise ParameterError(f"scheduler = {scheduler!r} must be an address like 'tcp://host:8786'")
    with Client(scheduler) as client:
        futures = [client.submit(run_tasks, spec, g, pure=False) for g in groups]
        for f in dask_as_completed(futures):
            write(f.result())


def _write_parquet(rows: list[dict[str, str]], columns: list[str], path: Path) -> Path | None:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None

    def convert(value: str) -> Any:
        if value == "":
            return None
        if value in ("True", "False"):
            return value == "True"
        try:
            return int(value)
        except ValueError:
            pass
        try:
            return float(value)
        except ValueError:
            return value

    data = {c: [convert(r[c]) for r in rows] for c in columns}
    pq.write_table(pa.table(data), path)
    return path

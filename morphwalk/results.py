"""Results of a simulation: preallocated logs, events, footprints, summary metrics, save/load."""

from __future__ import annotations

import contextlib
import itertools
import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from morphwalk.errors import MorphwalkError, require_extra
from morphwalk.parameters import Parameters

DOUBLE_SUPPORT, LEFT_SUPPORT, RIGHT_SUPPORT = 0, 1, 2
SUPPORT_NAMES = {DOUBLE_SUPPORT: "double", LEFT_SUPPORT: "left", RIGHT_SUPPORT: "right"}
COMMAND_COLUMNS = ("speed", "curvature", "yaw_rate", "lateral_speed")
STATE_COLUMNS = ("delta_u", "delta_w", "v_u", "v_w")

#: Logged channels: name -> number of columns (1 = a vector of length N).
CHANNELS: dict[str, int] = {
    "time_s": 1,
    "com_position_in_world": 2,
    "com_velocity_in_world": 2,
    "zmp_desired_in_world": 2,
    "zmp_in_world": 2,
    "left_foot_pose_in_world": 3,
    "right_foot_pose_in_world": 3,
    "left_foot_height_m": 1,
    "right_foot_height_m": 1,
    "left_contact": 1,
    "right_contact": 1,
    "support_phase": 1,
    "zmp_phase": 1,
    "reference_pose_in_world": 3,
    "reference_curvature_1_m": 1,
    "command_raw": 4,
    "command_applied": 4,
    "state_in_moving_frame": 4,
    "rho": 1,
    "push_force_in_world": 2,
}
_DTYPES = {"left_contact": bool, "right_contact": bool, "support_phase": np.int8}
_CSV_SUFFIX = {2: ("x", "y"), 3: ("x", "y", "yaw"), 4: COMMAND_COLUMNS}


def _csv_columns(name: str, ncols: int) -> list[str]:
    if ncols == 1:
        return [name]
    if name == "state_in_moving_frame":
        return [f"{name}.{c}" for c in STATE_COLUMNS]
    if name == "reference_pose_in_world":
        return [f"{name}.{c}" for c in ("x", "y", "heading")]
    return [f"{name}.{c}" for c in _CSV_SUFFIX[ncols]]


def csv_columns() -> list[str]:
    """The trajectory columns, in the order of ``trajectory.csv``."""
    cols: list[str] = []
    for name, ncols in CHANNELS.items():
        cols += _csv_columns(name, ncols)
    return cols


@dataclass(slots=True)
class Event:
    """Something that happened at one instant: lift-off, touch-down, push, stop, walk, stand, fall."""

    time_s: float
    kind: str
    foot: str | None = None
    data: dict[str, Any] = field(default_factory=dict)


@dataclass(slots=True)
class Footprint:
    """Where a sole stood: the initial stance and every touch-down."""

    time_s: float
    side: str
    x: float
    y: float
    yaw: float


@contextlib.contextmanager
def atomic_text_file(path: Path) -> Iterator[TextIO]:
    """A text file opened for writing that appears at ``path`` whole or not at all (a temporary file
    in the same folder, renamed when the ``with`` block ends; removed if it raises)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            yield fh
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)                 # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    """Write a text file atomically (temp file in the same folder, then rename)."""
    with atomic_text_file(path) as fh:
        fh.write(text)


def speed_along_heading(velocity_in_world: np.ndarray, heading_rad: np.ndarray) -> np.ndarray:
    """Velocity ``(N, 2)`` [m/s] (ΣW) projected on a heading ``(N,)`` [rad]: ``vx cos h + vy sin h`` [m/s]."""
    return velocity_in_world[:, 0] * np.cos(heading_rad) + velocity_in_world[:, 1] * np.sin(heading_rad)


def cycle_window(parameters: Parameters, sample_period_s: float) -> int:
    """Samples in one lateral period 2π/(ζ√q_w) at ``sample_period_s`` [s] (the moving-average window)."""
    return max(1, round(parameters.controller.lateral_period_s / sample_period_s))


class LogMetrics:
    """The summary figures that need every logged sample, accumulated chunk by chunk.

    :meth:`SimulationResult.metrics` feeds it the whole log as one chunk; a streamed run feeds it each
    chunk as it is written, so its figures are those of every logged sample without holding the log.
    Fed in several chunks the sums are taken per chunk and added, so the figures can differ from the
    one-chunk ones by rounding (a relative 1e-12 or so); the cycle average runs across chunk
    boundaries (the last ``window − 1`` samples are carried over).

    Args:
        parameters: The run's parameters (the lateral period of the cycle average).
        settle_s: Tracking figures start after this simulated time [s].
    """

    #: The channels :meth:`add` reads.
    CHANNELS = ("time_s", "com_velocity_in_world", "reference_pose_in_world", "rho", "command_applied",
                "state_in_moving_frame")

    def __init__(self, parameters: Parameters, settle_s: float = 2.0) -> None:
        self.parameters = parameters
        self.settle_s = float(settle_s)
        self.samples = 0
        self._first_times: list[float] = []
        self._window = 0
        self._speed_sum = 0.0
        self._walking = 0
        self._walking_speed_sum = 0.0
        self._walking_command_sum = 0.0
        self._walking_error_sum = 0.0
        self._lateral = 0
        self._lateral_sq_sum = 0.0
        self._lateral_head = np.zeros(0)          # the first `window` lateral samples (a short run's mean)
        self._lateral_tail = np.zeros(0)          # the last `window - 1` (the cycle average across chunks)
        self._average_sq_sum = 0.0
        self._averages = 0

    def add(self, chunk: Mapping[str, np.ndarray]) -> None:
        """Take the next rows of the log (``{channel: rows}``, at least :attr:`CHANNELS`)."""
        time_s = np.asarray(chunk["time_s"], dtype=float)
        n = len(time_s)
        if n == 0:
            return
        first = self._first_times + [float(t) for t in time_s[: max(0, 2 - len(self._first_times))]]
        window = self._window
        if len(first) >= 2 and window == 0:
            window = cycle_window(self.parameters, first[1] - first[0])
        v_along = speed_along_heading(np.asarray(chunk["com_velocity_in_world"], dtype=float),
                                      np.asarray(chunk["reference_pose_in_world"], dtype=float)[:, 2])
        settled = time_s >= self.settle_s
        walking = (np.asarray(chunk["rho"]) > 0.5) & settled
        cmd = np.asarray(chunk["command_applied"], dtype=float)[:, 0]
        lateral = -np.asarray(chunk["state_in_moving_frame"], dtype=float)[:, 1][settled]
        head, tail = self._lateral_head, self._lateral_tail
        average_sq, averages = 0.0, 0
        if len(lateral):
            if len(head) < max(window, 2):
                head = np.concatenate([head, lateral[: max(window, 2) - len(head)]])
            if window:
                signal = np.concatenate([tail, lateral]) if len(tail) else lateral
                if len(signal) >= window:
                    average = np.convolve(signal, np.ones(window) / window, mode="valid")
                    average_sq, averages = float(np.sum(average ** 2)), len(average)
                tail = signal[max(0, len(signal) - (window - 1)):].copy() if window > 1 else np.zeros(0)
            else:                                  # the window is known from the second sample on
                tail = np.concatenate([tail, lateral])
        # every figure computed: update the state at once (a chunk counts whole or not at all)
        self._first_times, self._window = first, window
        self._speed_sum += float(np.sum(v_along))
        self._walking += int(np.count_nonzero(walking))
        self._walking_speed_sum += float(np.sum(v_along[walking]))
        self._walking_command_sum += float(np.sum(cmd[walking]))
        self._walking_error_sum += float(np.sum(v_along[walking] - cmd[walking]))
        self._lateral += len(lateral)
        self._lateral_sq_sum += float(np.sum(lateral ** 2))
        self._lateral_head, self._lateral_tail = head, tail
        self._average_sq_sum += average_sq
        self._averages += averages
        self.samples += n

    def result(self) -> dict[str, Any]:
        """The figures: ``distance_m``, ``mean_speed_m_s``, ``mean_commanded_speed_m_s``, ``mean_speed_error``,
        ``lateral_error_rms_m`` (of the cycle average), ``lateral_sway_rms_m`` (``None`` where undefined)."""
        out: dict[str, Any] = {}
        if self.samples < 2:
            return {"distance_m": 0.0, "mean_speed_error": None, "lateral_error_rms_m": None}
        dt = self._first_times[1] - self._first_times[0]
        out["distance_m"] = float(self._speed_sum * dt)
        if self._walking:
            out["mean_speed_m_s"] = float(self._walking_speed_sum / self._walking)
            out["mean_commanded_speed_m_s"] = float(self._walking_command_sum / self._walking)
            out["mean_speed_error"] = float(self._walking_error_sum / self._walking)
        else:
            out["mean_speed_m_s"] = out["mean_commanded_speed_m_s"] = out["mean_speed_error"] = None
        if self._lateral > 1:
            if self._window >= self._lateral:      # shorter than one period: the mean over all of it
                mean = np.mean(self._lateral_head)
                out["lateral_error_rms_m"] = float(np.sqrt(np.mean(np.full(self._lateral, mean) ** 2)))
            else:
                out["lateral_error_rms_m"] = float(np.sqrt(self._average_sq_sum / self._averages))
            out["lateral_sway_rms_m"] = float(np.sqrt(self._lateral_sq_sum / self._lateral))
        else:
            out["lateral_error_rms_m"] = out["lateral_sway_rms_m"] = None
        return out


def _write_events_json(path: Path, events: Sequence[Event], rest: dict[str, Any]) -> None:
    """``{"events": [...], **rest}`` as ``json.dumps(..., indent=1)`` writes it, one event at a time
    (a day's walk has hundreds of thousands: no list of dicts and no whole-file string in memory),
    atomically (:func:`atomic_text_file`)."""
    with atomic_text_file(path) as fh:
        fh.write('{\n "events": [')
        for k, e in enumerate(events):
            text = json.dumps(asdict(e), indent=1, default=float).replace("\n", "\n  ")
            fh.write(("," if k else "") + "\n  " + text)
        fh.write("\n ]" if events else "]")
        for key, value in rest.items():
            text = json.dumps(value, indent=1, default=float).replace("\n", "\n ")
            fh.write(f",\n {json.dumps(key)}: {text}")
        fh.write("\n}")


class SimulationResult:
    """Logs of one run, with events, footprints and summary metrics.

    Every channel of :data:`CHANNELS` is an attribute holding an array of N samples.
    """

    def __init__(self, parameters: Parameters, capacity: int) -> None:
        self.parameters = parameters
        self._capacity = capacity
        self.n = 0
        for name, ncols in CHANNELS.items():
            shape = (capacity,) if ncols == 1 else (capacity, ncols)
            setattr(self, name, np.zeros(shape, dtype=_DTYPES.get(name, float)))
        self.events: list[Event] = []
        self.footprints: list[Footprint] = []
        self.fell = False
        self.fall_time_s: float | None = None
        self.fall_reason: str | None = None
        self.interrupted = False
        self.wall_time_s = 0.0
        self.simulated_s: float | None = None      # simulated time of the run [s] (steps × dt)
        self.path_points: tuple[list[float], list[float]] | None = None

    def __repr__(self) -> str:
        state = f"fell at {self.fall_time_s:.2f} s" if self.fell else "no fall"
        return (f"SimulationResult({self.n} samples, {self.duration_s:.2f} s, {self.steps} steps, {state})")

    # -- shape ---------------------------------------------------------------------------------
    def _truncate(self) -> None:
        for name in CHANNELS:
            setattr(self, name, getattr(self, name)[: self.n])
        self._capacity = self.n

    @property
    def duration_s(self) -> float:
        return float(self.time_s[self.n - 1]) if self.n else 0.0

    @property
    def steps(self) -> int:
        return sum(1 for e in self.events if e.kind == "touch-down")

    def events_of(self, kind: str) -> list[Event]:
        return [e for e in self.events if e.kind == kind]

    # -- derived signals -----------------------------------------------------------------------
    def speed_along_path(self) -> np.ndarray:
        """COM velocity projected on the reference heading [m/s]."""
        return speed_along_heading(self.com_velocity_in_world, self.reference_pose_in_world[:, 2])

    def lateral_offset_m(self) -> np.ndarray:
        """Lateral offset of the COM from the path, ``−Δw`` [m] (> 0: COM left of the path)."""
        return -self.state_in_moving_frame[:, 1]

    def cycle_average(self, signal: np.ndarray) -> np.ndarray:
        """Moving average over one lateral period 2π/(ζ√q_w) (removes the designed sway)."""
        dt = float(self.time_s[1] - self.time_s[0]) if self.n > 1 else 1.0
        window = cycle_window(self.parameters, dt)
        if window >= len(signal):
            return np.full_like(signal, np.mean(signal) if len(signal) else np.nan)
        kernel = np.ones(window) / window
        return np.convolve(signal, kernel, mode="valid")

    def metrics(self, settle_s: float = 2.0, logs: LogMetrics | None = None) -> dict[str, Any]:
        """Summary figures of the run (after ``settle_s`` seconds for tracking figures).

        Args:
            settle_s: Tracking figures start after this simulated time [s].
            logs: The figures of the logs accumulated elsewhere (a streamed run, whose logs are on
                disk: :class:`LogMetrics` fed chunk by chunk); ``None``: from this result's logs.
        """
        out: dict[str, Any] = {"fell": self.fell, "fall_time_s": self.fall_time_s, "fall_reason": self.fall_reason,
                               "simulated_s": self.simulated_s if self.simulated_s is not None else self.duration_s,
                               "wall_time_s": self.wall_time_s,
                               "interrupted": self.interrupted}
        if logs is None:
            logs = LogMetrics(self.parameters, settle_s)
            logs.add({name: getattr(self, name)[: self.n] for name in LogMetrics.CHANNELS})
        if logs.samples < 2:
            out.update(distance_m=0.0, mean_speed_error=None, lateral_error_rms_m=None, steps=0,
                       step_period_s=None, step_length_m=None)
            return out
        out.update(logs.result())
        touch = self.events_of("touch-down")
        out["steps"] = len(touch)
        if len(touch) >= 2:
            times = np.array([e.time_s for e in touch])
            out["step_period_s"] = float(np.mean(np.diff(times)))
        else:
            out["step_period_s"] = None
        prints = self.footprints
        lengths = []
        for a, b in itertools.pairwise(prints):
            if a.side != b.side and b.time_s > 0:
                h = math.atan2(math.sin(a.yaw) + math.sin(b.yaw), math.cos(a.yaw) + math.cos(b.yaw))
                lengths.append(abs((b.x - a.x) * math.cos(h) + (b.y - a.y) * math.sin(h)))
        out["step_length_m"] = float(np.mean(lengths)) if lengths else None
        out["max_zmp_outside_support_m"] = None
        return out

    # -- persistence ---------------------------------------------------------------------------
    def csv_header(self) -> list[str]:
        return csv_columns()

    def table(self) -> np.ndarray:
        """All channels side by side as an (N, C) float array (columns as :meth:`csv_header`)."""
        parts = []
        for name, ncols in CHANNELS.items():
            arr = np.asarray(getattr(self, name)[: self.n], dtype=float)
            parts.append(arr.reshape(self.n, ncols))
        return np.hstack(parts) if parts else np.zeros((0, 0))

    def to_csv_text(self) -> str:
        import io

        buf = io.StringIO()
        buf.write(",".join(self.csv_header()) + "\n")
        np.savetxt(buf, self.table(), delimiter=",", fmt="%.17g")
        return buf.getvalue()

    def to_dataframe(self) -> Any:
        """The logs as a pandas DataFrame (needs pandas: ``pip install "morphwalk[data]"``)."""
        pd = require_extra("pandas", "data")
        return pd.DataFrame(self.table(), columns=self.csv_header())

    def save(self, directory: str | Path) -> list[Path]:
        """Write ``trajectory.csv``, ``events.json`` and ``footprints.csv`` (atomically) into ``directory``."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        from morphwalk.streaming import write_trajectory  # the streamed run's writer: one CSV format

        p = write_trajectory(self, out / "trajectory.csv")
        return [p, *self.save_events(out)]

    def save_events(self, directory: str | Path) -> list[Path]:
        """Write ``events.json`` and ``footprints.csv`` (atomically) into ``directory``: what :meth:`save`
        writes besides the trajectory (a streamed run writes its trajectory as it runs)."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        written = []
        p = out / "events.json"
        _write_events_json(p, self.events, {
            "fell": self.fell, "fall_time_s": self.fall_time_s, "fall_reason": self.fall_reason,
            "interrupted": self.interrupted, "wall_time_s": self.wall_time_s, "simulated_s": self.simulated_s,
            "parameters": self.parameters.to_dict(),
        })
        written.append(p)
        p = out / "footprints.csv"
        lines = ["time_s,side,x,y,yaw"] + [f"{f.time_s!r},{f.side},{f.x!r},{f.y!r},{f.yaw!r}" for f in self.footprints]
        atomic_write_text(p, "\n".join(lines) + "\n")
        written.append(p)
        return written

    @classmethod
    def load(cls, directory: str | Path) -> SimulationResult:
        """Read back what :meth:`save` wrote."""
        d = Path(directory)
        try:
            meta = json.loads((d / "events.json").read_text(encoding="utf-8"))
            with open(d / "trajectory.csv", encoding="utf-8") as fh:
                header = fh.readline().strip().split(",")
            data = np.loadtxt(d / "trajectory.csv", delimiter=",", skiprows=1, ndmin=2)
            prints = (d / "footprints.csv").read_text(encoding="utf-8").strip().splitlines()[1:]
        except (OSError, ValueError) as exc:
            raise MorphwalkError(f"{d}: not a readable morphwalk run directory ({exc})") from exc
        res = cls(Parameters.from_dict(meta["parameters"]), len(data))
        res.n = len(data)
        col = 0
        for name, ncols in CHANNELS.items():
            expected = _csv_columns(name, ncols)
            if header[col: col + ncols] != expected:
                raise MorphwalkError(f"{d}/trajectory.csv: expected columns {expected} at {col}")
            block = data[:, col: col + ncols]
            arr = block[:, 0] if ncols == 1 else block
            setattr(res, name, arr.astype(_DTYPES.get(name, float)))
            col += ncols
        res.events = [Event(**e) for e in meta["events"]]
        res.fell, res.fall_time_s, res.fall_reason = meta["fell"], meta["fall_time_s"], meta["fall_reason"]
        res.interrupted = meta.get("interrupted", False)
        res.wall_time_s = meta.get("wall_time_s", 0.0)
        res.simulated_s = meta.get("simulated_s")
        for line in prints:
            t, side, x, y, yaw = line.split(",")
            res.footprints.append(Footprint(float(t), side, float(x), float(y), float(yaw)))
        return res

"""Logs streamed to disk in chunks, so a run's memory does not grow with its duration.

A long run hands its logs over in chunks (``{channel: rows}``, the channels of
:data:`morphwalk.results.CHANNELS`, each an array of the chunk's rows); a *sink* takes them:

- :class:`TrajectoryWriter`: ``trajectory.csv`` (appended chunk by chunk, byte for byte what
  :meth:`SimulationResult.to_csv_text` writes for the same samples) or ``trajectory.parquet`` (one
  row group per chunk; the ``[data]`` extra). The file is written under a temporary name and renamed
  when it is closed, so it appears whole; after Ctrl-C (``KeyboardInterrupt``) it is closed with the
  completed chunks, as the run directory promises; after any other error the temporary file is
  removed.
- :class:`EveryNth` and :class:`MinMaxBuckets`: reducers that keep a figure-sized summary in memory
  (every n-th sample, or the min and max of each bucket of n samples), so a day-long run's figures
  can be drawn (:func:`reduced_result`, :func:`figure_decimation`).
- :class:`StreamingLog`: all of them behind one callable sink.

Example:
    >>> with TrajectoryWriter("out/trajectory.csv") as writer:   # doctest: +SKIP
    ...     for chunk in chunks:
    ...         writer(chunk)
"""

from __future__ import annotations

import io
import os
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from morphwalk.errors import ParameterError, require_extra
from morphwalk.results import _DTYPES, CHANNELS, SimulationResult, csv_columns

Chunk = Mapping[str, np.ndarray]
#: A sink: called with every chunk of logged rows.
Sink = Callable[[Chunk], None]

#: Rows of ``trajectory.csv`` formatted at a time (about 2 MB of text).
CSV_SLICE_ROWS = 4096

#: Rows a :class:`StreamingLog` gathers before it writes them (one CSV append, one Parquet row group).
WRITE_ROWS = 65_536

FORMATS = ("csv", "parquet")

#: Most samples a figure draws per curve; longer logs are decimated to this (a 10 cm wide figure at
#: 300 dpi has about 1,200 pixel columns, so this is still far below visible). matplotlib takes about
#: 2.6 kB per sample of a walking time series (180,000 samples drew at +485 MB, 50,000 at +120 MB).
FIGURE_MAX_SAMPLES = 20_000
#: Most footprints a streamed run's top view draws: the last ones (footprints.csv keeps every one).
FIGURE_MAX_FOOTPRINTS = 2_000


def as_chunk(data: Any) -> Chunk:
    """Logged rows as a :data:`Chunk`: the one place where the engine's log samples meet the sinks.

    Args:
        data: A :data:`Chunk` (returned as it is), the engine's
            :class:`~morphwalk.engine.robots.LogChunk` (``.samples``: a structured array whose fields
            are the channels of :data:`CHANNELS`; the chunk of :meth:`Simulator.run` belongs to one
            robot) or such a structured array.

    Returns:
        ``{channel: rows}``, views of ``data`` (valid as long as ``data`` is: copy what you keep).
    """
    samples = getattr(data, "samples", data)
    if isinstance(samples, np.ndarray) and samples.dtype.names is not None:
        missing = [name for name in CHANNELS if name not in samples.dtype.names]
        if missing:
            raise ParameterError(f"a log chunk lacks the channels {', '.join(missing)}")
        return {name: samples[name] for name in CHANNELS}
    if isinstance(data, Mapping):
        return data
    raise ParameterError(f"a log chunk must be a mapping of channels or the engine's log samples, got "
                         f"{type(data).__name__}")


def chunk_rows(chunk: Chunk) -> int:
    """Rows of a chunk; every channel of :data:`CHANNELS` must be there with the same number of rows."""
    missing = [name for name in CHANNELS if name not in chunk]
    if missing:
        raise ParameterError(f"a log chunk lacks the channels {', '.join(missing)}")
    rows = {name: len(chunk[name]) for name in CHANNELS}
    if len(set(rows.values())) != 1:
        raise ParameterError(f"the channels of a log chunk have different row counts: {rows}")
    return next(iter(rows.values()))


def chunk_table(chunk: Chunk) -> np.ndarray:
    """A chunk as an ``(rows, columns)`` float array, columns as :func:`csv_columns`."""
    n = chunk_rows(chunk)
    parts = [np.asarray(chunk[name], dtype=float).reshape(n, ncols) for name, ncols in CHANNELS.items()]
    return np.hstack(parts)


def result_chunks(result: SimulationResult, rows: int) -> list[dict[str, np.ndarray]]:
    """An in-memory result cut into chunks of ``rows`` samples (as a streaming run would hand them over)."""
    return [{name: getattr(result, name)[lo: lo + rows] for name in CHANNELS} for lo in range(0, result.n, rows)]


def _float_column(pa: Any, values: np.ndarray) -> Any:
    """A float64 Arrow array of ``values`` with NaN (an undefined ZMP phase) as null, as pandas writes
    it; built from its buffers, because ``pyarrow.array`` imports pandas (a third of a second) to check
    its input."""
    data = np.ascontiguousarray(values, dtype=np.float64)
    missing = np.isnan(data)
    nulls = int(missing.sum())
    validity = pa.py_buffer(np.packbits(~missing, bitorder="little")) if nulls else None
    return pa.Array.from_buffers(pa.float64(), len(data), [validity, pa.py_buffer(data)], null_count=nulls)


def write_trajectory(result: SimulationResult, path: str | Path, fmt: str | None = None) -> Path:
    """Write an in-memory result's trajectory as a streamed run writes it (:class:`TrajectoryWriter`, in
    blocks of :data:`WRITE_ROWS` rows: the same file a streamed run of the same samples writes);
    returns the path. Parquet needs pyarrow only (``pip install "morphwalk[data]"``), not pandas."""
    with TrajectoryWriter(path, fmt) as writer:
        for chunk in result_chunks(result, WRITE_ROWS):
            writer.write(chunk)
    return writer.path


class TrajectoryWriter:
    """Writes chunks of logged rows to ``trajectory.csv`` or ``trajectory.parquet``, atomically.

    Args:
        path: The final file; its suffix (``.csv`` or ``.parquet``) picks the format unless given.
        fmt: ``"csv"`` or ``"parquet"`` (``None``: from the suffix).

    Attributes:
        rows: Rows written so far.
        chunks: Chunks written so far.
    """

    def __init__(self, path: str | Path, fmt: str | None = None) -> None:
        self.path = Path(path)
        self.fmt = fmt or self.path.suffix.lstrip(".").lower()
        if self.fmt not in FORMATS:
            raise ParameterError(f"trajectory format {self.fmt!r} is not known; choose one of {', '.join(FORMATS)}")
        self.rows = 0
        self.chunks = 0
        self.closed = False
        self._columns = csv_columns()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.name}.", suffix=".tmp")
        self._tmp = Path(tmp)
        self._pq: Any = None
        self._pa: Any = None
        if self.fmt == "csv":
            self._fh: Any = os.fdopen(fd, "w", encoding="utf-8", newline="\n")
            self._fh.write(",".join(self._columns) + "\n")
        else:
            os.close(fd)
            self._pa = require_extra("pyarrow", "data")
            self._pq = require_extra("pyarrow.parquet", "data")
            schema = self._pa.schema([(c, self._pa.float64()) for c in self._columns])
            self._fh = self._pq.ParquetWriter(str(self._tmp), schema)

    def __repr__(self) -> str:
        return f"TrajectoryWriter({str(self.path)!r}, {self.fmt}, {self.rows} rows in {self.chunks} chunks)"

    def __enter__(self) -> TrajectoryWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is None or issubclass(exc_type, KeyboardInterrupt):
            self.close()                     # interrupted: keep the completed chunks
        else:
            self.discard()

    def __call__(self, chunk: Chunk) -> None:
        """Append a chunk (the sink interface; the engine's log samples too, see :func:`as_chunk`)."""
        self.write(as_chunk(chunk))

    def write(self, chunk: Chunk) -> None:
        """Append a chunk of rows (every channel of :data:`CHANNELS`)."""
        if self.closed:
            raise ParameterError(f"{self.path}: the trajectory writer is closed")
        table = chunk_table(chunk)
        if len(table) == 0:
            return
        if self.fmt == "csv":             # formatted a slice at a time: the text of a slice only in memory
            text = []
            for lo in range(0, len(table), CSV_SLICE_ROWS):
                buf = io.StringIO()
                np.savetxt(buf, table[lo: lo + CSV_SLICE_ROWS], delimiter=",", fmt="%.17g")
                text.append(buf.getvalue())
            self._fh.writelines(text)
            self._fh.flush()
        else:
            arrays = [_float_column(self._pa, table[:, j]) for j in range(table.shape[1])]
            self._fh.write_table(self._pa.Table.from_arrays(arrays, names=self._columns))
        self.rows += len(table)
        self.chunks += 1

    def close(self) -> Path:
        """Finish the file and rename it into place; returns its path."""
        if self.closed:
            return self.path
        self.closed = True
        self._fh.close()
        if self.fmt == "csv":
            with open(self._tmp, "rb") as fh:
                os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(self._tmp, 0o666 & ~umask)
        os.replace(self._tmp, self.path)
        return self.path

    def discard(self) -> None:
        """Stop without writing the file (the temporary file is removed)."""
        if not self.closed:
            self.closed = True
            try:
                self._fh.close()
            finally:
                self._tmp.unlink(missing_ok=True)


def read_trajectory(path: str | Path) -> dict[str, np.ndarray]:
    """Read ``trajectory.csv`` or ``trajectory.parquet`` back into ``{channel: array}`` (all samples).

    Args:
        path: The file.

    Returns:
        Per channel of :data:`CHANNELS`, its rows with the channel's dtype (as in :class:`SimulationResult`).
    """
    path = Path(path)
    if path.suffix == ".parquet":
        pq = require_extra("pyarrow.parquet", "data")
        table = pq.read_table(path)
        columns = table.column_names
        data = np.column_stack([table.column(c).to_numpy() for c in columns]) if table.num_rows else \
            np.zeros((0, len(columns)))
    else:
        with open(path, encoding="utf-8") as fh:
            columns = fh.readline().strip().split(",")
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        if data.size == 0:
            data = np.zeros((0, len(columns)))
    if columns != csv_columns():
        raise ParameterError(f"{path}: not a morphwalk trajectory (its columns differ from trajectory.csv's)")
    out: dict[str, np.ndarray] = {}
    col = 0
    for name, ncols in CHANNELS.items():
        block = data[:, col: col + ncols]
        out[name] = (block[:, 0] if ncols == 1 else block).astype(_DTYPES.get(name, float))
        col += ncols
    return out


# -- reducers for figures -------------------------------------------------------------------------


def figure_decimation(samples: int, max_samples: int = FIGURE_MAX_SAMPLES) -> int:
    """Keep every this many samples so that ``samples`` become at most ``max_samples``."""
    return max(1, -(-int(samples) // int(max_samples)))


class EveryNth:
    """Keeps every ``every``-th row over all chunks (row 0, every, 2·every, … of the whole log).

    Memory: ``total rows / every`` rows. The kept rows are exactly ``log[::every]`` of the whole log,
    whatever the chunk boundaries.
    """

    def __init__(self, every: int) -> None:
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ParameterError(f"every = {every!r} must be a whole number >= 1")
        self.every = every
        self.seen = 0
        self._parts: dict[str, list[np.ndarray]] = {name: [] for name in CHANNELS}

    def __call__(self, chunk: Chunk) -> None:
        """Take a chunk (the sink interface)."""
        chunk = as_chunk(chunk)
        n = chunk_rows(chunk)
        first = (-self.seen) % self.every               # index in this chunk of the next kept row
        kept = {name: np.array(chunk[name][first::self.every]) for name in CHANNELS}
        for name in CHANNELS:                           # the chunk counts whole or not at all
            self._parts[name].append(kept[name])
        self.seen += n

    def result(self) -> dict[str, np.ndarray]:
        """The kept rows per channel."""
        out = {}
        for name, ncols in CHANNELS.items():
            parts = self._parts[name]
            empty = np.zeros((0,) if ncols == 1 else (0, ncols), dtype=_DTYPES.get(name, float))
            out[name] = np.concatenate(parts) if len(parts) > 1 else (parts[0] if parts else empty)
            self._parts[name] = [out[name]]             # joined once: not held twice
        return out


class MinMaxBuckets:
    """The minimum and maximum of every column over each bucket of ``bucket`` consecutive rows.

    A figure drawing ``fill_between(time, low, high)`` then shows every excursion of a long log, which
    keeping every n-th sample may miss. Buckets run across chunk boundaries; the last, shorter bucket
    is included by :meth:`result`. NaN samples (an undefined ZMP phase) are skipped; a bucket of NaN
    only stays NaN.
    """

    def __init__(self, bucket: int) -> None:
        if isinstance(bucket, bool) or not isinstance(bucket, int) or bucket < 1:
            raise ParameterError(f"bucket = {bucket!r} must be a whole number >= 1")
        self.bucket = bucket
        self._carry: np.ndarray | None = None
        self._low: list[np.ndarray] = []
        self._high: list[np.ndarray] = []

    def __call__(self, chunk: Chunk) -> None:
        """Take a chunk (the sink interface)."""
        table = chunk_table(as_chunk(chunk))
        if self._carry is not None:
            table = np.vstack([self._carry, table])
        whole = len(table) // self.bucket * self.bucket
        if whole:
            blocks = table[:whole].reshape(-1, self.bucket, table.shape[1])
            self._low.append(np.fmin.reduce(blocks, axis=1))      # NaN (an undefined phase) is skipped
            self._high.append(np.fmax.reduce(blocks, axis=1))
        self._carry = table[whole:] if whole < len(table) else None

    def result(self) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """``(low, high, columns)``: per bucket the column minima and maxima ``(buckets, columns)``.

        ``low[:, 0]`` (the ``time_s`` column) is each bucket's start time.
        """
        low, high = list(self._low), list(self._high)
        if self._carry is not None and len(self._carry):
            low.append(np.fmin.reduce(self._carry, axis=0, keepdims=True))
            high.append(np.fmax.reduce(self._carry, axis=0, keepdims=True))
        ncols = len(csv_columns())
        return (np.vstack(low) if low else np.zeros((0, ncols)), np.vstack(high) if high else np.zeros((0, ncols)),
                csv_columns())


def reduced_result(parameters: Any, logs: Mapping[str, np.ndarray], template: SimulationResult | None = None,
                   max_footprints: int | None = None) -> SimulationResult:
    """A :class:`SimulationResult` holding reduced logs (e.g. :meth:`EveryNth.result`), for the figures.

    Args:
        parameters: The run's parameters.
        logs: Per channel, the kept rows.
        template: A result whose events, footprints, fall and path are copied (its logs are not).
        max_footprints: Keep only the last this many footprints (a figure of a day's walk would
            otherwise draw hundreds of thousands of soles); ``None``: all.

    Returns:
        The result; its metrics that integrate over samples use the reduced sample spacing.
    """
    n = chunk_rows(logs)
    res = SimulationResult(parameters, 0)
    for name in CHANNELS:
        setattr(res, name, np.asarray(logs[name]).astype(_DTYPES.get(name, float), copy=False))
    res.n = res._capacity = n
    if template is not None:
        for attr in ("events", "footprints", "fell", "fall_time_s", "fall_reason", "interrupted", "wall_time_s",
                     "simulated_s", "path_points"):
            setattr(res, attr, getattr(template, attr))
        if max_footprints is not None and len(res.footprints) > max_footprints:
            res.footprints = list(res.footprints[-max_footprints:])
    return res


class StreamingLog:
    """One sink for a streamed run: trajectory files, the summary figures and a figure-sized summary.

    The chunks it is handed (the engine's, a few thousand rows each; any form :func:`as_chunk` takes)
    are gathered into blocks of ``write_rows`` rows; each block goes to the trajectory writers, to
    ``metrics`` (e.g. a :class:`~morphwalk.results.LogMetrics`) and to an :class:`EveryNth` kept for the
    figures, in that order. Each of them takes a block whole or not at all, and a block interrupted
    half-way (Ctrl-C) is handed to the rest when the log is closed, so the files, the figures and the
    metrics all hold the same rows.

    Args:
        directory: The run (staging) directory.
        formats: Which of ``trajectory.csv`` / ``trajectory.parquet`` to write.
        figure_every: Keep every this many samples in memory for the figures (``None``: none).
        metrics: Also fed every block (an object with ``add(chunk)``; ``None``: none).
        write_rows: Rows per block, the memory held besides the figure summary (``None``: :data:`WRITE_ROWS`).

    Use as a context manager: leaving it closes the files (after Ctrl-C too, keeping the completed
    rows; a Ctrl-C while it writes the last rows is raised again once they are written); an error
    discards them.
    """

    def __init__(self, directory: str | Path, formats: Sequence[str] = ("csv",), figure_every: int | None = None,
                 metrics: Any = None, write_rows: int | None = None) -> None:
        write_rows = WRITE_ROWS if write_rows is None else write_rows
        if isinstance(write_rows, bool) or not isinstance(write_rows, int) or write_rows < 1:
            raise ParameterError(f"write_rows = {write_rows!r} must be a whole number >= 1")
        directory = Path(directory)
        self.write_rows = write_rows
        self.writers = [TrajectoryWriter(directory / f"trajectory.{fmt}", fmt) for fmt in formats]
        self.figures = EveryNth(figure_every) if figure_every is not None else None
        self.metrics = metrics
        self.received = 0                        # rows handed over (some may still be gathered)
        self.last_time_s: float | None = None    # time of the last row handed over [s]
        self._consumers: list[Callable[[Chunk], None]] = list(self.writers)
        if metrics is not None:
            self._consumers.append(metrics.add)
        if self.figures is not None:
            self._consumers.append(self.figures)
        self._gathered: list[dict[str, np.ndarray]] = []
        self._gathered_rows = 0
        self._block: dict[str, np.ndarray] | None = None      # a block not yet taken by every consumer
        self._next = 0                                         # the consumer it goes to next

    def __call__(self, data: Any) -> None:
        """Take the next rows (the sink interface)."""
        chunk = as_chunk(data)
        n = chunk_rows(chunk)
        if n == 0:
            return
        copied = {name: np.array(chunk[name]) for name in CHANNELS}   # the engine reuses its buffer
        self._gathered.append(copied)
        self._gathered_rows += n
        self.received += n
        self.last_time_s = float(copied["time_s"][-1])
        if self._gathered_rows >= self.write_rows:
            self.flush()

    def flush(self) -> None:
        """Hand the gathered rows (and any block interrupted before) to the writers, metrics and figures."""
        if self._block is not None:
            self._hand_over()
        if not self._gathered:
            return
        parts, self._gathered, self._gathered_rows = self._gathered, [], 0
        self._block = {name: np.concatenate([p[name] for p in parts]) for name in CHANNELS}
        self._next = 0
        self._hand_over()

    def _hand_over(self) -> None:
        if self._block is None:
            return
        while self._next < len(self._consumers):
            self._consumers[self._next](self._block)
            self._next += 1
        self._block = None

    def close(self) -> None:
        """Write what is gathered and close the files."""
        self.flush()
        for w in self.writers:
            w.close()

    def __enter__(self) -> StreamingLog:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is not None and not issubclass(exc_type, KeyboardInterrupt):
            for w in self.writers:
                w.discard()
            return
        interrupted = False
        for _ in range(3):                       # interrupted: keep every row handed over
            try:
                self.flush()
                break
            except KeyboardInterrupt:            # Ctrl-C while the last block was written: hand it on again
                interrupted = True
            except BaseException:
                for w in self.writers:
                    w.discard()
                raise
        for w in self.writers:
            w.close()
        if interrupted and exc_type is None:
            raise KeyboardInterrupt

    @property
    def rows(self) -> int:
        """Rows written so far (handed to the files, or to the figures when no file is written)."""
        return self.writers[0].rows if self.writers else (self.figures.seen if self.figures else 0)

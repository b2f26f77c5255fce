"""A run streamed through its sink: the engine's chunks, the accumulated metrics, Ctrl-C, the estimate."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import morphwalk as mw
from morphwalk import budget
from morphwalk.engine.layout import LOG
from morphwalk.engine.robots import LogChunk
from morphwalk.results import CHANNELS, LogMetrics
from morphwalk.streaming import StreamingLog, as_chunk, read_trajectory, result_chunks

#: Relative tolerance of a metric accumulated in chunks against the one-chunk metric (sums added per
#: chunk instead of one pairwise sum: rounding only).
METRIC_RTOL = 1e-12


@functools.cache
def walk() -> mw.SimulationResult:
    """3 s at 0.2 m/s, stopping at 2.5 s: 3,000 samples, walking, settled after 2 s and stopping."""
    schedule = mw.CommandSchedule([(0.0, mw.Command(speed=0.2)), (2.5, mw.Command(step=False))])
    return mw.Simulator(None, schedule).run(3.0)


def _assert_metrics_match(got: dict, want: dict) -> None:
    assert got.keys() == want.keys()
    for key, value in want.items():
        if isinstance(value, float) and not isinstance(value, bool):
            assert math.isclose(got[key], value, rel_tol=METRIC_RTOL, abs_tol=1e-15), key
        else:
            assert got[key] == value, key


def test_as_chunk_takes_the_engines_samples_as_views() -> None:
    """The engine's LogChunk (a structured array of the channels) becomes {channel: rows} without copies."""
    samples = np.zeros(5, dtype=LOG)
    samples["time_s"] = np.arange(5) * 0.001
    samples["com_position_in_world"][:, 1] = 2.0
    chunk = as_chunk(LogChunk(np.zeros(5, dtype=np.int64), samples))
    assert list(chunk) == list(CHANNELS)
    assert np.shares_memory(chunk["time_s"], samples)
    assert chunk["com_position_in_world"].shape == (5, 2) and np.all(chunk["com_position_in_world"][:, 1] == 2.0)
    plain = {"time_s": np.zeros(1)}
    assert as_chunk(plain) is plain
    with pytest.raises(mw.ParameterError, match="log chunk"):
        as_chunk([1, 2, 3])


@pytest.mark.parametrize("rows", [1, 7, 333, 2999, 5000])
def test_metrics_accumulated_in_chunks_equal_the_whole_log_metrics(rows: int) -> None:
    """LogMetrics fed in chunks of any size: the figures of SimulationResult.metrics (within rounding)."""
    res = walk()
    acc = LogMetrics(res.parameters)
    for chunk in result_chunks(res, rows):
        acc.add(chunk)
    assert acc.samples == res.n == 3000
    want = res.metrics()
    assert want["mean_speed_m_s"] is not None and want["lateral_error_rms_m"] is not None
    _assert_metrics_match(res.metrics(logs=acc), want)


def test_metrics_of_a_run_shorter_than_one_lateral_period() -> None:
    """A lateral signal shorter than the cycle-average window: the rms of its mean, in chunks too."""
    res = mw.Simulator(None, mw.Command(speed=0.2)).run(2.3)       # 300 settled samples < one period
    window = round(res.parameters.controller.lateral_period_s / 0.001)
    assert 1 < np.count_nonzero(res.time_s >= 2.0) <= window
    acc = LogMetrics(res.parameters)
    for chunk in result_chunks(res, 128):
        acc.add(chunk)
    _assert_metrics_match(res.metrics(logs=acc), res.metrics())


def test_a_run_streamed_through_its_sink_writes_the_in_memory_trajectory(tmp_path) -> None:
    """Simulator.run(log=False, sink=StreamingLog): the same CSV bytes, events and metrics as the logged run."""
    schedule = mw.CommandSchedule([(0.0, mw.Command(speed=0.2)), (2.5, mw.Command(step=False))])
    sim = mw.Simulator(None, schedule)
    log = StreamingLog(tmp_path, figure_every=10, metrics=LogMetrics(sim.parameters), write_rows=700)
    with log:
        streamed = sim.run(3.0, log=False, sink=log)
    res = walk()
    assert streamed.n == 0 and log.rows == res.n == log.received
    assert (tmp_path / "trajectory.csv").read_text() == res.to_csv_text()
    assert streamed.events == res.events and streamed.footprints == res.footprints
    _assert_metrics_match(streamed.metrics(logs=log.metrics), res.metrics() | {"wall_time_s": streamed.wall_time_s})
    kept = log.figures.result()
    assert np.array_equal(kept["time_s"], res.time_s[::10])


def test_ctrl_c_from_the_sink_keeps_the_completed_chunks_once(tmp_path) -> None:
    """A KeyboardInterrupt raised by the sink on its 4th chunk: the run ends interrupted, the file holds
    the rows of the first three chunks (the interrupted chunk is not handed over again), in order."""
    sim = mw.Simulator(None, mw.Command(speed=0.2))
    log = StreamingLog(tmp_path, metrics=LogMetrics(sim.parameters), write_rows=500)
    calls: list[int] = []

    def sink(chunk: LogChunk) -> None:
        calls.append(len(chunk.samples))
        if len(calls) == 4:
            raise KeyboardInterrupt
        log(chunk)

    with log:                           # a progress callback: the engine hands over 30 steps at a time
        res = sim.run(3.0, progress=lambda fraction: None, log=False, sink=sink)
    assert res.interrupted and len(calls) == 4
    done = sum(calls[:3])
    back = read_trajectory(tmp_path / "trajectory.csv")
    whole = mw.Simulator(None, mw.Command(speed=0.2)).run(3.0)
    assert len(back["time_s"]) == log.rows == done < whole.n
    assert np.array_equal(back["time_s"], whole.time_s[:done])
    assert np.array_equal(back["com_position_in_world"], whole.com_position_in_world[:done])
    assert log.metrics.samples == done


def test_the_estimate_of_a_streamed_day_is_below_a_gigabyte() -> None:
    """A day at the default 100 Hz: 13 GB held and written from memory, under 1 GB streamed (one write
    block twice, one engine chunk, the figure samples and the day's events)."""
    whole = budget.run_estimate(86_400.0, 0.001, 10, saving=True)
    streamed = budget.streamed_run_estimate(86_400.0, 0.001, 10)
    assert whole.memory_bytes > 13e9
    assert streamed.memory_bytes < 1e9
    from morphwalk.streaming import FIGURE_MAX_SAMPLES, WRITE_ROWS

    held = 2 * WRITE_ROWS + 4096 // 10 + 1
    kept = -(-8_640_001 // 433)                               # every 433rd sample of the day
    assert kept <= FIGURE_MAX_SAMPLES
    assert streamed.memory_bytes == (held * (299 + budget.SAVE_BYTES_PER_SAMPLE) + kept * 299
                                     + budget.events_bytes(86_400.0))
    streamed.check(available_bytes=int(1.25e9))             # fits where 1 GB may be used
    with pytest.raises(mw.ResourceError):
        whole.check(available_bytes=int(1.25e9))
    assert budget.should_stream(86_400.0) and not budget.should_stream(3_600.0)
    assert budget.should_stream(1.0, forced=True)


class _FlakyMetrics:
    """Metrics whose first ``add`` is cut by a Ctrl-C (before it takes anything)."""

    def __init__(self) -> None:
        self.rows = 0
        self.calls = 0

    def add(self, chunk) -> None:
        self.calls += 1
        if self.calls == 1:
            raise KeyboardInterrupt
        self.rows += len(chunk["time_s"])


def test_ctrl_c_while_the_last_block_is_written_still_writes_it(tmp_path) -> None:
    """Ctrl-C in the final flush: the block is handed on again to the consumers that had not taken it,
    the files are closed with every row, and the KeyboardInterrupt is raised again afterwards."""
    res = walk()
    metrics = _FlakyMetrics()
    with pytest.raises(KeyboardInterrupt), StreamingLog(tmp_path, metrics=metrics, write_rows=10**6) as log:
        for chunk in result_chunks(res, 400):
            log(chunk)
    assert (tmp_path / "trajectory.csv").read_text() == res.to_csv_text()
    assert metrics.calls == 2 and metrics.rows == res.n == log.rows


def test_an_error_discards_the_streamed_files(tmp_path) -> None:
    res = walk()
    with pytest.raises(ValueError), StreamingLog(tmp_path) as log:
        log(result_chunks(res, 400)[0])
        raise ValueError("boom")
    assert list(tmp_path.iterdir()) == []

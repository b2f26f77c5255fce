"""The chunked trajectory writer and the figure reducers (small sizes)."""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.results import CHANNELS
from morphwalk.streaming import (
    EveryNth,
    MinMaxBuckets,
    StreamingLog,
    TrajectoryWriter,
    figure_decimation,
    read_trajectory,
    reduced_result,
    result_chunks,
)


@functools.cache
def walk() -> mw.SimulationResult:
    """A 1.5 s walk at 0.2 m/s: 1,500 samples (each logged at the start of its step)."""
    return mw.Simulator(None, mw.Command(speed=0.2)).run(1.5)


def test_csv_in_chunks_is_byte_for_byte_the_in_memory_csv(tmp_path):
    """Chunks of 200 rows appended: the same bytes as SimulationResult.to_csv_text, and read back equal."""
    res = walk()
    path = tmp_path / "trajectory.csv"
    with TrajectoryWriter(path) as writer:
        for chunk in result_chunks(res, 200):
            writer(chunk)
    assert writer.rows == res.n == 1500 and writer.chunks == 8
    assert path.read_text() == res.to_csv_text()
    back = read_trajectory(path)
    for name in CHANNELS:
        assert np.array_equal(back[name], getattr(res, name), equal_nan=True), name
        assert back[name].dtype == getattr(res, name).dtype
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trajectory.csv"]          # no temporary file left


def test_parquet_row_groups_round_trip(tmp_path):
    """One row group per chunk; the reader gets the in-memory logs."""
    pq = pytest.importorskip("pyarrow.parquet")
    res = walk()
    path = tmp_path / "trajectory.parquet"
    with TrajectoryWriter(path) as writer:
        for chunk in result_chunks(res, 500):
            writer(chunk)
    meta = pq.ParquetFile(path).metadata
    assert meta.num_row_groups == 3 and meta.num_rows == 1500
    back = read_trajectory(path)
    for name in CHANNELS:
        assert np.array_equal(back[name], getattr(res, name), equal_nan=True), name


def test_an_interrupted_stream_keeps_the_completed_chunks(tmp_path):
    """Ctrl-C after three chunks: the file holds exactly those rows; another error leaves no file at all."""
    res = walk()
    chunks = result_chunks(res, 100)
    path = tmp_path / "trajectory.csv"
    assert not path.exists()
    with pytest.raises(KeyboardInterrupt), TrajectoryWriter(path) as writer:
        for k, chunk in enumerate(chunks):
            if k == 3:
                raise KeyboardInterrupt
            writer(chunk)
            assert not path.exists()                    # appears only when closed
    back = read_trajectory(path)
    assert len(back["time_s"]) == 300
    assert np.array_equal(back["com_position_in_world"], res.com_position_in_world[:300])
    other = tmp_path / "broken.csv"
    with pytest.raises(RuntimeError), TrajectoryWriter(other) as writer:
        writer(chunks[0])
        raise RuntimeError("disk on fire")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trajectory.csv"]


def test_a_chunk_missing_channels_or_of_ragged_rows_is_refused(tmp_path):
    res = walk()
    chunk = result_chunks(res, 10)[0]
    with TrajectoryWriter(tmp_path / "t.csv") as writer:
        with pytest.raises(mw.ParameterError, match="lacks the channels rho"):
            writer({k: v for k, v in chunk.items() if k != "rho"})
        with pytest.raises(mw.ParameterError, match="different row counts"):
            writer({**chunk, "rho": chunk["rho"][:5]})
    with pytest.raises(mw.ParameterError, match="format 'txt'"):
        TrajectoryWriter(tmp_path / "t.txt")


@pytest.mark.parametrize("rows", [1, 7, 100, 1500])
def test_every_nth_is_the_whole_log_sliced_whatever_the_chunks(rows):
    res = walk()
    keep = EveryNth(10)
    for chunk in result_chunks(res, rows):
        keep(chunk)
    out = keep.result()
    assert len(out["time_s"]) == 150
    for name in CHANNELS:
        assert np.array_equal(out[name], getattr(res, name)[::10], equal_nan=True), name


def test_min_max_buckets_bound_every_sample_across_chunk_boundaries():
    """Buckets of 64 rows over chunks of 100: each bucket's min/max equal those of the whole log's bucket."""
    res = walk()
    mm = MinMaxBuckets(64)
    for chunk in result_chunks(res, 100):
        mm(chunk)
    low, high, columns = mm.result()
    table = res.table()
    assert low.shape == high.shape == (-(-1500 // 64), table.shape[1])
    for b in range(low.shape[0]):
        block = table[b * 64: (b + 1) * 64]
        with warnings.catch_warnings():                     # an all-NaN column (standing: no ZMP phase)
            warnings.simplefilter("ignore", RuntimeWarning)
            assert np.array_equal(low[b], np.nanmin(block, axis=0), equal_nan=True)
            assert np.array_equal(high[b], np.nanmax(block, axis=0), equal_nan=True)
    assert columns[0] == "time_s" and low[1, 0] == pytest.approx(0.064)


def test_a_reduced_result_draws_the_figures_of_the_run(tmp_path):
    """Every 5th sample of the walk as a SimulationResult: the same steps and distance, and figures."""
    res = walk()
    keep = EveryNth(5)
    for chunk in result_chunks(res, 300):
        keep(chunk)
    small = reduced_result(res.parameters, keep.result(), template=res)
    assert small.n == 300 and small.steps == res.steps
    assert small.metrics()["distance_m"] == pytest.approx(res.metrics()["distance_m"], rel=0.02)
    from morphwalk import plotting

    written = plotting.save_figures(small, tmp_path)
    assert written and all(p.stat().st_size > 5_000 for p in written)


def test_figure_decimation_and_the_streaming_sink(tmp_path):
    """figure_decimation caps the samples; StreamingLog writes both formats and keeps the figure summary."""
    assert figure_decimation(86_400_001) == 4321 and figure_decimation(1000) == 1
    assert -(-86_400_001 // figure_decimation(86_400_001)) <= 20_000
    pytest.importorskip("pyarrow")
    res = walk()
    with StreamingLog(tmp_path, formats=("csv", "parquet"), figure_every=100) as sink:
        for chunk in result_chunks(res, 256):
            sink(chunk)
    assert sink.rows == 1500 and len(sink.figures.result()["time_s"]) == 15
    assert (tmp_path / "trajectory.csv").read_text() == res.to_csv_text()
    assert np.array_equal(read_trajectory(tmp_path / "trajectory.parquet")["rho"], res.rho)

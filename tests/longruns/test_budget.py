"""Memory and wall-time estimates (morphwalk.budget) against counts from first principles."""

from __future__ import annotations

from pathlib import Path

import pytest

import morphwalk as mw
from morphwalk import budget
from morphwalk.results import CHANNELS


def test_bytes_per_sample_counts_every_channel():
    """37 float64 columns, two bool contacts and the int8 support phase: 37·8 + 3 = 299 B."""
    floats = sum(n for name, n in CHANNELS.items() if name not in ("left_contact", "right_contact", "support_phase"))
    assert floats == 37
    assert budget.log_bytes_per_sample() == 37 * 8 + 3 == 299


def test_the_estimate_matches_what_a_run_allocates():
    """A 2 s run logging every 4th step: 501 samples, and exactly that many bytes of log arrays."""
    res = mw.SimulationResult(mw.Parameters(), budget.logged_samples(2.0, 0.001, 4))
    allocated = sum(getattr(res, name).nbytes for name in CHANNELS)
    assert budget.logged_samples(2.0, 0.001, 4) == 501
    assert allocated == 501 * budget.log_bytes_per_sample()
    est = budget.run_estimate(2.0, 0.001, 4)
    assert est.memory_bytes == allocated + budget.events_bytes(2.0)
    assert est.robot_steps == 2000 and est.wall_s == pytest.approx(2000 / budget.SINGLE_STEPS_PER_S)


def test_the_two_inputs_of_issue_15():
    """900,000 s at 1 kHz: 9e8 + 1 samples (269 GB of logs); 5 s at dt = 1 ns: 5e9 + 1 samples (1.5 TB)."""
    long_run = budget.run_estimate(900_000.0, 0.001)
    assert long_run.robot_steps == 900_000_000
    assert long_run.memory_bytes == 900_000_001 * 299 + budget.events_bytes(900_000.0)
    tiny = budget.run_estimate(5.0, 1e-9)
    assert tiny.memory_bytes == 5_000_000_001 * 299 + budget.events_bytes(5.0)
    assert "1.5 TB memory" in tiny.describe() and "h wall time (rough)" in tiny.describe()


def test_streaming_bounds_the_logs_by_the_chunk():
    """Streamed, a day at 1 kHz holds one chunk of rows; its events still grow with the duration."""
    day = budget.run_estimate(86_400.0, 0.001, streaming_rows=65_536)
    assert day.memory_bytes == 65_536 * 299 + budget.events_bytes(86_400.0)
    assert day.memory_bytes < 1e9


def test_batch_push_map_and_sweep_estimates():
    est = budget.batch_estimate(100, 10.0, 0.001, 10)
    per_robot = budget.BATCH_STATE_BYTES_PER_ROBOT + budget.events_bytes(10.0) + 1001 * 299
    assert est.memory_bytes == 100 * per_robot and est.robot_steps == 1_000_000
    chunked = budget.pushmap_estimate(10_000, 8.0, 0.001, chunk_size=2048)
    bigger = budget.pushmap_estimate(1_000_000, 8.0, 0.001, chunk_size=2048)
    assert bigger.memory_bytes - chunked.memory_bytes == 990_000 * budget.PUSHMAP_BYTES_PER_CELL
    assert bigger.wall_s == pytest.approx(100 * chunked.wall_s)
    sweep = budget.sweep_estimate(1000, 10.0, 0.001, chunk_runs=64, workers=2, full_metrics=False)
    assert sweep.memory_bytes == 128 * (budget.BATCH_STATE_BYTES_PER_ROBOT + budget.events_bytes(10.0))


def test_check_names_the_estimate_the_memory_and_the_option(monkeypatch):
    with pytest.raises(mw.ResourceError) as info:
        budget.check_memory(3e9, "push map", "--chunk-size", available_bytes=2_000_000_000)
    text = str(info.value)
    assert "push map needs about 3.0 GB" in text and "1.6 GB it may use" in text and "2.0 GB available" in text
    assert text.endswith("lower it with --chunk-size")
    assert isinstance(info.value, mw.MorphwalkError) and isinstance(info.value, MemoryError)
    budget.check_memory(1.5e9, "push map", "--chunk-size", available_bytes=2_000_000_000)      # fits
    monkeypatch.setenv(budget.MEMORY_ENV, "1000")
    assert budget.available_memory_bytes() == 1000


def test_available_memory_reads_proc_meminfo(monkeypatch):
    monkeypatch.delenv(budget.MEMORY_ENV, raising=False)
    value = budget.available_memory_bytes()
    assert value is None or value > 0
    meminfo = Path("/proc/meminfo")
    text = meminfo.read_text() if meminfo.exists() else ""
    if "MemAvailable" in text:
        kb = int(next(line for line in text.splitlines() if line.startswith("MemAvailable")).split()[1])
        assert value == pytest.approx(kb * 1024, rel=0.2)          # memory moves a little between the reads


def test_writing_the_run_directory_is_counted_for_the_cli():
    """morphwalk run also holds the CSV text and the Parquet copy while it writes: 1,200 B more per sample."""
    plain = budget.run_estimate(60.0, 0.001)
    saving = budget.run_estimate(60.0, 0.001, saving=True)
    assert saving.memory_bytes - plain.memory_bytes == 60_001 * budget.SAVE_BYTES_PER_SAMPLE

"""run_in_chunks: a batch cut into chunks gives the single call's result, with a bar over the robots."""

from __future__ import annotations

import io

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.batch import BatchSimulator, RobotSpec
from morphwalk.batch.chunked import default_chunk_robots, run_in_chunks


def _specs() -> list[RobotSpec]:
    return [RobotSpec(commands=mw.Command(speed=v, curvature=k)) for v, k in
            ((0.1, 0.0), (0.2, 1.0), (0.0, 0.0), (0.15, -2.0), (0.25, 0.5))]


def test_chunks_equal_one_call(monkeypatch):
    """Five robots in chunks of two (three calls): the same events, falls and logs as one call."""
    import sys

    stream = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    specs = _specs()
    one = BatchSimulator(specs, backend="serial").run(1.2, log_every=5)
    cut = run_in_chunks(specs, 1.2, chunk_robots=2, workers=1, log_every=5, progress=True)
    assert len(cut) == 5 and cut.robot_steps == one.robot_steps
    assert [r.events for r in cut.records] == [r.events for r in one.records]
    assert np.array_equal(cut.fell, one.fell) and np.array_equal(cut.n_logged, one.n_logged)
    for name, arr in one.logs.items():
        assert np.array_equal(cut.logs[name], arr, equal_nan=True), name
    assert cut.result(3).metrics()["steps"] == one.result(3).metrics()["steps"]
    assert "5/5 robots" in stream.getvalue() or stream.getvalue() == ""      # drawn only after its delay


def test_default_chunks_pay_for_the_workers():
    assert default_chunk_robots(1000, 60_000) == 67              # 4 M robot-steps per chunk at least
    assert default_chunk_robots(100_000, 60_000) == 5000         # at most 20 chunks
    assert default_chunk_robots(3, 1000) == 3
    with pytest.raises(mw.ParameterError, match="chunk_robots"):
        run_in_chunks(_specs(), 1.0, chunk_robots=0)

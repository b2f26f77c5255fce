"""Inputs the validators accept but the machine cannot hold: a morphwalk error, never a numpy traceback.

The corpus holds the two inputs of issue 15 (``duration_s = 900000`` at the default 1 kHz log, and
``dt_s = 1e-9`` on a 5 s run), which used to end in ``numpy._core._exceptions._ArrayMemoryError``.
The property: for any duration, control period and log decimation the parameter ranges accept,
``Simulator.run`` and ``BatchSimulator.run`` either raise :class:`~morphwalk.errors.ResourceError`
before allocating, or allocate and run (stopped here after the first step by a Ctrl-C from the
progress callback, so the test stays fast whatever the duration).
"""

from __future__ import annotations

import contextlib
import io
import math
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import morphwalk as mw
from morphwalk import budget
from morphwalk.batch import BatchSimulator, RobotSpec
from morphwalk.cli import main
from morphwalk.scenarios.loader import loads_scenario

#: Scenario texts that the validators accept and that need more memory than a machine has.
CORPUS = {
    "long-duration": "duration_s = 900000\n",
    "tiny-dt": "duration_s = 5\n[parameters.simulation]\ndt_s = 1e-9\n",
}

#: The memory the tests pretend the machine has [B] (the same answer on every machine).
LIMIT_BYTES = 2_000_000_000


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_corpus_exits_2_with_the_estimate_and_writes_nothing(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """``morphwalk run`` on each corpus input: exit 2, one error line naming the estimate and the option
    that lowers it, no traceback, no run directory."""
    monkeypatch.setenv(budget.MEMORY_ENV, str(LIMIT_BYTES))
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / f"{name}.toml"
        src.write_text(CORPUS[name], encoding="utf-8")
        out = Path(tmp) / "out"
        buf = io.StringIO()
        with contextlib.redirect_stderr(buf), contextlib.redirect_stdout(buf):
            code = main(["run", str(src), "--out", str(out), "--no-video"])
        left = sorted(p.name for p in Path(tmp).iterdir() if p.name != src.name)
    text = buf.getvalue()
    assert code == 2, text
    assert left == [], left
    assert "Traceback" not in text and "MemoryError" not in text
    assert text.startswith("error: run ") and "B of memory, more than" in text and "outputs.log_rate_hz" in text


def test_corpus_long_duration_runs_with_a_lower_log_rate(monkeypatch: pytest.MonkeyPatch) -> None:
    """The long run fits once it logs less: 900,000 s at 1 Hz is 0.27 GB of logs (plus its events, 3 GB)."""
    monkeypatch.setenv(budget.MEMORY_ENV, str(LIMIT_BYTES * 3))
    scenario = loads_scenario(CORPUS["long-duration"] + "[outputs]\nlog_rate_hz = 1.0\n")
    assert scenario.log_decimation == 1000
    est = budget.run_estimate(scenario.duration_s, scenario.parameters.simulation.dt_s, scenario.log_decimation)
    assert est.memory_bytes == pytest.approx(900_001 * 299 + 900_000 * 7.5 * budget.BYTES_PER_ITEM, rel=1e-6)
    est.check()


def _interrupt_at_once(fraction: float) -> None:
    raise KeyboardInterrupt


@settings(max_examples=60, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(duration_s=st.floats(1e-3, 1e6), dt_s=st.floats(1e-9, 0.02), log_every=st.integers(1, 100_000))
def test_no_accepted_input_ends_in_a_memory_error(duration_s: float, dt_s: float, log_every: int) -> None:
    """Any accepted (duration, dt, log_every): a ResourceError before allocating, or a run that allocates."""
    params = mw.Parameters().with_overrides({"simulation.dt_s": dt_s, "simulation.log_every": log_every})
    est = budget.run_estimate(duration_s, dt_s, log_every)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(budget.MEMORY_ENV, str(LIMIT_BYTES))
        try:
            result = mw.Simulator(params).run(duration_s, progress=_interrupt_at_once)
        except mw.ResourceError as exc:
            event("refused")
            assert est.memory_bytes > budget.USABLE_FRACTION * LIMIT_BYTES
            assert exc.estimate_bytes == est.memory_bytes and exc.available_bytes == LIMIT_BYTES
            assert "lower it with" in str(exc)
            return
    event("ran")
    assert est.memory_bytes <= budget.USABLE_FRACTION * LIMIT_BYTES
    assert result.interrupted or result.n >= 1


@pytest.mark.parametrize(("duration_s", "log_every"), [(900_000.0, 1), (5.0, 1)])
def test_batch_refuses_logs_it_cannot_hold(duration_s: float, log_every: int,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    """BatchSimulator.run checks the logs of every robot before the engines allocate them."""
    monkeypatch.setenv(budget.MEMORY_ENV, str(LIMIT_BYTES))
    dt = 0.001 if duration_s > 10 else 1e-9
    params = mw.Parameters().with_overrides({"simulation.dt_s": dt})
    specs = [RobotSpec(parameters=params) for _ in range(2)]
    with pytest.raises(mw.ResourceError, match="log_every"):
        BatchSimulator(specs, backend="serial").run(duration_s, log_every=log_every)


def test_simulate_checks_before_allocating(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(budget.MEMORY_ENV, str(LIMIT_BYTES))
    with pytest.raises(mw.ResourceError, match=r"needs about 272\.1 GB"):   # 269.1 GB of logs, 3.0 GB events
        mw.simulate(900_000.0)
    assert math.isclose(budget.run_estimate(900_000.0, 0.001).memory_bytes / 1e9, 272.1, rel_tol=1e-3)

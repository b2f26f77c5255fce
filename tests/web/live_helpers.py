"""Shared helpers of the live-view tests (imported as live_helpers): clocks and the replay check."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from morphwalk.results import SimulationResult
from morphwalk.scenarios import load_scenario


class ManualClock:
    """A wall clock that moves only when told [s]; at rest the live session does not advance by itself."""

    def __init__(self, start_s: float = 100.0) -> None:
        self.now_s = start_s

    def __call__(self) -> float:
        return self.now_s

    def advance(self, seconds: float) -> None:
        self.now_s += seconds


def replay_difference(run_dir: Path) -> tuple[SimulationResult, SimulationResult, float]:
    """Re-simulate ``run_dir/scenario.toml``, compare with ``run_dir/trajectory.csv``: (recorded, replayed, max |Δ|)."""
    scenario = load_scenario(run_dir / "scenario.toml")
    replayed = scenario.simulator().run(scenario.duration_s)
    recorded = SimulationResult.load(run_dir)
    assert recorded.n == replayed.n
    a, b = recorded.table(), replayed.table()
    assert np.array_equal(np.isnan(a), np.isnan(b))
    diff = float(np.nanmax(np.abs(a - b))) if a.size else 0.0
    return recorded, replayed, diff

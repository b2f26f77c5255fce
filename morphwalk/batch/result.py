"""Results of a batch: per-robot :class:`SimulationResult` access, metrics and a tidy table."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from morphwalk.engine.robots import RobotRecord
from morphwalk.results import CHANNELS, SimulationResult

from .spec import RobotSpec


@dataclass
class _Part:
    """What one engine (one chunk of robots) hands back."""

    records: list[RobotRecord]
    logs: dict[str, np.ndarray] | None
    n_logged: np.ndarray
    wall_time_s: float


class BatchResult:
    """The outcome of :meth:`BatchSimulator.run` for N robots.

    Attributes:
        specs: The robots' inputs.
        records: Per robot: events, footprints, fall, online monitor counts.
        logs: Per channel of :data:`morphwalk.results.CHANNELS`, an array ``(N, samples[, columns])``
            (``None`` without logging); robot ``i`` has ``n_logged[i]`` valid samples.
        log_every: Control steps per logged sample (``None``: no logs).
        dt_s: Control period [s].
        duration_s: Simulated time asked for [s].
        wall_time_s: Wall time of the whole run [s].
    """

    def __init__(self, specs: Sequence[RobotSpec], parts: Sequence[_Part], *, log_every: int | None, dt_s: float,
                 duration_s: float, wall_time_s: float, n_steps: int) -> None:
        self.specs = list(specs)
        self.records: list[RobotRecord] = [r for part in parts for r in part.records]
        self.log_every = log_every
        self.dt_s = dt_s
        self.duration_s = duration_s
        self.wall_time_s = wall_time_s
        self.n_steps = n_steps
        self.n_logged = np.concatenate([part.n_logged for part in parts]) if parts else np.zeros(0, dtype=np.int64)
        self.logs: dict[str, np.ndarray] | None = None
        if log_every is not None and parts and parts[0].logs is not None:
            self.logs = {name: np.concatenate([part.logs[name] for part in parts if part.logs is not None], axis=0)
                         for name in CHANNELS}

    def __len__(self) -> int:
        return len(self.specs)

    def __repr__(self) -> str:
        return (f"BatchResult({len(self)} robots, {self.duration_s:g} s, {int(self.fell.sum())} fell, "
                f"{self.robot_steps} robot-steps in {self.wall_time_s:.2f} s)")

    # -- whole-batch arrays --------------------------------------------------------------------
    @property
    def fell(self) -> np.ndarray:
        """``(N,)`` whether each robot fell."""
        return np.array([r.fell for r in self.records], dtype=bool)

    @property
    def fall_time_s(self) -> np.ndarray:
        """``(N,)`` fall times [s] (NaN: no fall)."""
        return np.array([r.fall_time_s if r.fell else math.nan for r in self.records], dtype=float)

    @property
    def robot_steps(self) -> int:
        """Control steps simulated over all robots."""
        return int(sum(r.steps_simulated for r in self.records))

    @property
    def fall_rate(self) -> float:
        """Fraction of robots that fell."""
        return float(self.fell.mean()) if len(self) else 0.0

    # -- one robot -----------------------------------------------------------------------------
    def result(self, i: int) -> SimulationResult:
        """Robot ``i`` as a :class:`SimulationResult` (logs only if the batch logged)."""
        spec, rec = self.specs[i], self.records[i]
        n = int(self.n_logged[i]) if self.logs is not None else 0
        res = SimulationResult(spec.parameters, 0)
        if self.logs is not None:
            for name in CHANNELS:
                setattr(res, name, self.logs[name][i, :n].copy())
        res.n = n
        res._capacity = n
        res.events = list(rec.events)
        res.footprints = list(rec.footprints)
        res.fell = rec.fell
        res.fall_reason = rec.fall_reason
        res.fall_time_s = rec.fall_time_s
        res.wall_time_s = self.wall_time_s / max(len(self), 1)
        res.simulated_s = rec.steps_simulated * self.dt_s
        if spec.path is not None:
            res.path_points = spec.path.sample()
        return res

    def metrics(self, i: int, settle_s: float = 2.0) -> dict[str, Any]:
        """Summary figures of robot ``i``.

        With logs at every step, the figures of :meth:`SimulationResult.metrics`; otherwise those
        that events and online monitors give (fall, steps, step period and length). Both carry the
        monitors: ``max_zmp_outside_support_m``, ``feet_overlap_checks``, ``both_feet_lifted_checks``.
        """
        rec = self.records[i]
        if self.logs is not None and self.log_every == 1:
            out = self.result(i).metrics(settle_s)
        else:
            out = _event_metrics(rec, self.dt_s)
        if rec.monitor_checks:
            out["max_zmp_outside_support_m"] = rec.max_zmp_outside_support_m
        out["feet_overlap_checks"] = rec.feet_overlap_checks
        out["both_feet_lifted_checks"] = rec.both_feet_lifted_checks
        out["monitor_checks"] = rec.monitor_checks
        return out

    def metrics_table(self, settle_s: float = 2.0) -> list[dict[str, Any]]:
        """One row of metrics per robot, with its label."""
        return [{"robot": i, "label": s.label, **self.metrics(i, settle_s)} for i, s in enumerate(self.specs)]


def _event_metrics(rec: RobotRecord, dt_s: float) -> dict[str, Any]:
    """The metrics that need no logs (same definitions as :meth:`SimulationResult.metrics`)."""
    touch = [e for e in rec.events if e.kind == "touch-down"]
    out: dict[str, Any] = {"fell": rec.fell, "fall_time_s": rec.fall_time_s, "fall_reason": rec.fall_reason,
                           "simulated_s": rec.steps_simulated * dt_s, "steps": len(touch)}
    out["step_period_s"] = float(np.mean(np.diff([e.time_s for e in touch]))) if len(touch) >= 2 else None
    lengths = []
    for a, b in itertools.pairwise(rec.footprints):
        if a.side != b.side and b.time_s > 0:
            h = math.atan2(math.sin(a.yaw) + math.sin(b.yaw), math.cos(a.yaw) + math.cos(b.yaw))
            lengths.append(abs((b.x - a.x) * math.cos(h) + (b.y - a.y) * math.sin(h)))
    out["step_length_m"] = float(np.mean(lengths)) if lengths else None
    return out

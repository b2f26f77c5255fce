"""Random command sequences inside the envelope, and the invariants a batch run must keep.

The envelope tested: speed ``v ∈ [−0.3, 0.3]`` m/s, curvature ``|κ| ≤ 3`` 1/m, a new command every
0.5–3 s, then a stop (docs/spec-notes.md §10). Each sequence is seeded, so a failure names the seed that reproduces
it with the single simulator: ``Simulator(commands=sequence(seed, ...))``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from morphwalk.commands import CommandSchedule
from morphwalk.parameters import Parameters

from .result import BatchResult
from .spec import RobotSpec

#: The envelope of the robustness suite.
SPEED_RANGE_M_S = (-0.3, 0.3)
CURVATURE_RANGE_1_M = (-3.0, 3.0)
INTERVAL_RANGE_S = (0.5, 3.0)

#: Time left after the stop for the robot to come to rest [s].
SETTLE_AFTER_STOP_S = 4.0


def sequence(seed: int, duration_s: float, *, speed_range: tuple[float, float] = SPEED_RANGE_M_S,
             curvature_range: tuple[float, float] = CURVATURE_RANGE_1_M,
             interval_s: tuple[float, float] = INTERVAL_RANGE_S) -> CommandSchedule:
    """Random commands until ``duration_s − 4 s``, then a stop (seeded)."""
    return CommandSchedule.random(seed, duration_s=duration_s, interval_s=interval_s, speed_range=speed_range,
                                  curvature_range=curvature_range, stop_at_s=duration_s - SETTLE_AFTER_STOP_S)


def sequence_specs(seeds: range | list[int], duration_s: float, parameters: Parameters | None = None,
                   **kwargs: Any) -> list[RobotSpec]:
    """One :class:`RobotSpec` per seed, with :func:`sequence` commands."""
    params = parameters if parameters is not None else Parameters()
    return [RobotSpec(parameters=params, commands=sequence(seed, duration_s, **kwargs), label=f"seed {seed}")
            for seed in seeds]


@dataclass
class InvariantReport:
    """Invariants over a batch (from the online monitors and the events).

    Attributes:
        robots: Robots checked.
        falls: ``(robot, time_s, reason)`` of every fall.
        max_zmp_outside_support_m: Largest distance of the applied ZMP outside the support region [m].
        feet_overlap_robots: Robots whose soles overlapped at some checked step.
        airborne_robots: Robots with both feet off the floor at some checked step.
        not_standing_at_end: Robots that did not come to rest (no "stand" after the last "stop").
        longest_swing_s: The longest single support (lift-off to touch-down, or to the fall) [s].
        longest_swing_robot: The robot it happened to (``-1``: no step).
    """

    robots: int
    falls: list[tuple[int, float, str]] = field(default_factory=list)
    max_zmp_outside_support_m: float = 0.0
    feet_overlap_robots: list[int] = field(default_factory=list)
    airborne_robots: list[int] = field(default_factory=list)
    not_standing_at_end: list[int] = field(default_factory=list)
    longest_swing_s: float = 0.0
    longest_swing_robot: int = -1

    @property
    def fall_rate(self) -> float:
        return len(self.falls) / self.robots if self.robots else 0.0

    @property
    def ok(self) -> bool:
        """No fall, the ZMP inside S (1e-9 m), soles apart, a foot down, at rest at the end."""
        return not (self.falls or self.feet_overlap_robots or self.airborne_robots or self.not_standing_at_end) \
            and self.max_zmp_outside_support_m < 1e-9


def check_invariants(result: BatchResult) -> InvariantReport:
    """Summarise a batch run with monitors (``run(..., monitor_every=k)``) as an :class:`InvariantReport`."""
    report = InvariantReport(len(result))
    for i, rec in enumerate(result.records):
        if rec.fell:
            report.falls.append((i, float(rec.fall_time_s or np.nan), rec.fall_reason or ""))
        report.max_zmp_outside_support_m = max(report.max_zmp_outside_support_m, rec.max_zmp_outside_support_m)
        if rec.feet_overlap_checks:
            report.feet_overlap_robots.append(i)
        if rec.both_feet_lifted_checks:
            report.airborne_robots.append(i)
        lifted_at = None
        for e in rec.events:
            if e.kind == "lift-off":
                lifted_at = e.time_s
            elif e.kind in ("touch-down", "fall") and lifted_at is not None:
                if e.time_s - lifted_at > report.longest_swing_s:
                    report.longest_swing_s, report.longest_swing_robot = e.time_s - lifted_at, i
                lifted_at = None
        kinds = [e.kind for e in rec.events if e.kind in ("stop", "stand", "walk", "recover")]
        if not rec.fell and (not kinds or kinds[-1] != "stand"):
            report.not_standing_at_end.append(i)
    return report

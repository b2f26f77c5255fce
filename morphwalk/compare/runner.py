"""Run one scenario with both controllers, and the same push map for both.

A scenario (built-in, file, or one of :data:`EXTRA_SCENARIOS`) gives the parameters, the command
schedule, the given path and the pushes; morphwalk runs it with its own :class:`Simulator`, placo with
:class:`~morphwalk.compare.placo_walker.PlacoWalker` on the same point mass, and
:func:`~morphwalk.compare.metrics.comparison_metrics` scores both logs the same way.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from morphwalk.commands import Command
from morphwalk.parameters import Parameters
from morphwalk.pushes import Push
from morphwalk.results import SimulationResult
from morphwalk.scenarios.loader import Override, Scenario, load_scenario, loads_scenario

from .metrics import comparison_metrics
from .placo_walker import PlacoSettings, PlacoWalker

CONTROLLERS = ("morphwalk", "placo")
#: The optional variant: placo with its step adjustment (``update_supports``).
STEP_ADJUSTMENT = "placo-adjust"

#: Scenarios made for the comparison (besides the built-ins): a speed step response.
EXTRA_SCENARIOS: dict[str, str] = {
    "speed-step": """
name = "speed-step"
description = "Speed steps 0.1 -> 0.25 -> 0.1 m/s every 6 s walking straight, then a stop."
duration_s = 22.0

[commands]
entries = [
    { time_s = 0.0, speed = 0.1, curvature = 0.0 },
    { time_s = 6.0, speed = 0.25, curvature = 0.0 },
    { time_s = 12.0, speed = 0.1, curvature = 0.0 },
    { time_s = 18.0, step = false },
]
""",
    "curvature-step": """
name = "curvature-step"
description = "Curvature steps 0 -> 1.5 -> -1.5 -> 0 1/m every 5 s at 0.2 m/s, then a stop."
duration_s = 24.0

[commands]
entries = [
    { time_s = 0.0, speed = 0.2, curvature = 0.0 },
    { time_s = 5.0, speed = 0.2, curvature = 1.5 },
    { time_s = 10.0, speed = 0.2, curvature = -1.5 },
    { time_s = 15.0, speed = 0.2, curvature = 0.0 },
    { time_s = 20.0, step = false },
]
""",
}


def load_comparison_scenario(source: str | Path, overrides: Sequence[Override] = ()) -> Scenario:
    """A built-in scenario, a file, a run directory or one of :data:`EXTRA_SCENARIOS` (by name)."""
    if isinstance(source, str) and source in EXTRA_SCENARIOS:
        return loads_scenario(EXTRA_SCENARIOS[source], default_name=source, overrides=overrides)
    return load_scenario(source, overrides)


@dataclass
class Comparison:
    """Both controllers' runs of one scenario and their figures of merit.

    Attributes:
        scenario: The scenario run.
        results: ``{"morphwalk": SimulationResult, "placo": SimulationResult}``.
        metrics: ``{"morphwalk": {...}, "placo": {...}}`` (see :mod:`morphwalk.compare.metrics`).
        placo_replan_ms: Mean wall time of one placo replan [ms].
    """

    scenario: Scenario
    results: dict[str, SimulationResult]
    metrics: dict[str, dict[str, Any]]
    placo_replan_ms: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """``{"scenario": name, "controllers": {"morphwalk": {...}, "placo": {...}}}``."""
        return {"scenario": self.scenario.name, "duration_s": self.extra.get("duration_s", self.scenario.duration_s),
                "seed": self.scenario.seed,
                "controllers": self.metrics, "placo_replan_ms": self.placo_replan_ms}


def compare_scenario(scenario: Scenario, settings: PlacoSettings | None = None,
                     duration_s: float | None = None, step_adjustment: bool = False) -> Comparison:
    """Run ``scenario`` with both controllers and score them.

    Args:
        scenario: The scenario.
        settings: placo's set-up (default :class:`PlacoSettings`).
        duration_s: Override the scenario's duration [s].
        step_adjustment: Also run placo with its step adjustment, as controller ``"placo-adjust"``.
    """
    duration = float(duration_s if duration_s is not None else scenario.duration_s)
    ours = scenario.simulator().run(duration)
    walker = PlacoWalker(scenario.parameters, scenario.commands, scenario.build_path(), scenario.pushes,
                         scenario.resolved_initial_pose(), settings)
    theirs = walker.run(duration)
    results = {"morphwalk": ours, "placo": theirs}
    metrics = {name: comparison_metrics(res, scenario.commands) for name, res in results.items()}
    replan = 1e3 * float(np.mean(walker.replan_wall_s)) if walker.replan_wall_s else None
    metrics["placo"]["planned_zmp_outside_support_m"] = float(theirs.zmp_phase.max()) if theirs.n else None
    if step_adjustment:
        base = settings if settings is not None else PlacoSettings()
        adjusted = PlacoWalker(scenario.parameters, scenario.commands, scenario.build_path(), scenario.pushes,
                               scenario.resolved_initial_pose(), dataclasses.replace(base, step_adjustment=True))
        results[STEP_ADJUSTMENT] = adjusted.run(duration)
        metrics[STEP_ADJUSTMENT] = comparison_metrics(results[STEP_ADJUSTMENT], scenario.commands)
        metrics[STEP_ADJUSTMENT]["step_adjustments"] = adjusted.adjustments
    return Comparison(scenario, results, metrics, replan, {"duration_s": duration})


# -- push maps -------------------------------------------------------------------------------------


@dataclass
class PushGrid:
    """The push grid both controllers get (robot-relative directions, Δv, phases of a step).

    Attributes:
        directions: Number of directions, evenly from −180°.
        delta_v_m_s: Push magnitudes Δv = J/m [m/s], increasing.
        phases: Push times per step, from a touch-down of the unpushed run.
        speed_m_s: Walking speed [m/s] (straight).
        push_duration_s: Push duration [s].
        after_s: A robot still up this long after the push survived [s].
        settle_s: Walking time before the push window [s].
    """

    directions: int = 8
    delta_v_m_s: tuple[float, ...] = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7)
    phases: int = 4
    speed_m_s: float = 0.15
    push_duration_s: float = 0.1
    after_s: float = 2.5
    settle_s: float = 4.0

    @property
    def directions_rad(self) -> np.ndarray:
        return -math.pi + 2 * math.pi * np.arange(self.directions) / self.directions


def morphwalk_push_map(grid: PushGrid, parameters: Parameters | None = None, workers: int | None = 1) -> Any:
    """morphwalk's map through its batch engine (:func:`morphwalk.batch.pushmap.push_map`)."""
    from morphwalk.batch.pushmap import push_map

    return push_map(gaits=("walking",), speed_m_s=grid.speed_m_s, directions=grid.directions,
                    delta_v_m_s=list(grid.delta_v_m_s), phases=grid.phases, push_duration_s=grid.push_duration_s,
                    after_s=grid.after_s, settle_s=grid.settle_s, parameters=parameters, workers=workers)


def placo_push_map(grid: PushGrid, parameters: Parameters | None = None,
                   settings: PlacoSettings | None = None) -> Any:
    """placo's map, one walker per push (placo's planner state cannot be batched).

    Push times are phases of a step counted from a touch-down of placo's unpushed run after
    ``settle_s`` (phase 0 = the start of double support), directions relative to the heading there,
    as morphwalk's map does. Along each (direction, phase) the Δv grid is walked upward and stops at
    the first fall: larger pushes are counted as falls (the largest survivable Δv, what the map
    reports, is unchanged by this shortcut).
    """
    from morphwalk.batch.pushmap import PushMapResult, one_step_capture_bound

    params = parameters if parameters is not None else Parameters()
    cmd = Command(speed=grid.speed_m_s)
    wall0 = _time.perf_counter()
    probe = PlacoWalker(params, cmd, settings=settings)
    period = probe.step_period_s
    unpushed = probe.run(grid.settle_s + 2 * period + 0.1)
    touch = [e.time_s for e in unpushed.events if e.kind == "touch-down" and e.time_s >= grid.settle_s]
    t0 = touch[0]
    phase_grid = np.arange(grid.phases) / grid.phases
    times = [t0 + float(ph) * period for ph in phase_grid]
    dt = params.simulation.dt_s
    headings = [float(unpushed.reference_pose_in_world[min(round(t / dt), unpushed.n - 1), 2]) for t in times]
    dirs = grid.directions_rad
    dvs = np.asarray(grid.delta_v_m_s, dtype=float)
    survived = np.zeros((len(dirs), len(dvs), grid.phases), dtype=bool)
    runs = 0
    for di, d in enumerate(dirs):
        for pi, (t, h) in enumerate(zip(times, headings, strict=True)):
            for vi, dv in enumerate(dvs):
                push = Push.from_velocity_change(t, float(dv), h + float(d), params.robot.mass_kg, grid.push_duration_s)
                res = PlacoWalker(params, cmd, pushes=[push], settings=settings).run(t + grid.after_s, log=False)
                runs += 1
                if res.fell:
                    break
                survived[di, vi, pi] = True
    b0, b1 = one_step_capture_bound(dirs, params, grid.push_duration_s)
    return PushMapResult(("walking",), dirs, dvs, phase_grid, {"walking": survived}, grid.speed_m_s, 0.0,
                         grid.push_duration_s, b0, b1, _time.perf_counter() - wall0, {"robots": runs}, params)


# -- table -----------------------------------------------------------------------------------------

#: Columns of the comparison table: (key, header, scale, format).
TABLE_COLUMNS: tuple[tuple[str, str, float, str], ...] = (
    ("fell", "fell", 1.0, ""),
    ("mean_speed_error", "speed error [mm/s]", 1e3, ".1f"),
    ("lateral_error_rms_m", "lateral error RMS [mm]", 1e3, ".1f"),
    ("response_time_s", "response [s]", 1.0, ".2f"),
    ("stop_time_s", "stop time [s]", 1.0, ".2f"),
    ("stop_distance_m", "stop distance [mm]", 1e3, ".0f"),
    ("max_zmp_outside_support_m", "desired ZMP outside [mm]", 1e3, ".1f"),
    ("compute_us_per_step", "compute [µs/step]", 1.0, ".0f"),
)


def _cell(value: Any, scale: float, fmt: str, metrics: dict[str, Any]) -> str:
    if isinstance(value, bool):
        return f"at {metrics['fall_time_s']:.2f} s" if value else "no"
    if value is None:
        return "–"
    return format(value * scale, fmt)


def comparison_table(comparisons: Sequence[Comparison]) -> str:
    """A Markdown table, one row per scenario and controller."""
    head = "| scenario | controller | " + " | ".join(h for _, h, _, _ in TABLE_COLUMNS) + " |"
    rule = "|" + "---|" * (len(TABLE_COLUMNS) + 2)
    rows = [head, rule]
    for c in comparisons:
        for name in c.metrics:
            m = c.metrics[name]
            cells = [_cell(m.get(k), s, f, m) for k, _, s, f in TABLE_COLUMNS]
            label = c.extra.get("label", c.scenario.name)
            rows.append(f"| {label} | {name} | " + " | ".join(cells) + " |")
    return "\n".join(rows) + "\n"

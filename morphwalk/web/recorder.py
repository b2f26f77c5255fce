"""Recording a live session as a run directory that ``morphwalk run`` can replay exactly.

The recorder keeps two things while the robot walks:

* the command stream, as ``(time_s, Command)`` at the exact control step where each new command
  was first used, and every push with its exact start time; written as the ``[commands]`` schedule
  and the ``[[pushes]]`` of ``scenario.toml``, so that re-simulating it reproduces the session;
* the logs, by advancing the simulator with its own :meth:`~morphwalk.simulator.Simulator.run` in
  short chunks, so ``trajectory.csv`` has the very samples (and columns) of ``morphwalk run``.

A reset ends a *segment*: the first goes to ``DIR``, later ones to ``DIR/reset-1``, ``DIR/reset-2``, ...
each a complete run directory (``scenario.toml``, ``trajectory.csv``, ``events.json``,
``footprints.csv``, ``summary.json``, figures).
"""

from __future__ import annotations

import datetime as _dt
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from morphwalk import __version__
from morphwalk.commands import Command, CommandSchedule
from morphwalk.parameters import Parameters
from morphwalk.pushes import Push
from morphwalk.results import CHANNELS, SimulationResult, atomic_write_text
from morphwalk.rundir import RunDirectory, run_summary

#: Chunks kept before they are merged into one block (bounds the number of small arrays).
MERGE_EVERY_CHUNKS = 256


def concatenate_results(parameters: Parameters, parts: list[SimulationResult]) -> SimulationResult:
    """One :class:`SimulationResult` holding the samples of ``parts`` one after the other (logs only)."""
    total = sum(p.n for p in parts)
    out = SimulationResult(parameters, total)
    i = 0
    for part in parts:
        for name in CHANNELS:
            getattr(out, name)[i: i + part.n] = getattr(part, name)[: part.n]
        i += part.n
    out.n = total
    return out


class SegmentRecorder:
    """Records one segment (from a start or reset to the next reset or the end) of a live session.

    Args:
        parameters: The parameters of the simulator.
        dt_s: Control period [s].
    """

    def __init__(self, parameters: Parameters) -> None:
        self.parameters = parameters
        self.dt_s = parameters.simulation.dt_s
        self.log_every = parameters.simulation.log_every
        self.entries: list[tuple[float, Command]] = []
        self.live_pushes: list[Push] = []
        self.steps = 0
        self.compute_s = 0.0
        self._last: Command | None = None
        self._blocks: list[SimulationResult] = []
        self._chunks: list[SimulationResult] = []
        self._pending_steps = 0                  # steps not yet run because they would split a log period

    def __repr__(self) -> str:
        return (f"SegmentRecorder({self.steps} steps, {len(self.entries)} commands, "
                f"{len(self.live_pushes)} live pushes)")

    @property
    def duration_s(self) -> float:
        """Simulated time recorded [s] (a whole number of control periods)."""
        return self.steps * self.dt_s

    def note_command(self, time_s: float, command: Command) -> None:
        """Called by the command source at every control step: keeps each new command with its time."""
        if command is not self._last and command != self._last:
            self.entries.append((time_s, command))
        self._last = command

    def note_push(self, push: Push) -> None:
        """A push applied live (its ``start_s`` is the exact simulated time it starts)."""
        self.live_pushes.append(push)

    def advance(self, simulator: Any, n_steps: int) -> int:
        """Advance ``simulator`` by about ``n_steps`` control steps, logging them.

        Steps are run in whole multiples of ``log_every`` (the rest waits for the next call), so the
        logged samples are those that one long :meth:`Simulator.run` would log.

        Returns:
            The number of steps run (fewer if the robot fell).
        """
        self._pending_steps += n_steps
        chunk = (self._pending_steps // self.log_every) * self.log_every
        if chunk <= 0 or simulator.fell:
            return 0
        self._pending_steps -= chunk
        t0 = simulator.step_index
        result = simulator.run(chunk * self.dt_s)
        ran = simulator.step_index - t0
        self.steps += ran
        self.compute_s += result.wall_time_s
        self._chunks.append(result)
        if len(self._chunks) >= MERGE_EVERY_CHUNKS:
            self._blocks.append(concatenate_results(self.parameters, self._chunks))
            self._chunks = []
        return ran

    def result(self, simulator: Any) -> SimulationResult:
        """The recorded logs with the simulator's events and footprints, as from ``Simulator.run``."""
        res = concatenate_results(self.parameters, [*self._blocks, *self._chunks])
        res.events = list(simulator.events)
        res.footprints = list(simulator.footprints)
        res.fell = simulator.fell
        res.fall_reason = simulator.fall_reason
        res.fall_time_s = simulator.time_s if simulator.fell else None
        res.wall_time_s = self.compute_s
        given = getattr(simulator, "given_path", None)
        if given is not None:
            res.path_points = given.sample()
        return res

    def schedule(self) -> CommandSchedule:
        """The recorded command stream as a schedule (``Command()`` before the first entry)."""
        return CommandSchedule(self.entries or [(0.0, Command())])


def recorded_scenario(base: Any, recorder: SegmentRecorder, *, name: str, scenario_pushes: tuple[Push, ...]) -> Any:
    """The scenario that replays a segment: the base scenario with the recorded schedule and pushes.

    Args:
        base: The :class:`~morphwalk.scenarios.loader.Scenario` the session started from.
        recorder: The segment.
        name: Name of the recorded scenario.
        scenario_pushes: The pushes of the base scenario that fall inside the segment.
    """
    import dataclasses

    pushes = sorted([*scenario_pushes, *recorder.live_pushes], key=lambda p: p.start_s)
    description = (f"Live session recorded by morphwalk {__version__} (from {base.name}): "
                   f"{recorder.duration_s:.3f} s, {len(recorder.entries)} commands, {len(pushes)} pushes.")
    return dataclasses.replace(base, name=name, description=description, duration_s=recorder.duration_s,
                               commands=recorder.schedule(), pushes=tuple(pushes),
                               initial_pose=base.resolved_initial_pose(), source=None)


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_segment(final: Path, base: Any, recorder: SegmentRecorder, simulator: Any, *,
                  scenario_pushes: tuple[Push, ...], live: dict[str, Any], figures: bool = True,
                  warn: Callable[[str], None] | None = None) -> Path | None:
    """Write one segment as a run directory (atomically: staged, then renamed into place).

    Args:
        final: The run directory to create (must not exist or be empty).
        base: The base scenario.
        recorder: The segment.
        simulator: The simulator that ran it (events, footprints, fall).
        scenario_pushes: Pushes of the base scenario that started inside the segment.
        live: Session figures to store under ``summary["live"]``.
        figures: Also draw the PNG figures (needs matplotlib; a failure is a warning).
        warn: Called with a message when the figures cannot be drawn.

    Returns:
        ``final``, or ``None`` when the segment holds no step.
    """
    if recorder.steps == 0:
        return None
    scenario = recorded_scenario(base, recorder, name=f"live-{base.name}", scenario_pushes=scenario_pushes)
    result = recorder.result(simulator)
    header = (f"Live session recorded by morphwalk {__version__}: the command stream and pushes with their exact\n"
              "times. Running this file with `morphwalk run scenario.toml --out DIR` reproduces trajectory.csv.")
    run_dir = RunDirectory(final)
    with run_dir as staging:
        atomic_write_text(staging / "scenario.toml", scenario.to_toml(header))
        result.save(staging)
        skipped: dict[str, str] = {}
        if figures and result.n > 1:
            try:
                from morphwalk import plotting

                plotting.save_figures(result, staging)
            except Exception as exc:  # figures are a convenience: never lose the recording for them
                skipped["figures"] = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                if warn is not None:
                    warn(f"figures skipped: {skipped['figures']}")
        summary = run_summary(scenario, result, final, source=base.source)
        summary["interrupted"] = False
        summary["created"] = _dt.datetime.now().astimezone().isoformat(timespec="seconds")
        summary["exit_code"] = 1 if result.fell else 0
        summary["live"] = {**live, "commands": len(recorder.entries), "live_pushes": len(recorder.live_pushes)}
        if skipped:
            summary["skipped"] = skipped
        files = sorted(p.relative_to(staging).as_posix() for p in staging.rglob("*") if p.is_file())
        summary["files"] = sorted([*files, "summary.json"])
        atomic_write_text(staging / "summary.json", json.dumps(_clean(summary), indent=2, ensure_ascii=False) + "\n")
        run_dir.commit()
    return final


def segment_dir(root: Path, index: int) -> Path:
    """Where segment ``index`` (0 = before any reset) is written."""
    return root if index == 0 else root / f"reset-{index}"


__all__ = ["SegmentRecorder", "concatenate_results", "recorded_scenario", "segment_dir", "write_segment"]

"""Robots in the kernel's layout: their records, the shared input tables, and the buffers drained into
Python objects between kernel calls.

:class:`Robots` is what both views use: :class:`morphwalk.Simulator` holds one robot,
:class:`morphwalk.batch.BatchSimulator` many. It builds the :data:`~morphwalk.engine.layout.STATE`
and :data:`~morphwalk.engine.layout.PARAMS` records, the :class:`~morphwalk.engine.kernel.Tables`
(given paths, command schedules and pushes, each stored once however many robots share it), and
the preallocated event and log buffers; :meth:`Robots.advance` calls the kernel up to a step and
drains the buffers: events become :class:`~morphwalk.results.Event` objects (falls with their
messages), log samples go to a sink.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numba
import numpy as np

from morphwalk.commands import CommandSchedule
from morphwalk.engine import kernel
from morphwalk.engine.jit import recarray
from morphwalk.engine.layout import (
    EV_LIFT_OFF,
    EV_PUSH,
    EV_STAND,
    EV_TOUCH_DOWN,
    EVENT,
    EVENT_NAMES,
    FALL_CAPTURE_POINT,
    FALL_COM_OUT,
    FALL_FRAME_SINGULAR,
    FALL_RADIUS_RATIO,
    LOG,
    SIDES,
    initial_states,
    parameter_record,
)
from morphwalk.geometry.frames import singular_frame_message
from morphwalk.parameters import Parameters
from morphwalk.paths.given import GivenPath
from morphwalk.pushes import Push
from morphwalk.results import Event, Footprint

#: Events a robot's buffer holds between drains (besides room for one step's worth): at most this
#: many, and fewer for large batches (:func:`event_capacity`).
EVENT_CAPACITY = 256


def event_capacity(n_robots: int) -> int:
    """Events per robot between drains: 256 for one robot, down to 8 for a million (~4 MB each way)."""
    return int(min(EVENT_CAPACITY, max(8, (1 << 22) // (EVENT.itemsize * max(n_robots, 1)) * 8)))

#: Chunks of robots each thread takes in turn in the parallel run, per thread (:func:`parallel_chunk`).
CHUNKS_PER_THREAD = 32


def parallel_chunk(n_robots: int, threads: int) -> int:
    """Robots per chunk of the parallel run: a thread takes the next chunk when it is done with its
    own, so a thread slowed down (a core shared with other work, robots that fall early) no longer
    holds back the others, as one equal block per thread did. Fewer robots than chunks: 0, numba's
    own split."""
    return n_robots // (threads * CHUNKS_PER_THREAD)

#: A log sink: called with each drained chunk (robot index per sample, samples as LOG records).
LogSink = Callable[["LogChunk"], None]


@dataclass
class LogChunk:
    """Log samples drained from the kernel's buffer: ``samples[k]`` belongs to robot ``robots[k]``.

    The arrays are only valid during the sink call (copy what you keep).
    """

    robots: np.ndarray
    samples: np.ndarray


@dataclass
class RobotRecord:
    """What one robot leaves behind besides its logs: events, footprints, fall, monitors."""

    events: list[Event] = field(default_factory=list)
    footprints: list[Footprint] = field(default_factory=list)
    fell: bool = False
    fall_time_s: float | None = None
    fall_reason: str | None = None
    steps_simulated: int = 0
    max_zmp_outside_support_m: float = 0.0
    feet_overlap_checks: int = 0
    both_feet_lifted_checks: int = 0
    monitor_checks: int = 0


@dataclass
class RobotInputs:
    """What one robot starts from (checked by the caller)."""

    parameters: Parameters
    schedule: CommandSchedule | None
    path: GivenPath | None
    pushes: tuple[Push, ...]
    initial_pose: tuple[float, float, float]


def fall_message(code: int, a: float, b: float, parameters: Parameters) -> str:
    """The fall reason for a kernel fall code and its numbers."""
    sim = parameters.simulation
    if code == FALL_FRAME_SINGULAR:
        return f"geometry: {singular_frame_message(a, b)}"
    if code == FALL_RADIUS_RATIO:
        return (f"geometry: 1 + κΔw must be > 0 (the COM may not reach the arc centre); got κ = {a}, "
                f"Δw = {b}")
    if code == FALL_COM_OUT:
        return f"the COM left the support region by {a:.3f} m (> {sim.fall_com_distance_m:g} m)"
    if code == FALL_CAPTURE_POINT:
        return (f"the capture point stayed more than {sim.fall_capture_margin_m:g} m outside the support region "
                f"for {sim.fall_time_s:g} s")
    raise ValueError(f"unknown fall code {code}")


class Robots:
    """N robots in the kernel's layout (see the module docstring).

    Args:
        robots: The robots' inputs (all with the same ``simulation.dt_s``).
        keep_events: ``False`` drops the events (and footprints) when the buffers are drained:
            for very large batches that only need falls and monitors.
    """

    def __init__(self, robots: Sequence[RobotInputs], *, keep_events: bool = True) -> None:
        self.inputs = list(robots)
        n = len(self.inputs)
        self.keep_events = keep_events
        self.dt_s = self.inputs[0].parameters.simulation.dt_s
        index: dict[Parameters, int] = {}          # equal parameters share one record
        unique: list[np.ndarray] = []
        which = np.empty(n, dtype=np.int64)
        for i, r in enumerate(self.inputs):
            j = index.get(r.parameters)
            if j is None:
                j = index[r.parameters] = len(unique)
                unique.append(parameter_record(r.parameters))
            which[i] = j
        self.params = np.concatenate(unique)[which]
        pose = np.array([r.initial_pose for r in self.inputs], dtype=float).reshape(n, 3)
        self.states = initial_states(pose[:, 0], pose[:, 1], pose[:, 2], self.params["foot_distance_m"])
        self._paths: list[GivenPath] = []
        self._schedules: list[CommandSchedule] = []
        self._push_sets: list[tuple[Push, ...]] = []
        self.tables = self._build_tables()
        for i in np.nonzero(self.params["path_id"] >= 0)[0]:
            x, y, h, k = self.inputs[i].path.pose_at(0.0)     # type: ignore[union-attr]
            st = self.states[i: i + 1]
            st["ref_x"], st["ref_y"], st["ref_heading"], st["ref_kappa"] = x, y, h, k
        self.event_capacity = event_capacity(n)
        self.events = np.zeros((n, self.event_capacity + kernel.EVENTS_PER_STEP + self.tables.pushes.shape[1]),
                               dtype=EVENT)
        self.logs = np.zeros((n, 0), dtype=LOG)
        feet = zip(self.states["foot_x"].tolist(), self.states["foot_y"].tolist(), self.states["foot_yaw"].tolist(),
                   strict=True)
        self.records = [RobotRecord(footprints=[Footprint(0.0, "left", fx[0], fy[0], fyaw[0]),
                                                Footprint(0.0, "right", fx[1], fy[1], fyaw[1])])
                        for fx, fy, fyaw in feet]
        self._reported = np.zeros(n, dtype=bool)
        self.scratch = np.zeros((numba.config.NUMBA_NUM_THREADS, 4, 17))     # polygons, per thread
        self._views_key: tuple[int, int] | None = None
        self._views: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] = ()  # type: ignore[assignment]

    # -- tables ---------------------------------------------------------------------------------
    def _build_tables(self) -> kernel.Tables:
        path_ids: dict[int, int] = {}
        sched_ids: dict[int, int] = {}
        push_ids: dict[tuple[Push, ...], int] = {(): 0}
        self._push_sets = [()]
        n = len(self.inputs)
        path_id = np.full(n, -1, dtype=np.int64)
        sched_id = np.zeros(n, dtype=np.int64)
        push_id = np.zeros(n, dtype=np.int64)
        default = CommandSchedule([])
        for i, r in enumerate(self.inputs):
            if r.path is not None:
                j = path_ids.get(id(r.path))
                if j is None:
                    j = path_ids[id(r.path)] = len(self._paths)
                    self._paths.append(r.path)
                path_id[i] = j
            sched = r.schedule if r.schedule is not None else default
            j = sched_ids.get(id(sched))
            if j is None:
                j = sched_ids[id(sched)] = len(self._schedules)
                self._schedules.append(sched)
            sched_id[i] = j
            j = push_ids.get(r.pushes)
            if j is None:
                j = push_ids[r.pushes] = len(self._push_sets)
                self._push_sets.append(r.pushes)
            push_id[i] = j
        p = self.params
        p["path_id"], p["schedule_id"], p["push_id"] = path_id, sched_id, push_id
        given = path_id >= 0
        if given.any():
            p["path_segment_m"][given] = np.array([path.segment_length_m for path in self._paths])[path_id[given]]
            p["path_length_m"][given] = np.array([path.length_m for path in self._paths])[path_id[given]]
            p["path_segments"][given] = np.array([len(path.kappas) for path in self._paths])[path_id[given]]
        n_seg = max((len(p.kappas) for p in self._paths), default=1)
        paths = np.zeros((max(len(self._paths), 1), 4, n_seg + 1))
        for j, path in enumerate(self._paths):
            m = len(path.kappas)
            paths[j, kernel.PATH_X, : m + 1] = path.xs
            paths[j, kernel.PATH_Y, : m + 1] = path.ys
            paths[j, kernel.PATH_HEADING, : m + 1] = path.hs
            paths[j, kernel.PATH_KAPPA, :m] = path.kappas
        m = max(len(s) for s in self._schedules)
        schedules = np.zeros((len(self._schedules), m, 6))
        schedules[:, :, kernel.SCHEDULE_TIME] = np.inf
        for j, sched in enumerate(self._schedules):
            for k, (t, c) in enumerate(zip(sched.times_s, sched.commands, strict=True)):
                schedules[j, k] = (t, c.speed, c.curvature, c.yaw_rate, c.lateral_speed, float(c.wants_to_walk))
        return kernel.Tables(paths, schedules, self._push_table())

    def _push_table(self) -> np.ndarray:
        m = max(1, max(len(p) for p in self._push_sets))
        table = np.zeros((len(self._push_sets), m, 4))
        table[:, :, kernel.PUSH_START] = table[:, :, kernel.PUSH_END] = np.inf
        for j, pushes in enumerate(self._push_sets):
            for k, push in enumerate(pushes):
                fx, fy = push.force_in_world()
                table[j, k] = (push.start_s, push.end_s, fx, fy)
        return table

    def set_pushes(self, i: int, pushes: tuple[Push, ...]) -> None:
        """Give robot ``i`` these pushes from now on (a live push)."""
        self.inputs[i].pushes = pushes
        if len(self.inputs) == 1:                  # one robot: its set replaces the former (a bounded table)
            self._push_sets = [(), pushes]
        else:
            self._push_sets.append(pushes)
        self.params[i: i + 1]["push_id"] = len(self._push_sets) - 1
        self.tables = self.tables._replace(pushes=self._push_table())
        width = self.event_capacity + kernel.EVENTS_PER_STEP + self.tables.pushes.shape[1]
        if width > self.events.shape[1]:
            grown = np.zeros((self.events.shape[0], width), dtype=EVENT)
            grown[:, : self.events.shape[1]] = self.events
            self.events = grown

    def robot_pushes(self, i: int, j: int) -> Push:
        """Push ``j`` of robot ``i``'s push set."""
        return self._push_sets[int(self.params[i]["push_id"])][j]

    # -- running --------------------------------------------------------------------------------
    def allocate_logs(self, samples: int) -> None:
        """A log buffer of ``samples`` samples per robot (0: no logs)."""
        if self.logs.shape[1] != samples:
            self.logs = np.zeros((len(self.inputs), samples), dtype=LOG)

    def views(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """States, parameters, events and logs as the kernel takes them (see :func:`recarray`)."""
        key = (id(self.events), id(self.logs))
        if self._views_key != key:
            self._views = (recarray(self.states), recarray(self.params), recarray(self.events), recarray(self.logs))
            self._views_key = key
        return self._views

    def advance(self, end_step: int, *, use_schedule: bool = True, log_every: int = 0, monitor_every: int = 0,
                parallel: bool = False, sink: LogSink | None = None) -> list[list[Event]]:
        """Run every robot up to step ``end_step`` (or its fall), draining the buffers as they fill.

        Returns:
            Per robot, the events added (falls included).
        """
        new: list[list[Event]] = [[] for _ in self.inputs]
        run = kernel.run_parallel if parallel else kernel.run_serial
        chunk = parallel_chunk(len(self.inputs), numba.get_num_threads()) if parallel else 0
        while True:
            states, params, events, logs = self.views()
            with numba.parallel_chunksize(chunk):
                run(states, params, events, logs, *self.tables, self.scratch, end_step, use_schedule, log_every,
                    monitor_every)
            self.drain(new, sink)
            s = self.states
            if not np.any((s["step_index"] < end_step) & ~s["fell"]):
                return new

    def drain(self, new: list[list[Event]] | None = None, sink: LogSink | None = None) -> None:
        """Turn the buffered events into Python objects and hand the buffered samples to ``sink``."""
        s = self.states
        if sink is not None and self.logs.shape[1]:
            counts = s["n_logged"]
            if len(s) == 1:
                if counts[0]:
                    sink(LogChunk(np.zeros(int(counts[0]), dtype=np.int64), self.logs[0, : counts[0]]))
            elif counts.any():
                rows = np.repeat(np.arange(len(s)), counts)
                cols = np.arange(rows.shape[0]) - np.repeat(np.cumsum(counts) - counts, counts)
                sink(LogChunk(rows, self.logs[rows, cols]))
        s["n_logged"] = 0
        if self.keep_events:
            for i in np.nonzero(s["n_events"])[0]:
                out = self._decode(int(i), self.events[i, : s["n_events"][i]])
                if new is not None:
                    new[i] += out
        s["n_events"] = 0
        for i in np.nonzero(s["fell"] & ~self._reported)[0]:
            self._reported[i] = True
            rec = self.records[i]
            reason = fall_message(int(s["fall_code"][i]), float(s["fall_a"][i]), float(s["fall_b"][i]),
                                  self.inputs[i].parameters)
            rec.fell, rec.fall_reason, rec.fall_time_s = True, reason, float(s["fall_time_s"][i])
            event = Event(rec.fall_time_s, "fall", None, {"reason": reason})
            rec.events.append(event)
            if new is not None:
                new[i].append(event)

    def _decode(self, i: int, buf: np.ndarray) -> list[Event]:
        rec = self.records[i]
        out = []
        for e in buf.tolist():
            time_s, x, y, yaw, index, kind, foot, reflex = e
            if kind == EV_LIFT_OFF:
                data: dict[str, object] = {"x": x, "y": y}
                if reflex:
                    data["reflex"] = True
                event = Event(time_s, "lift-off", SIDES[foot], data)
            elif kind == EV_TOUCH_DOWN:
                data = {"x": x, "y": y, "yaw": yaw}
                if reflex:
                    data["reflex"] = True
                event = Event(time_s, "touch-down", SIDES[foot], data)
                rec.footprints.append(Footprint(time_s, SIDES[foot], x, y, yaw))
            elif kind == EV_PUSH:
                push = self.robot_pushes(i, index)
                event = Event(push.start_s, "push", None, {
                    "force_n": push.force_n, "direction_rad": push.direction_rad, "duration_s": push.duration_s,
                    "delta_v_m_s": push.velocity_change(self.inputs[i].parameters.robot.mass_kg),
                    "com_x": x, "com_y": y})
            elif kind == EV_STAND:
                event = Event(time_s, "stand", None, {"x": x, "y": y})
            else:
                event = Event(time_s, EVENT_NAMES[kind])
            out.append(event)
        rec.events += out
        return out

    def finish(self) -> None:
        """Copy the step counts and monitors into the records."""
        s = self.states
        for i, rec in enumerate(self.records):
            rec.steps_simulated = int(s["step_index"][i])
            rec.monitor_checks = int(s["mon_checks"][i])
            rec.max_zmp_outside_support_m = float(s["mon_zmp_out"][i])
            rec.feet_overlap_checks = int(s["mon_overlap"][i])
            rec.both_feet_lifted_checks = int(s["mon_airborne"][i])


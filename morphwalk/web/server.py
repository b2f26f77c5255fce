"""Steer the walking robot from a browser in real time.

::

    from morphwalk.web.server import serve
    serve("straight", port=8765, record_dir="runs/live-1")   # open http://127.0.0.1:8765/

Three layers, each testable on its own:

* :class:`LiveSession` — the simulator against a wall clock, the current command target, control
  arbitration (one controller, any number of viewers) and the recording; no networking.
* :class:`LiveServer` — the aiohttp application: the page (``morphwalk/web/static/``), the
  WebSocket ``/ws`` and ``/api/state``; one task advances the simulation and broadcasts the state
  at display rate, each client has its own sender so a slow viewer never holds up the others.
  Every request passes the :class:`~morphwalk.web.access.AccessPolicy` (Host, Origin, token).
* :func:`serve` — the blocking entry point for the command line (Ctrl-C or SIGTERM stops cleanly
  and writes the recording; a further signal during the write is refused with a warning);
  :func:`run_live` is its ``async`` core.

One client cannot slow the session down or make it lose data: messages are rate limited (the
latest command held back by the limit is applied when it allows), at most
:data:`MAX_ACTIVE_PUSHES` pushes act at once, resets are rate limited and at most
:data:`MAX_PENDING_SEGMENTS` recorded segments wait to be written.
"""

from __future__ import annotations

import asyncio
import collections
import concurrent.futures
import contextlib
import itertools
import logging
import math
import signal
import sys
import threading
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from morphwalk.commands import Command
from morphwalk.errors import MorphwalkError, require_extra
from morphwalk.pushes import Push
from morphwalk.rundir import check_target
from morphwalk.simulator import Simulator
from morphwalk.web import protocol
from morphwalk.web.access import AccessPolicy, is_loopback, is_wildcard, new_token
from morphwalk.web.protocol import ClientMessage, Limits, ProtocolError
from morphwalk.web.recorder import SegmentRecorder, segment_dir, write_segment

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765

#: The simulation may fall this far behind the wall clock before the gap is dropped [s].
MAX_CATCH_UP_S = 0.25

#: Messages a client may send per second (burst: twice as many); more are dropped with an error.
MESSAGES_PER_S = 100.0

#: Hard cap of a WebSocket frame [bytes]; larger frames close the connection (1009).
#: Frames above :data:`protocol.MAX_MESSAGE_BYTES` but below this get an error message.
WS_MAX_FRAME_BYTES = 64 * 1024

#: Messages waiting for one client before it is considered stuck and disconnected.
MAX_OUTBOX = 256

#: Pushes acting at the same time; one more is refused (``too-many-pushes``) until one ends.
MAX_ACTIVE_PUSHES = 3

#: Resets a second, after a burst of :data:`RESET_BURST`; more are refused (``rate-limited``).
RESETS_PER_S = 1.0
RESET_BURST = 3

#: Recorded segments (ended by a reset) waiting to be written; one more reset is refused (``busy``).
MAX_PENDING_SEGMENTS = 2

#: The achieved speed and curvature use one COM sample every this many control steps (the same
#: samples however the simulation is chunked by the wall clock).
ACHIEVED_SAMPLE_STEPS = 20

#: Refusals (403) logged per 10 s; the rest are counted.
MAX_REFUSAL_LOGS = 20

#: Log of the live server (refused requests, failed ticks).
logger = logging.getLogger("morphwalk.web")

STATIC_DIR = resources.files("morphwalk.web") / "static"


class LiveError(MorphwalkError):
    """The live session cannot start (e.g. the record directory exists and is not empty)."""


class RecordingLostError(LiveError):
    """Part of a recording could not be written (the session ran; its record is incomplete)."""


@dataclass
class SessionStats:
    """Timing figures of a session.

    Attributes:
        sim_s: Simulated time advanced, all segments [s].
        wall_s: Wall time during which the simulation ran (not fallen) [s].
        dropped_s: Simulated time skipped because the machine could not keep up [s].
        compute_s: Time spent computing steps [s].
    """

    sim_s: float = 0.0
    wall_s: float = 0.0
    dropped_s: float = 0.0
    compute_s: float = 0.0

    @property
    def realtime_ratio(self) -> float:
        """Simulated time per wall time (1.0 = real time); ``nan`` before anything ran."""
        return self.sim_s / self.wall_s if self.wall_s > 0 else math.nan

    def to_dict(self) -> dict[str, float | None]:
        ratio = self.realtime_ratio
        return {"sim_s": self.sim_s, "wall_s": self.wall_s, "dropped_s": self.dropped_s,
                "compute_s": self.compute_s, "realtime_ratio": ratio if math.isfinite(ratio) else None}


def _default_scenario() -> Any:
    from morphwalk.scenarios.loader import parse_scenario

    return parse_scenario({"name": "live", "description": "Live session: commands from the browser."},
                          default_name="live")


def resolve_scenario(scenario: Any) -> Any:
    """A :class:`~morphwalk.scenarios.loader.Scenario` from a scenario, a source (name, file, run dir) or ``None``."""
    if scenario is None:
        return _default_scenario()
    if isinstance(scenario, (str, Path)):
        from morphwalk.scenarios.loader import load_scenario

        return load_scenario(scenario)
    return scenario


class AchievedMotion:
    """Speed and curvature the COM actually achieves, averaged over one lateral sway period.

    Over a full sway period the designed side-to-side motion cancels: the chord of the COM path over
    the last period gives the speed, and the turn between the chords of the last two periods, over
    the arc they span, gives the curvature. Both are signed like the command: the speed is negative
    when the chord points behind the robot's heading (walking backward), and the arc length is
    signed the same way, so κ keeps the sign of the commanded curvature either way.

    Args:
        period_s: Lateral period 2π/(ζ√q_w) [s].
    """

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self.samples: collections.deque[tuple[float, float, float]] = collections.deque()
        self.heading_rad = 0.0

    def clear(self) -> None:
        self.samples.clear()

    def add(self, time_s: float, x: float, y: float, heading_rad: float = 0.0) -> None:
        """Add a COM sample [s, m, m] with the robot heading [rad] (older than two periods are dropped)."""
        if self.samples and time_s <= self.samples[-1][0]:
            if time_s < self.samples[-1][0]:
                self.samples.clear()
            else:
                return
        self.samples.append((time_s, x, y))
        self.heading_rad = heading_rad
        while self.samples and time_s - self.samples[0][0] > 2.0 * self.period_s + 0.1:
            self.samples.popleft()

    def _at(self, time_s: float) -> tuple[float, float, float] | None:
        best = None
        for sample in self.samples:
            if sample[0] <= time_s:
                best = sample
            else:
                break
        return best

    def estimate(self) -> tuple[float | None, float | None]:
        """``(speed [m/s], curvature [1/m])``, signed (see the class); ``None`` until enough samples."""
        if not self.samples:
            return None, None
        t2, x2, y2 = self.samples[-1]
        mid = self._at(t2 - self.period_s)
        if mid is None or t2 - mid[0] < 0.5 * self.period_s:
            return None, None
        t1, x1, y1 = mid
        chord = math.hypot(x2 - x1, y2 - y1)
        h = self.heading_rad
        sign = -1.0 if (x2 - x1) * math.cos(h) + (y2 - y1) * math.sin(h) < 0.0 else 1.0
        speed = sign * chord / (t2 - t1)
        first = self._at(t1 - self.period_s)
        if first is None or t1 - first[0] < 0.5 * self.period_s or chord < 0.01:
            return speed, None
        _, x0, y0 = first
        chord0 = math.hypot(x1 - x0, y1 - y0)
        if chord0 < 0.01:
            return speed, None
        turn = math.remainder(math.atan2(y2 - y1, x2 - x1) - math.atan2(y1 - y0, x1 - x0), 2.0 * math.pi)
        return speed, turn / (sign * 0.5 * (chord0 + chord))


class LiveSession:
    """The simulator running in real time, steered by one controlling client.

    The scenario gives the parameters, the initial pose, an optional given path (then the client
    sets only the speed) and scheduled pushes; its command schedule is not used: commands come live.

    Args:
        scenario: A scenario (see :func:`resolve_scenario`); ``None`` for the defaults.
        record_dir: Write the session here (a run directory per segment) on :meth:`close`.
        clock: Wall clock [s] (monotonic).
        time_scale: Simulated seconds per wall second.
        figures: Draw the PNG figures in the recording.
        write_in_background: Write the segment ended by a reset in a worker thread (figures take a
            second or two; the simulation goes on meanwhile). :meth:`close` waits for it. At most
            :data:`MAX_PENDING_SEGMENTS` wait; a reset beyond that is refused (``busy``).

    Attributes:
        written: Run directories written, in order.
        lost: What could not be written (``"DIR: reason"``); empty when the recording is complete.
    """

    def __init__(self, scenario: Any = None, *, record_dir: str | Path | None = None,
                 clock: Callable[[], float] = time.monotonic, time_scale: float = 1.0,
                 figures: bool = True, write_in_background: bool = False) -> None:
        if isinstance(time_scale, bool) or not isinstance(time_scale, (int, float)) \
                or not math.isfinite(time_scale) or not 0.0 < time_scale <= 100.0:
            raise LiveError(f"time_scale = {time_scale!r} is out of range: must be in (0, 100]")
        self.scenario = resolve_scenario(scenario)
        self.parameters = self.scenario.parameters
        self.limits = Limits.from_parameters(self.parameters)
        self.dt_s = self.parameters.simulation.dt_s
        self.clock = clock
        self.time_scale = float(time_scale)
        self.figures = figures
        self.write_in_background = write_in_background
        self._writer: concurrent.futures.ThreadPoolExecutor | None = None
        self._pending: list[tuple[Path, concurrent.futures.Future[Path | None]]] = []
        self.lost: list[str] = []
        self._reset_bucket = _TokenBucket(RESETS_PER_S, RESET_BURST, clock)
        self._segments_ended = 0
        self.record_dir = Path(record_dir) if record_dir is not None else None
        if self.record_dir is not None:
            try:
                check_target(self.record_dir, overwrite=False)
            except MorphwalkError as exc:
                raise LiveError(f"cannot record to {self.record_dir}: {exc}") from exc
        self.given_path = self.scenario.path_spec is not None
        self.stats = SessionStats()
        self.written: list[Path] = []
        self.segment = 0
        self.closed = False
        self.controller: int | None = None
        self._target = Command()
        self._steps_taken = 0
        self._event_cursor = 0
        self._notices: list[dict[str, Any]] = []
        self.achieved = AchievedMotion(self.parameters.controller.lateral_period_s)
        self._wall_mark: float | None = None
        self._owed_s = 0.0
        self._new_segment()

    def __repr__(self) -> str:
        return (f"LiveSession({self.scenario.name!r}, t = {self.simulator.time_s:.3f} s, mode {self.simulator.mode}, "
                f"segment {self.segment}, {'recording' if self.record_dir else 'not recording'})")

    # -- the simulator ---------------------------------------------------------------------------
    def _new_segment(self) -> None:
        sc = self.scenario
        self.simulator = Simulator(sc.parameters, self._command_source, sc.build_path(), sc.pushes,
                                   sc.resolved_initial_pose())
        self.recorder = SegmentRecorder(self.parameters) if self.record_dir is not None else None
        self._target = Command()
        self._steps_taken = 0
        self._event_cursor = 0
        if hasattr(self, "achieved"):
            self.achieved.clear()

    def _command_source(self, time_s: float, simulator: Any) -> Command:
        command = self._target
        if self.recorder is not None:
            self.recorder.note_command(time_s, command)
        return command

    @property
    def target(self) -> Command:
        """The command the simulator follows now (before its rate limits)."""
        return self._target

    def set_command(self, command: Command) -> Command:
        """Follow ``command`` from the next control step on (it goes through the simulator's rate limits).

        With a given path only the speed and ``step`` are kept (the path sets the curvature).
        """
        if not isinstance(command, Command):
            raise ProtocolError("bad-type", f"expected a Command, got {command!r}")
        if self.given_path and (command.curvature or command.yaw_rate or command.lateral_speed):
            command = Command(speed=command.speed, step=command.step)
        self.simulator.filter.validate(command)     # the geometric curvature bound (clamped before)
        self._target = command
        return command

    def push(self, request: protocol.PushRequest) -> Push:
        """Apply a push now (direction relative to the robot heading for ``frame = "robot"``).

        Pushes that have ended leave the simulator (they act no more; the recording keeps them), and
        at most :data:`MAX_ACTIVE_PUSHES` act at once.

        Raises:
            ProtocolError: ``too-many-pushes`` when as many pushes act already.
        """
        sim = self.simulator
        t = sim.time_s
        # an ended push (end_s < t) has no overlap with any later step: removing it changes no force
        sim.pushes = tuple(p for p in sim.pushes if p.end_s >= t)
        active = sum(1 for p in sim.pushes if p.start_s <= t)
        if active >= MAX_ACTIVE_PUSHES:
            raise ProtocolError("too-many-pushes", f"push refused: {active} pushes act already, at most "
                                f"{MAX_ACTIVE_PUSHES} at once; wait until one ends")
        direction = request.direction_rad
        if request.frame == "robot":
            direction = math.remainder(direction + protocol.robot_heading(sim), 2.0 * math.pi)
        push = Push.from_velocity_change(sim.time_s, request.delta_v_m_s, direction, self.parameters.robot.mass_kg,
                                         request.duration_s)
        # keep the pushes sorted by start time, as a scenario file lists them (same summation order on replay)
        sim.pushes = tuple(sorted((*sim.pushes, push), key=lambda p: p.start_s))
        if self.recorder is not None:
            self.recorder.note_push(push)
        return push

    @property
    def pending_segments(self) -> int:
        """Recorded segments still being written in the background."""
        return sum(1 for _, future in self._pending if not future.done())

    def reset(self) -> None:
        """Back to the start; with recording, the segment so far is written (see ``write_in_background``).

        Raises:
            ProtocolError: ``busy`` while :data:`MAX_PENDING_SEGMENTS` segments wait to be written;
                ``rate-limited`` beyond :data:`RESETS_PER_S` resets a second (after a burst of
                :data:`RESET_BURST`).
        """
        self._reap()
        recording_steps = self.recorder is not None and self.recorder.steps > 0
        if recording_steps and self.write_in_background and self.pending_segments >= MAX_PENDING_SEGMENTS:
            raise ProtocolError("busy", f"reset refused: still writing the recording of {self.pending_segments} "
                                "earlier segments; try again in a moment")
        if not self._reset_bucket.take():
            raise ProtocolError("rate-limited", f"reset refused: at most {RESETS_PER_S:g} resets a second "
                                f"(after {RESET_BURST} in a row)")
        self._finish_segment("reset", background=self.write_in_background)
        self.segment += 1
        self._new_segment()
        self._wall_mark = None
        self._notices.append({"type": "notice", "kind": "reset", "message": "reset to the start pose"})

    def advance(self, n_steps: int) -> int:
        """Advance ``n_steps`` control steps (fewer if the robot falls); returns the steps run."""
        sim = self.simulator
        if n_steps <= 0 or sim.fell:
            return 0
        t0 = time.perf_counter()
        ran = requested = 0
        grid = ACHIEVED_SAMPLE_STEPS
        while requested < n_steps and not sim.fell:
            # up to the next sample point of the achieved motion, so its samples do not depend on
            # how the wall clock chunks the simulation
            k = min(n_steps - requested, grid - sim.step_index % grid)
            requested += k
            before = sim.step_index
            if self.recorder is not None:
                self.recorder.advance(sim, k)
            else:
                for _ in range(k):
                    sim.step()
                    if sim.fell:
                        break
            ran += sim.step_index - before
            if sim.step_index != before and sim.step_index % grid == 0:
                self.achieved.add(sim.time_s, sim.com_x, sim.com_y, protocol.robot_heading(sim))
        self.stats.compute_s += time.perf_counter() - t0
        self.stats.sim_s += ran * self.dt_s
        self._scan_events()
        return ran

    def advance_to_wall_clock(self) -> int:
        """Advance the simulation to match the wall clock (dropping a gap > :data:`MAX_CATCH_UP_S`)."""
        now = self.clock()
        if self._wall_mark is None or self.simulator.fell:
            self._wall_mark = now
            self._owed_s = 0.0
            return 0
        elapsed = now - self._wall_mark
        self._wall_mark = now
        self.stats.wall_s += elapsed
        self._owed_s += elapsed * self.time_scale
        if self._owed_s > MAX_CATCH_UP_S:
            self.stats.dropped_s += self._owed_s - MAX_CATCH_UP_S
            self._owed_s = MAX_CATCH_UP_S
        n = int(self._owed_s / self.dt_s + 1e-9)
        if n <= 0:
            return 0
        self._owed_s -= n * self.dt_s
        ran = self.advance(n)
        return ran

    def _scan_events(self) -> None:
        events = self.simulator.events
        for e in events[self._event_cursor:]:
            if e.kind == "touch-down":
                self._steps_taken += 1
            elif e.kind == "push":
                self._notices.append({"type": "notice", "kind": "push", "time_s": e.time_s,
                                      "direction_rad": e.data.get("direction_rad"),
                                      "delta_v_m_s": e.data.get("delta_v_m_s"),
                                      "message": f"push of {e.data.get('delta_v_m_s', 0.0):.2f} m/s"})
            elif e.kind == "fall":
                self._notices.append({"type": "notice", "kind": "fall", "time_s": e.time_s,
                                      "message": f"the robot fell: {e.data.get('reason', '')} (press R to reset)"})
        self._event_cursor = len(events)

    def take_notices(self) -> list[dict[str, Any]]:
        """Notices (push, fall, reset) since the last call."""
        out, self._notices = self._notices, []
        return out

    # -- control ---------------------------------------------------------------------------------
    def handle(self, client_id: int, message: ClientMessage) -> list[dict[str, Any]]:
        """Carry out a validated message from a client; returns the replies for that client.

        A command that differs from the current target and whose yaw rate or lateral speed the
        joint limits lower (:func:`~morphwalk.web.protocol.joint_limit_cuts`, with the current Δw)
        is answered with a ``jointly-limited`` warning.

        Raises:
            ProtocolError: The client may not do this (not the controller), or the command is refused.
        """
        kind = message.kind
        if kind == "ping":
            return [{"type": "pong", "id": message.ping_id, "time_s": self.simulator.time_s}]
        if kind == "take_control":
            self.controller = client_id
            return []
        if kind == "release_control":
            if self.controller == client_id:
                self.controller = None
            return []
        if self.controller != client_id:
            raise ProtocolError("not-controller", f"'{kind}' refused: this client is a viewer; send take_control "
                                "(or press T) to control the robot")
        replies: list[dict[str, Any]] = []
        if kind in ("command", "stop"):
            assert message.command is not None
            previous = self._target
            used = self.set_command(message.command)
            if used is not message.command:
                replies.append({"type": "warning", "code": "given-path",
                                "message": "the scenario's path sets the curvature: only the speed is used"})
            if used != previous:                    # once per change of the command, not per repeat
                warning = protocol.joint_limit_warning(
                    protocol.joint_limit_cuts(used, self.parameters, self.simulator.state.delta_w))
                if warning is not None:
                    replies.append(warning)
        elif kind == "push":
            assert message.push is not None
            if self.simulator.fell:
                raise ProtocolError("fallen", "the robot has fallen: reset (R) before pushing it again")
            self.push(message.push)
        elif kind == "reset":
            self.reset()
        return replies

    def connect(self, client_id: int) -> None:
        """A client joined: it controls if nobody does."""
        if self.controller is None:
            self.controller = client_id

    def disconnect(self, client_id: int) -> None:
        """A client left; if it controlled, the robot is told to stop and control is free."""
        if self.controller == client_id:
            self.controller = None
            self._target = Command.stop()

    # -- state -----------------------------------------------------------------------------------
    def frame(self) -> dict[str, Any]:
        """The current ``state`` message (without the per-client ``you_control`` flag)."""
        frame = protocol.state_frame(self.simulator, steps=self._steps_taken, extra={
            "segment": self.segment, "controller": self.controller, "recording": self.record_dir is not None,
            "stats": self.stats.to_dict(), "time_scale": self.time_scale})
        speed, curvature = self.achieved.estimate()
        frame["achieved"]["speed_avg"] = None if speed is None else round(speed, 5)
        frame["achieved"]["curvature"] = None if curvature is None else round(curvature, 5)
        return frame

    def hello(self, client_id: int) -> dict[str, Any]:
        """The ``hello`` message for a new client: limits, dimensions, the given path."""
        robot = self.parameters.robot
        msg: dict[str, Any] = {
            "type": "hello", "protocol": protocol.PROTOCOL_VERSION, "client_id": client_id,
            "scenario": self.scenario.name, "limits": {**self.limits.to_dict(), "max_active_pushes": MAX_ACTIVE_PUSHES},
            "robot": {"sole_length_m": robot.sole_length_m, "sole_width_m": robot.sole_width_m,
                      "foot_distance_m": robot.foot_distance_m, "max_lift_height_m": robot.max_lift_height_m},
            "dt_s": self.dt_s, "given_path": None, "controller": self.controller,
            "you_control": self.controller == client_id, "recording": self.record_dir is not None,
            "max_message_bytes": protocol.MAX_MESSAGE_BYTES,
        }
        path = self.simulator.given_path
        if path is not None:
            xs, ys = path.sample(0.02)
            msg["given_path"] = [[round(x, 4), round(y, 4)] for x, y in zip(xs, ys, strict=True)]
        return msg

    # -- end -------------------------------------------------------------------------------------
    def _finish_segment(self, reason: str, background: bool = False) -> None:
        if self.recorder is None or self.record_dir is None:
            return
        rec, sim = self.recorder, self.simulator
        self.recorder = SegmentRecorder(self.parameters)
        if rec.steps == 0:
            return
        pushes = tuple(p for p in self.scenario.pushes if p.start_s < rec.duration_s)
        ratio = self.stats.realtime_ratio
        target = segment_dir(self.record_dir, self._segments_ended)
        self._segments_ended += 1
        live = {"ended_by": reason, "segment": self.segment,
                "realtime_ratio": ratio if math.isfinite(ratio) else None,
                "dropped_s": self.stats.dropped_s, "time_scale": self.time_scale}

        def write() -> Path | None:
            return write_segment(target, self.scenario, rec, sim, scenario_pushes=pushes, figures=self.figures,
                                 warn=_warn, live=live)
        if background:
            if self._writer is None:
                self._writer = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="morphwalk-record")
            self._pending.append((target, self._writer.submit(write)))
        else:
            self._collect()
            future: concurrent.futures.Future[Path | None] = concurrent.futures.Future()
            try:
                future.set_result(write())
            except Exception as exc:  # noted in lost; the session goes on
                future.set_exception(exc)
            self._pending.append((target, future))
            self._collect()

    def _take(self, target: Path, future: concurrent.futures.Future[Path | None]) -> None:
        try:
            path = future.result()
        except Exception as exc:  # keep going: the other segments are still worth writing
            reason = f"{type(exc).__name__}: {exc}"
            _warn(f"could not write the recorded segment {target}: {reason}")
            self.lost.append(f"{target}: {reason}")
            return
        if path is not None:
            self.written.append(path)

    def _reap(self) -> None:
        """Take the segments already written, in order (up to the first still being written)."""
        while self._pending and self._pending[0][1].done():
            self._take(*self._pending.pop(0))

    def _collect(self) -> None:
        """Wait for the segments being written in the background, in order."""
        pending, self._pending = self._pending, []
        for target, future in pending:
            self._take(target, future)

    def close(self, reason: str = "shutdown") -> list[Path]:
        """End the session: write the last segment (if recording); returns the run directories written.

        A segment that cannot be written is reported (a warning) and listed in :attr:`lost`.
        """
        if not self.closed:
            self.closed = True
            try:
                self._finish_segment(reason)
            finally:
                self._collect()
                self.recorder = None
                if self._writer is not None:
                    self._writer.shutdown(wait=True)
                    self._writer = None
        return list(self.written)


def _warn(message: str) -> None:
    print(f"warning: {message}", file=sys.stderr)


class _TokenBucket:
    def __init__(self, rate: float, burst: float, clock: Callable[[], float]) -> None:
        self.rate, self.burst, self.clock = rate, burst, clock
        self.tokens = burst
        self.stamp = clock()

    def take(self) -> bool:
        now = self.clock()
        self.tokens = min(self.burst, self.tokens + (now - self.stamp) * self.rate)
        self.stamp = now
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        return False


class _Client:
    """One WebSocket connection: an outbox of messages and the latest state frame to send.

    ``held`` is the latest command the rate limit held back; it is applied when the limit allows.
    """

    def __init__(self, client_id: int, ws: Any, clock: Callable[[], float]) -> None:
        self.id = client_id
        self.ws = ws
        self.outbox: collections.deque[str] = collections.deque()
        self.state_text: str | None = None
        self.wake = asyncio.Event()
        self.bucket = _TokenBucket(MESSAGES_PER_S, 2 * MESSAGES_PER_S, clock)
        self.last_rate_error = -math.inf
        self.held: ClientMessage | None = None
        self.received = 0
        self.errors = 0
        self.frames_sent = 0

    def post(self, message: dict[str, Any]) -> None:
        if len(self.outbox) < MAX_OUTBOX:
            self.outbox.append(protocol.dumps(message))
            self.wake.set()

    def post_state(self, text: str) -> None:
        self.state_text = text                  # older frames are dropped: a viewer always gets the latest
        self.wake.set()


class LiveServer:
    """The aiohttp application around a :class:`LiveSession`.

    Args:
        session: The session to serve.
        host: Address to bind (default loopback only).
        port: TCP port (0: any free port; see :attr:`port` after :meth:`start`).
        frame_rate_hz: State frames per second sent to each client (the simulation advances at the same rate).
        allowed_origins: Extra ``Origin`` values accepted besides the server's own address.
        allowed_hosts: Extra names accepted in ``Host`` besides 127.0.0.1, localhost, [::1] and ``host``.
        token: Secret the page, ``/ws`` and ``/api/state`` must carry as ``?token=``; ``None``: none on
            loopback, a fresh random one on any other address (see :attr:`url`).

    The rate limits use the session's clock (``session.clock``), like the simulation.
    """

    def __init__(self, session: LiveSession, *, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                 frame_rate_hz: float = 60.0, allowed_origins: tuple[str, ...] = (),
                 allowed_hosts: tuple[str, ...] = (), token: str | None = None) -> None:
        self.web = require_extra("aiohttp.web", "web")
        require_extra("aiohttp", "web")
        if not 1.0 <= frame_rate_hz <= 240.0:
            raise LiveError(f"frame_rate_hz = {frame_rate_hz!r} is out of range: must be in [1, 240]")
        self.session = session
        self.host = host
        self.port = port
        self.frame_rate_hz = float(frame_rate_hz)
        self.allowed_origins = tuple(allowed_origins)
        self.allowed_hosts = tuple(allowed_hosts)
        if token is not None and (not isinstance(token, str) or not token or len(token) > 200
                                  or not all(c.isalnum() or c in "-_.~" for c in token)):
            raise LiveError("token must be 1 to 200 characters among letters, digits and - _ . ~")
        self.token = token if token is not None or is_loopback(host) else new_token()
        self.policy = self._policy()
        self.refused = 0
        self._refusal_window = (-math.inf, 0)
        self.clients: dict[int, _Client] = {}
        self._ids = itertools.count(1)
        self._runner: Any = None
        self._ticker: asyncio.Task[None] | None = None
        self.frames = 0
        self.tick_errors = 0
        self.last_frame: dict[str, Any] | None = None

    def __repr__(self) -> str:
        return f"LiveServer(http://{self.host}:{self.port}/, {len(self.clients)} clients)"

    @property
    def url(self) -> str:
        """The page's address, with its token (on a wildcard address: as seen from this machine)."""
        host = self.host.strip("[]")
        if is_wildcard(host):
            host = "::1" if ":" in host else "127.0.0.1"
        host = f"[{host}]" if ":" in host else host
        query = f"?token={self.token}" if self.token else ""
        return f"http://{host}:{self.port}/{query}"

    @property
    def base_url(self) -> str:
        """:attr:`url` without the token."""
        return self.url.split("?", 1)[0]

    def _policy(self) -> AccessPolicy:
        return AccessPolicy(self.host, self.port, self.token, extra_hosts=self.allowed_hosts,
                            extra_origins=self.allowed_origins)

    def app(self) -> Any:
        """The aiohttp :class:`~aiohttp.web.Application`."""
        web = self.web

        @web.middleware
        async def guard(request: Any, handler: Any) -> Any:
            needs_token = request.path in ("/", "/ws", "/api/state")
            reason = self.policy.check(request.headers.get("Host"), request.headers.get("Origin"),
                                       request.query.get("token"), needs_token=needs_token)
            if reason is not None:
                self._log_refusal(request, reason)
                return web.Response(status=403, text=f"403 refused: {reason}\n")
            return await handler(request)

        app = web.Application(client_max_size=64 * 1024, middlewares=[guard])
        app.router.add_get("/", self._index)
        app.router.add_get("/ws", self._websocket)
        app.router.add_get("/api/state", self._api_state)
        app.router.add_get("/favicon.ico", self._favicon)
        app.router.add_static("/static/", Path(str(STATIC_DIR)), show_index=False, follow_symlinks=False)
        return app

    async def start(self) -> None:
        """Bind and start serving, and start the simulation ticker."""
        web = self.web
        self._runner = web.AppRunner(self.app(), handle_signals=False, access_log=None, shutdown_timeout=1.0)
        await self._runner.setup()
        site = web.TCPSite(self._runner, self.host, self.port)
        await site.start()
        if self.port == 0:
            server = getattr(site, "_server", None)
            sockets = getattr(server, "sockets", None) or []
            if sockets:
                self.port = sockets[0].getsockname()[1]
        self.policy = self._policy()
        self._ticker = asyncio.create_task(self._tick_loop(), name="morphwalk-live-ticker")

    async def stop(self) -> None:
        """Stop the ticker, close every WebSocket (1001 going away), stop serving."""
        if self._ticker is not None:
            self._ticker.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._ticker
            self._ticker = None
        for client in list(self.clients.values()):
            with contextlib.suppress(Exception):
                await asyncio.wait_for(client.ws.close(code=1001, message=b"server shutting down"), 1.0)
        if self._runner is not None:
            await self._runner.cleanup()
            self._runner = None

    # -- the simulation --------------------------------------------------------------------------
    async def _tick_loop(self) -> None:
        period = 1.0 / self.frame_rate_hz
        next_tick = time.monotonic()
        while True:
            try:
                self.tick()
            except Exception as exc:  # never let one bad step kill the server; report it to everyone
                self.tick_errors += 1
                if self.tick_errors <= 5:
                    _warn(f"simulation tick failed: {type(exc).__name__}: {exc}")
                self._broadcast({"type": "error", "code": "simulation", "message": f"{type(exc).__name__}: {exc}"})
            next_tick += period
            delay = next_tick - time.monotonic()
            if delay < -period:                 # far behind: do not try to catch up frames
                next_tick = time.monotonic()
                delay = 0.0
            await asyncio.sleep(max(delay, 0.0))

    def tick(self) -> None:
        """Apply held-back commands the rate limit now allows, advance the simulation to the wall clock
        and send the state to every client."""
        session = self.session
        for client in list(self.clients.values()):
            if client.held is not None and client.bucket.take():
                message, client.held = client.held, None
                self._apply(client, message)
        session.advance_to_wall_clock()
        for notice in session.take_notices():
            self._broadcast(notice)
        frame = session.frame()
        frame["viewers"] = len(self.clients)
        self.last_frame = frame
        self.frames += 1
        if not self.clients:
            return
        controller = session.controller
        base = protocol.dumps({**frame, "you_control": False})
        mine = protocol.dumps({**frame, "you_control": True}) if controller in self.clients else base
        for client in self.clients.values():
            client.post_state(mine if client.id == controller else base)

    def _broadcast(self, message: dict[str, Any]) -> None:
        for client in self.clients.values():
            client.post(message)

    def _broadcast_control(self) -> None:
        controller = self.session.controller
        for client in self.clients.values():
            client.post({"type": "control", "controller": controller, "you_control": client.id == controller,
                         "viewers": len(self.clients)})

    # -- HTTP ------------------------------------------------------------------------------------
    async def _index(self, request: Any) -> Any:
        text = (STATIC_DIR / "index.html").read_text(encoding="utf-8")
        return self.web.Response(text=text, content_type="text/html", headers={"Cache-Control": "no-cache"})

    async def _favicon(self, request: Any) -> Any:
        return self.web.Response(status=204)

    async def _api_state(self, request: Any) -> Any:
        frame = self.last_frame or self.session.frame()
        return self.web.Response(text=protocol.dumps(frame), content_type="application/json",
                                 headers={"Cache-Control": "no-store"})

    def _log_refusal(self, request: Any, reason: str) -> None:
        """One log line per refused request (at most :data:`MAX_REFUSAL_LOGS` per 10 s; the rest counted)."""
        self.refused += 1
        now = time.monotonic()
        start, count = self._refusal_window
        if now - start >= 10.0:
            if count > MAX_REFUSAL_LOGS:
                logger.warning("morphwalk live: %d more requests refused (not logged)", count - MAX_REFUSAL_LOGS)
            start, count = now, 0
        count += 1
        self._refusal_window = (start, count)
        if count <= MAX_REFUSAL_LOGS:
            path = request.path if len(request.path) <= 80 else request.path[:77] + "..."
            logger.warning("morphwalk live: refused %s %s from %s: %s (403)", request.method, path,
                           request.remote, reason)

    async def _websocket(self, request: Any) -> Any:
        web = self.web
        ws = web.WebSocketResponse(max_msg_size=WS_MAX_FRAME_BYTES, heartbeat=20.0, compress=False)
        await ws.prepare(request)
        client = _Client(next(self._ids), ws, self.session.clock)
        self.clients[client.id] = client
        session = self.session
        session.connect(client.id)
        client.post(session.hello(client.id))
        self._broadcast_control()
        sender = asyncio.create_task(self._sender(client), name=f"morphwalk-live-sender-{client.id}")
        aiohttp = require_extra("aiohttp", "web")
        try:
            async for msg in ws:
                if msg.type in (aiohttp.WSMsgType.TEXT, aiohttp.WSMsgType.BINARY):
                    self._receive(client, msg.data)
                elif msg.type == aiohttp.WSMsgType.ERROR:
                    break
        finally:
            self.clients.pop(client.id, None)
            was_controller = session.controller == client.id
            session.disconnect(client.id)
            sender.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await sender
            if was_controller:
                self._broadcast_control()
        return ws

    def _receive(self, client: _Client, data: str | bytes) -> None:
        client.received += 1
        session = self.session
        if not client.bucket.take():
            now = session.clock()
            if now - client.last_rate_error > 1.0:
                client.last_rate_error = now
                client.post({"type": "error", "code": "rate-limited",
                             "message": f"too many messages: at most {MESSAGES_PER_S:g} per second; some were dropped "
                             "(the latest command is applied as soon as the limit allows)"})
            with contextlib.suppress(ProtocolError):
                message = protocol.parse_message(data, session.limits)
                if message.kind in ("command", "stop"):
                    client.held = message          # a command is a target: only the latest one matters
            return
        try:
            message = protocol.parse_message(data, session.limits)
        except ProtocolError as exc:
            client.errors += 1
            client.post(exc.to_message())
            return
        if message.kind in ("command", "stop"):
            client.held = None                      # superseded
        self._apply(client, message)

    def _apply(self, client: _Client, message: ClientMessage) -> None:
        session = self.session
        before = session.controller
        try:
            replies = session.handle(client.id, message)
        except ProtocolError as exc:
            client.errors += 1
            client.post(exc.to_message())
            return
        except MorphwalkError as exc:            # e.g. a command the core refuses: report, keep running
            client.errors += 1
            client.post({"type": "error", "code": "refused", "message": str(exc)})
            return
        except Exception as exc:  # a bug must not take the connection (or the server) down
            client.errors += 1
            _warn(f"message from client {client.id} failed: {type(exc).__name__}: {exc}")
            client.post({"type": "error", "code": "internal", "message": f"{type(exc).__name__}: {exc}"})
            return
        warning = message.warning()
        if warning is not None:
            client.post(warning)
        for reply in replies:
            client.post(reply)
        if session.controller != before:
            self._broadcast_control()

    async def _sender(self, client: _Client) -> None:
        ws = client.ws
        try:
            while not ws.closed:
                await client.wake.wait()
                client.wake.clear()
                while client.outbox:
                    await ws.send_str(client.outbox.popleft())
                text, client.state_text = client.state_text, None
                if text is not None:
                    await ws.send_str(text)
                    client.frames_sent += 1
        except (ConnectionError, RuntimeError):
            pass


async def run_live(session: LiveSession, *, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                   frame_rate_hz: float = 60.0, stop: asyncio.Event | None = None,
                   on_ready: Callable[[LiveServer], Awaitable[None] | None] | None = None,
                   duration_s: float | None = None, token: str | None = None,
                   allowed_hosts: tuple[str, ...] = (), allowed_origins: tuple[str, ...] = (),
                   close_session: bool = True) -> LiveServer:
    """Serve ``session`` until ``stop`` is set (or ``duration_s`` of wall time), then shut down cleanly.

    The recording is written in every case (stop, cancellation), after the server has stopped.

    Args:
        session: The session.
        host: Address to bind.
        port: Port (0: any free one).
        frame_rate_hz: State frames per second.
        stop: Set it to stop; ``None``: run until cancelled (or ``duration_s``).
        on_ready: Called with the started server (e.g. to print its URL); may be a coroutine function.
        duration_s: Stop after this much wall time [s].
        token: URL token (see :class:`LiveServer`).
        allowed_hosts: Extra ``Host`` names (see :class:`LiveServer`).
        allowed_origins: Extra ``Origin`` values (see :class:`LiveServer`).
        close_session: Close the session (write the recording) before returning; ``False`` leaves it
            to the caller (:func:`serve` writes it outside the event loop, guarded against signals).

    Returns:
        The stopped server (``server.session.written`` lists the run directories written).
    """
    server = LiveServer(session, host=host, port=port, frame_rate_hz=frame_rate_hz, token=token,
                        allowed_hosts=allowed_hosts, allowed_origins=allowed_origins)
    stop = stop if stop is not None else asyncio.Event()
    try:
        await server.start()
        if on_ready is not None:
            ready = on_ready(server)
            if asyncio.iscoroutine(ready):
                await ready
        if duration_s is None:
            await stop.wait()
        else:
            with contextlib.suppress(asyncio.TimeoutError):
                await asyncio.wait_for(stop.wait(), duration_s)
    finally:
        try:
            await asyncio.shield(server.stop())
        finally:
            if close_session:
                session.close()
    return server


def startup_lines(server: LiveServer, *, scenario: str, record_dir: str | Path | None) -> list[str]:
    """What ``morphwalk live`` prints when it is ready (lines starting ``warning:`` go to stderr).

    On a non-loopback address it warns that anyone on the network can steer the robot, gives the
    URL with its token, and never suggests opening a wildcard address such as ``0.0.0.0``.
    """
    rec = f", recording to {record_dir}" if record_dir is not None else ""
    lines = []
    if not is_loopback(server.host):
        lines.append(f"warning: listening on {server.host}:{server.port}, not only on this machine: anyone on the "
                     "network who has the URL below (with its token) can steer the robot; keep the token secret")
    lines.append(f"morphwalk live: open {server.url} (scenario {scenario}{rec}); Ctrl-C to stop")
    if is_wildcard(server.host):
        names = [n for n in server.policy.names if n not in ("127.0.0.1", "localhost", "::1")]
        if names:
            shown = sorted(names, key=lambda n: (n.count("."), n))[-1]
            other = f"[{shown}]" if ":" in shown else shown
            lines.append(f"  from another machine: http://{other}:{server.port}/?token={server.token} "
                         "(or this machine's IP address)")
    return lines


class _StopSignals:
    """SIGINT and SIGTERM for :func:`serve`: the first one stops the server; while the recording is being
    written every further one is refused with a warning, so the recording is never cut short.

    Installed for both signals even when the process started with SIGINT ignored (a background job
    of a non-interactive shell), so ``kill -INT`` stops it like Ctrl-C. Main thread only.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.received = 0
        self.writing_to: str | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._previous: dict[int, Any] = {}

    def install(self) -> bool:
        if threading.current_thread() is not threading.main_thread():
            return False
        for sig in self.SIGNALS:
            self._previous[sig] = signal.signal(sig, self._handle)
        return True

    def restore(self) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    def attach(self, loop: asyncio.AbstractEventLoop, stop: asyncio.Event) -> None:
        self._loop, self._stop = loop, stop
        if self.received:
            loop.call_soon_threadsafe(stop.set)

    def detach(self) -> None:
        self._loop = self._stop = None

    def _handle(self, signum: int, frame: Any) -> None:
        self.received += 1
        name = signal.Signals(signum).name
        if self.writing_to is not None:
            _warn(f"{name} ignored: still writing the recording to {self.writing_to}/ - wait until it is done "
                  "(SIGKILL would lose it)")
            return
        if self.received > 1:
            _warn(f"{name}: already stopping")
        if self._loop is not None and self._stop is not None:
            with contextlib.suppress(RuntimeError):        # the loop closed meanwhile
                self._loop.call_soon_threadsafe(self._stop.set)


def serve(scenario: Any = None, *, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
          record_dir: str | Path | None = None, frame_rate_hz: float = 60.0, time_scale: float = 1.0,
          figures: bool = True, open_browser: bool = False, duration_s: float | None = None,
          quiet: bool = False, token: str | None = None, allowed_hosts: tuple[str, ...] = ()) -> list[Path]:
    """Run the live view until Ctrl-C (or SIGTERM): the blocking entry point of ``morphwalk live``.

    The first SIGINT or SIGTERM stops the server; the recording is then written ("writing recording
    to ..."), and further signals are refused with a warning until it is done.

    Args:
        scenario: A :class:`~morphwalk.scenarios.loader.Scenario`, a source (built-in name, TOML file,
            run directory) or ``None`` for the defaults. Its parameters, initial pose, given path and
            pushes are used; the commands come from the browser.
        host: Address to bind (loopback by default; anything else exposes the robot to the network and
            needs the URL token).
        port: TCP port (0: any free port).
        record_dir: Write the session as a run directory there (must not exist or be empty).
        frame_rate_hz: State frames per second sent to the page.
        time_scale: Simulated seconds per wall second (1 = real time).
        figures: Draw the PNG figures in the recording.
        open_browser: Open the page in the default browser.
        duration_s: Stop by itself after this much wall time [s] (``None``: until Ctrl-C).
        quiet: Print nothing but warnings.
        token: URL token (default: none on loopback, a random one on any other address).
        allowed_hosts: More names clients may use to reach the server (``Host`` header).

    Returns:
        The run directories written (empty without ``record_dir``).

    Raises:
        MissingExtraError: aiohttp is not installed (``pip install "morphwalk[web]"``).
        LiveError: Bad settings (record directory not empty, frame rate out of range, ...).
        RecordingLostError: Part of the recording could not be written (after the session ran).
        OSError: The port cannot be bound.
    """
    require_extra("aiohttp", "web")
    session = LiveSession(scenario, record_dir=record_dir, time_scale=time_scale, figures=figures,
                          write_in_background=True)
    signals = _StopSignals()

    def ready(server: LiveServer) -> None:
        for line in startup_lines(server, scenario=session.scenario.name, record_dir=record_dir):
            if line.startswith("warning:"):
                print(line, file=sys.stderr, flush=True)
            elif not quiet:
                print(line, flush=True)
        if open_browser:
            import webbrowser

            webbrowser.open(server.url)

    async def main() -> None:
        stop = asyncio.Event()
        signals.attach(asyncio.get_running_loop(), stop)
        try:
            await run_live(session, host=host, port=port, frame_rate_hz=frame_rate_hz, stop=stop, on_ready=ready,
                           duration_s=duration_s, token=token, allowed_hosts=allowed_hosts, close_session=False)
        finally:
            signals.detach()

    signals.install()
    try:
        try:
            asyncio.run(main())
        finally:
            if session.record_dir is not None and not session.closed:
                signals.writing_to = str(record_dir)
                if not quiet:
                    print(f"morphwalk live: writing recording to {record_dir}/ ...", flush=True)
            session.close()      # outside the event loop; signals are refused meanwhile
    finally:
        signals.restore()
    if not quiet:
        stats = session.stats
        ratio = stats.realtime_ratio
        ratio_text = f"{ratio:.3f}" if math.isfinite(ratio) else "n/a"
        print(f"morphwalk live: stopped after {stats.sim_s:.1f} s simulated (real-time ratio {ratio_text})",
              flush=True)
        for path in session.written:
            print(f"  wrote {path}/", flush=True)
    if session.lost:
        raise RecordingLostError("recording lost: " + "; ".join(session.lost))
    return list(session.written)


__all__ = ["DEFAULT_HOST", "DEFAULT_PORT", "MAX_ACTIVE_PUSHES", "MAX_PENDING_SEGMENTS", "LiveError", "LiveServer",
           "LiveSession", "RecordingLostError", "SessionStats", "run_live", "serve", "startup_lines"]

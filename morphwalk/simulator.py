"""The point-mass biped walking with the dynamics-morphing controller: the one-robot view of the engine.

One control step is :func:`morphwalk.engine.kernel.step`, compiled; it reads like the block
diagram of the paper (Fig. 9):

    commands → reference update → estimate (state in ΣM) → COM controller (desired ZMP)
             → foot control → support region (ZMP clamp) → log → dynamics (LIPM) → fall check

:class:`Simulator` holds one robot's record and shows it as Python attributes (the COM, the feet,
the mode, the reference, the commands); :meth:`Simulator.run` calls the kernel in chunks of at most
:data:`CHUNK_STEPS` steps and drains the log samples into the :class:`SimulationResult`.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from morphwalk.budget import check_run
from morphwalk.commands import Command, CommandFilter, CommandSchedule
from morphwalk.engine import kernel
from morphwalk.engine.jit import compiled_entry, njit, recarray
from morphwalk.engine.layout import LEFT, LEFT_SUPPORT, MODE_NAMES, RIGHT, RIGHT_SUPPORT, SIDES
from morphwalk.engine.robots import LogChunk, LogSink, RobotInputs, Robots
from morphwalk.errors import CommandError, ParameterError
from morphwalk.geometry.frames import MovingFrameState
from morphwalk.parameters import Parameters
from morphwalk.paths.commanded import CommandedPath
from morphwalk.paths.given import GivenPath
from morphwalk.pushes import Push
from morphwalk.results import CHANNELS, Event, Footprint, SimulationResult
from morphwalk.support import sole_corners

#: The modes as :attr:`Simulator.mode` names them.
STANDING_NAME, WALKING_NAME, STOPPING_NAME = MODE_NAMES

#: A given path is finished this close to its end [m]; the speed is capped to arrive there at rest.
END_MARGIN_M = kernel.END_MARGIN_M

#: Most control steps per kernel call of :meth:`Simulator.run` (the log buffer holds that many samples).
CHUNK_STEPS = 4096

CommandSource = Callable[[float, Any], Command]


def check_run_inputs(parameters: Parameters, path: GivenPath | None, pushes: Sequence[Push],
                     initial_pose: tuple[float, float, float] | None
                     ) -> tuple[GivenPath | None, tuple[Push, ...], tuple[float, float, float]]:
    """Validate what a run starts from (shared by :class:`Simulator` and the batch).

    Returns:
        ``(path, pushes, initial_pose)`` with the pushes as a tuple and the pose resolved (a given path's
        start when ``None``) as three finite floats.

    Raises:
        ParameterError: a path that is not a :class:`GivenPath` or is too curved for the feet, a push
            that is not a :class:`Push`, or a malformed or non-finite pose.
    """
    if path is not None and not isinstance(path, GivenPath):
        raise ParameterError(f"path must be a GivenPath (e.g. CurvatureProfilePath), got {type(path).__name__}")
    if path is not None:
        kmax = parameters.max_curvature_1_m
        worst = max(abs(k) for k in path.kappas)
        if worst > kmax:
            raise ParameterError(
                f"the given path's curvature reaches |κ| = {worst:g} 1/m, out of range: must be <= "
                f"(1 - limits.curvature_margin)/robot.foot_distance_m = {kmax:g} 1/m")
    pushes = tuple(pushes)
    for push in pushes:
        if not isinstance(push, Push):
            raise ParameterError(f"pushes must be Push objects, got {push!r}")
    if initial_pose is None:
        initial_pose = path.start_pose if path is not None else (0.0, 0.0, 0.0)
    try:
        x0, y0, h0 = (float(v) for v in initial_pose)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"initial_pose must be (x, y, heading), got {initial_pose!r}") from exc
    if not all(math.isfinite(v) for v in (x0, y0, h0)):
        raise ParameterError(f"initial_pose must be finite, got {initial_pose!r}")
    return path, pushes, (x0, y0, h0)


@njit
def _refresh_support(states, params, scratch, i: int) -> None:
    """The support polygon of robot ``i`` for its feet as they are now (after a foothold was set)."""
    kernel.update_support(states[i], params[i], scratch[0])


class FootView:
    """One foot of the simulated robot: pose in ΣW [m, rad], height [m] (reads the engine's state)."""

    def __init__(self, sim: Simulator, index: int) -> None:
        self._sim = sim
        self._i = index
        self.side = SIDES[index]

    def _get(self, name: str) -> float:
        return float(self._sim._robots.states[name][0, self._i])

    x = property(lambda self: self._get("foot_x"))
    y = property(lambda self: self._get("foot_y"))
    yaw = property(lambda self: self._get("foot_yaw"))
    z = property(lambda self: self._get("foot_z"))
    target_x = property(lambda self: self._get("target_x"))
    target_y = property(lambda self: self._get("target_y"))
    target_yaw = property(lambda self: self._get("target_yaw"))
    progress = property(lambda self: self._get("progress"))
    reflex = property(lambda self: bool(self._sim._robots.states["reflex"][0, self._i]))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, FootView) and other._sim is self._sim and other._i == self._i

    def __hash__(self) -> int:
        return hash((id(self._sim), self._i))

    def __repr__(self) -> str:
        return f"Foot({self.side}, x={self.x:.4f}, y={self.y:.4f}, yaw={self.yaw:.4f}, z={self.z:.4f})"


class FeetView:
    """The feet of the simulated robot and their state machine, as the former ``FootController`` showed them."""

    def __init__(self, sim: Simulator) -> None:
        self._sim = sim
        self.left = FootView(sim, LEFT)
        self.right = FootView(sim, RIGHT)

    @property
    def phase(self) -> int:
        """Support phase: 0 double, 1 left, 2 right."""
        return int(self._sim._robots.states["phase"][0])

    @property
    def zmp_phase(self) -> float:
        """ZMP phase φ across the support sole (NaN in double support or when undefined)."""
        return float(self._sim._robots.states["zmp_phase"][0])

    @property
    def kicking(self) -> FootView | None:
        """The swinging foot, or ``None`` in double support."""
        phase = self.phase
        if phase == LEFT_SUPPORT:
            return self.right
        if phase == RIGHT_SUPPORT:
            return self.left
        return None

    def in_contact(self, foot: FootView) -> bool:
        """Whether ``foot`` touches the floor."""
        return foot.z <= self._sim.parameters.robot.contact_tolerance_m

    def sole(self, foot: FootView) -> list[tuple[float, float]]:
        """The corners of ``foot``'s sole in ΣW, counter-clockwise."""
        r = self._sim.parameters.robot
        return sole_corners(foot.x, foot.y, foot.yaw, r.sole_length_m, r.sole_width_m)


class Simulator:
    """A point-mass biped with two rectangular soles, walking with the dynamics-morphing controller.

    Args:
        parameters: All parameters (defaults: docs/spec-notes.md §8).
        commands: A :class:`CommandSchedule`, a single :class:`Command`, or a callable
            ``(time_s, simulator) -> Command`` queried every control step (it then writes the
            command into the engine before each compiled step).
        path: A given path to follow (:class:`GivenPath`); ``None`` for first-person commands.
        pushes: External pushes on the COM.
        initial_pose: ``(x, y, heading)`` of the robot at rest in ΣW; with a given path and no
            pose, the robot starts at the path's start.
    """

    def __init__(self, parameters: Parameters | None = None,
                 commands: CommandSchedule | Command | CommandSource | None = None,
                 path: GivenPath | None = None, pushes: Sequence[Push] = (),
                 initial_pose: tuple[float, float, float] | None = None) -> None:
        self.parameters = parameters if parameters is not None else Parameters()
        if not isinstance(self.parameters, Parameters):
            raise ParameterError(f"parameters must be a Parameters, got {type(parameters).__name__}")
        if commands is None:
            commands = CommandSchedule([(0.0, Command())])
        elif isinstance(commands, Command):
            commands = CommandSchedule([(0.0, commands)])
        if not callable(commands):
            raise CommandError(f"commands must be a CommandSchedule, a Command or a callable, got {commands!r}")
        self.commands = commands
        self.given_path, self.pushes, self.initial_pose = check_run_inputs(self.parameters, path, pushes,
                                                                           initial_pose)
        self.filter = CommandFilter(self.parameters)
        self.reset()

    # -- state -----------------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to rest at the initial pose, standing, both feet down."""
        schedule = self.commands if isinstance(self.commands, CommandSchedule) else None
        self._schedule = schedule
        self._validated = False
        self._robots = Robots([RobotInputs(self.parameters, schedule, self.given_path, self.pushes,
                                           self.initial_pose)])
        self.feet = FeetView(self)
        self._commanded_path = CommandedPath(*self.initial_pose)
        self._last_raw: Command | None = None
        self._raw = Command()
        self._stepped = False
        self._bound: tuple[Any, Any, int] = (None, None, -1)
        self._step_call: tuple[Callable[..., int], tuple[Any, ...]] = (kernel.step_once, ())
        self._refresh_support()

    @property
    def _s(self) -> np.void:
        return self._robots.states[0]

    def _f(self, name: str) -> float:
        return float(self._robots.states[name][0])

    time_s = property(lambda self: self._robots.states["step_index"][0] * self.parameters.simulation.dt_s,
                      doc="Simulated time [s].")
    step_index = property(lambda self: int(self._robots.states["step_index"][0]), doc="Control steps done.")
    com_x = property(lambda self: self._f("com_x"), doc="COM x in ΣW [m].")
    com_y = property(lambda self: self._f("com_y"), doc="COM y in ΣW [m].")
    com_vx = property(lambda self: self._f("com_vx"), doc="COM velocity x in ΣW [m/s].")
    com_vy = property(lambda self: self._f("com_vy"), doc="COM velocity y in ΣW [m/s].")
    rho = property(lambda self: self._f("rho"), doc="ρ: 1 walking, 0 standing.")
    kappa = property(lambda self: self._f("kappa"), doc="Curvature of the reference at the robot [1/m].")
    stand_x = property(lambda self: self._f("stand_x"), doc="Standing reference x [m].")
    stand_y = property(lambda self: self._f("stand_y"), doc="Standing reference y [m].")
    stand_heading = property(lambda self: self._f("stand_heading"), doc="Standing reference heading [rad].")
    fell = property(lambda self: bool(self._robots.states["fell"][0]), doc="Whether the robot fell.")

    @property
    def fall_reason(self) -> str | None:
        return self._robots.records[0].fall_reason

    @property
    def events(self) -> list[Event]:
        """Every event so far."""
        return self._robots.records[0].events

    @property
    def footprints(self) -> list[Footprint]:
        """The initial stance and every touch-down."""
        return self._robots.records[0].footprints

    @property
    def mode(self) -> str:
        """``"standing"``, ``"walking"`` or ``"stopping"``."""
        return MODE_NAMES[int(self._robots.states["mode"][0])]

    @property
    def com_position_in_world(self) -> tuple[float, float]:
        return self.com_x, self.com_y

    @property
    def com_velocity_in_world(self) -> tuple[float, float]:
        return self.com_vx, self.com_vy

    @property
    def support_phase(self) -> int:
        return self.feet.phase

    @property
    def raw(self) -> Command:
        """The raw command of the last step."""
        if self._schedule is not None and self._stepped:
            return self._schedule.commands[int(self._robots.states["sched_ptr"][0])]
        return self._raw

    @property
    def applied(self) -> tuple[float, float, float, float]:
        """The command applied in the last step: ``(v_d, κ, yaw rate, lateral speed)``."""
        s = self._s
        return (float(s["applied_speed"]), float(s["applied_curvature"]), float(s["applied_yaw_rate"]),
                float(s["applied_lateral"]))

    @property
    def state(self) -> MovingFrameState:
        """The state in ΣM of the last step."""
        s = self._s
        return MovingFrameState(float(s["delta_u"]), float(s["delta_w"]), float(s["v_u"]), float(s["v_w"]),
                                float(s["frame_heading"]), 1.0 + float(s["kappa"]) * float(s["delta_w"]))

    @property
    def zmp_desired(self) -> tuple[float, float]:
        return self._f("zmp_desired_x"), self._f("zmp_desired_y")

    @property
    def zmp(self) -> tuple[float, float]:
        """The ZMP applied to the dynamics in the last step [m] (ΣW)."""
        return self._f("zmp_x"), self._f("zmp_y")

    @property
    def push_force(self) -> tuple[float, float]:
        return self._f("push_fx"), self._f("push_fy")

    @property
    def path(self) -> CommandedPath | GivenPath:
        """The reference path with its referential point where the engine has it."""
        s = self._s
        if self.given_path is not None:
            self.given_path.s = float(s["path_s"])
            self.given_path.move_along(0.0)
            return self.given_path
        path = self._commanded_path
        path.x, path.y, path.heading, path.kappa = (float(s["ref_x"]), float(s["ref_y"]), float(s["ref_heading"]),
                                                    float(s["ref_kappa"]))
        return path

    def set_estimated_state(self, x: float, y: float, vx: float, vy: float) -> None:
        """Replace the COM state [m, m/s] (ΣW) the next :meth:`step` starts from.

        For a robot whose COM is measured (e.g. physics mode): the controller then acts on the estimate
        and the LIPM integrates the desired COM from it.
        """
        values = (float(x), float(y), float(vx), float(vy))
        if not all(math.isfinite(v) for v in values):
            raise ParameterError(f"set_estimated_state: the COM state must be finite, got {values!r}")
        st = self._robots.states
        st["com_x"][0], st["com_y"][0], st["com_vx"][0], st["com_vy"][0] = values

    def set_foothold(self, side: str, x: float, y: float) -> None:
        """Move a foot that is on the ground to a measured position [m] (ΣW); its yaw is kept."""
        foot = {"left": self.feet.left, "right": self.feet.right}.get(side)
        if foot is None:
            raise ParameterError(f"set_foothold: side must be 'left' or 'right', got {side!r}")
        if foot == self.feet.kicking or not self.feet.in_contact(foot):
            raise ParameterError(f"set_foothold: the {side} foot is not on the ground")
        st = self._robots.states
        st["foot_x"][0, foot._i], st["foot_y"][0, foot._i] = float(x), float(y)
        self._refresh_support()

    def apply_push(self, push: Push) -> None:
        """Add a push while running (e.g. from a live session); times are absolute [s]."""
        if not isinstance(push, Push):
            raise ParameterError(f"apply_push takes a Push, got {push!r}")
        self.pushes = (*self.pushes, push)

    @property
    def pushes(self) -> tuple[Push, ...]:
        """The external pushes, in the order their forces are summed; assigning replaces them from the
        next step on (e.g. a live session dropping those that ended)."""
        return self._pushes

    @pushes.setter
    def pushes(self, pushes: Sequence[Push]) -> None:
        pushes = tuple(pushes)
        for push in pushes:
            if not isinstance(push, Push):
                raise ParameterError(f"pushes must be Push objects, got {push!r}")
        self._pushes = pushes
        if hasattr(self, "_robots"):
            self._robots.set_pushes(0, pushes)

    # -- support region --------------------------------------------------------------------------
    def _refresh_support(self) -> None:
        _refresh_support(recarray(self._robots.states), recarray(self._robots.params), self._robots.scratch, 0)

    def support_polygon(self) -> list[tuple[float, float]]:
        """Convex hull of the soles in contact (ΣW), counter-clockwise."""
        s = self._s
        n = int(s["poly_n"])
        return [(float(s["poly_x"][k]), float(s["poly_y"][k])) for k in range(n)]

    # -- one control step --------------------------------------------------------------------------
    def _validate_schedule(self) -> None:
        if not self._validated and self._schedule is not None:
            for cmd in self._schedule.commands:
                self.filter.validate(cmd)
        self._validated = True

    def _write_command(self) -> None:
        """Query the command callback and write its command into the engine."""
        t = self.time_s
        raw = self.commands(t, self)
        if raw is not self._last_raw:
            if not isinstance(raw, Command):
                raise CommandError(f"the command source returned {raw!r} at t = {t:g} s, not a Command")
            self.filter.validate(raw)
            self._last_raw = raw
        self._raw = raw
        st = self._robots.states
        st["raw_speed"][0], st["raw_curvature"][0] = raw.speed, raw.curvature
        st["raw_yaw_rate"][0], st["raw_lateral"][0] = raw.yaw_rate, raw.lateral_speed
        st["raw_wants"][0] = raw.wants_to_walk

    def _advance(self, steps: int, log_every: int = 0, sink: LogSink | None = None) -> list[Event]:
        """``steps`` steps of a scheduled run in compiled chunks."""
        if self.fell:
            return []
        self._validate_schedule()
        self._stepped = True
        return self._robots.advance(self.step_index + steps, use_schedule=self._schedule is not None,
                                    log_every=log_every, sink=sink)[0]

    def _compiled_step(self, log_every: int) -> int:
        """One compiled step (the command written first when it comes from a callback); returns the
        kernel's count of buffered events (0: nothing to drain)."""
        if self._schedule is None:
            self._write_command()
        elif not self._validated:
            self._validate_schedule()
        self._stepped = True
        robots = self._robots
        views, tables = robots.views(), robots.tables
        if self._bound[0] is not views or self._bound[1] is not tables or self._bound[2] != log_every:
            self._bound = (views, tables, log_every)         # bind the compiled step's arguments once
            self._step_call = (compiled_entry(kernel.step_once), (*views, *tables, robots.scratch,
                                                                 self._schedule is not None, log_every))
        call, args = self._step_call
        count = call(*args)
        if call is kernel.step_once:               # it compiled just now: bind the compiled code next time
            self._bound = (None, None, -1)
        return count

    def step(self) -> list[Event]:
        """Advance one control period; returns this step's foot and push events."""
        if self._compiled_step(0) == 0:
            return []
        new: list[list[Event]] = [[]]
        self._robots.drain(new)
        return [e for e in new[0] if e.kind in ("lift-off", "touch-down", "push")]

    # -- running -----------------------------------------------------------------------------------
    def run(self, duration_s: float, progress: Callable[[float], None] | None = None,
            log: bool = True, sink: LogSink | None = None) -> SimulationResult:
        """Simulate ``duration_s`` seconds (a fall ends the run early; Ctrl-C keeps what was done).

        Args:
            duration_s: Simulated time [s].
            progress: Called with the fraction done, about a hundred times per run.
            log: Record the logs (``False``: events and footprints only, for speed).
            sink: Called with every chunk of log samples drained from the engine (a
                :class:`~morphwalk.engine.robots.LogChunk`), e.g. a
                :class:`~morphwalk.streaming.StreamingLog` (which takes it as it is); the samples
                still go into the result when ``log`` is true. One sample every
                ``simulation.log_every`` control steps. A ``KeyboardInterrupt`` raised while a chunk
                is handed over (Ctrl-C, or from the sink itself) ends the run as interrupted, and
                that chunk is not handed over again: the sink has the rows it took, in order.

        Returns:
            The :class:`SimulationResult`.
        """
        if isinstance(duration_s, bool) or not isinstance(duration_s, (int, float)) \
                or not math.isfinite(duration_s) or duration_s <= 0:
            raise ParameterError(f"duration_s = {duration_s!r} is out of range: must be a finite number > 0 s")
        check_run(self.parameters, duration_s, log=log)           # before allocating the logs
        p = self.parameters
        dt = p.simulation.dt_s
        every = p.simulation.log_every
        n_steps = round(duration_s / dt)
        capacity = (n_steps // every + 1) if log else 0
        result = SimulationResult(p, capacity)
        if self.given_path is not None:
            result.path_points = self.given_path.sample()
        logging = log or sink is not None
        robots = self._robots
        robots.states["log_origin"][0] = self.step_index
        chunk = min(CHUNK_STEPS, n_steps)
        if progress is not None:
            chunk = min(chunk, max(1, n_steps // 100))
        robots.allocate_logs((min(CHUNK_STEPS, n_steps) // every + 1) if logging else 0)

        handed: list[bool] = [False]   # a chunk was handed over when Ctrl-C stopped it: not again

        def collect(c: LogChunk) -> None:
            if handed[0]:                 # the final drain hands the interrupted chunk over again
                handed[0] = False
                return
            handed[0] = True
            if log:
                i = result.n
                k = min(len(c.samples), result._capacity - i)
                for name in CHANNELS:
                    getattr(result, name)[i: i + k] = c.samples[name][:k]
                result.n = i + k
            if sink is not None:
                sink(c)
            handed[0] = False

        wall0 = _time.perf_counter()
        start_step = self.step_index
        done = 0
        next_report = 0
        try:
            while done < n_steps and not self.fell:
                steps = min(chunk, n_steps - done)
                if self._schedule is not None:
                    self._advance(steps, every if logging else 0, collect if logging else None)
                else:                                   # the callback writes the command before each step
                    for _ in range(steps):
                        count = self._compiled_step(every if logging else 0)
                        if count != 0:
                            robots.drain(None, collect if logging else None)
                        if count < 0:
                            break
                done = self.step_index - start_step
                if progress is not None and done >= next_report and not self.fell:
                    progress(done / n_steps)
                    next_report = done + max(1, n_steps // 100)
        except KeyboardInterrupt:
            result.interrupted = True
        finally:
            robots.drain(None, collect if logging else None)
        result.wall_time_s = _time.perf_counter() - wall0
        if progress is not None and not result.interrupted:
            progress(1.0)
        result._truncate()
        result.events = list(self.events)
        result.footprints = list(self.footprints)
        result.fell = self.fell
        result.fall_reason = self.fall_reason
        result.fall_time_s = self.time_s if self.fell else None
        result.simulated_s = self.time_s - start_step * dt
        return result


def simulate(duration_s: float, commands: CommandSchedule | Command | CommandSource | None = None, *,
             parameters: Parameters | None = None, path: GivenPath | None = None,
             pushes: Sequence[Push] = (), initial_pose: tuple[float, float, float] | None = None) -> SimulationResult:
    """Build a :class:`Simulator` and run it: the one-call entry point."""
    check_run(parameters if parameters is not None else Parameters(), duration_s)
    return Simulator(parameters, commands, path, pushes, initial_pose).run(duration_s)

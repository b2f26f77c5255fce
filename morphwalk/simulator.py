"""The point-mass biped walking with the dynamics-morphing controller.

One control step reads like the block diagram of the paper (Fig. 9):

    commands → reference update → estimate (state in ΣM) → COM controller (desired ZMP)
             → foot control → support region (ZMP clamp) → dynamics (LIPM) → log

The loop runs on plain Python floats for one robot; logs go into preallocated arrays.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Sequence
from typing import Any

from morphwalk.budget import check_run
from morphwalk.commands import Command, CommandFilter, CommandSchedule
from morphwalk.control.morphing import desired_zmp
from morphwalk.dynamics import lipm_advance, lipm_step_coefficients
from morphwalk.errors import CommandError, GeometryError, ParameterError
from morphwalk.feet.controller import Foot, FootController
from morphwalk.geometry.frames import MovingFrameState, moving_frame_state, moving_to_world
from morphwalk.parameters import Parameters
from morphwalk.paths.commanded import CommandedPath
from morphwalk.paths.given import GivenPath
from morphwalk.pushes import Push
from morphwalk.results import DOUBLE_SUPPORT, Event, Footprint, SimulationResult
from morphwalk.support import convex_hull, nearest_point

STANDING, WALKING, STOPPING = "standing", "walking", "stopping"

#: A given path is finished this close to its end [m]; the speed is capped to arrive there at rest.
END_MARGIN_M = 0.005

CommandSource = Callable[[float, Any], Command]


def check_run_inputs(parameters: Parameters, path: GivenPath | None, pushes: Sequence[Push],
                     initial_pose: tuple[float, float, float] | None
                     ) -> tuple[GivenPath | None, tuple[Push, ...], tuple[float, float, float]]:
    """Validate what a run starts from (shared by :class:`Simulator` and the batch engine).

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


class Simulator:
    """A point-mass biped with two rectangular soles, walking with the dynamics-morphing controller.

    Args:
        parameters: All parameters (defaults: docs/spec-notes.md §8).
        commands: A :class:`CommandSchedule`, a single :class:`Command`, or a callable
            ``(time_s, simulator) -> Command`` queried every control step.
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
        self.reset()

    # -- state -----------------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to rest at the initial pose, standing, both feet down."""
        p = self.parameters
        x0, y0, h0 = self.initial_pose
        half = 0.5 * p.robot.foot_distance_m
        s, c = math.sin(h0), math.cos(h0)
        left = Foot("left", x0 - s * half, y0 + c * half, h0)
        right = Foot("right", x0 + s * half, y0 - c * half, h0)
        self.feet = FootController(p, left, right)
        self.time_s = 0.0
        self.step_index = 0
        self.com_x, self.com_y, self.com_vx, self.com_vy = x0, y0, 0.0, 0.0
        self.mode = STANDING
        self.rho = 0.0
        self.filter = CommandFilter(p)
        self.path: CommandedPath | GivenPath = (
            self.given_path if self.given_path is not None else CommandedPath(x0, y0, h0))
        if isinstance(self.path, GivenPath):
            self.path.s = 0.0
            self.path.move_along(0.0)
        self.stand_x, self.stand_y, self.stand_heading = x0, y0, h0
        self._lifted_since_start = False
        self._kick_left_s = 0.0
        self._fall_timer_s = 0.0
        self._poly_key: tuple[Any, ...] | None = None
        self._poly: list[tuple[float, float]] = []
        self._last_raw: Command | None = None
        self._log_target: SimulationResult | None = None
        self.fell = False
        self.fall_reason: str | None = None
        self.events: list[Event] = []
        self.footprints = [Footprint(0.0, "left", left.x, left.y, left.yaw),
                           Footprint(0.0, "right", right.x, right.y, right.yaw)]
        self.state = moving_frame_state(x0, y0, 0.0, 0.0, x0, y0, h0, 0.0)
        self.kappa = 0.0
        self.raw = Command()
        self.applied = (0.0, 0.0, 0.0, 0.0)
        self.zmp_desired = (x0, y0)
        self.zmp = (x0, y0)
        self.push_force = (0.0, 0.0)
        zeta = p.controller.zeta
        self._lipm = lipm_step_coefficients(zeta, p.simulation.dt_s)

    @property
    def com_position_in_world(self) -> tuple[float, float]:
        return self.com_x, self.com_y

    @property
    def com_velocity_in_world(self) -> tuple[float, float]:
        return self.com_vx, self.com_vy

    @property
    def support_phase(self) -> int:
        return self.feet.phase

    def set_estimated_state(self, x: float, y: float, vx: float, vy: float) -> None:
        """Replace the COM state [m, m/s] (ΣW) the next :meth:`step` starts from.

        For a robot whose COM is measured (e.g. physics mode): the controller then acts on the estimate
        and the LIPM integrates the desired COM from it.
        """
        values = (float(x), float(y), float(vx), float(vy))
        if not all(math.isfinite(v) for v in values):
            raise ParameterError(f"set_estimated_state: the COM state must be finite, got {values!r}")
        self.com_x, self.com_y, self.com_vx, self.com_vy = values

    def set_foothold(self, side: str, x: float, y: float) -> None:
        """Move a foot that is on the ground to a measured position [m] (ΣW); its yaw is kept."""
        foot = {"left": self.feet.left, "right": self.feet.right}.get(side)
        if foot is None:
            raise ParameterError(f"set_foothold: side must be 'left' or 'right', got {side!r}")
        if foot is self.feet.kicking or not self.feet.in_contact(foot):
            raise ParameterError(f"set_foothold: the {side} foot is not on the ground")
        foot.x, foot.y = float(x), float(y)

    def apply_push(self, push: Push) -> None:
        """Add a push while running (e.g. from a live session); times are absolute [s]."""
        if not isinstance(push, Push):
            raise ParameterError(f"apply_push takes a Push, got {push!r}")
        self.pushes = (*self.pushes, push)

    # -- support region --------------------------------------------------------------------------
    def support_polygon(self) -> list[tuple[float, float]]:
        """Convex hull of the soles in contact (ΣW), counter-clockwise."""
        fc = self.feet
        left, right = fc.left, fc.right
        lc, rc = fc.in_contact(left), fc.in_contact(right)
        key = (lc and (left.x, left.y, left.yaw), rc and (right.x, right.y, right.yaw))
        if key != self._poly_key:
            pts: list[tuple[float, float]] = []
            if lc:
                pts += fc.sole(left)
            if rc:
                pts += fc.sole(right)
            self._poly = convex_hull(pts) if pts else []
            self._poly_key = key
        return self._poly

    def _clamp(self, x: float, y: float) -> tuple[float, float]:
        if not self.parameters.simulation.constrain_zmp:
            return x, y
        poly = self.support_polygon()
        if not poly:
            return x, y
        cx, cy, _ = nearest_point(poly, x, y)
        return cx, cy

    # -- modes -------------------------------------------------------------------------------------
    def _start_walking(self) -> None:
        self.mode = WALKING
        self.rho = 1.0
        self._lifted_since_start = False
        self._kick_left_s = self.parameters.simulation.start_zmp_shift_duration_s
        if isinstance(self.path, CommandedPath):
            self.path.reset_at(self.stand_x, self.stand_y, self.stand_heading)
        self.events.append(Event(self.time_s, "walk"))

    def _start_standing(self) -> None:
        fc = self.feet
        self.mode = STANDING
        self.rho = 0.0
        self.stand_x = 0.5 * (fc.left.x + fc.right.x)
        self.stand_y = 0.5 * (fc.left.y + fc.right.y)
        self.stand_heading = math.atan2(math.sin(fc.left.yaw) + math.sin(fc.right.yaw),
                                        math.cos(fc.left.yaw) + math.cos(fc.right.yaw))
        self.filter.reset()
        self.events.append(Event(self.time_s, "stand", None, {"x": self.stand_x, "y": self.stand_y}))

    def _update_mode(self, raw: Command) -> None:
        wants = raw.wants_to_walk and not (isinstance(self.path, GivenPath) and self.path.at_end(2 * END_MARGIN_M))
        if self.mode == STANDING:
            if wants:
                self._start_walking()
        elif self.mode == WALKING:
            if not wants:
                self.mode = STOPPING
                self.events.append(Event(self.time_s, "stop"))
        elif wants:                                    # STOPPING
            self.mode = WALKING
        else:
            speed, _, yaw_rate, lateral = self.applied  # the curvature does not matter at rest
            if speed == 0.0 and yaw_rate == 0.0 and lateral == 0.0 and self.feet.phase == DOUBLE_SUPPORT \
                    and abs(self.state.v_u) < self.parameters.simulation.stop_speed_threshold_m_s:
                self._start_standing()                 # ρ → 0 only in double support (spec-notes §6)

    def _estimate(self, cx: float, cy: float, cvx: float, cvy: float, kappa_cmd: float, yaw_rate: float,
                  lateral: float, dt: float) -> tuple[MovingFrameState, float, float]:
        """Reference update (docs/spec-notes.md §5) and the state in ΣM: returns (state, Δu, κ)."""
        path = self.path
        if self.mode == STANDING:
            st = moving_frame_state(cx, cy, cvx, cvy, self.stand_x, self.stand_y, self.stand_heading, 0.0)
            kappa = 0.0
            delta_u = st.delta_u
        else:
            path.set_curvature(kappa_cmd)
            if yaw_rate:
                path.turn(yaw_rate * dt)
            if lateral:
                path.shift(lateral * dt)
            st = moving_frame_state(cx, cy, cvx, cvy, path.x, path.y, path.heading, path.kappa)
            path.move_along(-st.delta_u)              # the referential point stays abreast of the COM
            if isinstance(path, GivenPath):
                st = moving_frame_state(cx, cy, cvx, cvy, path.x, path.y, path.heading, path.kappa)
                delta_u = st.delta_u
            else:
                delta_u = 0.0
            kappa = path.kappa
        return st, delta_u, kappa

    # -- one control step --------------------------------------------------------------------------
    def step(self) -> list[Event]:
        """Advance one control period; returns this step's events."""
        p = self.parameters
        ctrl = p.controller
        dt = p.simulation.dt_s
        t = self.time_s
        step_events: list[Event] = []

        # commands (raw → mode → rate limits)
        raw = self.commands(t, self)
        if raw is not self._last_raw:
            if not isinstance(raw, Command):
                raise CommandError(f"the command source returned {raw!r} at t = {t:g} s, not a Command")
            self.filter.validate(raw)
            self._last_raw = raw
        self.raw = raw
        self._update_mode(raw)
        walking = self.mode == WALKING and self._lifted_since_start
        path = self.path
        if isinstance(path, GivenPath):
            speed = raw.speed if walking else 0.0
            # arrive at the ends of the path at rest: v <= sqrt(2 a d) with d the distance left
            ahead = path.length_m - path.s if speed >= 0.0 else path.s
            vcap = math.sqrt(2.0 * p.limits.max_acceleration_m_s2 * max(ahead - END_MARGIN_M, 0.0))
            speed = min(max(speed, -vcap), vcap)
            if path.kappa != 0.0:
                vmax = p.limits.max_turn_rate_rad_s / abs(path.kappa)
                speed = min(max(speed, -vmax), vmax)
            v_d, _, yaw_rate, lateral = self.filter.update(speed, 0.0, 0.0, 0.0, self.state.delta_w)
            kappa_cmd = path.kappa
        elif walking:
            v_d, kappa_cmd, yaw_rate, lateral = self.filter.update(
                raw.speed, raw.curvature, raw.yaw_rate, raw.lateral_speed, self.state.delta_w)
        else:
            v_d, kappa_cmd, yaw_rate, lateral = self.filter.update(0.0, raw.curvature, 0.0, 0.0,
                                                                   self.state.delta_w)
        self.applied = (v_d, kappa_cmd, yaw_rate, lateral)

        # reference update (spec-notes §5) and estimate: the state in ΣM
        cx, cy, cvx, cvy = self.com_x, self.com_y, self.com_vx, self.com_vy
        try:
            st, delta_u, kappa = self._estimate(cx, cy, cvx, cvy, kappa_cmd, yaw_rate, lateral, dt)
        except GeometryError as exc:
            self._fall(f"geometry: {exc}")
            return step_events
        self.state = st
        self.kappa = kappa
        v_w_rel = st.v_w - lateral

        # COM controller: desired ZMP, eqs. (28)(29)
        try:
            u_z, w_z = desired_zmp(delta_u, st.delta_w, st.v_u, v_w_rel, v_ref=v_d, kappa=kappa,
                                   zeta=ctrl.zeta, q_u=ctrl.q_u, q_w=ctrl.q_w, k=ctrl.k, dbar=ctrl.dbar_m,
                                   rho=self.rho)
        except GeometryError as exc:
            self._fall(f"geometry: {exc}")
            return step_events
        if self._kick_left_s > 0.0:
            w_z += p.simulation.start_zmp_shift_m
            self._kick_left_s -= dt
        # The ZMP is held over the control period: place it relative to the COM at mid-period, which
        # removes the zero-order-hold bias (a speed excess of v·dt·ζ/(2(q_u+1)) ≈ 0.2 % at 1 ms).
        half_dt = 0.5 * dt
        zdx, zdy = moving_to_world(u_z, w_z, cx + half_dt * cvx, cy + half_dt * cvy, st.frame_heading)
        self.zmp_desired = (zdx, zdy)

        # foot control with the ZMP as applied in the current support region
        zx, zy = self._clamp(zdx, zdy)
        foot_events = self.feet.update(t, cx, cy, st.frame_heading, delta_u, st.delta_w, st.v_u, v_w_rel,
                                       kappa, zx, zy, self.mode != STANDING, self.rho, cvx, cvy,
                                       lateral)
        for e in foot_events:
            if e.kind == "lift-off":
                self._lifted_since_start = True
            elif e.kind == "touch-down":
                self.footprints.append(Footprint(e.time_s, e.foot or "", e.data["x"], e.data["y"], e.data["yaw"]))
        step_events += foot_events

        # support region after foot control, and the ZMP applied to the dynamics
        zx, zy = self._clamp(zdx, zdy)
        self.zmp = (zx, zy)
        # external pushes over [t, t + dt] (an input, logged with this sample)
        fx = fy = 0.0
        for push in self.pushes:
            overlap = min(t + dt, push.end_s) - max(t, push.start_s)
            if overlap > 1e-12:                    # ignore rounding slivers
                pfx, pfy = push.force_in_world()
                fx += pfx * overlap / dt
                fy += pfy * overlap / dt
                if push.start_s >= t and push.start_s < t + dt:
                    step_events.append(Event(push.start_s, "push", None, {
                        "force_n": push.force_n, "direction_rad": push.direction_rad,
                        "duration_s": push.duration_s,
                        "delta_v_m_s": push.velocity_change(p.robot.mass_kg),
                        "com_x": cx, "com_y": cy}))
        self.push_force = (fx, fy)
        if self._log_target is not None:
            self._log(self._log_target)             # the sample at time t: state, decisions, ZMP

        # dynamics: closed-form LIPM over dt with the ZMP and external force held
        fx, fy = self.push_force
        m = p.robot.mass_kg
        self.com_x, self.com_vx = lipm_advance(cx, cvx, zx, fx / m, self._lipm)
        self.com_y, self.com_vy = lipm_advance(cy, cvy, zy, fy / m, self._lipm)
        self.step_index += 1
        self.time_s = self.step_index * dt
        self.events += step_events

        # fall detection (spec-notes §7)
        if p.simulation.constrain_zmp:
            self._check_fall(ctrl.zeta, dt)
        return step_events

    def _check_fall(self, zeta: float, dt: float) -> None:
        poly = self.support_polygon()
        sim = self.parameters.simulation
        xi_x, xi_y = self.com_x + self.com_vx / zeta, self.com_y + self.com_vy / zeta
        _, _, d_cp = nearest_point(poly, xi_x, xi_y)
        _, _, d_com = nearest_point(poly, self.com_x, self.com_y)
        if d_com > sim.fall_com_distance_m:
            self._fall(f"the COM left the support region by {d_com:.3f} m (> {sim.fall_com_distance_m:g} m)")
            return
        if d_cp > sim.fall_capture_margin_m:
            self._fall_timer_s += dt
            if self._fall_timer_s >= sim.fall_time_s:
                self._fall(f"the capture point stayed more than {sim.fall_capture_margin_m:g} m outside the "
                           f"support region for {sim.fall_time_s:g} s")
        else:
            self._fall_timer_s = 0.0

    def _fall(self, reason: str) -> None:
        self.fell = True
        self.fall_reason = reason
        self.events.append(Event(self.time_s, "fall", None, {"reason": reason}))

    # -- running -----------------------------------------------------------------------------------
    def run(self, duration_s: float, progress: Callable[[float], None] | None = None,
            log: bool = True) -> SimulationResult:
        """Simulate ``duration_s`` seconds (a fall ends the run early; Ctrl-C keeps what was done).

        Args:
            duration_s: Simulated time [s].
            progress: Called with the fraction done, about a hundred times per run.
            log: Record the logs (``False``: events and footprints only, for speed).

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
        wall0 = _time.perf_counter()
        start_s = self.time_s
        report_every = max(1, n_steps // 100)
        try:
            for k in range(n_steps):
                self._log_target = result if log and k % every == 0 else None
                self.step()
                if self.fell:
                    break
                if progress is not None and k % report_every == 0:
                    progress(k / n_steps)
        except KeyboardInterrupt:
            result.interrupted = True
        finally:
            self._log_target = None
        result.wall_time_s = _time.perf_counter() - wall0
        if progress is not None and not result.interrupted:
            progress(1.0)
        result._truncate()
        result.events = list(self.events)
        result.footprints = list(self.footprints)
        result.fell = self.fell
        result.fall_reason = self.fall_reason
        result.fall_time_s = self.time_s if self.fell else None
        result.simulated_s = self.time_s - start_s
        return result

    def _log(self, r: SimulationResult) -> None:
        i = r.n
        if i >= r._capacity:
            return
        fc = self.feet
        left, right = fc.left, fc.right
        st = self.state
        r.time_s[i] = self.time_s                   # logged before the dynamics: all at time t
        r.com_position_in_world[i] = (self.com_x, self.com_y)
        r.com_velocity_in_world[i] = (self.com_vx, self.com_vy)
        r.zmp_desired_in_world[i] = self.zmp_desired
        r.zmp_in_world[i] = self.zmp
        r.left_foot_pose_in_world[i] = (left.x, left.y, left.yaw)
        r.right_foot_pose_in_world[i] = (right.x, right.y, right.yaw)
        r.left_foot_height_m[i] = left.z
        r.right_foot_height_m[i] = right.z
        r.left_contact[i] = fc.in_contact(left)
        r.right_contact[i] = fc.in_contact(right)
        r.support_phase[i] = fc.phase
        r.zmp_phase[i] = fc.zmp_phase
        if self.mode == STANDING:
            r.reference_pose_in_world[i] = (self.stand_x, self.stand_y, self.stand_heading)
        else:
            r.reference_pose_in_world[i] = (self.path.x, self.path.y, self.path.heading)
        r.reference_curvature_1_m[i] = self.kappa
        raw = self.raw
        r.command_raw[i] = (raw.speed, raw.curvature, raw.yaw_rate, raw.lateral_speed)
        r.command_applied[i] = self.applied
        r.state_in_moving_frame[i] = (st.delta_u, st.delta_w, st.v_u, st.v_w)
        r.rho[i] = self.rho
        r.push_force_in_world[i] = self.push_force
        r.n = i + 1


def simulate(duration_s: float, commands: CommandSchedule | Command | CommandSource | None = None, *,
             parameters: Parameters | None = None, path: GivenPath | None = None,
             pushes: Sequence[Push] = (), initial_pose: tuple[float, float, float] | None = None) -> SimulationResult:
    """Build a :class:`Simulator` and run it: the one-call entry point."""
    check_run(parameters if parameters is not None else Parameters(), duration_s)
    return Simulator(parameters, commands, path, pushes, initial_pose).run(duration_s)

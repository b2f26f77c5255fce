"""placo's planned footsteps executed on morphwalk's point mass: the comparison's second controller.

The planner side is placo's own code, used as its examples do: a ``HumanoidRobot`` loaded from the
URDF of our humanoid (:mod:`morphwalk.compare.urdf`), ``HumanoidParameters`` set to our COM height,
feet spacing, sole size, reach and step timing (:func:`~morphwalk.compare.adapter.matched_timing`),
a ``FootstepsPlannerRepetitive`` configured with the per-step displacement of the current command
(:func:`~morphwalk.compare.adapter.step_command`), and a ``WalkPatternGenerator`` that plans the COM
and ZMP (``plan`` from standing; ``replan_supports`` + ``replan`` while walking, at most every
``replan_period_s`` and only when ``can_replan_supports`` allows it, i.e. in single support).

The execution side is exactly morphwalk's simulator: the same closed-form LIPM
(:func:`morphwalk.dynamics.lipm_advance`) at the same control period, the same soles and support
region (:mod:`morphwalk.support`), the ZMP clamped onto it, the same pushes and the same fall test.
Between the two sits the tracking feedback a placo user adds, DCM feedback onto the planned ZMP:

    p = p_ref + k_ξ (ξ − ξ_ref),    ξ = x + ẋ/ω

With ``ξ̇ = ω(ξ − p)`` the DCM error obeys ``ė = −ω(k_ξ − 1) e``; the default ``k_ξ = 2`` makes it
decay with the pendulum's own rate ω (time constant 1/ω = 0.16 s). The planned feet (placo's
supports and swing trajectories) are the feet in contact.

The log is a :class:`~morphwalk.results.SimulationResult`, so the same metrics, figures and files
serve both controllers. Its reference pose (for the speed along the path and the lateral error) is
computed as morphwalk computes its own: the commanded path (or the given path) with its referential
point kept abreast of the COM.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from morphwalk.commands import Command, CommandFilter, CommandSchedule
from morphwalk.dynamics import lipm_advance, lipm_step_coefficients
from morphwalk.errors import CommandError, GeometryError, ParameterError, require_extra, require_in_ranges
from morphwalk.geometry.frames import moving_frame_state
from morphwalk.parameters import Parameters
from morphwalk.paths.commanded import CommandedPath
from morphwalk.paths.given import GivenPath
from morphwalk.pushes import Push
from morphwalk.results import DOUBLE_SUPPORT, LEFT_SUPPORT, RIGHT_SUPPORT, Event, Footprint, SimulationResult
from morphwalk.simulator import END_MARGIN_M, check_run_inputs
from morphwalk.support import convex_hull, nearest_point, sole_corners

from .adapter import StepCommand, StepTiming, matched_timing, pursuit_curvature, step_command
from .urdf import humanoid_urdf

STANDING, WALKING, STOPPING = "standing", "walking", "stopping"


@dataclass(frozen=True)
class PlacoSettings:
    """How placo is set up and tracked.

    Attributes:
        dcm_gain: ``k_ξ`` of the DCM feedback (> 1 for a stable DCM error; 1 = open loop on the DCM).
        single_support_timesteps: Planner time steps per single support (placo's ``dt`` is the single
            support over this).
        planned_timesteps: Planning horizon in planner time steps.
        replan_period_s: Least time between two replans [s].
        steps_ahead: Steps planned ahead at each replan (``configure(dx, dy, dθ, steps_ahead)``).
        zmp_margin_m: placo's margin keeping the planned ZMP inside the soles [m].
        startend_double_support_ratio: Start/end double support over the single support.
        lookahead_m: Pure-pursuit lookahead on a given path, from the COM's projection [m].
        timing: Single/double support durations; ``None``: matched to morphwalk's gait (with step
            adjustment: the whole matched step period as single support).
        step_adjustment: Also use placo's step adjustment (``update_supports``: the next footstep and the
            current step's duration re-optimised from the measured DCM) whenever the DCM is more than
            ``adjust_threshold_m`` from the plan, at most every ``adjust_period_s``. placo's
            ``update_supports`` takes the next support to be the next foot, so this mode walks without
            double support.
        adjust_threshold_m: DCM error that triggers a step adjustment [m].
        adjust_period_s: Least time between two step adjustments [s].
    """

    dcm_gain: float = 2.0
    single_support_timesteps: int = 14
    planned_timesteps: int = 48
    replan_period_s: float = 0.1
    steps_ahead: int = 4
    zmp_margin_m: float = 0.0
    startend_double_support_ratio: float = 1.0
    lookahead_m: float = 0.25
    timing: StepTiming | None = None
    step_adjustment: bool = False
    adjust_threshold_m: float = 0.01
    adjust_period_s: float = 0.02

    def __post_init__(self) -> None:
        require_in_ranges(self, "placo", (("dcm_gain", 0.0, 50.0), ("single_support_timesteps", 2, 200),
                                          ("planned_timesteps", 10, 2000), ("replan_period_s", 0.0, 10.0),
                                          ("steps_ahead", 2, 100), ("zmp_margin_m", 0.0, 0.05),
                                          ("startend_double_support_ratio", 0.1, 10.0),
                                          ("lookahead_m", 0.01, 10.0), ("adjust_threshold_m", 0.0, 1.0),
                                          ("adjust_period_s", 0.0, 10.0)))
        if not isinstance(self.step_adjustment, bool):
            raise ParameterError(f"placo.step_adjustment = {self.step_adjustment!r} must be true or false")


def _frame(x: float, y: float, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    m = np.eye(4)
    m[0, 0], m[0, 1], m[1, 0], m[1, 1] = c, -s, s, c
    m[0, 3], m[1, 3] = x, y
    return m


def _pose(matrix: np.ndarray) -> tuple[float, float, float, float]:
    """``(x, y, yaw, z)`` of a 4x4 homogeneous transform."""
    return (float(matrix[0, 3]), float(matrix[1, 3]), math.atan2(float(matrix[1, 0]), float(matrix[0, 0])),
            float(matrix[2, 3]))


class PlacoWalker:
    """placo's walk pattern generator tracked with DCM feedback on morphwalk's point mass.

    Args:
        parameters: The robot, limits and simulation (the same :class:`Parameters` as morphwalk's).
        commands: A :class:`CommandSchedule` or a single :class:`Command` (queried every control step).
        path: A given path to follow, or ``None`` for first-person commands.
        pushes: External pushes on the COM.
        initial_pose: ``(x, y, heading)`` at rest; default the path's start or the origin.
        settings: placo's set-up and the DCM gain.

    Raises:
        MissingExtraError: placo is not installed (``pip install "morphwalk[compare]"``).
    """

    def __init__(self, parameters: Parameters | None = None, commands: CommandSchedule | Command | None = None,
                 path: GivenPath | None = None, pushes: Sequence[Push] = (),
                 initial_pose: tuple[float, float, float] | None = None,
                 settings: PlacoSettings | None = None) -> None:
        self.placo = require_extra("placo", "compare")
        self.parameters = parameters if parameters is not None else Parameters()
        if commands is None:
            commands = CommandSchedule([(0.0, Command())])
        elif isinstance(commands, Command):
            commands = CommandSchedule([(0.0, commands)])
        if not isinstance(commands, CommandSchedule):
            raise CommandError(f"commands must be a CommandSchedule or a Command, got {commands!r}")
        for cmd in commands.commands:
            CommandFilter(self.parameters).validate(cmd)
        self.commands = commands
        self.given_path, self.pushes, self.initial_pose = check_run_inputs(self.parameters, path, pushes,
                                                                           initial_pose)
        self.settings = settings if settings is not None else PlacoSettings()
        if self.settings.timing is not None:
            self.timing = self.settings.timing
        else:
            matched = matched_timing(self.parameters)
            self.timing = StepTiming(matched.step_period_s, 0.0) if self.settings.step_adjustment else matched
        self.humanoid_parameters = self._humanoid_parameters()
        # planned ZMP/DCM use ω = sqrt(g / walk_com_height) with placo's g; ours is the controller's ζ
        self.omega = self.parameters.controller.zeta
        self.replan_times_s: list[float] = []
        self.replan_wall_s: list[float] = []
        self.reset()

    # -- placo set-up ----------------------------------------------------------------------------
    def _humanoid_parameters(self) -> Any:
        placo, p, s = self.placo, self.parameters, self.settings
        hp = placo.HumanoidParameters()
        hp.single_support_duration = self.timing.single_support_s
        hp.single_support_timesteps = int(s.single_support_timesteps)
        hp.double_support_ratio = self.timing.double_support_s / self.timing.single_support_s
        hp.startend_double_support_ratio = s.startend_double_support_ratio
        hp.planned_timesteps = int(s.planned_timesteps)
        hp.walk_com_height = p.controller.com_height_m
        hp.walk_foot_height = p.robot.max_lift_height_m
        hp.feet_spacing = p.robot.foot_distance_m
        hp.foot_length = p.robot.sole_length_m
        hp.foot_width = p.robot.sole_width_m
        hp.zmp_margin = s.zmp_margin_m
        hp.walk_max_dx_forward = p.robot.max_step_forward_m
        hp.walk_max_dx_backward = p.robot.max_step_backward_m
        hp.walk_max_dy = p.robot.max_step_width_m - p.robot.foot_distance_m
        hp.walk_max_dtheta = p.robot.max_step_yaw_rad
        if s.step_adjustment:
            r = p.robot
            # in the frame of a right support foot (placo mirrors them for a left one); placo's polygon
            # constraints want the corners clockwise. Where the next (left) sole may land: our reach box.
            hp.op_space_polygon = [np.array(c) for c in ((-r.max_step_backward_m, r.max_step_width_m),
                                                         (r.max_step_forward_m, r.max_step_width_m),
                                                         (r.max_step_forward_m, r.min_step_width_m),
                                                         (-r.max_step_backward_m, r.min_step_width_m))]
            # where the DCM may end relative to that next sole: within its length, between its centre
            # and the midpoint of the feet
            hl, half = 0.5 * r.sole_length_m, 0.5 * r.foot_distance_m
            hp.dcm_offset_polygon = [np.array(c) for c in ((-hl, 0.0), (hl, 0.0), (hl, -half), (-hl, -half))]
        return hp

    @property
    def step_period_s(self) -> float:
        """placo's step period as planned: single support plus the double support it rounds to [s]."""
        hp = self.humanoid_parameters
        return float(hp.single_support_duration + hp.double_support_duration())

    def reset(self) -> None:
        """Back to rest at the initial pose, standing, both feet down."""
        placo = self.placo
        p = self.parameters
        x0, y0, h0 = self.initial_pose
        self.robot = placo.HumanoidRobot("", 0, humanoid_urdf())
        self.wpg = placo.WalkPatternGenerator(self.robot, self.humanoid_parameters)
        self.planner = placo.FootstepsPlannerRepetitive(self.humanoid_parameters)
        half = 0.5 * p.robot.foot_distance_m
        s, c = math.sin(h0), math.cos(h0)
        self.left_pose = (x0 - s * half, y0 + c * half, h0)
        self.right_pose = (x0 + s * half, y0 - c * half, h0)
        self.trajectory: Any = None
        self.time_s = 0.0
        self.step_index = 0
        self.com_x, self.com_y, self.com_vx, self.com_vy = x0, y0, 0.0, 0.0
        self.rest_x, self.rest_y = x0, y0
        self.mode = STANDING
        self.filter = CommandFilter(p)
        self.path: CommandedPath | GivenPath = (
            self.given_path if self.given_path is not None else CommandedPath(x0, y0, h0))
        if isinstance(self.path, GivenPath):
            self.path.s = 0.0
            self.path.move_along(0.0)
        self.stand_x, self.stand_y, self.stand_heading = x0, y0, h0
        self.last_replan_s = -math.inf
        self.step_cmd = StepCommand(0.0, 0.0, 0.0)
        self.phase = DOUBLE_SUPPORT
        self.fell = False
        self.fall_reason: str | None = None
        self._fall_timer_s = 0.0
        self.events: list[Event] = []
        self.footprints = [Footprint(0.0, "left", *self.left_pose), Footprint(0.0, "right", *self.right_pose)]
        self.state = moving_frame_state(x0, y0, 0.0, 0.0, x0, y0, h0, 0.0)
        self.kappa = 0.0
        self.raw = Command()
        self.applied = (0.0, 0.0, 0.0, 0.0)
        self.zmp_planned = (x0, y0)
        self.zmp_desired = (x0, y0)
        self.zmp = (x0, y0)
        self.push_force = (0.0, 0.0)
        self.left_z = self.right_z = 0.0
        self.replan_times_s = []
        self.replan_wall_s = []
        self.adjustments = 0
        self._lipm = lipm_step_coefficients(p.controller.zeta, p.simulation.dt_s)
        self._poly_key: tuple[Any, ...] | None = None
        self._poly: list[tuple[float, float]] = []

    # -- commands to steps ---------------------------------------------------------------------
    def _step_frame(self, t: float) -> tuple[float, float, float]:
        """Midpoint pose of the current support foot and the committed next one (where new steps start)."""
        traj = self.trajectory
        cur, nxt = traj.get_support(t), traj.get_next_support(t, 1)
        frames = []
        for side in (self.placo.HumanoidRobot_Side.left, self.placo.HumanoidRobot_Side.right):
            for sup in (nxt, cur):
                try:
                    frames.append(_pose(sup.footstep_frame(side)))
                    break
                except RuntimeError:
                    continue
        (lx, ly, lyaw, _), (rx, ry, ryaw, _) = frames
        return 0.5 * (lx + rx), 0.5 * (ly + ry), math.atan2(math.sin(lyaw) + math.sin(ryaw),
                                                           math.cos(lyaw) + math.cos(ryaw))

    def _current_step_command(self, t: float | None) -> StepCommand:
        v, kappa, yaw_rate, lateral = self.applied
        period = self.step_period_s
        if isinstance(self.path, GivenPath) and t is not None and self.trajectory is not None:
            path = self.path
            fx, fy, fh = self._step_frame(t)
            tx, ty, _, _ = path.pose_at(min(path.s + self.settings.lookahead_m, path.length_m))
            kappa = pursuit_curvature(fx, fy, fh, tx, ty)
        elif isinstance(self.path, GivenPath):
            kappa = self.path.kappa
        return step_command(v, kappa, period, yaw_rate_rad_s=yaw_rate, lateral_speed_m_s=lateral)

    def _plan_from_standing(self, t: float) -> None:
        placo = self.placo
        self.step_cmd = self._current_step_command(None)
        self.planner.configure(*self.step_cmd, self.settings.steps_ahead)
        left = _frame(*self.left_pose)
        right = _frame(*self.right_pose)
        flying = placo.HumanoidRobot_Side.left if self.step_cmd.dy >= 0.0 else placo.HumanoidRobot_Side.right
        footsteps = self.planner.plan(flying, left, right)
        double = self.humanoid_parameters.has_double_support()
        supports = placo.FootstepsPlanner.make_supports(footsteps, t, True, double, True)
        wall0 = _time.perf_counter()
        self.trajectory = self.wpg.plan(supports, np.array([self.com_x, self.com_y,
                                                            self.parameters.controller.com_height_m]), t)
        self.replan_wall_s.append(_time.perf_counter() - wall0)
        self.replan_times_s.append(t)
        self.last_replan_s = t

    def _maybe_replan(self, t: float) -> None:
        traj = self.trajectory
        s = self.settings
        if t >= traj.t_end:
            return
        periodic = t - self.last_replan_s >= s.replan_period_s
        adjust = False
        if s.step_adjustment and t - self.last_replan_s >= s.adjust_period_s:
            xi_ref = traj.get_p_world_DCM(t, self.omega)
            err = math.hypot(self.com_x + self.com_vx / self.omega - float(xi_ref[0]),
                             self.com_y + self.com_vy / self.omega - float(xi_ref[1]))
            adjust = err > s.adjust_threshold_m
        if not (periodic or adjust) or not self.wpg.can_replan_supports(traj, t):
            return
        wall0 = _time.perf_counter()
        if self.mode == STOPPING:
            self.step_cmd = StepCommand(0.0, 0.0, 0.0)
            self.planner.configure(0.0, 0.0, 0.0, 1)       # one step to bring the feet together, then stop
        else:
            self.step_cmd = self._current_step_command(t)
            self.planner.configure(*self.step_cmd, self.settings.steps_ahead)
        supports = self.wpg.replan_supports(self.planner, traj, t, self.last_replan_s)
        if adjust:
            supports[0].target_world_dcm = traj.get_support(t).target_world_dcm   # the DCM the step aims at
            measured = np.array([self.com_x + self.com_vx / self.omega, self.com_y + self.com_vy / self.omega])
            supports = self.wpg.update_supports(t, supports, measured)
            self.adjustments += 1
        self.trajectory = self.wpg.replan(supports, traj, t)
        self.replan_wall_s.append(_time.perf_counter() - wall0)
        self.replan_times_s.append(t)
        self.last_replan_s = t

    # -- modes -------------------------------------------------------------------------------------
    def _update_mode(self, raw: Command, t: float) -> None:
        at_end = isinstance(self.path, GivenPath) and self.path.at_end(2 * END_MARGIN_M)
        wants = raw.wants_to_walk and not at_end
        if self.trajectory is not None and t >= self.trajectory.t_end:     # the plan has ended: stand
            self._start_standing(t)
        if self.mode == STANDING:
            if wants:
                self.mode = WALKING
                if isinstance(self.path, CommandedPath):
                    self.path.reset_at(self.stand_x, self.stand_y, self.stand_heading)
                self.events.append(Event(t, "walk"))
                self._plan_from_standing(t)
        elif self.mode == WALKING:
            if not wants:
                self.mode = STOPPING
                self.events.append(Event(t, "stop"))
        elif wants:                                                         # STOPPING, told to walk again
            self.mode = WALKING

    def _start_standing(self, t: float) -> None:
        self.mode = STANDING
        traj = self.trajectory
        end = traj.t_end
        lx, ly, lyaw, _ = _pose(traj.get_T_world_left(end))
        rx, ry, ryaw, _ = _pose(traj.get_T_world_right(end))
        self.left_pose, self.right_pose = (lx, ly, lyaw), (rx, ry, ryaw)
        com = traj.get_p_world_CoM(end)
        self.rest_x, self.rest_y = float(com[0]), float(com[1])
        self.stand_x, self.stand_y = 0.5 * (lx + rx), 0.5 * (ly + ry)
        self.stand_heading = math.atan2(math.sin(lyaw) + math.sin(ryaw), math.cos(lyaw) + math.cos(ryaw))
        self.trajectory = None
        self.filter.reset()
        self.events.append(Event(t, "stand", None, {"x": self.stand_x, "y": self.stand_y}))

    # -- feet and support ------------------------------------------------------------------------
    def _feet(self, t: float) -> tuple[int, tuple[float, float, float], tuple[float, float, float]]:
        traj = self.trajectory
        if traj is None or t >= traj.t_end:
            if traj is not None:
                t = traj.t_end
            else:
                return DOUBLE_SUPPORT, self.left_pose, self.right_pose
        lx, ly, lyaw, lz = _pose(traj.get_T_world_left(t))
        rx, ry, ryaw, rz = _pose(traj.get_T_world_right(t))
        self.left_z, self.right_z = lz, rz
        if traj.support_is_both(t):
            phase = DOUBLE_SUPPORT
        else:
            phase = LEFT_SUPPORT if traj.support_side(t) == self.placo.HumanoidRobot_Side.left else RIGHT_SUPPORT
        return phase, (lx, ly, lyaw), (rx, ry, ryaw)

    def support_polygon(self) -> list[tuple[float, float]]:
        """Convex hull of the soles in contact (ΣW), counter-clockwise."""
        left_c = self.phase in (DOUBLE_SUPPORT, LEFT_SUPPORT)
        right_c = self.phase in (DOUBLE_SUPPORT, RIGHT_SUPPORT)
        key = (left_c and self.left_pose, right_c and self.right_pose)
        if key != self._poly_key:
            r = self.parameters.robot
            pts: list[tuple[float, float]] = []
            if left_c:
                pts += sole_corners(*self.left_pose, r.sole_length_m, r.sole_width_m)
            if right_c:
                pts += sole_corners(*self.right_pose, r.sole_length_m, r.sole_width_m)
            self._poly = convex_hull(pts)
            self._poly_key = key
        return self._poly

    # -- reference (for the metrics; as morphwalk's) -----------------------------------------------
    def _reference(self, kappa_cmd: float, yaw_rate: float, lateral: float, dt: float) -> None:
        cx, cy, cvx, cvy = self.com_x, self.com_y, self.com_vx, self.com_vy
        path = self.path
        if self.mode == STANDING:
            st = moving_frame_state(cx, cy, cvx, cvy, self.stand_x, self.stand_y, self.stand_heading, 0.0)
            self.kappa = 0.0
        else:
            path.set_curvature(kappa_cmd)
            if yaw_rate:
                path.turn(yaw_rate * dt)
            if lateral:
                path.shift(lateral * dt)
            st = moving_frame_state(cx, cy, cvx, cvy, path.x, path.y, path.heading, path.kappa)
            path.move_along(-st.delta_u)
            if isinstance(path, GivenPath):
                st = moving_frame_state(cx, cy, cvx, cvy, path.x, path.y, path.heading, path.kappa)
            self.kappa = path.kappa
        self.state = st

    # -- one control step --------------------------------------------------------------------------
    def step(self, log: SimulationResult | None = None) -> list[Event]:
        """Advance one control period; returns this step's events."""
        p = self.parameters
        dt = p.simulation.dt_s
        t = self.time_s
        step_events: list[Event] = []
        raw = self.commands(t)
        self.raw = raw
        self._update_mode(raw, t)
        walking = self.mode == WALKING
        path = self.path
        if isinstance(path, GivenPath):
            speed = raw.speed if walking else 0.0
            ahead = path.length_m - path.s if speed >= 0.0 else path.s
            vcap = math.sqrt(2.0 * p.limits.max_acceleration_m_s2 * max(ahead - END_MARGIN_M, 0.0))
            speed = min(max(speed, -vcap), vcap)
            if path.kappa != 0.0:
                vmax = p.limits.max_turn_rate_rad_s / abs(path.kappa)
                speed = min(max(speed, -vmax), vmax)
            v_d, _, yaw_rate, lateral = self.filter.update(speed, 0.0, 0.0, 0.0, self.state.delta_w)
            kappa_cmd = path.kappa
        elif walking:
            v_d, kappa_cmd, yaw_rate, lateral = self.filter.update(raw.speed, raw.curvature, raw.yaw_rate,
                                                                   raw.lateral_speed, self.state.delta_w)
        else:
            v_d, kappa_cmd, yaw_rate, lateral = self.filter.update(0.0, raw.curvature, 0.0, 0.0, self.state.delta_w)
        self.applied = (v_d, kappa_cmd, yaw_rate, lateral)
        try:
            self._reference(kappa_cmd, yaw_rate, lateral, dt)
        except GeometryError as exc:
            self._fall(f"geometry: {exc}")
            return step_events

        # placo: replan, then the planned ZMP and DCM at t
        traj = self.trajectory
        omega = self.omega
        if traj is not None and self.mode != STANDING:
            self._maybe_replan(t)
            traj = self.trajectory
        if traj is not None:
            tq = min(t, traj.t_end)
            z_ref = traj.get_p_world_ZMP(tq, omega)
            xi_ref = traj.get_p_world_DCM(tq, omega)
            zrx, zry, xrx, xry = float(z_ref[0]), float(z_ref[1]), float(xi_ref[0]), float(xi_ref[1])
        else:
            zrx, zry = xrx, xry = self.rest_x, self.rest_y
        self.zmp_planned = (zrx, zry)
        cx, cy, cvx, cvy = self.com_x, self.com_y, self.com_vx, self.com_vy
        k = self.settings.dcm_gain
        zdx = zrx + k * (cx + cvx / omega - xrx)
        zdy = zry + k * (cy + cvy / omega - xry)
        self.zmp_desired = (zdx, zdy)

        # feet as planned: support phase, touch-downs and lift-offs
        phase, left, right = self._feet(t)
        if phase != self.phase:
            if self.phase != DOUBLE_SUPPORT:            # the swing foot lands (on a double or its own support)
                side = "left" if self.phase == RIGHT_SUPPORT else "right"
                pose = left if side == "left" else right
                step_events.append(Event(t, "touch-down", side, {"x": pose[0], "y": pose[1], "yaw": pose[2]}))
                self.footprints.append(Footprint(t, side, *pose))
            if phase != DOUBLE_SUPPORT:                 # the other foot lifts
                side = "right" if phase == LEFT_SUPPORT else "left"
                step_events.append(Event(t, "lift-off", side))
        self.phase, self.left_pose, self.right_pose = phase, left, right
        poly = self.support_polygon()
        zx, zy = zdx, zdy
        if p.simulation.constrain_zmp:
            zx, zy, _ = nearest_point(poly, zdx, zdy)
        self.zmp = (zx, zy)

        fx = fy = 0.0
        for push in self.pushes:
            overlap = min(t + dt, push.end_s) - max(t, push.start_s)
            if overlap > 1e-12:
                pfx, pfy = push.force_in_world()
                fx += pfx * overlap / dt
                fy += pfy * overlap / dt
                if t <= push.start_s < t + dt:
                    step_events.append(Event(push.start_s, "push", None, {
                        "force_n": push.force_n, "direction_rad": push.direction_rad,
                        "duration_s": push.duration_s, "delta_v_m_s": push.velocity_change(p.robot.mass_kg),
                        "com_x": cx, "com_y": cy}))
        self.push_force = (fx, fy)
        if log is not None:
            self._log(log)
        m = p.robot.mass_kg
        self.com_x, self.com_vx = lipm_advance(cx, cvx, zx, fx / m, self._lipm)
        self.com_y, self.com_vy = lipm_advance(cy, cvy, zy, fy / m, self._lipm)
        self.step_index += 1
        self.time_s = self.step_index * dt
        self.events += step_events
        if p.simulation.constrain_zmp:
            self._check_fall(poly, dt)
        return step_events

    def _check_fall(self, poly: list[tuple[float, float]], dt: float) -> None:
        """The simulator's fall test (COM far from the support, or the capture point outside it too long)."""
        sim = self.parameters.simulation
        zeta = self.parameters.controller.zeta
        _, _, d_cp = nearest_point(poly, self.com_x + self.com_vx / zeta, self.com_y + self.com_vy / zeta)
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
    def run(self, duration_s: float, log: bool = True) -> SimulationResult:
        """Simulate ``duration_s`` seconds (a fall ends the run early).

        Returns:
            A :class:`SimulationResult` with the same channels as morphwalk's; ``rho`` is 1 while
            walking and 0 while standing, ``zmp_phase`` holds the planned ZMP's distance outside the
            support region [m] (placo's own plan, before the feedback).
        """
        if isinstance(duration_s, bool) or not isinstance(duration_s, (int, float)) \
                or not math.isfinite(duration_s) or duration_s <= 0:
            raise ParameterError(f"duration_s = {duration_s!r} is out of range: must be a finite number > 0 s")
        p = self.parameters
        every = p.simulation.log_every
        n_steps = round(duration_s / p.simulation.dt_s)
        result = SimulationResult(p, (n_steps // every + 1) if log else 0)
        if self.given_path is not None:
            result.path_points = self.given_path.sample()
        wall0 = _time.perf_counter()
        start_s = self.time_s
        for k in range(n_steps):
            self.step(result if log and k % every == 0 else None)
            if self.fell:
                break
        result.wall_time_s = _time.perf_counter() - wall0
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
        st = self.state
        r.time_s[i] = self.time_s
        r.com_position_in_world[i] = (self.com_x, self.com_y)
        r.com_velocity_in_world[i] = (self.com_vx, self.com_vy)
        r.zmp_desired_in_world[i] = self.zmp_desired
        r.zmp_in_world[i] = self.zmp
        r.left_foot_pose_in_world[i] = self.left_pose
        r.right_foot_pose_in_world[i] = self.right_pose
        r.left_foot_height_m[i] = self.left_z
        r.right_foot_height_m[i] = self.right_z
        r.left_contact[i] = self.phase in (DOUBLE_SUPPORT, LEFT_SUPPORT)
        r.right_contact[i] = self.phase in (DOUBLE_SUPPORT, RIGHT_SUPPORT)
        r.support_phase[i] = self.phase
        _, _, planned_out = nearest_point(self.support_polygon(), *self.zmp_planned)
        r.zmp_phase[i] = planned_out
        if self.mode == STANDING:
            r.reference_pose_in_world[i] = (self.stand_x, self.stand_y, self.stand_heading)
        else:
            r.reference_pose_in_world[i] = (self.path.x, self.path.y, self.path.heading)
        r.reference_curvature_1_m[i] = self.kappa
        raw = self.raw
        r.command_raw[i] = (raw.speed, raw.curvature, raw.yaw_rate, raw.lateral_speed)
        r.command_applied[i] = self.applied
        r.state_in_moving_frame[i] = (st.delta_u, st.delta_w, st.v_u, st.v_w)
        r.rho[i] = 0.0 if self.mode == STANDING else 1.0
        r.push_force_in_world[i] = self.push_force
        r.n = i + 1

"""The control step, written once, compiled: one robot's step over its flat state, and the run loops.

:func:`step` reads like the block diagram of the paper (Fig. 9)::

    commands → reference update → estimate (state in ΣM) → COM controller (desired ZMP)
             → foot control → support region (ZMP clamp) → external force → log → dynamics (LIPM)
             → fall check

each block a function of the robot's :data:`~morphwalk.engine.layout.STATE` record ``s`` and its
:data:`~morphwalk.engine.layout.PARAMS` record ``p``. :func:`run_serial` and :func:`run_parallel`
step robots ``0 … N−1`` (``prange`` over robots in the parallel one) up to a step index, each
stopping early at its fall or when its event or log buffer is full; Python drains the buffers and
calls again. The given inputs are tables the kernel reads: :class:`Tables` (paths as constant-curvature
segments, command schedules, pushes), shared between robots by id.

The step is inlined into the run loops, and the foot block (:func:`~morphwalk.feet.controller.foot_control`)
into the step, by numba (``inline="always"``): a compiled call passes each array argument as its seven to
nine fields, and the step and the foot block take five and two buffers (events, log, scratch, tables).
The other blocks stay calls that LLVM inlines or not as it sees fit: inlining every block that takes a
buffer saved about 6 % more of the step's time for 4 s more of the first compile (docs/performance.md).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import get_thread_id, prange

from morphwalk.commands import filter_step
from morphwalk.control.morphing import desired_zmp
from morphwalk.control.recovery import lowest_holding_zmp
from morphwalk.dynamics import LipmStep, lipm_advance
from morphwalk.engine.jit import njit, twin
from morphwalk.engine.layout import (
    DOUBLE_SUPPORT_PHASE,
    EV_PUSH,
    EV_RECOVER,
    EV_STAND,
    EV_STOP,
    EV_WALK,
    FALL_CAPTURE_POINT,
    FALL_COM_OUT,
    FALL_FRAME_SINGULAR,
    FALL_RADIUS_RATIO,
    LEFT,
    LEFT_SUPPORT,
    RIGHT,
    STANDING,
    STOPPING,
    WALKING,
)
from morphwalk.feet.controller import (
    add_event,
    capture_point,
    foot_axes,
    foot_control,
    in_contact,
    just_landed,
    kept_axes,
    same_number,
    side_sign,
    sole_into,
)
from morphwalk.feet.reach import wrap_angle
from morphwalk.geometry.frames import moving_frame_axes_cs, moving_to_world_cs, singular_radius_ratio
from morphwalk.paths.arcs import advance_on_arc_cs
from morphwalk.paths.given import pose_on_segments
from morphwalk.support import (
    convex_hull_xy,
    edge_lengths_xy,
    nearest_on_sole,
    nearest_point_known_xy,
    polygons_overlap_xy,
    sole_distance,
)

#: A given path is finished this close to its end [m]; the speed is capped to arrive there at rest.
END_MARGIN_M = 0.005

#: A push overlapping a control period by less than this [s] is a rounding sliver.
PUSH_SLIVER_S = 1e-12

#: Most events one step can add besides its pushes (a mode change, a lift-off, a touch-down).
EVENTS_PER_STEP = 4

#: How long the lateral return is held after a catch step, in lateral periods (spec-notes §12).
RETURN_HOLD_PERIODS = 1.0

#: While the return is bounded, a swing still in the air past half a lateral period is held to land
#: within this time [s] (:func:`bound_return`): the bound does not lapse while the foot is still up.
RETURN_LATE_SWING_S = 0.05

#: A swing's target this close to the smallest step width [m] counts as at it (spec-notes §12).
RETURN_NARROW_TOLERANCE_M = 1e-3

#: Once a push has set the robot back, the applied speed leads the COM's own by at most this [m/s]
#: (:func:`resync_speed`, spec-notes §12).
RESYNC_LEAD_M_S = 0.2

#: :func:`resync_speed` acts where the commanded step, speed × half a lateral period, is longer than this
#: fraction of the reach in its direction (``robot.max_step_forward_m`` or ``max_step_backward_m``).
RESYNC_REACH_FRACTION = 0.5

#: What :func:`step_once` returns when the event or log buffer is full.
BUFFER_FULL = 1 << 30

_desired_zmp = twin(desired_zmp)
_lowest_holding_zmp = twin(lowest_holding_zmp)
_filter_step = twin(filter_step)
_lipm_advance = twin(lipm_advance)
_moving_frame_cs = twin(moving_frame_axes_cs)
_singular = twin(singular_radius_ratio)
_moving_to_world = twin(moving_to_world_cs)
_advance_on_arc = twin(advance_on_arc_cs)
_pose_on_segments = twin(pose_on_segments)


class Tables(NamedTuple):
    """What the kernel reads besides the robots' records (rows shared by id: ``p.path_id`` …), three
    float arrays whose last axis is named by the ``PATH_*``, ``SCHEDULE_*`` and ``PUSH_*`` constants.

    Attributes:
        paths: ``(G, 4, S+1)`` per given path: start pose of each segment (``PATH_X``, ``PATH_Y``,
            ``PATH_HEADING``) and its curvature (``PATH_KAPPA``) [m, rad, 1/m].
        schedules: ``(Q, M, 6)`` per command schedule and entry: time (``SCHEDULE_TIME``, padded with
            +inf), speed, curvature, yaw rate, lateral speed, and 1.0 when it asks for stepping.
        pushes: ``(R, P, 4)`` per push set: window (``PUSH_START``, ``PUSH_END``, padded with +inf)
            and force in ΣW (``PUSH_FX``, ``PUSH_FY``) [s, N].
    """

    paths: np.ndarray
    schedules: np.ndarray
    pushes: np.ndarray


PATH_X, PATH_Y, PATH_HEADING, PATH_KAPPA = 0, 1, 2, 3
SCHEDULE_TIME, SCHEDULE_SPEED, SCHEDULE_CURVATURE, SCHEDULE_YAW_RATE, SCHEDULE_LATERAL, SCHEDULE_WANTS = range(6)
PUSH_START, PUSH_END, PUSH_FX, PUSH_FY = 0, 1, 2, 3


# -- commands ----------------------------------------------------------------------------------------
@njit
def read_schedule(s, p, schedules: np.ndarray, time_s: float) -> None:
    """The schedule entry in force at ``time_s`` becomes the raw command."""
    entries = schedules[p.schedule_id]
    while s.sched_ptr + 1 < entries.shape[0] and entries[s.sched_ptr + 1, SCHEDULE_TIME] <= time_s:
        s.sched_ptr += 1
    cmd = entries[s.sched_ptr]
    s.raw_speed, s.raw_curvature = cmd[SCHEDULE_SPEED], cmd[SCHEDULE_CURVATURE]
    s.raw_yaw_rate, s.raw_lateral = cmd[SCHEDULE_YAW_RATE], cmd[SCHEDULE_LATERAL]
    s.raw_wants = cmd[SCHEDULE_WANTS] != 0.0


@njit
def start_walking(s, p, ev, time_s: float) -> None:
    s.mode = WALKING
    s.rho = 1.0
    s.recovering = False
    s.lifted_since_start = False
    s.kick_left_s = p.start_zmp_shift_duration_s
    if p.path_id < 0:                          # the commanded path restarts where the robot stands
        s.ref_x, s.ref_y, s.ref_heading = s.stand_x, s.stand_y, s.stand_heading
    add_event(s, ev, time_s, EV_WALK, -1, 0.0, 0.0, 0.0, False, -1)


@njit
def mean_foot_heading(s) -> float:
    """The mean heading of the two feet [rad] (of their unit vectors): the stance's heading."""
    return math.atan2(math.sin(s.foot_yaw[LEFT]) + math.sin(s.foot_yaw[RIGHT]),
                      math.cos(s.foot_yaw[LEFT]) + math.cos(s.foot_yaw[RIGHT]))


@njit
def start_standing(s, ev, time_s: float) -> None:
    s.mode = STANDING
    s.rho = 0.0
    s.recovering = False
    s.stand_x = 0.5 * (s.foot_x[LEFT] + s.foot_x[RIGHT])
    s.stand_y = 0.5 * (s.foot_y[LEFT] + s.foot_y[RIGHT])
    s.stand_heading = mean_foot_heading(s)
    s.filter_speed = s.filter_curvature = s.filter_yaw_rate = s.filter_lateral = 0.0
    add_event(s, ev, time_s, EV_STAND, -1, s.stand_x, s.stand_y, 0.0, False, -1)


@njit
def capture_point_lost(s, p) -> bool:
    """Whether the capture point ξ = p + v/ζ, held on by the ZMP at the point p* of the support region
    nearest it, will be more than ``simulation.reflex_margin_m`` away from p* after
    ``simulation.reflex_swing_s``: the ankles alone no longer hold it (spec-notes §13)."""
    xi_x, xi_y = capture_point(s, p)
    d = support_distance(s, p, xi_x, xi_y)
    return d * p.reflex_swing_growth > p.reflex_margin_m           # e^{ζ T}, T = reflex_swing_s


@njit
def start_recovery(s, p, ev, time_s: float) -> None:
    """A standing robot starts stepping (spec-notes §13): it stops at once, which keeps stepping (ρ = 1)
    until it may stand again; its reference is its stance."""
    s.mode = STOPPING
    s.rho = 1.0
    s.recovering = True
    s.lifted_since_start = True
    s.kick_left_s = 0.0
    if p.path_id < 0:
        s.ref_x, s.ref_y, s.ref_heading = s.stand_x, s.stand_y, s.stand_heading
    add_event(s, ev, time_s, EV_RECOVER, -1, s.com_x, s.com_y, 0.0, True, -1)


@njit
def feet_abreast(s, p) -> bool:
    """Both feet down, abreast within ``simulation.stand_alignment_m`` along their mean heading and
    parallel within ``robot.max_step_yaw_rad``/4: a stance to stand in after recovery steps."""
    heading = mean_foot_heading(s)
    dx, dy = s.foot_x[LEFT] - s.foot_x[RIGHT], s.foot_y[LEFT] - s.foot_y[RIGHT]
    along = dx * math.cos(heading) + dy * math.sin(heading)
    dyaw = wrap_angle(s.foot_yaw[LEFT] - s.foot_yaw[RIGHT])
    return abs(along) <= p.stand_alignment_m and abs(dyaw) <= 0.25 * p.max_step_yaw_rad


@njit
def update_mode(s, p, ev, time_s: float) -> None:
    """Standing / walking / stopping from the raw command; ρ → 0 only in double support (spec-notes §6);
    with ``simulation.standing_steps`` a standing robot whose capture point is lost steps (§13)."""
    wants = s.raw_wants and not (p.path_id >= 0 and s.path_s >= p.path_length_m - 2 * END_MARGIN_M)
    if s.mode == STANDING:
        if wants:
            start_walking(s, p, ev, time_s)
        elif p.standing_steps and capture_point_lost(s, p):
            start_recovery(s, p, ev, time_s)
    elif s.mode == WALKING:
        if not wants:
            s.mode = STOPPING
            add_event(s, ev, time_s, EV_STOP, -1, 0.0, 0.0, 0.0, False, -1)
    elif wants:                                # stopping
        s.mode = WALKING
        s.recovering = False
    elif s.applied_speed == 0.0 and s.applied_yaw_rate == 0.0 and s.applied_lateral == 0.0 \
            and s.phase == DOUBLE_SUPPORT_PHASE and abs(s.v_u) < p.stop_speed_threshold_m_s \
            and not (s.recovering and (capture_point_lost(s, p) or not feet_abreast(s, p))):
        start_standing(s, ev, time_s)


@njit
def limit_command(s, p, speed: float, curvature: float, yaw_rate: float, lateral: float) -> None:
    """Move the filtered command one step toward the targets: :func:`~morphwalk.commands.filter_step`
    (the rule of ``CommandFilter.update``, spec-notes §6–§7, with the transition rules of
    docs/sidestep.md "Changing commands") on the robot's record (an edit of ``commands.py`` recompiles
    it: the cache is stamped with every compiled source, ``engine.jit.COMPILED_SOURCES``). Once the
    applied command has reached its targets the filter is a fixed point, and its step is not taken
    again while nothing it depends on moved (the same numbers).

    The filter's step holds the command where it is when its last step did (``s.filter_fixed``) with
    these targets, from the command it left, which no one has changed since (the speed's
    re-synchronisation, a stop), and ``|Δw|`` is again within ``robot.foot_distance_m``: then every
    input of :func:`~morphwalk.commands.filter_step` that its result depends on is the same number as
    then (Δw enters only through the geometric bound ``(1 − margin)/max(|Δw|, l)``, which is
    ``(1 − margin)/l`` for both), and so is its result."""
    if s.filter_fixed and abs(s.delta_w) <= p.foot_distance_m \
            and same_number(speed, s.fixed_target_speed) and same_number(curvature, s.fixed_target_curvature) \
            and same_number(yaw_rate, s.fixed_target_yaw_rate) and same_number(lateral, s.fixed_target_lateral) \
            and same_number(s.filter_speed, s.fixed_speed) and same_number(s.filter_curvature, s.fixed_curvature) \
            and same_number(s.filter_yaw_rate, s.fixed_yaw_rate) and same_number(s.filter_lateral, s.fixed_lateral):
        return
    v0, k0, y0, l0 = s.filter_speed, s.filter_curvature, s.filter_yaw_rate, s.filter_lateral
    v1, k1, y1, l1 = _filter_step(
        v0, k0, y0, l0, speed, curvature, yaw_rate, lateral, s.delta_w, p.max_speed_m_s, p.max_turn_rate_rad_s,
        p.max_yaw_rate_rad_s, p.max_lateral_speed_m_s, p.curvature_margin, p.foot_distance_m, p.dv, p.dk, p.dyaw,
        p.dlat)
    s.filter_speed, s.filter_curvature, s.filter_yaw_rate, s.filter_lateral = v1, k1, y1, l1
    s.filter_fixed = abs(s.delta_w) <= p.foot_distance_m and same_number(v1, v0) and same_number(k1, k0) \
        and same_number(y1, y0) and same_number(l1, l0)
    if s.filter_fixed:
        s.fixed_target_speed, s.fixed_target_curvature = speed, curvature
        s.fixed_target_yaw_rate, s.fixed_target_lateral = yaw_rate, lateral
        s.fixed_speed, s.fixed_curvature, s.fixed_yaw_rate, s.fixed_lateral = v1, k1, y1, l1


@njit
def resync_applies(s, p, speed: float) -> bool:
    """Whether :func:`resync_speed` acts: the stepping reflex on, walking (not a standing robot's
    recovery), at a target speed [m/s] whose step ``|speed| T/2`` is longer than
    ``RESYNC_REACH_FRACTION`` of the reach in its direction."""
    if not p.stepping_reflex or s.recovering or s.mode != WALKING:
        return False
    reach = p.max_step_forward_m if speed >= 0.0 else p.max_step_backward_m
    return abs(speed) * 0.5 * p.lateral_period_s > RESYNC_REACH_FRACTION * reach


@njit
def resync_speed(s, p, speed: float) -> None:
    """Re-synchronise the command filter's speed with the COM's own speed ``v_u`` after a push from the
    front (beyond the paper, spec-notes §12), before the filter moves it toward the target ``speed``
    [m/s]: while a reflex swing is under way it is at most ``v_u``, otherwise at most
    ``RESYNC_LEAD_M_S`` ahead of it, and never beyond 0 or the applied speed (it only ever slows the
    command, toward zero); the filter ramps it back at ``limits.max_acceleration_m_s2``. Undisturbed,
    the COM follows its command far closer than that lead and no reflex swing flies, so it never acts;
    only where :func:`resync_applies`."""
    applied = s.filter_speed
    if applied == 0.0 or not resync_applies(s, p, speed):
        return
    lead = 0.0 if (s.reflex[LEFT] or s.reflex[RIGHT]) else RESYNC_LEAD_M_S
    own = s.v_u + math.copysign(lead, applied)
    s.filter_speed = min(max(own, min(applied, 0.0)), max(applied, 0.0))


@njit
def commands(s, p, ev, time_s: float) -> None:
    """Raw command → mode → rate limits: the applied ``(v_d, κ, yaw rate, lateral speed)``."""
    update_mode(s, p, ev, time_s)
    walking = s.mode == WALKING and s.lifted_since_start
    if p.path_id >= 0:
        speed = s.raw_speed if walking else 0.0
        # arrive at the ends of the path at rest: v <= sqrt(2 a d) with d the distance left
        ahead = p.path_length_m - s.path_s if speed >= 0.0 else s.path_s
        vcap = math.sqrt(2.0 * p.max_acceleration_m_s2 * max(ahead - END_MARGIN_M, 0.0))
        speed = min(max(speed, -vcap), vcap)
        if s.ref_kappa != 0.0:
            vmax = p.max_turn_rate_rad_s / abs(s.ref_kappa)
            speed = min(max(speed, -vmax), vmax)
        if walking:
            resync_speed(s, p, speed)
        limit_command(s, p, speed, 0.0, 0.0, 0.0)
        kappa_cmd = s.ref_kappa
    elif walking:
        resync_speed(s, p, s.raw_speed)
        limit_command(s, p, s.raw_speed, s.raw_curvature, s.raw_yaw_rate, s.raw_lateral)
        kappa_cmd = s.filter_curvature
    else:
        limit_command(s, p, 0.0, s.raw_curvature, 0.0, 0.0)
        kappa_cmd = s.filter_curvature
    s.applied_speed, s.applied_curvature = s.filter_speed, kappa_cmd
    s.applied_yaw_rate, s.applied_lateral = s.filter_yaw_rate, s.filter_lateral


# -- reference and estimate --------------------------------------------------------------------------
@njit
def given_path_pose(s, p, paths: np.ndarray) -> None:
    """The referential point at ``s.path_s`` on the given path."""
    path = paths[p.path_id]
    s.ref_x, s.ref_y, s.ref_heading, s.ref_kappa = _pose_on_segments(
        path[PATH_X], path[PATH_Y], path[PATH_HEADING], path[PATH_KAPPA], p.path_segment_m, p.path_length_m,
        p.path_segments, s.path_s)


@njit
def geometry_fall(s, code: int, a: float, b: float, time_s: float) -> bool:
    s.fell = True
    s.fall_code, s.fall_a, s.fall_b, s.fall_time_s = code, a, b, time_s
    return False


@njit
def reference_axes(s, heading: float) -> tuple[float, float]:
    """Cosine and sine of the referential heading ``heading`` [rad] (or the stance's, standing), kept in
    ``s.ref_cos``, ``s.ref_sin`` until it changes (standing, or walking a straight path, it does not: no
    trigonometry)."""
    return kept_axes(heading, s.ref_trig_heading, s.ref_cos, s.ref_sin, 0)


@njit
def reference_and_estimate(s, p, paths: np.ndarray, time_s: float) -> tuple[bool, float]:
    """Reference update (spec-notes §5) and the state in ΣM. Returns ``(ok, Δu)`` with Δu as the
    controller sees it (0 on a commanded path: the referential point stays abreast of the COM);
    ``ok`` is False on a geometry fall (the COM at the centre of the path's arc)."""
    cx, cy, cvx, cvy = s.com_x, s.com_y, s.com_vx, s.com_vy
    if s.mode == STANDING:
        c, sn = reference_axes(s, s.stand_heading)
        st = _moving_frame_cs(cx, cy, cvx, cvy, s.stand_x, s.stand_y, s.stand_heading, c, sn, 0.0)
        if _singular(st[5]):
            return geometry_fall(s, FALL_FRAME_SINGULAR, st[5], 0.0, time_s), 0.0
        kappa = 0.0
        delta_u = st[0]
    else:
        given = p.path_id >= 0
        if not given:
            dt = p.dt
            s.ref_kappa = s.applied_curvature
            if s.applied_yaw_rate:
                s.ref_heading += s.applied_yaw_rate * dt
            if s.applied_lateral:
                d_lat = s.applied_lateral * dt
                s.ref_x -= d_lat * math.sin(s.ref_heading)
                s.ref_y += d_lat * math.cos(s.ref_heading)
        c, sn = reference_axes(s, s.ref_heading)
        st = _moving_frame_cs(cx, cy, cvx, cvy, s.ref_x, s.ref_y, s.ref_heading, c, sn, s.ref_kappa)
        if _singular(st[5]):
            return geometry_fall(s, FALL_FRAME_SINGULAR, st[5], s.ref_kappa, time_s), 0.0
        if given:
            s.path_s = min(max(s.path_s - st[0], 0.0), p.path_length_m)
            given_path_pose(s, p, paths)
            c, sn = reference_axes(s, s.ref_heading)
            st = _moving_frame_cs(cx, cy, cvx, cvy, s.ref_x, s.ref_y, s.ref_heading, c, sn, s.ref_kappa)
            if _singular(st[5]):
                return geometry_fall(s, FALL_FRAME_SINGULAR, st[5], s.ref_kappa, time_s), 0.0
            delta_u = st[0]
        else:
            s.ref_x, s.ref_y, s.ref_heading = _advance_on_arc(s.ref_x, s.ref_y, s.ref_heading, st[8], st[9],
                                                              s.ref_kappa, -st[0])
            delta_u = 0.0
        kappa = s.ref_kappa
    s.delta_u, s.delta_w, s.v_u, s.v_w, s.frame_heading = st[0], st[1], st[2], st[3], st[4]
    s.frame_cos, s.frame_sin = st[6], st[7]
    s.kappa = kappa
    return True, delta_u


# -- COM controller ----------------------------------------------------------------------------------
@njit
def com_controller(s, p, delta_u: float, v_w: float, time_s: float) -> bool:
    """Desired ZMP, eqs. (28)(29), placed in ΣW relative to the COM at mid-period (the ZMP is held over
    the control period: this removes the zero-order-hold bias). False on a geometry fall (1 + κΔw <= 0)."""
    ratio = 1.0 + s.kappa * s.delta_w
    if not ratio > 0.0:
        return geometry_fall(s, FALL_RADIUS_RATIO, s.kappa, s.delta_w, time_s)
    u_z, w_z = _desired_zmp(delta_u, s.delta_w, s.v_u, v_w, s.applied_speed, s.kappa, p.zeta, p.q_u, p.q_w, p.k,
                            p.dbar, s.rho)
    if s.kick_left_s > 0.0:                    # the start: shift the ZMP to kick off the first step
        w_z += p.start_zmp_shift_m
        s.kick_left_s -= p.dt
    half_dt = 0.5 * p.dt
    s.zmp_desired_x, s.zmp_desired_y = _moving_to_world(u_z, w_z, s.com_x + half_dt * s.com_vx,
                                                        s.com_y + half_dt * s.com_vy, s.frame_cos, s.frame_sin)
    return True


@njit
def hold_return(s, p, swung: bool, reflex_swung: bool) -> None:
    """A swing just touched down (``swung``: one flew before foot control, and the feet are both down
    now) with the COM more than d̄ beside the path: when it was a reflex step of a walking robot, or
    the return is already bounded, bound it for ``RETURN_HOLD_PERIODS`` lateral periods from now
    (:func:`bound_return`, spec-notes §12). Never without a reflex step, nor for a standing robot's
    recovery steps; renewed at each touch-down while the COM is still that far out (beyond the paper,
    spec-notes §12, "the return stays bounded in double support, and until the COM is back")."""
    if not (swung and s.phase == DOUBLE_SUPPORT_PHASE) or not abs(s.delta_w) > p.dbar:
        return
    if s.return_hold_left_s > 0.0 or (reflex_swung and not s.recovering and s.mode != STANDING):
        s.return_hold_left_s = RETURN_HOLD_PERIODS * p.lateral_period_s


@njit
def catch_step_hold(s, p) -> None:
    """While a catch step flies (a reflex swing, in single support) of a robot walking forward (applied
    speed > 0; not a standing robot's recovery steps), the desired ZMP along the stance foot's heading
    is that of ξ's nearest point of the stance sole; across it the controller's own is kept (beyond the
    paper, spec-notes §12, "a catch step holds ξ"). The paper's controller keeps driving the walk
    meanwhile, with the ZMP behind ξ, so ξ, and the landing aimed at it, runs ahead at the walking speed
    while the foot chases it. Held, ξ moves along the heading only where it is beyond the sole, and the
    step lands sooner and nearer. The walk resumes at touch-down."""
    if s.phase == DOUBLE_SUPPORT_PHASE or s.mode == STANDING or s.recovering or not s.applied_speed > 0.0:
        return
    support = LEFT if s.phase == LEFT_SUPPORT else RIGHT
    if not s.reflex[RIGHT if support == LEFT else LEFT]:
        return
    xi_x, xi_y = capture_point(s, p)
    c, sn = foot_axes(s, support)
    px, py, _ = nearest_on_sole(xi_x, xi_y, s.foot_x[support], s.foot_y[support], c, sn, p.sole_length_m,
                                p.sole_width_m)
    along = (px - s.zmp_desired_x) * c + (py - s.zmp_desired_y) * sn
    s.zmp_desired_x += along * c
    s.zmp_desired_y += along * sn


@njit
def bound_return(s, p, time_s: float) -> None:
    """While the return is bounded: keep the desired ZMP along the stance sole's outward lateral axis
    ``o`` within the bounds of :func:`~morphwalk.control.recovery.lowest_holding_zmp` for the time until
    the swing can land (half a lateral period after its lift-off, at least ``simulation.reflex_swing_s``
    after it, and at least :data:`RETURN_LATE_SWING_S` from now: a late paper swing is still in the
    air), so that ξ̂ at that time is not outward of the stance sole's centre line and, when the
    swing's target is at the smallest step width, not beyond that target's outer edge (the lower bound
    wins when both cannot hold); clamped to the support after. In double support the stance is the foot
    that landed last and the whole half period lies ahead (beyond the paper, spec-notes §12, "the
    return stays bounded in double support, and until the COM is back"): the hull of both soles lets
    the return drive ξ past that foot's centre line before the other one lifts, and the swing that
    follows lands too late to catch it."""
    if s.return_hold_left_s <= 0.0:
        return
    s.return_hold_left_s -= p.dt
    double = s.phase == DOUBLE_SUPPORT_PHASE
    if double:
        if not s.lifted_since_start:
            return
        support = LEFT if just_landed(s, LEFT) else RIGHT      # the stance of the next swing
    else:
        support = LEFT if s.phase == LEFT_SUPPORT else RIGHT
    kick = RIGHT if support == LEFT else LEFT
    c, sn = foot_axes(s, support)
    sign = side_sign(support)
    ox, oy = -sn * sign, c * sign              # outward of the stance sole
    centre = s.foot_x[support] * ox + s.foot_y[support] * oy
    xi_x, xi_y = capture_point(s, p)
    xi_o = xi_x * ox + xi_y * oy
    elapsed = 0.0 if double else time_s - s.lift_time[kick]     # in double support the swing is all ahead
    time_left = max(0.5 * p.lateral_period_s - elapsed, p.reflex_swing_s - elapsed, RETURN_LATE_SWING_S)
    lowest = _lowest_holding_zmp(xi_o, centre, p.zeta, time_left)
    target = s.target_x[kick] * ox + s.target_y[kick] * oy
    highest = math.inf
    if not double and centre - target <= p.min_step_width_m + RETURN_NARROW_TOLERANCE_M:   # the feet cannot part less
        far_edge = target - 0.5 * p.sole_width_m                              # the target's outer edge
        highest = -_lowest_holding_zmp(-xi_o, -far_edge, p.zeta, time_left)
    zmp_o = s.zmp_desired_x * ox + s.zmp_desired_y * oy
    bounded = max(min(zmp_o, highest), lowest)
    if bounded != zmp_o:
        s.zmp_desired_x += (bounded - zmp_o) * ox
        s.zmp_desired_y += (bounded - zmp_o) * oy


# -- support region ----------------------------------------------------------------------------------
@njit
def update_support(s, p, work) -> bool:
    """The support region S (3): the convex hull of the soles in contact (rebuilt when they change).
    Returns whether it was rebuilt."""
    lc, rc = in_contact(s, p, LEFT), in_contact(s, p, RIGHT)
    key = s.poly_key
    same = key[0] == (1.0 if lc else 0.0) and key[1] == (1.0 if rc else 0.0)
    for foot in (LEFT, RIGHT):
        down = lc if foot == LEFT else rc
        o = 2 + 3 * foot
        same = same and key[o] == (s.foot_x[foot] if down else 0.0) \
            and key[o + 1] == (s.foot_y[foot] if down else 0.0) and key[o + 2] == (s.foot_yaw[foot] if down else 0.0)
    if same:
        return False
    n = 0
    if lc:
        sole_into(s, p, LEFT, work[0], work[1], 0)
        n = 4
    if rc:
        sole_into(s, p, RIGHT, work[0], work[1], n)
        n += 4
    m = convex_hull_xy(work[0], work[1], n, work[2], work[3])
    for j in range(m):
        s.poly_x[j], s.poly_y[j] = work[2, j], work[3, j]
    s.poly_n = m
    edge_lengths_xy(s.poly_x, s.poly_y, m, s.poly_edge_length)
    key[0], key[1] = (1.0 if lc else 0.0), (1.0 if rc else 0.0)
    for foot in (LEFT, RIGHT):
        down = lc if foot == LEFT else rc
        o = 2 + 3 * foot
        key[o] = s.foot_x[foot] if down else 0.0
        key[o + 1] = s.foot_y[foot] if down else 0.0
        key[o + 2] = s.foot_yaw[foot] if down else 0.0
    return True


@njit
def clamp_zmp(s, p, x: float, y: float) -> tuple[float, float]:
    """The ZMP as applied: the nearest point of S (when ``simulation.constrain_zmp``)."""
    if not p.constrain_zmp or s.poly_n == 0:
        return x, y
    cx, cy, _ = nearest_point_known_xy(s.poly_x, s.poly_y, s.poly_edge_length, s.poly_n, x, y)
    return cx, cy


@njit
def support_region(s, p, work, zmp_x: float, zmp_y: float) -> None:
    """S after foot control, and the ZMP applied to the dynamics: ``(zmp_x, zmp_y)``, the desired ZMP
    clamped to S before foot control, unless a foot's contact or pose changed S."""
    if update_support(s, p, work):
        zmp_x, zmp_y = clamp_zmp(s, p, s.zmp_desired_x, s.zmp_desired_y)
    s.zmp_x, s.zmp_y = zmp_x, zmp_y


@njit
def monitor(s, p, work) -> None:
    """Online invariant checks: applied ZMP vs S, soles apart, a foot on the floor."""
    s.mon_checks += 1
    if p.constrain_zmp:
        d = nearest_point_known_xy(s.poly_x, s.poly_y, s.poly_edge_length, s.poly_n, s.zmp_x, s.zmp_y)[2]
        s.mon_zmp_out = max(s.mon_zmp_out, d)
    sole_into(s, p, LEFT, work[0], work[1], 0)
    sole_into(s, p, RIGHT, work[2], work[3], 0)
    if polygons_overlap_xy(work[0], work[1], 4, work[2], work[3], 4, 0.0):
        s.mon_overlap += 1
    if not in_contact(s, p, LEFT) and not in_contact(s, p, RIGHT):
        s.mon_airborne += 1


# -- external force, log, dynamics, fall ---------------------------------------------------------------
@njit
def external_force(s, p, ev, pushes: np.ndarray, time_s: float) -> None:
    """Pushes over ``[t, t + dt]`` averaged over the period (an input, logged with this sample)."""
    own = pushes[p.push_id]
    dt = p.dt
    fx = fy = 0.0
    for j in range(own.shape[0]):
        start, end = own[j, PUSH_START], own[j, PUSH_END]
        overlap = min(time_s + dt, end) - max(time_s, start)
        if overlap > PUSH_SLIVER_S:            # ignore rounding slivers
            fx += own[j, PUSH_FX] * overlap / dt
            fy += own[j, PUSH_FY] * overlap / dt
            if start >= time_s and start < time_s + dt:
                add_event(s, ev, start, EV_PUSH, -1, s.com_x, s.com_y, 0.0, False, j)
    s.push_fx, s.push_fy = fx, fy


@njit
def log_sample(s, p, log, time_s: float) -> None:
    """The sample at time ``t`` (before the dynamics): state, decisions, ZMP."""
    r = log[s.n_logged]
    r.time_s = time_s
    r.com_position_in_world[0], r.com_position_in_world[1] = s.com_x, s.com_y
    r.com_velocity_in_world[0], r.com_velocity_in_world[1] = s.com_vx, s.com_vy
    r.zmp_desired_in_world[0], r.zmp_desired_in_world[1] = s.zmp_desired_x, s.zmp_desired_y
    r.zmp_in_world[0], r.zmp_in_world[1] = s.zmp_x, s.zmp_y
    left, right = r.left_foot_pose_in_world, r.right_foot_pose_in_world
    left[0], left[1], left[2] = s.foot_x[LEFT], s.foot_y[LEFT], s.foot_yaw[LEFT]
    right[0], right[1], right[2] = s.foot_x[RIGHT], s.foot_y[RIGHT], s.foot_yaw[RIGHT]
    r.left_foot_height_m, r.right_foot_height_m = s.foot_z[LEFT], s.foot_z[RIGHT]
    r.left_contact, r.right_contact = in_contact(s, p, LEFT), in_contact(s, p, RIGHT)
    r.support_phase = s.phase
    r.zmp_phase = s.zmp_phase
    ref = r.reference_pose_in_world
    if s.mode == STANDING:
        ref[0], ref[1], ref[2] = s.stand_x, s.stand_y, s.stand_heading
    else:
        ref[0], ref[1], ref[2] = s.ref_x, s.ref_y, s.ref_heading
    r.reference_curvature_1_m = s.kappa
    raw, applied, st = r.command_raw, r.command_applied, r.state_in_moving_frame
    raw[0], raw[1], raw[2], raw[3] = s.raw_speed, s.raw_curvature, s.raw_yaw_rate, s.raw_lateral
    applied[0], applied[1] = s.applied_speed, s.applied_curvature
    applied[2], applied[3] = s.applied_yaw_rate, s.applied_lateral
    st[0], st[1], st[2], st[3] = s.delta_u, s.delta_w, s.v_u, s.v_w
    r.rho = s.rho
    r.push_force_in_world[0], r.push_force_in_world[1] = s.push_fx, s.push_fy
    s.n_logged += 1


@njit
def dynamics(s, p) -> None:
    """Closed-form LIPM over dt with the ZMP and the external force held, eqs. (1)(2)."""
    lipm = LipmStep(p.lipm_cosh, p.lipm_sinh_over_zeta, p.lipm_zeta_sinh, p.lipm_zeta2)
    m = p.mass_kg
    fx, fy = s.push_fx, s.push_fy
    # without a push no division: ±0/m is ±0 (m > 0)
    ax = fx / m if fx != 0.0 else fx
    ay = fy / m if fy != 0.0 else fy
    s.com_x, s.com_vx = _lipm_advance(s.com_x, s.com_vx, s.zmp_x, ax, lipm)
    s.com_y, s.com_vy = _lipm_advance(s.com_y, s.com_vy, s.zmp_y, ay, lipm)
    s.step_index += 1


@njit
def support_distance(s, p, x: float, y: float) -> float:
    """Distance [m] from ``(x, y)`` to S (0 inside): in single support, S is one sole, in closed form
    (:func:`~morphwalk.support.sole_distance`, equal to the polygon's to rounding)."""
    left, right = s.poly_key[0] == 1.0, s.poly_key[1] == 1.0
    if left != right:
        foot = LEFT if left else RIGHT
        c, sn = foot_axes(s, foot)
        return sole_distance(x, y, s.foot_x[foot], s.foot_y[foot], c, sn, p.sole_length_m, p.sole_width_m)
    return nearest_point_known_xy(s.poly_x, s.poly_y, s.poly_edge_length, s.poly_n, x, y)[2]


@njit
def fall_check(s, p) -> None:
    """A fall: the COM beyond S, or the capture point outside S for a while (spec-notes §7)."""
    time_s = s.step_index * p.dt
    xi_x, xi_y = capture_point(s, p)
    d_cp = support_distance(s, p, xi_x, xi_y)
    dx, dy = s.com_x - s.poly_x[0], s.com_y - s.poly_y[0]
    # within the fall distance of a vertex of S, the COM is within it of S: no need to measure
    if s.poly_n == 0 or dx * dx + dy * dy > p.fall_com_distance_m * p.fall_com_distance_m:
        d_com = nearest_point_known_xy(s.poly_x, s.poly_y, s.poly_edge_length, s.poly_n, s.com_x, s.com_y)[2]
        if d_com > p.fall_com_distance_m:
            s.fell = True
            s.fall_code, s.fall_a, s.fall_time_s = FALL_COM_OUT, d_com, time_s
            return
    if d_cp > p.fall_capture_margin_m:
        s.fall_timer_s += p.dt
        if s.fall_timer_s >= p.fall_time_s:
            s.fell = True
            s.fall_code, s.fall_time_s = FALL_CAPTURE_POINT, time_s
    else:
        s.fall_timer_s = 0.0


# -- one control step ----------------------------------------------------------------------------------
@njit(inline="always")
def step(s, p, ev, log, work, paths, schedules, pushes, use_schedule: bool, log_every: int,
         monitor_every: int, support_current: bool = False) -> None:
    """One control period of one robot (the block diagram). ``support_current``: S is as the previous
    step left it (the run loop's steps after its first: between the support region at the end of a
    step and the next step nothing moves a foot or a contact), so it is not checked again."""
    t = s.step_index * p.dt
    if use_schedule:
        read_schedule(s, p, schedules, t)
    commands(s, p, ev, t)
    ok, delta_u = reference_and_estimate(s, p, paths, t)
    v_w = s.v_w - s.applied_lateral                # relative to the path's own lateral motion
    if not ok or not com_controller(s, p, delta_u, v_w, t):
        return
    bound_return(s, p, t)
    catch_step_hold(s, p)
    if not support_current:
        update_support(s, p, work)
    zx, zy = clamp_zmp(s, p, s.zmp_desired_x, s.zmp_desired_y)
    swinging = s.phase != DOUBLE_SUPPORT_PHASE
    reflex_swinging = swinging and (s.reflex[LEFT] or s.reflex[RIGHT])
    foot_control(s, p, ev, work, t, delta_u, v_w, zx, zy)
    hold_return(s, p, swinging, reflex_swinging)
    support_region(s, p, work, zx, zy)
    if monitor_every > 0 and s.step_index % monitor_every == 0:
        monitor(s, p, work)
    external_force(s, p, ev, pushes, t)
    if log_every > 0 and (s.step_index - s.log_origin) % log_every == 0:
        log_sample(s, p, log, t)
    dynamics(s, p)
    if p.constrain_zmp:
        fall_check(s, p)


# -- run loops ------------------------------------------------------------------------------------------
@njit
def run_robot(states, params, events, logs, paths, schedules, pushes, work, i: int, end_step: int,
              use_schedule: bool, log_every: int, monitor_every: int) -> None:
    """Step robot ``i`` up to ``end_step``, its fall, or a full event or log buffer (``work``: 4 × 17
    floats of scratch for polygons)."""
    s, p = states[i], params[i]
    ev, log = events[i], logs[i]
    event_limit = ev.shape[0] - EVENTS_PER_STEP - pushes.shape[1]
    log_room = log.shape[0] if log_every > 0 else 1 << 62
    first = True                               # S checked on the first step: Python may have moved a foot
    while s.step_index < end_step and not s.fell and s.n_events <= event_limit and s.n_logged < log_room:
        step(s, p, ev, log, work, paths, schedules, pushes, use_schedule, log_every, monitor_every, not first)
        first = False


@njit
def run_serial(states, params, events, logs, paths, schedules, pushes, scratch, end_step: int, use_schedule: bool,
               log_every: int, monitor_every: int) -> None:
    """:func:`run_robot` for every robot, in this thread (the arrays of :class:`Tables` unpacked;
    ``scratch``: one 4 × 17 work array per thread)."""
    for i in range(states.shape[0]):
        run_robot(states, params, events, logs, paths, schedules, pushes, scratch[0], i, end_step, use_schedule,
                  log_every, monitor_every)


@njit(parallel=True)
def run_parallel(states, params, events, logs, paths, schedules, pushes, scratch, end_step: int,
                 use_schedule: bool, log_every: int, monitor_every: int) -> None:
    """:func:`run_robot` for every robot, robots spread over numba's threads."""
    for i in prange(states.shape[0]):
        run_robot(states, params, events, logs, paths, schedules, pushes, scratch[get_thread_id()], i, end_step,
                  use_schedule, log_every, monitor_every)


@njit
def step_once(states, params, events, logs, paths, schedules, pushes, scratch, use_schedule: bool,
              log_every: int) -> int:
    """One step of robot 0 (``Simulator.step``, or ``run`` with a command callback): returns its
    buffered event count, −1 once it fell, :data:`BUFFER_FULL` when the buffers must be drained."""
    s = states[0]
    if not s.fell:
        step(s, params[0], events[0], logs[0], scratch[0], paths, schedules, pushes, use_schedule, log_every, 0)
    if s.fell:
        return -1
    if s.n_events > events.shape[1] - EVENTS_PER_STEP - pushes.shape[1] or (
            log_every > 0 and s.n_logged >= logs.shape[1]):
        return BUFFER_FULL
    return s.n_events

"""Foot control (the engine's foot block): support/kick from the ZMP phase, swing, landing (docs/spec-notes.md §4).

Phases: double support; left support (the right foot kicks); right support (the left foot kicks).
In double support, when the ZMP (as applied, inside S) enters a sole on its way out (φ < ½), the
other foot lifts. During single support the swing progress is the largest φ reached so far, so the
foot rises and falls once even when a push turns the phase back; the foot is down when φ reaches 1.
The progress is also at least the time since lift-off over ``robot.max_swing_s``, so a swing ends
even when φ stays undefined (|c_Z| no longer reaches the inner edge).

Stepping reflex (beyond the paper, ``simulation.stepping_reflex``, on by default, off in the ``paper``
preset; also on while a standing robot recovers, spec-notes §13): with ξ = p + v/ζ
the capture point and ξ̂ = p* + (ξ − p*) e^{ζT} where it will be T from now with the ZMP held at the
point p* of the support nearest ξ (:mod:`morphwalk.feet.reflex`), while walking or stepping (not
standing):

* in double support, when ξ̂ for T = ``simulation.reflex_swing_s`` is more than
  ``simulation.reflex_margin_m`` outside the hull of the two soles (that is, ξ has left the hull by
  more than the margin times e^{−ζT}), a foot lifts at once, whatever the ZMP phase says (the lift-off
  event carries ``{"reflex": True}``): the one whose reflex step leaves ξ̂ nearer the new support
  region (support sole and landing sole; a lateral ξ beyond one foot is reachable only by that foot:
  the feet do not cross), and on a tie (both contain it, e.g. a forward push) the one farther from ξ;
* in single support, when ξ̂ at the time the swing could land (the rest of the reflex swing time, or
  the time to the paper's target at the foot speed bound) is more than the margin outside the hull of
  the support sole and the sole at the paper's landing target, the swing becomes a reflex swing until
  it lands: its target is ξ̂ (yaw from the paper's rule) clipped by :func:`limit_to_reach`, when that
  lands nearer ξ̂ than the paper's target (a foot on the wrong side keeps the paper's target), and it
  is frozen once the swing's progress reaches 1, so the foot can land (while a push still acts and
  the foot is more than 20 ms from it, it follows the push at half the foot speed bound,
  :func:`chase_pushed_landing`); a landing that costs no flight time lands half a sole width
  outward of ξ̂ (:func:`reflex_landing`);
* while a push acts, a paper swing of a robot walking forward whose target the forward reach clips
  becomes a reflex swing as soon as ξ̂ lies ahead of that target's centre (:func:`pushed_past_reach`):
  the push stalls the ZMP phase, and the foot would creep toward the one landing it can make; and
  also once ξ̂ lies near or beyond the heel of the sole at its target (:func:`pushed_behind_landing`);
* the progress of a reflex swing is at least the time since lift-off over ``simulation.reflex_swing_s``
  (never back); a swing the reflex lifted follows time only (no chattering lift/land), a paper swing
  turned into a reflex swing keeps its φ progress too. A reflex swing keeps off the floor (at least
  the hover height) until down, and its touch-down event carries ``{"reflex": True}``. The foot speed
  and yaw rate bounds hold as for any swing.

Every function here takes the robot's :data:`~morphwalk.engine.layout.STATE` record ``s``, its
:data:`~morphwalk.engine.layout.PARAMS` record ``p``, and where needed its event buffer ``ev`` and a
scratch array ``work`` (4 × 17 floats) for polygons.
"""

from __future__ import annotations

import math

from morphwalk.control.regulator import regulator_zmp
from morphwalk.engine.jit import njit, twin
from morphwalk.engine.layout import (
    DOUBLE_SUPPORT_PHASE,
    EV_LIFT_OFF,
    EV_TOUCH_DOWN,
    LEFT,
    LEFT_SUPPORT,
    RIGHT,
    RIGHT_SUPPORT,
    STANDING,
)
from morphwalk.feet.landing import landing_target_on_side
from morphwalk.feet.phase import inner_edge_offset_cs, zmp_phase_coordinates, zmp_phase_of
from morphwalk.feet.reach import limit_to_reach_axes, wrap_angle
from morphwalk.feet.reflex import predicted_capture_point, reflex_horizon_s
from morphwalk.feet.sidestep import sidestep_track
from morphwalk.feet.swing import lift_height_of_cos, swing_fraction_of_cos
from morphwalk.geometry.arc import arc_angle_and_axes
from morphwalk.geometry.frames import moving_to_world_cs, world_to_moving_cs
from morphwalk.support import (
    contains_xy,
    convex_hull_xy,
    in_gap,
    nearest_on_sole,
    nearest_point_known_xy,
    nearest_point_xy,
    sole_distance,
    sole_xy_cs,
)

#: A ZMP this close to a sole [m] counts as inside it (on the edge is inside).
INSIDE_TOLERANCE_M = 1e-9

#: The progress of a reflex swing flying at the foot speed bound: the end of the profile, not yet down.
FULL_SPEED_PROGRESS = 1.0 - 1e-9

#: A paper swing is timed by the reflex when ξ̂ falls behind it only if the COM moves this much slower
#: than commanded [m/s] (:func:`paper_swing_too_slow`): a push set it back. Undisturbed, walking
#: backward included, the COM follows its command far closer than that.
SLOW_SWING_SPEED_GAP_M_S = 0.25

#: A walking swing that a push turns into a reflex swing only once its progress has reached 1 and its
#: time floor has passed aims at ξ̂ as if it had flown this long already [s] (:func:`reflex_elapsed_s`):
#: its horizon is the rest of ``simulation.reflex_swing_s`` after that, 0.075 s at the default 0.15 s.
LATE_REFLEX_HEAD_START_S = 0.075

#: ξ drifting from the LIPM's prediction faster than this [m/s] means a push acts (:func:`pushed`): a
#: push of Δv over T drives it at Δv/(ζT), 0.08 m/s for the push map's smallest (0.05 m/s over 0.1 s).
PUSH_DRIFT_M_S = 0.05

#: A late swing that a push still drives aims with the push kept on only when that lands it farther
#: outward by more than this share of ``robot.sole_width_m`` (:func:`late_pushed_landing_wins`).
LATE_PUSHED_GAIN_SOLE_WIDTHS = 0.25

#: A reflex swing whose time is up keeps its target once its foot is within this flight [s] at
#: ``robot.max_foot_speed_m_s`` of it; farther away, a push may still move it (:func:`reflex_target_kept`).
REFLEX_FROZEN_FLIGHT_S = 0.02

#: A landing that follows a push after the swing's time is up moves by at most this share of the foot
#: speed bound (:func:`chase_pushed_landing`): the foot still closes in on it at half its speed or more.
CHASE_FOOT_SPEED_SHARE = 0.5

#: A reflex landing that the time floor, not the foot's way, times lands this share of
#: ``robot.sole_width_m`` outward of ξ̂ when the reach allows it (:func:`reflex_landing`): ξ̂ on the
#: sole's inner edge, so that the ZMP anywhere on that sole drives ξ back inward.
REFLEX_INBOARD_SOLE_WIDTHS = 0.5

#: A target this close [m] to ``robot.max_step_forward_m`` ahead of the support foot is at the reach
#: (:func:`pushed_past_reach`): the reach clips it.
REACH_TOLERANCE_M = 1e-6

#: While a push acts, a paper swing turns into a reflex swing when ξ̂ lies more than this share of
#: ``robot.sole_length_m`` behind its target's centre (:func:`pushed_behind_landing`): within 15 mm of
#: the heel of the sole it would land.
BEHIND_LANDING_SOLE_LENGTHS = 0.35

#: For this long [s] after the stepping reflex first sees a push (:func:`note_push`), a paper swing also
#: turns into a reflex swing when ξ̂ predicted with the push kept on lies ahead of the planned support
#: (:func:`ahead_with_push_kept_on`, spec-notes §12, "a fresh push looks ahead").
FRESH_PUSH_S = 0.02

_regulator_zmp = twin(regulator_zmp)
_sidestep_track = twin(sidestep_track)
_landing_target = twin(landing_target_on_side)
_inner_edge_offset = twin(inner_edge_offset_cs)
_zmp_phase_coordinates = twin(zmp_phase_coordinates)
_zmp_phase_of = twin(zmp_phase_of)
_predicted_capture_point = twin(predicted_capture_point)
_reflex_horizon_s = twin(reflex_horizon_s)
_lift_height_of_cos = twin(lift_height_of_cos)
_swing_fraction_of_cos = twin(swing_fraction_of_cos)
_arc_angle_and_axes = twin(arc_angle_and_axes)
_moving_to_world = twin(moving_to_world_cs)
_world_to_moving = twin(world_to_moving_cs)


@njit
def side_sign(foot: int) -> float:
    """``+1`` for the left foot, ``−1`` for the right."""
    return 1.0 if foot == LEFT else -1.0


@njit
def in_contact(s, p, foot: int) -> bool:
    """Whether ``foot`` touches the floor."""
    return s.foot_z[foot] <= p.contact_tolerance_m


@njit
def capture_point(s, p) -> tuple[float, float]:
    """The capture point ξ = p + v/ζ of the COM in ΣW [m] (v/ζ with ζ = sqrt(g/z_c))."""
    return s.com_x + s.com_vx / p.zeta, s.com_y + s.com_vy / p.zeta


@njit
def same_number(a: float, b: float) -> bool:
    """Whether ``a`` and ``b`` are the same number: equal, and of the same sign when zero (NaN never is)."""
    return a == b and (a != 0.0 or math.copysign(1.0, a) == math.copysign(1.0, b))


@njit
def kept_axes(angle: float, keys, cosines, sines, i: int) -> tuple[float, float]:
    """Cosine and sine of ``angle`` [rad] kept in ``cosines[i]``, ``sines[i]`` for the angle ``keys[i]``:
    computed again only when that is another number (:func:`same_number`; NaN: none kept yet)."""
    if not same_number(keys[i], angle):
        cosines[i], sines[i] = math.cos(angle), math.sin(angle)
        keys[i] = angle
    return cosines[i], sines[i]


@njit
def foot_axes(s, foot: int) -> tuple[float, float]:
    """Cosine and sine of ``foot``'s yaw, kept in ``s.foot_cos``, ``s.foot_sin`` until the yaw changes."""
    return kept_axes(s.foot_yaw[foot], s.foot_trig_yaw, s.foot_cos, s.foot_sin, foot)


@njit
def target_axes(s, foot: int) -> tuple[float, float]:
    """Cosine and sine of ``foot``'s landing target yaw: those :func:`set_target` kept with it, or
    computed when the yaw was set otherwise (from Python: ``set_foothold``)."""
    return kept_axes(s.target_yaw[foot], s.target_trig_yaw, s.target_cos, s.target_sin, foot)


@njit
def set_target(s, foot: int, x: float, y: float, yaw: float, cos_yaw: float, sin_yaw: float) -> None:
    """``foot``'s landing target, with the cosine and sine of its yaw (kept for :func:`target_axes`)."""
    s.target_x[foot], s.target_y[foot], s.target_yaw[foot] = x, y, yaw
    s.target_cos[foot], s.target_sin[foot], s.target_trig_yaw[foot] = cos_yaw, sin_yaw, yaw


@njit
def sole_into(s, p, foot: int, xs, ys, offset: int) -> None:
    """The four corners of ``foot``'s sole into ``xs[offset:offset+4], ys[…]``."""
    c, sn = foot_axes(s, foot)
    cx, cy = sole_xy_cs(s.foot_x[foot], s.foot_y[foot], c, sn, p.sole_length_m, p.sole_width_m)
    for k in range(4):
        xs[offset + k], ys[offset + k] = cx[k], cy[k]


@njit
def pose_sole_into(x: float, y: float, cos_yaw: float, sin_yaw: float, p, xs, ys, offset: int) -> None:
    """The four corners of a sole at ``(x, y)`` whose yaw has cosine ``cos_yaw`` and sine ``sin_yaw``
    into ``xs[offset:offset+4], ys[…]``."""
    cx, cy = sole_xy_cs(x, y, cos_yaw, sin_yaw, p.sole_length_m, p.sole_width_m)
    for k in range(4):
        xs[offset + k], ys[offset + k] = cx[k], cy[k]


@njit
def hull_distance(work, n: int, x: float, y: float) -> tuple[float, float, float]:
    """Nearest point and distance from ``(x, y)`` to the hull of the ``n`` points in ``work[0], work[1]``:
    soles of four corners each, as :func:`sole_into` and :func:`pose_sole_into` write them. A point in
    one of the soles is in the hull (the usual case: the hull is not built then, and ``work`` keeps
    the corners)."""
    for k in range(0, n - 3, 4):
        if contains_xy(work[0, k:k + 4], work[1, k:k + 4], 4, x, y, 0.0):
            return x, y, 0.0
    m = convex_hull_xy(work[0], work[1], n, work[2], work[3])
    return nearest_point_xy(work[2], work[3], m, x, y)


@njit
def add_event(s, ev, time_s: float, kind: int, foot: int, x: float, y: float, yaw: float, reflex: bool,
              index: int) -> None:
    """Append an event to the robot's buffer (room is kept by the run loop)."""
    e = ev[s.n_events]
    e.time_s, e.kind, e.foot = time_s, kind, foot
    e.x, e.y, e.yaw, e.reflex, e.index = x, y, yaw, reflex, index
    s.n_events += 1


@njit
def phase_in(s, p, support: int, re: float, im: float, zmp_u: float) -> float:
    """The ZMP phase φ across the sole of ``support`` (NaN when undefined)."""
    ch, sh = s.frame_cos, s.frame_sin
    su, sw = _world_to_moving(s.foot_x[support], s.foot_y[support], s.com_x, s.com_y, ch, sh)
    cf, sf = foot_axes(s, support)
    c, sn = cf * ch + sf * sh, sf * ch - cf * sh      # of the sole's yaw in ΣM (foot yaw − frame heading)
    if support == LEFT:
        a = _inner_edge_offset("left", su, sw, c, sn, p.sole_width_m, zmp_u, s.delta_w)
    else:
        a = _inner_edge_offset("right", su, sw, c, sn, p.sole_width_m, zmp_u, s.delta_w)
    return _zmp_phase_of(re, im, a, side_sign(support))


@njit
def lift(s, ev, kick: int, time_s: float, reflex: bool) -> None:
    """Lift ``kick`` off the floor now (the phase is already set)."""
    s.lift_x[kick], s.lift_y[kick], s.lift_yaw[kick] = s.foot_x[kick], s.foot_y[kick], s.foot_yaw[kick]
    s.progress[kick] = 0.0
    s.lift_time[kick] = time_s
    s.reflex[kick] = reflex
    s.reflex_lift[kick] = reflex
    s.lifted_since_start = True
    add_event(s, ev, time_s, EV_LIFT_OFF, kick, s.foot_x[kick], s.foot_y[kick], 0.0, reflex, -1)


@njit
def within_reach(s, p, kick: int, support: int, x: float, y: float, yaw: float, yaw_cos: float,
                 yaw_sin: float) -> tuple[float, float, float, float, float]:
    """The landing ``(x, y, yaw)`` of ``kick`` (cosine and sine of ``yaw`` given) clipped by the reach
    from ``support`` (:func:`~morphwalk.feet.reach.limit_to_reach`): ``(x, y, yaw, cos yaw, sin yaw)``."""
    sc, ss = foot_axes(s, support)
    return limit_to_reach_axes(side_sign(kick), x, y, yaw, yaw_cos, yaw_sin, s.foot_x[support], s.foot_y[support],
                               s.foot_yaw[support], sc, ss, p.max_step_backward_m, p.max_step_forward_m,
                               p.min_step_width_m, p.max_step_width_m, p.max_step_yaw_rad, p.cos_max_step_yaw,
                               p.sin_max_step_yaw, p.sole_length_m, p.sole_width_m)


@njit
def reflex_landing(s, p, kick: int, support: int, px: float, py: float, xi_x: float, xi_y: float, yaw: float,
                   yaw_cos: float, yaw_sin: float,
                   elapsed_s: float) -> tuple[float, float, float, float, float, float, float]:
    """Landing of a reflex step of ``kick`` from ``support`` keeping the yaw ``yaw`` (its cosine and
    sine given): the capture point ξ̂ predicted at touch-down with the ZMP held at ``(px, py)``, the
    point of the support sole nearest ξ, clipped by the reach. When the time floor rather than the
    foot's way sets the touch-down, and the reach allows it, the sole lands half its width farther
    outward instead, so that ξ̂ lies on its inner edge (beyond the paper, spec-notes §12, "a free
    catch step lands wider"). Returns ``(x, y, yaw, cos yaw, sin yaw)`` of the landing and the point
    it aims at (ξ̂, or ξ̂ half a sole width inward of the landing's centre)."""
    lx, ly, _, _, _ = within_reach(s, p, kick, support, xi_x, xi_y, yaw, yaw_cos, yaw_sin)
    dx, dy = lx - s.foot_x[kick], ly - s.foot_y[kick]
    horizon = _reflex_horizon_s(elapsed_s, math.sqrt(dx * dx + dy * dy), p.reflex_swing_s, p.max_foot_speed_m_s)
    ex, ey = _predicted_capture_point(xi_x, xi_y, px, py, p.zeta, horizon)
    sc, ss = foot_axes(s, support)
    inboard = side_sign(kick) * REFLEX_INBOARD_SOLE_WIDTHS * p.sole_width_m
    ax, ay = ex - inboard * ss, ey + inboard * sc      # outward of ξ̂, across the support foot's heading
    wx, wy, wyaw, wc, ws = within_reach(s, p, kick, support, ax, ay, yaw, yaw_cos, yaw_sin)
    dx, dy = wx - s.foot_x[kick], wy - s.foot_y[kick]
    if (wx - ax) ** 2 + (wy - ay) ** 2 <= 1e-6 and math.sqrt(dx * dx + dy * dy) <= horizon * p.max_foot_speed_m_s:
        return wx, wy, wyaw, wc, ws, ax, ay            # within reach, and there by the same touch-down
    lx, ly, lyaw, lc, ls = within_reach(s, p, kick, support, ex, ey, yaw, yaw_cos, yaw_sin)
    return lx, ly, lyaw, lc, ls, ex, ey


@njit
def reflex_foot(s, p, work, xi_x: float, xi_y: float) -> int:
    """The foot a double-support reflex lifts: the one whose reflex step leaves the predicted capture
    point nearer the new support region (support sole and landing sole); on a tie (within 1 µm, e.g.
    both contain it), the foot farther from ξ."""
    miss_left = miss_right = 0.0
    for kick in (LEFT, RIGHT):
        support = RIGHT if kick == LEFT else LEFT
        sole_into(s, p, support, work[0], work[1], 0)
        px, py, _ = nearest_point_xy(work[0], work[1], 4, xi_x, xi_y)
        kc, ks = foot_axes(s, kick)
        lx, ly, _, lc, ls, ex, ey = reflex_landing(s, p, kick, support, px, py, xi_x, xi_y, s.foot_yaw[kick], kc,
                                                   ks, 0.0)
        pose_sole_into(lx, ly, lc, ls, p, work[0], work[1], 4)
        miss = hull_distance(work, 8, ex, ey)[2]
        if kick == LEFT:
            miss_left = miss
        else:
            miss_right = miss
    if miss_left < miss_right - 1e-6:
        return LEFT
    if miss_right < miss_left - 1e-6:
        return RIGHT
    d_left = math.hypot(s.foot_x[LEFT] - xi_x, s.foot_y[LEFT] - xi_y)
    d_right = math.hypot(s.foot_x[RIGHT] - xi_x, s.foot_y[RIGHT] - xi_y)
    return LEFT if d_left > d_right else RIGHT


@njit
def late_swing_lands(s, p, kick: int) -> bool:
    """Whether the swing of ``kick`` keeps its target because it is late (beyond the paper, spec-notes
    §12): its progress has reached 1, the stepping reflex is on (or a standing robot recovers), and
    the robot is not side-stepping (there the tracks move with the command and the foot follows them)."""
    return (p.stepping_reflex or s.recovering) and s.progress[kick] >= 1.0 and s.applied_lateral == 0.0


@njit
def retarget(s, p, kick: int, support: int, delta_u: float, v_w: float) -> None:
    """Landing target of the kicking foot from the regulator point SP, eqs. (37)–(42); while
    side-stepping the tracks lead by ``v_w λT`` and are ``l + |v_w| T/2`` apart (:mod:`.sidestep`).
    Beyond the paper (the stepping reflex on, not side-stepping): a late swing, whose progress has
    reached 1, keeps its target, so the foot lands instead of chasing a regulator point that a push
    moves away (:func:`late_swing_lands`)."""
    if late_swing_lands(s, p, kick):
        return
    u_sp, w_sp = _regulator_zmp(delta_u, s.delta_w, s.v_u, v_w, s.kappa, p.zeta, p.q_u, p.q_w)
    track_w, track_distance = s.delta_w, p.foot_distance_m
    if s.applied_lateral:                      # side-stepping: the tracks lead by v_w λT, l + |v_w| T/2 apart
        track_w, track_distance = _sidestep_track(s.delta_w, s.applied_lateral, track_distance, p.lateral_period_s,
                                                  p.sidestep_lead)
    u_kf, w_kf = _landing_target(side_sign(kick), u_sp, w_sp, track_w, s.kappa, track_distance)
    phi_kf, cos_kf, sin_kf = _arc_angle_and_axes(u_kf, w_kf, s.delta_w, s.kappa)
    fc, fs = s.frame_cos, s.frame_sin
    tx, ty = _moving_to_world(u_kf, w_kf, s.com_x, s.com_y, fc, fs)
    sc, ss = foot_axes(s, support)
    # the target's yaw is the frame's heading turned by φ_KF: its cosine and sine by the angle-sum identity
    x, y, yaw, c, sn = limit_to_reach_axes(
        side_sign(kick), tx, ty, s.frame_heading + phi_kf, fc * cos_kf - fs * sin_kf, fs * cos_kf + fc * sin_kf,
        s.foot_x[support], s.foot_y[support], s.foot_yaw[support], sc, ss, p.max_step_backward_m,
        p.max_step_forward_m, p.min_step_width_m, p.max_step_width_m, p.max_step_yaw_rad, p.cos_max_step_yaw,
        p.sin_max_step_yaw, p.sole_length_m, p.sole_width_m)
    set_target(s, kick, x, y, yaw, c, sn)


@njit
def nearest_on_both_soles(s, p, work, x: float, y: float) -> tuple[float, float, float]:
    """The point of the hull of both soles nearest ``(x, y)`` and its distance [m]: S itself when S is
    that hull (both feet in contact when it was built this step), else the hull built in ``work``."""
    if s.poly_key[0] == 1.0 and s.poly_key[1] == 1.0:
        return nearest_point_known_xy(s.poly_x, s.poly_y, s.poly_edge_length, s.poly_n, x, y)
    sole_into(s, p, LEFT, work[0], work[1], 0)
    sole_into(s, p, RIGHT, work[0], work[1], 4)
    return hull_distance(work, 8, x, y)


@njit
def double_support(s, p, ev, work, time_s: float, re: float, im: float, zmp_u: float, zmp_x: float, zmp_y: float,
                   reflex: bool, xi_x: float, xi_y: float) -> bool:
    """In double support: lift a foot (reflex, or the ZMP entering a sole on its way out)? Returns
    whether one lifted (the phase is then single support)."""
    if reflex:
        px, py, _ = nearest_on_both_soles(s, p, work, xi_x, xi_y)
        ex, ey = _predicted_capture_point(xi_x, xi_y, px, py, p.zeta, p.reflex_swing_s)
        if math.hypot(ex - px, ey - py) > p.reflex_margin_m:
            kick = reflex_foot(s, p, work, xi_x, xi_y)
            s.phase = RIGHT_SUPPORT if kick == LEFT else LEFT_SUPPORT
            lift(s, ev, kick, time_s, True)
            s.push_lift[kick] = False
            return True
        kick = -1
        if push_acts(s, p, time_s):
            kick = outward_kick(s, p, work, xi_x, xi_y, (xi_x - s.reflex_xi_x) / p.dt, (xi_y - s.reflex_xi_y) / p.dt)
            if kick < 0 and fresh_push(s, p, time_s):
                kick = rear_kick_pushed_ahead(s, p, work, xi_x, xi_y, px, py)
        remember_capture_point(s, xi_x, xi_y, time_s)
        if kick >= 0:
            s.phase = RIGHT_SUPPORT if kick == LEFT else LEFT_SUPPORT
            lift(s, ev, kick, time_s, True)
            s.push_lift[kick] = True
            return True
    for support in (LEFT, RIGHT):
        sole_into(s, p, support, work[0], work[1], 0)
        if not contains_xy(work[0], work[1], 4, zmp_x, zmp_y, INSIDE_TOLERANCE_M):
            continue
        kick = RIGHT if support == LEFT else LEFT
        if reflex and just_landed(s, kick):
            continue
        phi = phase_in(s, p, support, re, im, zmp_u)
        if phi == phi and phi < 0.5:
            s.phase = LEFT_SUPPORT if support == LEFT else RIGHT_SUPPORT
            lift(s, ev, kick, time_s, False)
            s.push_lift[kick] = False
            return True
    return False


@njit
def previous_step_seen(s, p, time_s: float) -> bool:
    """Whether the stepping reflex stored ξ (``s.reflex_xi_x``, ``s.reflex_xi_y``) at the control step
    just before ``time_s`` [s] (:func:`pushed` compares with it)."""
    return s.reflex_xi_time_s > 0.0 and abs(time_s - p.dt - s.reflex_xi_time_s) < 0.5 * p.dt


@njit
def push_acts(s, p, time_s: float) -> bool:
    """Whether a push acts now: ξ was stored at the control step before (:func:`previous_step_seen`)
    and has since drifted off the LIPM's prediction (:func:`pushed`), as :func:`note_push` found it
    at the start of this control step's foot control (it runs whenever the stepping reflex does)."""
    return previous_step_seen(s, p, time_s) and s.push_since_s > 0.0


@njit
def remember_capture_point(s, xi_x: float, xi_y: float, time_s: float) -> None:
    """Store ξ [m] and its time [s] for the push test of the next control step (:func:`push_acts`)."""
    s.reflex_xi_x, s.reflex_xi_y, s.reflex_xi_time_s = xi_x, xi_y, time_s


@njit
def note_push(s, p, time_s: float, xi_x: float, xi_y: float) -> None:
    """Keep in ``s.push_since_s`` the time [s] at which the push acting now was first seen (0 when none
    acts), whenever the stepping reflex stored ξ at the control step before: the one push test of a
    control step (:func:`pushed`), which :func:`push_acts` reads."""
    if not previous_step_seen(s, p, time_s):
        return
    if not pushed(s, p, xi_x, xi_y):
        s.push_since_s = 0.0
    elif s.push_since_s == 0.0:
        s.push_since_s = time_s


@njit
def fresh_push(s, p, time_s: float) -> bool:
    """Whether a push acts that was first seen less than :data:`FRESH_PUSH_S` ago (:func:`note_push`)."""
    return s.push_since_s > 0.0 and time_s - s.push_since_s < FRESH_PUSH_S


@njit
def pushed(s, p, xi_x: float, xi_y: float) -> bool:
    """Whether ξ moved over the last control step by more than ``PUSH_DRIFT_M_S`` dt away from where
    the LIPM with the applied ZMP ``(s.zmp_x, s.zmp_y)`` held takes it, ``p + (ξ₋ − p) e^{ζ dt}`` from
    ``ξ₋`` = ``(s.reflex_xi_x, s.reflex_xi_y)``: an external force acts (undisturbed the two agree to rounding)."""
    dx, dy = push_drift(s, p, xi_x, xi_y)
    return dx * dx + dy * dy > (PUSH_DRIFT_M_S * p.dt) ** 2


@njit
def push_drift(s, p, xi_x: float, xi_y: float) -> tuple[float, float]:
    """ξ less where the LIPM with the applied ZMP held over the last control step takes it from
    ``(s.reflex_xi_x, s.reflex_xi_y)`` [m]: ``(w/ζ)(e^{ζ dt} − 1)`` for a push adding ``w`` to ξ̇."""
    growth = p.xi_step_growth                  # e^{ζ dt}
    return (xi_x - (s.zmp_x + (s.reflex_xi_x - s.zmp_x) * growth),
            xi_y - (s.zmp_y + (s.reflex_xi_y - s.zmp_y) * growth))


@njit
def pushed_hold(s, p, px: float, py: float, xi_x: float, xi_y: float) -> tuple[float, float]:
    """The point ``(px, py)`` [m] where the ZMP holds ξ, moved by ``−w/ζ`` for the push measured over the
    last control step (:func:`push_drift`): with ``ξ̇ = ζ(ξ − p) + w``, ``ξ(T) = p' + (ξ − p') e^{ζT}``
    for ``p' = p − w/ζ``, so :func:`reflex_landing` given ``p'`` predicts ξ̂ with the push kept on."""
    dx, dy = push_drift(s, p, xi_x, xi_y)
    k = 1.0 / (p.xi_step_growth - 1.0)         # the drift over dt is (w/ζ)(e^{ζ dt} − 1)
    return px - dx * k, py - dy * k


@njit
def outward_kick(s, p, work, xi_x: float, xi_y: float, vx: float, vy: float) -> int:
    """The rear foot a push toward its side lifts at once in double support (beyond the paper,
    spec-notes §12), or -1. Walking forward, not side-stepping, while a push acts (:func:`pushed`,
    checked by the caller): the foot that did not land last, when it is not ahead of the one that did,
    and ξ moved on at its measured velocity ``(vx, vy)`` [m/s] for ``simulation.reflex_swing_s`` — the
    point ξₑ — lies more than ``simulation.reflex_margin_m`` outward of that foot's centre (across the
    landed foot's heading) and outside the hull of both soles, and both ξ and ξₑ lie more than the
    margin ahead of that foot's sole (behind its front edge the ZMP on it can still hold ξ). The
    double-support reflex of :func:`double_support` waits for ξ itself to leave the hull; pushed
    toward the rear foot just after a touch-down, ξ leaves it by the front corner of that sole, fast,
    and the catch step, lifted then, lands with ξ beyond its outer edge."""
    landed, kick = rear_foot_left_behind(s)
    if kick < 0:
        return -1
    c, sn = foot_axes(s, landed)
    ex, ey = xi_x + vx * p.reflex_swing_s, xi_y + vy * p.reflex_swing_s
    dx, dy = ex - s.foot_x[kick], ey - s.foot_y[kick]
    if outward_of_cs(side_sign(kick), dx, dy, c, sn) <= p.reflex_margin_m:
        return -1
    kc, ks = foot_axes(s, kick)
    front = s.foot_x[kick] * kc + s.foot_y[kick] * ks + 0.5 * p.sole_length_m + p.reflex_margin_m
    if min(xi_x * kc + xi_y * ks, ex * kc + ey * ks) <= front:
        return -1                              # ξ not ahead of the kicking sole, nor heading there: it can hold it
    return kick if nearest_on_both_soles(s, p, work, ex, ey)[2] > p.reflex_margin_m else -1


@njit
def walks_forward(s) -> bool:
    """Whether the robot walks forward (applied speed > 0) and does not side-step: the gait the push
    rules of a walking robot's swings are for (:func:`rear_foot_left_behind`, :func:`pushed_past_reach`,
    :func:`pushed_behind_landing`)."""
    return s.applied_speed > 0.0 and s.applied_lateral == 0.0


@njit
def rear_foot_left_behind(s) -> tuple[int, int]:
    """``(landed, rear)``: the foot that landed last and the other one, when the robot walks forward
    (not side-stepping, not recovering) and the other one is not ahead of it along its heading; else
    ``(-1, -1)``. The feet a push in double support may answer with a catch step of the rear foot."""
    if s.recovering or not walks_forward(s):
        return -1, -1
    if just_landed(s, LEFT):
        landed, kick = LEFT, RIGHT
    elif just_landed(s, RIGHT):
        landed, kick = RIGHT, LEFT
    else:
        return -1, -1
    c, sn = foot_axes(s, landed)
    if (s.foot_x[kick] - s.foot_x[landed]) * c + (s.foot_y[kick] - s.foot_y[landed]) * sn > 0.0:
        return -1, -1                          # the foot to lift is the one ahead: not a rear foot left behind
    return landed, kick


@njit
def rear_kick_pushed_ahead(s, p, work, xi_x: float, xi_y: float, px: float, py: float) -> int:
    """The rear foot a fresh push from behind lifts at once in double support (beyond the paper,
    spec-notes §12, "a fresh push looks ahead"), or -1. Walking forward, not side-stepping, while a
    fresh push acts (:func:`fresh_push`, checked by the caller): the foot that did not land last, when
    it is not ahead of the one that did, and ξ̂ one ``simulation.reflex_swing_s`` from now, predicted
    with the push kept on (:func:`pushed_hold` of ``(px, py)``, the point of both soles nearest ξ),
    lies more than ``simulation.reflex_margin_m`` ahead of both soles along the landed foot's
    heading. ξ itself is still on the soles, so the double-support reflex does not see the push; the
    paper's rule lifts the same foot later, and swings it at its slow ZMP-phase pace."""
    landed, kick = rear_foot_left_behind(s)
    if kick < 0:
        return -1
    c, sn = foot_axes(s, landed)
    qx, qy = pushed_hold(s, p, px, py, xi_x, xi_y)
    ex, ey = _predicted_capture_point(xi_x, xi_y, qx, qy, p.zeta, p.reflex_swing_s)
    nx, ny, _ = nearest_on_both_soles(s, p, work, ex, ey)
    return kick if (ex - nx) * c + (ey - ny) * sn > p.reflex_margin_m else -1


@njit
def just_landed(s, foot: int) -> bool:
    """Whether ``foot`` is the one that touched down last since the gait started (both feet down:
    it lifted after the other did). The paper's phase rule lifts it again only after a push."""
    other = RIGHT if foot == LEFT else LEFT
    return s.lifted_since_start and s.lift_time[foot] > s.lift_time[other]


@njit
def outward_of(side_sign: float, dx: float, dy: float, support_yaw: float) -> float:
    """How far ``(dx, dy)`` [m] (ΣW) points outward, to the kicking foot's side (``side_sign``: +1
    left), across the support foot's heading ``support_yaw`` [rad]."""
    return outward_of_cs(side_sign, dx, dy, math.cos(support_yaw), math.sin(support_yaw))


@njit
def outward_of_cs(side_sign: float, dx: float, dy: float, cos_yaw: float, sin_yaw: float) -> float:
    """:func:`outward_of` from the cosine and sine of the support foot's yaw (kept: :func:`foot_axes`)."""
    return side_sign * (-dx * sin_yaw + dy * cos_yaw)


@njit
def reflex_retarget(s, p, work, kick: int, support: int, time_s: float, xi_x: float, xi_y: float) -> None:
    """Stepping reflex in single support: turn the swing into a reflex swing when the predicted ξ
    misses the planned support region or lies outward of the planned landing's centre (a push away
    from the stance foot: the paper's step would leave ξ on the new sole's outer edge), and then aim
    it at ξ at touch-down if that lands nearer it. (Distances compared are roots of sums of squares,
    or their squares: centimetres, nothing to overflow.) A late swing's landing looks further ahead
    (:func:`reflex_elapsed_s`); one that a push still drives may aim with the push kept on instead
    (:func:`late_pushed_landing_wins`). A late paper swing that a push drives toward its side while ξ̂
    still lies inward of its target turns late too when its head-start landing wins against that
    target (:func:`pushed_toward_kick`)."""
    sc, ss = foot_axes(s, support)
    px, py, _ = nearest_on_sole(xi_x, xi_y, s.foot_x[support], s.foot_y[support], sc, ss, p.sole_length_m,
                                p.sole_width_m)                   # p*: the ZMP's best hold on ξ
    elapsed = time_s - s.lift_time[kick]
    tx, ty, tyaw = s.target_x[kick], s.target_y[kick], s.target_yaw[kick]
    tc, ts = target_axes(s, kick)
    hx, hy = px, py                            # the ZMP's hold for the landing's ξ̂
    qx, qy = px, py                            # the hold with the push kept on (pushed_hold), if one acts
    push_on = push_acts(s, p, time_s)
    toward = push_on and pushed_toward_kick(s, p, kick, sc, ss, xi_x, xi_y)   # before ξ is stored below
    if push_on:
        qx, qy = pushed_hold(s, p, px, py, xi_x, xi_y)
        if s.push_lift[kick]:
            hx, hy = qx, qy
    remember_capture_point(s, xi_x, xi_y, time_s)
    late_pushed = False
    if not s.reflex[kick]:
        dx, dy = tx - s.foot_x[kick], ty - s.foot_y[kick]
        horizon = _reflex_horizon_s(elapsed, math.sqrt(dx * dx + dy * dy), p.reflex_swing_s, p.max_foot_speed_m_s)
        ex, ey = _predicted_capture_point(xi_x, xi_y, px, py, p.zeta, horizon)
        ahead = push_on and fresh_push(s, p, time_s) and ahead_with_push_kept_on(s, p, work, kick, support, horizon,
                                                                                 xi_x, xi_y, qx, qy)
        beyond = outward_of_cs(side_sign(kick), ex - tx, ey - ty, sc, ss)   # ξ̂ outward of the target [m]
        outward = beyond > 0.0
        s.reflex[kick] = ahead or misses_planned_support(s, p, work, kick, support, ex, ey) or outward \
            or paper_swing_too_slow(s, p, work, kick, horizon, xi_x, xi_y, px, py)
        if not s.reflex[kick] and push_on:
            s.reflex[kick] = pushed_past_reach(s, p, support, sc, ss, tx, ty, ex, ey) \
                or pushed_behind_landing(s, p, sc, ss, tx, ty, ex, ey)
        late = s.progress[kick] >= 1.0 and elapsed >= p.reflex_swing_s and s.applied_speed > 0.0
        if outward and late:
            s.reflex_late_since[kick] = time_s
            late_pushed = push_on
        elif not s.reflex[kick] and toward and late and s.applied_lateral == 0.0 and beyond < -p.reflex_margin_m:
            ax, ay, _, _, _, bx, by = reflex_landing(s, p, kick, support, px, py, xi_x, xi_y, tyaw, tc, ts,
                                                     LATE_REFLEX_HEAD_START_S)
            if late_pushed_landing_wins(p, side_sign(kick), sc, ss, tx, ty, ax, ay, bx, by):
                s.reflex[kick] = True          # a paper swing a push drives toward its side: a late swing
                s.reflex_late_since[kick] = time_s
                late_pushed = True
    if s.reflex[kick]:
        rx, ry, ryaw, rc, rs, ex, ey = reflex_landing(s, p, kick, support, hx, hy, xi_x, xi_y, tyaw, tc, ts,
                                                      reflex_elapsed_s(s, kick, time_s))
        if s.reflex_late_since[kick] > s.lift_time[kick] and (rx - ex) ** 2 + (ry - ey) ** 2 > 1e-6:
            # a late swing whose landing the reach clips (more than 1 mm from ξ̂): the usual horizon
            s.reflex_late_since[kick] = s.lift_time[kick]
            rx, ry, ryaw, rc, rs, ex, ey = reflex_landing(s, p, kick, support, hx, hy, xi_x, xi_y, tyaw, tc, ts,
                                                          elapsed)
        if late_pushed:                        # a late swing the push still drives: aim with it kept on?
            ax, ay, ayaw, ac, a_s, bx, by = reflex_landing(s, p, kick, support, qx, qy, xi_x, xi_y, tyaw, tc, ts,
                                                           elapsed)
            if late_pushed_landing_wins(p, side_sign(kick), sc, ss, rx, ry, ax, ay, bx, by):
                rx, ry, ryaw, rc, rs, ex, ey = ax, ay, ayaw, ac, a_s, bx, by
        if (rx - ex) ** 2 + (ry - ey) ** 2 < (tx - ex) ** 2 + (ty - ey) ** 2:
            set_target(s, kick, rx, ry, ryaw, rc, rs)
        reflex_timed(s, p, kick, elapsed)
        reflex_full_speed(s, p, kick, elapsed)


@njit
def pushed_toward_kick(s, p, kick: int, cos_yaw: float, sin_yaw: float, xi_x: float, xi_y: float) -> bool:
    """Whether the push measured over the last control step (:func:`push_drift`) drives ξ outward,
    toward ``kick``'s side across the support foot's heading (its cosine and sine given)."""
    dx, dy = push_drift(s, p, xi_x, xi_y)
    return outward_of_cs(side_sign(kick), dx, dy, cos_yaw, sin_yaw) > 0.0


@njit
def late_pushed_landing_wins(p, side_sign: float, cos_yaw: float, sin_yaw: float, x: float, y: float, ax: float,
                             ay: float, ex: float, ey: float) -> bool:
    """Whether a late swing that a push still drives lands at ``(ax, ay)`` [m] (ΣW), aimed at ξ̂ = ``(ex,
    ey)`` with the push kept on (:func:`pushed_hold`) for the rest of the foot's way, rather than at
    ``(x, y)``, aimed as if the push had ended with the late head start (beyond the paper, spec-notes
    §12). Only when the reach does not clip it (within 1 mm of ξ̂), it lies more than
    :data:`LATE_PUSHED_GAIN_SOLE_WIDTHS` of the sole's width farther outward (``side_sign``: the
    kicking foot's side, +1 left, across the support foot's heading given by its cosine and sine) and
    more outward than ahead or behind: a smaller or a mostly forward shift costs more flight time at
    the foot speed bound than it gains while the push drives ξ out."""
    if (ax - ex) ** 2 + (ay - ey) ** 2 > 1e-6:
        return False                           # the reach clips it: ξ̂ would land beyond that sole
    gain = outward_of_cs(side_sign, ax - x, ay - y, cos_yaw, sin_yaw)
    return gain > LATE_PUSHED_GAIN_SOLE_WIDTHS * p.sole_width_m and gain > abs((ax - x) * cos_yaw
                                                                              + (ay - y) * sin_yaw)


@njit
def planned_support_into(s, p, work, kick: int, support: int) -> None:
    """The corners of the planned support region (the support sole, then the sole at ``kick``'s
    landing target) into ``work[0, :8], work[1, :8]``, for :func:`hull_distance`."""
    sole_into(s, p, support, work[0], work[1], 0)
    tc, ts = target_axes(s, kick)
    pose_sole_into(s.target_x[kick], s.target_y[kick], tc, ts, p, work[0], work[1], 4)


@njit
def misses_planned_support(s, p, work, kick: int, support: int, x: float, y: float) -> bool:
    """Whether ``(x, y)`` lies more than ``simulation.reflex_margin_m`` from the planned support region,
    the hull of the support sole and the sole at ``kick``'s target. A point within the margin of
    either sole is within it of their hull, which contains both, and a point in the gap between the
    soles (:func:`~morphwalk.support.in_gap`) is in the hull: the hull is built only otherwise."""
    margin = p.reflex_margin_m
    sc, ss = foot_axes(s, support)
    if sole_distance(x, y, s.foot_x[support], s.foot_y[support], sc, ss, p.sole_length_m, p.sole_width_m) <= margin:
        return False
    tc, ts = target_axes(s, kick)
    if sole_distance(x, y, s.target_x[kick], s.target_y[kick], tc, ts, p.sole_length_m, p.sole_width_m) <= margin:
        return False
    if kick == LEFT:
        lx, ly, rx, ry = s.target_x[kick], s.target_y[kick], s.foot_x[support], s.foot_y[support]
        if in_gap(lx, ly, tc, ts, rx, ry, sc, ss, p.sole_length_m, p.sole_width_m, x, y):
            return False
    elif in_gap(s.foot_x[support], s.foot_y[support], sc, ss, s.target_x[kick], s.target_y[kick], tc, ts,
                p.sole_length_m, p.sole_width_m, x, y):
        return False
    planned_support_into(s, p, work, kick, support)
    return hull_distance(work, 8, x, y)[2] > margin


@njit
def ahead_with_push_kept_on(s, p, work, kick: int, support: int, horizon_s: float, xi_x: float, xi_y: float,
                            qx: float, qy: float) -> bool:
    """Whether ξ̂ at ``horizon_s`` [s] from now, predicted with the push kept on (the ZMP's hold moved to
    ``(qx, qy)`` by :func:`pushed_hold`), lies ahead of the planned support region (support sole and
    ``kick``'s target), along the support foot's heading, by more than ``simulation.reflex_margin_m``
    (beyond the paper, spec-notes §12, "a fresh push looks ahead"). A push from behind shows in ξ̂ only
    once ξ has left the stance sole, which a forward push at 0.3 m/s does about 70 ms after it starts:
    the swing the paper times slowly then starts its reflex too late to outrun ξ."""
    ex, ey = _predicted_capture_point(xi_x, xi_y, qx, qy, p.zeta, horizon_s)
    planned_support_into(s, p, work, kick, support)
    nx, ny, _ = hull_distance(work, 8, ex, ey)
    c, sn = foot_axes(s, support)
    return (ex - nx) * c + (ey - ny) * sn > p.reflex_margin_m


@njit
def pushed_past_reach(s, p, support: int, cos_yaw: float, sin_yaw: float, tx: float, ty: float, ex: float,
                      ey: float) -> bool:
    """Whether a push drives ξ̂ = ``(ex, ey)`` [m] past a paper landing ``(tx, ty)`` that the forward reach
    clips (beyond the paper, spec-notes §12, "a landing at the reach does not wait"): walking forward,
    not side-stepping, while a push acts (checked by the caller), the target at
    ``robot.max_step_forward_m`` ahead of the support foot (heading: cosine and sine given) and ξ̂ ahead
    of the target's centre along that heading. The push turns the ZMP phase back, so the paper's
    progress stalls and the foot creeps toward the one landing it can still make while ξ runs past it:
    as a reflex swing it flies there at the foot speed bound."""
    if not walks_forward(s):
        return False
    reach = (tx - s.foot_x[support]) * cos_yaw + (ty - s.foot_y[support]) * sin_yaw
    return reach >= p.max_step_forward_m - REACH_TOLERANCE_M and (ex - tx) * cos_yaw + (ey - ty) * sin_yaw > 0.0


@njit
def pushed_behind_landing(s, p, cos_yaw: float, sin_yaw: float, tx: float, ty: float, ex: float, ey: float) -> bool:
    """Whether a push drives ξ̂ = ``(ex, ey)`` [m] behind a paper landing ``(tx, ty)`` (beyond the paper,
    spec-notes §12, "a landing ξ̂ falls behind is given up"): walking forward, not side-stepping, while
    a push acts (checked by the caller), ξ̂ more than :data:`BEHIND_LANDING_SOLE_LENGTHS` of
    ``robot.sole_length_m`` behind the target's centre along the support foot's heading (cosine and
    sine given). A push from the front can rush the ZMP phase to its end, so the paper's swing goes on
    to its target ahead while ξ runs back past the heel of the sole it would land."""
    if not walks_forward(s):
        return False
    return (tx - ex) * cos_yaw + (ty - ey) * sin_yaw > BEHIND_LANDING_SOLE_LENGTHS * p.sole_length_m


@njit
def paper_swing_too_slow(s, p, work, kick: int, horizon_s: float, xi_x: float, xi_y: float, px: float,
                         py: float) -> bool:
    """Whether ξ̂ at the time the paper's φ-timed swing would land — the rest of half a lateral period,
    ``(1 − progress) T/2``, when that is longer than ``horizon_s`` — lies behind the planned support
    region (support sole and the paper's target), along the support foot's heading, by more than
    ``simulation.reflex_margin_m``."""
    if s.v_u > s.applied_speed - SLOW_SWING_SPEED_GAP_M_S or s.applied_lateral != 0.0:
        return False                           # not set back by a push; side-steps: tracks move with the command
    slow = (1.0 - s.progress[kick]) * 0.5 * p.lateral_period_s
    if slow <= horizon_s:
        return False
    ex, ey = _predicted_capture_point(xi_x, xi_y, px, py, p.zeta, slow)
    planned_support_into(s, p, work, kick, RIGHT if kick == LEFT else LEFT)
    nx, ny, _ = hull_distance(work, 8, ex, ey)
    c, sn = foot_axes(s, RIGHT if kick == LEFT else LEFT)
    return (ex - nx) * c + (ey - ny) * sn < -p.reflex_margin_m     # behind it


@njit
def reflex_elapsed_s(s, kick: int, time_s: float) -> float:
    """The time a reflex swing of ``kick`` has flown, for its landing's horizon [s]: since its lift-off,
    or, for a *late* one, :data:`LATE_REFLEX_HEAD_START_S` plus the time since it turned into a reflex
    swing (beyond the paper, spec-notes §12). A late swing is a paper swing of a robot walking forward
    that the outward test turns into a reflex swing once its progress has reached 1 and its time floor
    ``simulation.reflex_swing_s`` has passed: the foot is about to land where the paper put it while the
    push still drives ξ outward, and the usual horizon (what is left of the foot's way at its speed
    bound) aims it next to that target. Its landing, frozen from then on, is ξ̂ that much further ahead
    instead, unless the reach clips it (:func:`reflex_retarget` then falls back on the usual horizon)."""
    if s.reflex_late_since[kick] > s.lift_time[kick]:
        return time_s - s.reflex_late_since[kick] + LATE_REFLEX_HEAD_START_S
    return time_s - s.lift_time[kick]


@njit
def reflex_timed(s, p, kick: int, elapsed_s: float) -> None:
    """A reflex swing does not end before ``simulation.reflex_swing_s`` (beyond the paper, spec-notes
    §12): when the ZMP phase φ, which a push can rush to 1 within 0.1 s of lift-off, has brought its
    progress to the end of the profile earlier, the progress is held just below 1 (the foot flies at
    the foot speed bound, :func:`reflex_full_speed`) and φ no longer advances it, so its target follows
    ξ̂ until that time; the time floor then ends the swing. Before φ reaches its end nothing changes.
    Called before :func:`swing_progress`, with ``s.zmp_phase`` the φ of this control step."""
    if elapsed_s < p.reflex_swing_s and (s.progress[kick] >= FULL_SPEED_PROGRESS
                                         or s.zmp_phase >= FULL_SPEED_PROGRESS):   # φ of this step (NaN: no)
        s.progress[kick] = FULL_SPEED_PROGRESS
        s.reflex_lift[kick] = True             # φ, at its end, no longer advances the progress


@njit
def reflex_full_speed(s, p, kick: int, elapsed_s: float) -> None:
    """A reflex swing whose smooth profile would exceed the foot speed bound flies at that bound: its
    progress goes to just below 1 (the profile's end, the foot heads straight for its target at
    ``robot.max_foot_speed_m_s``), so it lands after ``max(floor, distance/speed)``, not later."""
    if s.progress[kick] >= FULL_SPEED_PROGRESS:
        return
    dx, dy = s.target_x[kick] - s.foot_x[kick], s.target_y[kick] - s.foot_y[kick]
    rest = math.sqrt(dx * dx + dy * dy)
    if 0.5 * math.pi * rest / p.max_foot_speed_m_s >= p.reflex_swing_s - elapsed_s:
        s.progress[kick] = FULL_SPEED_PROGRESS


@njit
def reflex_target_kept(s, p, kick: int) -> bool:
    """Whether a reflex swing whose time is up keeps its target whatever ξ does: once its foot is
    within :data:`REFLEX_FROZEN_FLIGHT_S` of flight of it, so that it lands."""
    dx, dy = s.target_x[kick] - s.foot_x[kick], s.target_y[kick] - s.foot_y[kick]
    reach = REFLEX_FROZEN_FLIGHT_S * p.max_foot_speed_m_s
    return dx * dx + dy * dy <= reach * reach


@njit
def chase_pushed_landing(s, p, kick: int, support: int, time_s: float, xi_x: float, xi_y: float) -> None:
    """A reflex swing whose time is up, its foot still on its way, while a push drives ξ on (beyond the
    paper, spec-notes §12, "a pushed landing follows the push"). Its target had been frozen: a swing
    the push turns into a reflex swing just as its progress reaches 1 may still have a tenth of a
    second to fly at the foot speed bound, while ξ runs on. Now it moves toward the reflex landing
    aimed with the push kept on (:func:`pushed_hold`), when that landing is nearer its ξ̂ than the
    present target is the ξ̂ of the time the foot needs to reach it; by at most
    :data:`CHASE_FOOT_SPEED_SHARE` of the foot speed bound per control step, so the foot still closes
    in and lands. Stores ξ for :func:`push_acts`, which ends the chase with the push."""
    sc, ss = foot_axes(s, support)
    px, py, _ = nearest_on_sole(xi_x, xi_y, s.foot_x[support], s.foot_y[support], sc, ss, p.sole_length_m,
                                p.sole_width_m)
    qx, qy = pushed_hold(s, p, px, py, xi_x, xi_y)
    remember_capture_point(s, xi_x, xi_y, time_s)
    tx, ty, tyaw = s.target_x[kick], s.target_y[kick], s.target_yaw[kick]
    tc, ts = target_axes(s, kick)
    dx, dy = tx - s.foot_x[kick], ty - s.foot_y[kick]
    flight_s = math.sqrt(dx * dx + dy * dy) / p.max_foot_speed_m_s
    ox, oy = _predicted_capture_point(xi_x, xi_y, qx, qy, p.zeta, flight_s)     # ξ̂ at the present target
    rx, ry, ryaw, rc, rs, ex, ey = reflex_landing(s, p, kick, support, qx, qy, xi_x, xi_y, tyaw, tc, ts,
                                                  time_s - s.lift_time[kick])
    if (rx - ex) ** 2 + (ry - ey) ** 2 >= (tx - ox) ** 2 + (ty - oy) ** 2:
        return
    step = CHASE_FOOT_SPEED_SHARE * p.max_foot_step_m
    mx, my = rx - tx, ry - ty
    move2 = mx * mx + my * my
    if move2 <= step * step:
        set_target(s, kick, rx, ry, ryaw, rc, rs)
    else:
        k = step / math.sqrt(move2)
        set_target(s, kick, tx + k * mx, ty + k * my, tyaw, tc, ts)


@njit
def swing_progress(s, p, kick: int, phi: float, time_s: float) -> float:
    """The swing's progress: the largest φ (not for a swing the reflex lifted, which is timed), then
    the time floors (``robot.max_swing_s``; ``simulation.reflex_swing_s`` for a reflex swing); at most 1."""
    if phi == phi and phi > s.progress[kick] and not s.reflex_lift[kick]:
        s.progress[kick] = phi
    elapsed = time_s - s.lift_time[kick]
    floor = elapsed / p.max_swing_s
    if floor > s.progress[kick]:
        s.progress[kick] = floor
    if s.reflex[kick]:
        floor = elapsed / p.reflex_swing_s
        if floor > s.progress[kick]:
            s.progress[kick] = floor
    if s.progress[kick] > 1.0:
        s.progress[kick] = 1.0                 # the time floors pass 1 when the foot is late
    return s.progress[kick]


@njit
def move_swing_foot(s, p, ev, kick: int, progress: float, c_z_magnitude: float, time_s: float) -> None:
    """Where the smooth swing profile wants the foot, reached at a bounded foot speed; touch-down at
    the end of the swing when the foot is on its target."""
    cos_pi_phase = math.cos(math.pi * progress)      # of the swing profile and, doubled, of the lift (36)
    f = _swing_fraction_of_cos(cos_pi_phase)
    want_x = s.lift_x[kick] + (s.target_x[kick] - s.lift_x[kick]) * f
    want_y = s.lift_y[kick] + (s.target_y[kick] - s.lift_y[kick]) * f
    want_yaw = s.lift_yaw[kick] + wrap_angle(s.target_yaw[kick] - s.lift_yaw[kick]) * f
    dx, dy = want_x - s.foot_x[kick], want_y - s.foot_y[kick]
    # the distance only when it may pass the bound: under the bound's square taken a hair low
    # (max_foot_step_m2), hypot is surely under the bound too
    dist = math.hypot(dx, dy) if dx * dx + dy * dy > p.max_foot_step_m2 else 0.0
    if dist > p.max_foot_step_m:
        scale = p.max_foot_step_m / dist
        dx, dy = dx * scale, dy * scale
    s.foot_x[kick] += dx
    s.foot_y[kick] += dy
    dyaw = wrap_angle(want_yaw - s.foot_yaw[kick])
    s.foot_yaw[kick] += min(max(dyaw, -p.max_foot_turn_rad), p.max_foot_turn_rad)
    if progress >= 1.0 - 1e-12:
        if (math.hypot(s.target_x[kick] - s.foot_x[kick], s.target_y[kick] - s.foot_y[kick]) <= 1e-12
                and abs(wrap_angle(s.target_yaw[kick] - s.foot_yaw[kick])) <= 1e-12):
            s.foot_x[kick], s.foot_y[kick], s.foot_yaw[kick] = s.target_x[kick], s.target_y[kick], s.target_yaw[kick]
            s.foot_z[kick] = 0.0
            s.phase = DOUBLE_SUPPORT_PHASE
            add_event(s, ev, time_s, EV_TOUCH_DOWN, kick, s.foot_x[kick], s.foot_y[kick], s.foot_yaw[kick],
                      s.reflex[kick], -1)
            s.reflex[kick] = False
            return
        s.foot_z[kick] = p.hover_m             # late: skim the floor until on target
        return
    cos_2pi_phase = 2.0 * cos_pi_phase * cos_pi_phase - 1.0
    z = s.rho * _lift_height_of_cos(cos_2pi_phase, c_z_magnitude, p.max_lift_height_m, p.dbar)
    if (dist > p.max_foot_step_m or s.reflex[kick]) and z < p.hover_m:
        z = p.hover_m
    s.foot_z[kick] = z


@njit(inline="always")
def foot_control(s, p, ev, work, time_s: float, delta_u: float, v_w: float, zmp_x: float, zmp_y: float) -> None:
    """One control step of the foot state machine, with the ZMP as applied in the current support
    region ``(zmp_x, zmp_y)`` [m] (ΣW), the controller's ``Δu`` and ``v_w`` relative to the path."""
    zmp_u, zmp_w = _world_to_moving(zmp_x, zmp_y, s.com_x, s.com_y, s.frame_cos, s.frame_sin)
    re, im = _zmp_phase_coordinates(zmp_w, s.delta_w, v_w, p.zeta, p.q_w)
    s.zmp_phase = math.nan
    stepping = s.mode != STANDING
    reflex = (p.stepping_reflex or s.recovering) and stepping
    xi_x, xi_y = capture_point(s, p)
    if reflex:
        note_push(s, p, time_s, xi_x, xi_y)
    if s.phase == DOUBLE_SUPPORT_PHASE:
        if not stepping:
            return
        if not double_support(s, p, ev, work, time_s, re, im, zmp_u, zmp_x, zmp_y, reflex, xi_x, xi_y):
            return
    support = LEFT if s.phase == LEFT_SUPPORT else RIGHT
    kick = RIGHT if support == LEFT else LEFT
    phi = phase_in(s, p, support, re, im, zmp_u)
    if phi == phi:
        s.zmp_phase = phi
    if not (s.reflex[kick] and s.progress[kick] >= 1.0):
        retarget(s, p, kick, support, delta_u, v_w)
        if reflex:
            reflex_retarget(s, p, work, kick, support, time_s, xi_x, xi_y)
    elif reflex and not reflex_target_kept(s, p, kick) and push_acts(s, p, time_s):
        chase_pushed_landing(s, p, kick, support, time_s, xi_x, xi_y)
    progress = swing_progress(s, p, kick, phi, time_s)
    # |c_Z| as the root of the sum of squares (c_Z is centimetres: no overflow to guard against, and
    # a sixth of hypot's cost; equal to rounding)
    move_swing_foot(s, p, ev, kick, progress, math.sqrt(re * re + im * im), time_s)

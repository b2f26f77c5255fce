"""The foot state machine: support/kick from the ZMP phase, swing, landing (docs/spec-notes.md §4).

Phases: double support; left support (the right foot kicks); right support (the left foot kicks).
In double support, when the ZMP (as applied, inside S) enters a sole on its way out (φ < ½), the
other foot lifts. During single support the swing progress is the largest φ reached so far, so the
foot rises and falls once even when a push turns the phase back; the foot is down when φ reaches 1.
The progress is also at least the time since lift-off over ``robot.max_swing_s``, so a swing ends
even when φ stays undefined (|c_Z| no longer reaches the inner edge).

Stepping reflex (beyond the paper, ``simulation.stepping_reflex``, off by default): with ξ = p + v/ζ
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
  is frozen once the swing's progress reaches 1, so the foot can land;
* the progress of a reflex swing is at least the time since lift-off over ``simulation.reflex_swing_s``
  (never back); a swing the reflex lifted follows time only (no chattering lift/land), a paper swing
  turned into a reflex swing keeps its φ progress too. A reflex swing keeps off the floor (at least
  the hover height) until down, and its touch-down event carries ``{"reflex": True}``. The foot speed
  and yaw rate bounds hold as for any swing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from morphwalk.control.regulator import regulator_zmp
from morphwalk.feet.landing import landing_target
from morphwalk.feet.phase import inner_edge_offset, zmp_phase, zmp_phase_point
from morphwalk.feet.reach import limit_to_reach, wrap_angle
from morphwalk.feet.reflex import predicted_capture_point, reflex_horizon_s
from morphwalk.feet.sidestep import lead_fraction, sidestep_track
from morphwalk.feet.swing import lift_height, swing_fraction
from morphwalk.geometry.arc import arc_angle_and_offset
from morphwalk.geometry.frames import moving_to_world, world_to_moving
from morphwalk.parameters import Parameters
from morphwalk.results import DOUBLE_SUPPORT, LEFT_SUPPORT, RIGHT_SUPPORT, Event
from morphwalk.support import contains, convex_hull, nearest_point, sole_corners

#: A ZMP this close to a sole [m] counts as inside it (on the edge is inside).
INSIDE_TOLERANCE_M = 1e-9


@dataclass
class Foot:
    """One foot: pose in ΣW, height, and its swing when it kicks."""

    side: str
    x: float
    y: float
    yaw: float
    z: float = 0.0
    lift_x: float = 0.0
    lift_y: float = 0.0
    lift_yaw: float = 0.0
    target_x: float = 0.0
    target_y: float = 0.0
    target_yaw: float = 0.0
    progress: float = 0.0
    lift_time: float = 0.0
    reflex: bool = False
    reflex_lift: bool = False


class FootController:
    """Decides lift-off and touch-down from the ZMP phase and moves the kicking foot."""

    def __init__(self, parameters: Parameters, left: Foot, right: Foot) -> None:
        self.parameters = parameters
        self.left = left
        self.right = right
        self.phase = DOUBLE_SUPPORT
        self.zmp_phase = math.nan
        ctrl, robot = parameters.controller, parameters.robot
        self._zeta, self._q_u, self._q_w = ctrl.zeta, ctrl.q_u, ctrl.q_w
        self._dbar = ctrl.dbar_m
        self._lateral_period = ctrl.lateral_period_s
        self._sidestep_lead = lead_fraction(foot_distance=robot.foot_distance_m, sole_width=robot.sole_width_m,
                                            dbar=ctrl.dbar_m)
        self._tol = robot.contact_tolerance_m
        dt = parameters.simulation.dt_s
        self._max_foot_step = robot.max_foot_speed_m_s * dt
        self._max_foot_turn = robot.max_foot_yaw_rate_rad_s * dt
        self._hover = 2.0 * robot.contact_tolerance_m + 1e-4   # a lagging foot is off the ground
        sim = parameters.simulation
        self._max_swing = robot.max_swing_s
        self._reflex = sim.stepping_reflex
        self._reflex_margin = sim.reflex_margin_m
        self._reflex_swing = sim.reflex_swing_s

    # -- queries -------------------------------------------------------------------------------
    def in_contact(self, foot: Foot) -> bool:
        return foot.z <= self._tol

    def sole(self, foot: Foot) -> list[tuple[float, float]]:
        r = self.parameters.robot
        return sole_corners(foot.x, foot.y, foot.yaw, r.sole_length_m, r.sole_width_m)

    @property
    def kicking(self) -> Foot | None:
        if self.phase == LEFT_SUPPORT:
            return self.right
        if self.phase == RIGHT_SUPPORT:
            return self.left
        return None

    def _phase_in(self, support: Foot, c_z: complex, zmp_u: float, delta_w: float, heading: float,
                  com_x: float, com_y: float) -> float:
        su, sw = world_to_moving(support.x, support.y, com_x, com_y, heading)
        a = inner_edge_offset(support.side, su, sw, support.yaw - heading,
                              self.parameters.robot.sole_width_m, zmp_u, delta_w)
        return zmp_phase(c_z, a, support.side)

    # -- the step ------------------------------------------------------------------------------
    def update(self, time_s: float, com_x: float, com_y: float, heading: float, delta_u: float,
               delta_w: float, v_u: float, v_w: float, kappa: float, zmp_x: float, zmp_y: float,
               stepping: bool, lift_scale: float, com_vx: float = 0.0, com_vy: float = 0.0,
               lateral_speed: float = 0.0) -> list[Event]:
        """One control step of the foot state machine.

        Args:
            time_s: Time [s].
            com_x, com_y: COM in ΣW [m].
            heading: Heading of the u axis of ΣM [rad].
            delta_u, delta_w, v_u, v_w: State in ΣM (``v_w`` relative to the path) [m, m/s].
            kappa: Path curvature [1/m].
            zmp_x, zmp_y: Applied ZMP in ΣW (inside the current support region) [m].
            stepping: Whether walking (ρ > 0): lifting is allowed.
            lift_scale: Scale of the lifting height (ρ while switching).
            com_vx, com_vy: COM velocity in ΣW [m/s] (for the capture point of the stepping reflex).
            lateral_speed: Applied lateral speed of the path (side-steps, left > 0) [m/s]; the landing
                tracks lead and widen with it (:func:`morphwalk.feet.sidestep.sidestep_track`).

        Returns:
            The events of this step (lift-off, touch-down).
        """
        events: list[Event] = []
        zmp_u, zmp_w = world_to_moving(zmp_x, zmp_y, com_x, com_y, heading)
        c_z = zmp_phase_point(zmp_w, delta_w, v_w, zeta=self._zeta, q_w=self._q_w)
        self.zmp_phase = math.nan
        reflex = self._reflex and stepping
        xi_x = com_x + com_vx / self._zeta
        xi_y = com_y + com_vy / self._zeta
        if self.phase == DOUBLE_SUPPORT:
            if not stepping:
                return events
            lifted = False
            if reflex:
                hull = convex_hull(self.sole(self.left) + self.sole(self.right))
                px, py, _ = nearest_point(hull, xi_x, xi_y)
                ex, ey = predicted_capture_point(xi_x, xi_y, px, py, omega=self._zeta, horizon_s=self._reflex_swing)
                if math.hypot(ex - px, ey - py) > self._reflex_margin:
                    kick = self._reflex_foot(xi_x, xi_y)
                    self.phase = RIGHT_SUPPORT if kick is self.left else LEFT_SUPPORT
                    self._lift(kick, time_s, True, events)
                    lifted = True
            if not lifted:
                for support, kick, phase in ((self.left, self.right, LEFT_SUPPORT),
                                             (self.right, self.left, RIGHT_SUPPORT)):
                    if not contains(self.sole(support), zmp_x, zmp_y, INSIDE_TOLERANCE_M):
                        continue
                    phi = self._phase_in(support, c_z, zmp_u, delta_w, heading, com_x, com_y)
                    if phi == phi and phi < 0.5:
                        self.phase = phase
                        self._lift(kick, time_s, False, events)
                        break
                else:
                    return events
        support = self.left if self.phase == LEFT_SUPPORT else self.right
        kick = self.right if self.phase == LEFT_SUPPORT else self.left
        phi = self._phase_in(support, c_z, zmp_u, delta_w, heading, com_x, com_y)
        if phi == phi:
            self.zmp_phase = phi
        if not (kick.reflex and kick.progress >= 1.0):  # a reflex step keeps its target once its time is up
            self._retarget(kick, support, com_x, com_y, heading, delta_u, delta_w, v_u, v_w, kappa, lateral_speed)
            if reflex:
                support_sole = self.sole(support)
                px, py, _ = nearest_point(support_sole, xi_x, xi_y)   # p*: the ZMP's best hold on ξ
                if not kick.reflex:
                    r = self.parameters.robot
                    planned = sole_corners(kick.target_x, kick.target_y, kick.target_yaw, r.sole_length_m,
                                           r.sole_width_m)
                    horizon = reflex_horizon_s(time_s - kick.lift_time,
                                               math.hypot(kick.target_x - kick.x, kick.target_y - kick.y),
                                               swing_floor_s=self._reflex_swing,
                                               max_foot_speed_m_s=r.max_foot_speed_m_s)
                    ex, ey = predicted_capture_point(xi_x, xi_y, px, py, omega=self._zeta, horizon_s=horizon)
                    hull = convex_hull(support_sole + planned)
                    kick.reflex = nearest_point(hull, ex, ey)[2] > self._reflex_margin
                if kick.reflex:                         # step to ξ at touch-down if that lands nearer it
                    rx, ry, ryaw, ex, ey = self._reflex_landing(kick, support, px, py, xi_x, xi_y, kick.target_yaw,
                                                                time_s - kick.lift_time)
                    if math.hypot(rx - ex, ry - ey) < math.hypot(kick.target_x - ex, kick.target_y - ey):
                        kick.target_x, kick.target_y, kick.target_yaw = rx, ry, ryaw
        if phi == phi and phi > kick.progress and not kick.reflex_lift:
            kick.progress = phi                         # a swing lifted by the reflex is timed, not phased
        elapsed = time_s - kick.lift_time
        floor = elapsed / self._max_swing
        if floor > kick.progress:
            kick.progress = floor
        if kick.reflex:
            floor = elapsed / self._reflex_swing
            if floor > kick.progress:
                kick.progress = floor
        if kick.progress > 1.0:
            kick.progress = 1.0                         # the time floors pass 1 when the foot is late
        progress = kick.progress
        # where the smooth swing profile wants the foot, reached at a bounded foot speed
        f = swing_fraction(progress)
        want_x = kick.lift_x + (kick.target_x - kick.lift_x) * f
        want_y = kick.lift_y + (kick.target_y - kick.lift_y) * f
        want_yaw = kick.lift_yaw + wrap_angle(kick.target_yaw - kick.lift_yaw) * f
        dx, dy = want_x - kick.x, want_y - kick.y
        dist = math.hypot(dx, dy)
        if dist > self._max_foot_step:
            scale = self._max_foot_step / dist
            dx, dy = dx * scale, dy * scale
        kick.x += dx
        kick.y += dy
        dyaw = wrap_angle(want_yaw - kick.yaw)
        kick.yaw += min(max(dyaw, -self._max_foot_turn), self._max_foot_turn)
        if progress >= 1.0 - 1e-12:
            if (math.hypot(kick.target_x - kick.x, kick.target_y - kick.y) <= 1e-12
                    and abs(wrap_angle(kick.target_yaw - kick.yaw)) <= 1e-12):
                kick.x, kick.y, kick.yaw, kick.z = kick.target_x, kick.target_y, kick.target_yaw, 0.0
                self.phase = DOUBLE_SUPPORT
                data: dict[str, object] = {"x": kick.x, "y": kick.y, "yaw": kick.yaw}
                if kick.reflex:
                    data["reflex"] = True
                kick.reflex = False
                events.append(Event(time_s, "touch-down", kick.side, data))
                return events
            kick.z = self._hover                           # late: skim the floor until on target
            return events
        kick.z = lift_scale * lift_height(progress, abs(c_z), max_height=self.parameters.robot.max_lift_height_m,
                                          dbar=self._dbar)
        if (dist > self._max_foot_step or kick.reflex) and kick.z < self._hover:
            kick.z = self._hover
        return events

    def _reflex_landing(self, kick: Foot, support: Foot, px: float, py: float, xi_x: float, xi_y: float,
                        yaw: float, elapsed_s: float) -> tuple[float, float, float, float, float]:
        """Landing of a reflex step of ``kick`` from ``support``: the capture point predicted at
        touch-down with the ZMP held at ``(px, py)``, the point of the support sole nearest ξ, clipped by
        :func:`limit_to_reach`. Returns ``(x, y, yaw)`` of the landing and the predicted ξ."""
        robot = self.parameters.robot
        lx, ly, _ = limit_to_reach(kick.side, xi_x, xi_y, yaw, support.x, support.y, support.yaw, robot)
        horizon = reflex_horizon_s(elapsed_s, math.hypot(lx - kick.x, ly - kick.y), swing_floor_s=self._reflex_swing,
                                   max_foot_speed_m_s=robot.max_foot_speed_m_s)
        ex, ey = predicted_capture_point(xi_x, xi_y, px, py, omega=self._zeta, horizon_s=horizon)
        lx, ly, lyaw = limit_to_reach(kick.side, ex, ey, yaw, support.x, support.y, support.yaw, robot)
        return lx, ly, lyaw, ex, ey

    def _reflex_foot(self, xi_x: float, xi_y: float) -> Foot:
        """The foot a double-support reflex lifts: the one whose reflex step leaves the predicted
        capture point nearer the new support region (support sole and landing sole); on a tie (within
        1 µm, e.g. both contain it), the foot farther from ξ."""
        r = self.parameters.robot
        miss = []
        for kick, support in ((self.left, self.right), (self.right, self.left)):
            support_sole = self.sole(support)
            px, py, _ = nearest_point(support_sole, xi_x, xi_y)
            lx, ly, lyaw, ex, ey = self._reflex_landing(kick, support, px, py, xi_x, xi_y, kick.yaw, 0.0)
            hull = convex_hull(support_sole + sole_corners(lx, ly, lyaw, r.sole_length_m, r.sole_width_m))
            miss.append(nearest_point(hull, ex, ey)[2])
        miss_left, miss_right = miss
        left, right = self.left, self.right
        if miss_left < miss_right - 1e-6:
            return left
        if miss_right < miss_left - 1e-6:
            return right
        d_left = math.hypot(left.x - xi_x, left.y - xi_y)
        d_right = math.hypot(right.x - xi_x, right.y - xi_y)
        return left if d_left > d_right else right

    def _lift(self, kick: Foot, time_s: float, reflex: bool, events: list[Event]) -> None:
        """Lift ``kick`` off the floor now (the phase is already set)."""
        kick.lift_x, kick.lift_y, kick.lift_yaw = kick.x, kick.y, kick.yaw
        kick.progress = 0.0
        kick.lift_time = time_s
        kick.reflex = reflex
        kick.reflex_lift = reflex
        data: dict[str, object] = {"x": kick.x, "y": kick.y}
        if reflex:
            data["reflex"] = True
        events.append(Event(time_s, "lift-off", kick.side, data))

    def _retarget(self, kick: Foot, support: Foot, com_x: float, com_y: float, heading: float,
                  delta_u: float, delta_w: float, v_u: float, v_w: float, kappa: float,
                  lateral_speed: float = 0.0) -> None:
        """Landing target of the kicking foot from the regulator point SP, eqs. (37)–(42); while
        side-stepping the tracks lead by ``v_w λT`` and are ``l + |v_w| T/2`` apart (:mod:`.sidestep`)."""
        u_sp, w_sp = regulator_zmp(delta_u, delta_w, v_u, v_w, kappa=kappa, zeta=self._zeta,
                                   q_u=self._q_u, q_w=self._q_w)
        robot = self.parameters.robot
        track_w, track_distance = delta_w, robot.foot_distance_m
        if lateral_speed:
            track_w, track_distance = sidestep_track(delta_w, lateral_speed, foot_distance=track_distance,
                                                     lateral_period_s=self._lateral_period, lead=self._sidestep_lead)
        u_kf, w_kf = landing_target(kick.side, u_sp, w_sp, track_w, kappa=kappa, foot_distance=track_distance)
        phi_kf, _ = arc_angle_and_offset(u_kf, w_kf, delta_w, kappa)
        tx, ty = moving_to_world(u_kf, w_kf, com_x, com_y, heading)
        kick.target_x, kick.target_y, kick.target_yaw = limit_to_reach(
            kick.side, tx, ty, heading + phi_kf, support.x, support.y, support.yaw, robot)

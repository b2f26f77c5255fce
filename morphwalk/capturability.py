r"""Time-aware N-step capturability: the largest push this robot could absorb with at most N steps.

The model (docs/pushmap.md, "The time-aware bound"):

- **LIPM.** The COM obeys ``ẍ = ω²(x − p) + a(t)`` with ``ω = ζ = √(g/z)``, ``p`` the ZMP and ``a``
  the push acceleration (``Δv/T`` along the push direction ``u`` for ``0 <= t <= T``; an impulse when
  ``T = 0``). The capture point ``ξ = x + ẋ/ω`` obeys ``ξ̇ = ω(ξ − p) + a/ω``: during the push it is the
  unpushed LIPM with the ZMP shifted by ``−a/ω²``.
- **ZMP.** Anywhere in the current support S (the stance sole in single support, the convex hull of
  both soles in double support). It is put at the point of S nearest ``ξ + a/ω²`` (after the push:
  nearest ξ). Outside S that point does not change while ξ runs away from it along a straight line,
  so between two events (push end, lift-off, touch-down) the motion is the closed form
  ``ξ(t) = p + (ξ₀ − p) e^{ωt}`` (or ξ stays where it is when it is inside). For a standing robot
  this choice reaches the sole-rectangle 0-step bound exactly.
- **Captured** when, after the push, ξ lies in the support: the ZMP can then sit on ξ and hold it.
- **Timing.** A new swing lasts at least ``min_swing_s`` and at least the time the foot needs at its
  speed bound (``max_foot_speed_m_s``) to cover its distance. The swing of the moment (in single
  support at the push) needs the rest of that: ``max(min_swing_s − elapsed, distance / speed)``; it
  may land early, and it may land where it is (distance 0). ``min_swing_s`` defaults to
  ``simulation.reflex_swing_s`` (0.15 s): the shortest swing the controller itself times (a reflex
  lift-off), shorter than the paper's ZMP-phase swing (about 0.34 s).
- **Reach.** A foot lands in the reach box of :func:`morphwalk.feet.reach.limit_to_reach` relative to
  the stance foot, in its frame: ``−max_step_backward_m … max_step_forward_m`` along its heading and
  ``min_step_width_m … max_step_width_m`` on the landing foot's own side, so the feet never cross;
  the landing sole keeps the stance foot's yaw.
- **Search.** Greedy with a few branches: in double support either foot may lift at once; each step
  lands, as early as allowed or exactly at the push's end, at the reachable point nearest ξ predicted
  at touch-down (at the push's end if it lands earlier), or at the reachable point farthest toward
  that ξ̂ as seen from the stance foot (when the reach clips the landing, a sole beyond ξ̂ covers it
  better in the two-sole hull); the swing of the moment may also land where it is. Every such
  sequence of at most N steps is tried; the push is N-step capturable if one captures. A brute force
  over landing points and lift-off / touch-down times of one step agrees to within its grid
  (tests/core/test_capturability.py).

What it leaves out (so it is an optimistic reference, not a prediction): the ZMP jumps at once
anywhere in the support (no COM controller), unloading the swing foot and the double support a
lift-off needs take no time, steps may alternate in any order, and the landing yaw is free of cost.

Plain numbers in and out; the state is a :class:`GaitState` of floats in the robot's heading frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from morphwalk.parameters import Parameters
from morphwalk.support import contains_xy, convex_hull, nearest_point_xy, sole_corners

#: Step counts reported by default. The bound still grows a little beyond 3 steps (stepping in place, a
#: push forward-right late in the right swing: 0.98 m/s with 3 steps, 1.01 with 4, which the controller
#: uses to survive 1.0 m/s there); 4 is the largest the maps compute (5 adds at most 0.06 m/s, on
#: average 0.002, for four times the work: docs/pushmap.md, "The time-aware bound").
STEPS = (0, 1, 2, 3, 4)


@dataclass(frozen=True)
class CaptureLimits:
    """What the bound knows of the robot (plain numbers; :func:`limits_from_parameters` fills it).

    Attributes:
        omega: ``ω = ζ = √(g/z)`` [1/s].
        sole_length_m, sole_width_m: Sole size [m].
        max_step_forward_m, max_step_backward_m: Reach ahead of / behind the stance foot [m].
        min_step_width_m, max_step_width_m: Lateral distance to the stance foot [m].
        max_foot_speed_m_s: Horizontal speed bound of a swinging foot [m/s].
        min_swing_s: Shortest swing [s].
    """

    omega: float
    sole_length_m: float
    sole_width_m: float
    max_step_forward_m: float
    max_step_backward_m: float
    min_step_width_m: float
    max_step_width_m: float
    max_foot_speed_m_s: float
    min_swing_s: float


def limits_from_parameters(parameters: Parameters | None = None, *,
                           min_swing_s: float | None = None) -> CaptureLimits:
    """The robot's :class:`CaptureLimits` from :class:`morphwalk.Parameters` (default parameters if ``None``).

    Args:
        parameters: A :class:`morphwalk.parameters.Parameters`.
        min_swing_s: Shortest swing [s] (default ``simulation.reflex_swing_s``).
    """
    p = parameters if parameters is not None else Parameters()
    r = p.robot
    return CaptureLimits(p.controller.zeta, r.sole_length_m, r.sole_width_m, r.max_step_forward_m,
                         r.max_step_backward_m, r.min_step_width_m, r.max_step_width_m, r.max_foot_speed_m_s,
                         p.simulation.reflex_swing_s if min_swing_s is None else float(min_swing_s))


@dataclass(frozen=True)
class GaitState:
    """The robot at the instant a push starts, in the heading frame (x forward, y left) [m, m/s, rad, s].

    Attributes:
        com_x, com_y: COM position [m].
        com_vx, com_vy: COM velocity [m/s].
        left, right: Foot poses ``(x, y, yaw)`` (for a lifted foot its horizontal pose now).
        left_down, right_down: Whether each foot is on the floor (at least one is).
        swing_elapsed_s: Time since the lifted foot's lift-off [s] (unused in double support).
    """

    com_x: float
    com_y: float
    com_vx: float
    com_vy: float
    left: tuple[float, float, float]
    right: tuple[float, float, float]
    left_down: bool = True
    right_down: bool = True
    swing_elapsed_s: float = 0.0

    def mirrored(self) -> GaitState:
        """The same state mirrored left ↔ right (y → −y, yaw → −yaw, the feet swapped)."""
        def m(pose: tuple[float, float, float]) -> tuple[float, float, float]:
            return (pose[0], -pose[1], -pose[2])
        return GaitState(self.com_x, -self.com_y, self.com_vx, -self.com_vy, m(self.right), m(self.left),
                         self.right_down, self.left_down, self.swing_elapsed_s)


def standing_state(limits: CaptureLimits, foot_distance_m: float) -> GaitState:
    """At rest on parallel feet ``foot_distance_m`` apart, the COM midway."""
    return GaitState(0.0, 0.0, 0.0, 0.0, (0.0, 0.5 * foot_distance_m, 0.0), (0.0, -0.5 * foot_distance_m, 0.0))


# -- support polygons and the capture point's motion -----------------------------------------------

class _Support:
    """A convex CCW polygon as coordinate arrays, for the compiled nearest-point and contains tests."""

    __slots__ = ("n", "px", "py")

    def __init__(self, polygon: list[tuple[float, float]]) -> None:
        self.px = np.array([q[0] for q in polygon], dtype=float)
        self.py = np.array([q[1] for q in polygon], dtype=float)
        self.n = len(polygon)

    def nearest(self, x: float, y: float) -> tuple[float, float, bool]:
        nx, ny, d = nearest_point_xy(self.px, self.py, self.n, x, y)
        return float(nx), float(ny), d == 0.0

    def contains(self, x: float, y: float, tolerance: float = 1e-9) -> bool:
        return bool(contains_xy(self.px, self.py, self.n, x, y, tolerance))


def _support(feet: dict[str, tuple[float, float, float]], limits: CaptureLimits) -> _Support:
    corners = [c for pose in feet.values() for c in sole_corners(*pose, limits.sole_length_m, limits.sole_width_m)]
    return _Support(corners if len(feet) == 1 else convex_hull(corners))


def _advance(xi: tuple[float, float], support: _Support, t0: float, t1: float, shift: tuple[float, float],
             push_end_s: float, omega: float) -> tuple[float, float]:
    """Capture point at ``t1`` from ``xi`` at ``t0`` [m], the ZMP in ``support`` (see the module doc).

    ``shift`` is ``a/ω²`` during the push ``[0, push_end_s]`` [m]."""
    x, y = xi
    for lo, hi, sx, sy in ((t0, min(t1, push_end_s), shift[0], shift[1]), (max(t0, push_end_s), t1, 0.0, 0.0)):
        if hi <= lo:
            continue
        px, py, inside = support.nearest(x + sx, y + sy)
        if inside:
            continue                                      # the ZMP holds ξ (+ the push's shift) still
        gain = math.exp(omega * (hi - lo))
        ex, ey = px - sx, py - sy                          # the effective ZMP: p − a/ω²
        x, y = ex + (x - ex) * gain, ey + (y - ey) * gain
    return x, y


def _clip_to_reach(side: str, target: tuple[float, float], stance: tuple[float, float, float],
                   limits: CaptureLimits) -> tuple[float, float, float]:
    """The landing pose nearest ``target`` in the reach box of ``stance`` (:func:`feet.reach.limit_to_reach`'s box)."""
    sx, sy, syaw = stance
    c, s = math.cos(syaw), math.sin(syaw)
    dx, dy = target[0] - sx, target[1] - sy
    forward = min(max(c * dx + s * dy, -limits.max_step_backward_m), limits.max_step_forward_m)
    sign = 1.0 if side == "left" else -1.0
    width = min(max(sign * (-s * dx + c * dy), limits.min_step_width_m), limits.max_step_width_m)
    return sx + c * forward - s * sign * width, sy + s * forward + c * sign * width, syaw


def _other(side: str) -> str:
    return "right" if side == "left" else "left"


@dataclass(frozen=True)
class _Push:
    shift: tuple[float, float]          # a/ω² during the push [m]
    end_s: float                        # push end [s]
    omega: float


def _landings(t: float, xi: tuple[float, float], feet: dict[str, tuple[float, float, float]], side: str,
              foot_xy: tuple[float, float], floor_s: float, push: _Push,
              limits: CaptureLimits) -> list[tuple[float, tuple[float, float, float]]]:
    """Candidate ``(touch-down time, landing pose)`` of the ``side`` foot, lifted or lifting at ``t``,
    which needs at least ``floor_s`` more: nearest ξ̂ as early as allowed, and at the push's end."""
    stance = feet[_other(side)]
    support = _support({_other(side): stance}, limits)
    speed = limits.max_foot_speed_m_s

    def pose_for(t_aim: float) -> tuple[float, float, float]:
        return _clip_to_reach(side, _advance(xi, support, t, t_aim, push.shift, push.end_s, push.omega), stance,
                              limits)

    def need(pose: tuple[float, float, float]) -> float:
        return max(floor_s, math.hypot(pose[0] - foot_xy[0], pose[1] - foot_xy[1]) / speed)

    def toward(t_aim: float) -> tuple[float, float, float]:      # as far as the reach allows, toward ξ̂
        x, y = _advance(xi, support, t, t_aim, push.shift, push.end_s, push.omega)
        far = 1.0 / max(math.hypot(x - stance[0], y - stance[1]), 1e-9)
        return _clip_to_reach(side, (stance[0] + (x - stance[0]) * far, stance[1] + (y - stance[1]) * far), stance,
                              limits)

    out = []
    for aim in (pose_for, toward):
        tau = t + floor_s
        for _ in range(12):                                  # touch-down time ↔ where ξ is then
            pose = aim(max(tau, push.end_s))
            nxt = t + need(pose)
            if abs(nxt - tau) < 1e-6:
                break
            tau = nxt
        out.append((tau, pose))
        if tau < push.end_s:
            out.append((push.end_s, pose))                  # the same aim, landing when the push ends
            early = aim(tau)                                # aimed at ξ at touch-down, before the push ends
            if t + need(early) <= tau + 1e-9:
                out.append((tau, early))
    here = _clip_to_reach(side, foot_xy, stance, limits)    # put the foot down where it is (or the nearest legal spot)
    out.append((t + need(here), here))
    unique: list[tuple[float, tuple[float, float, float]]] = []
    for cand in out:                                        # the aims often agree (ξ̂ inside the reach box)
        if not any(abs(cand[0] - u[0]) < 1e-9 and math.hypot(cand[1][0] - u[1][0], cand[1][1] - u[1][1]) < 1e-9
                   for u in unique):
            unique.append(cand)
    return unique


def _captured(t: float, xi: tuple[float, float], feet: dict[str, tuple[float, float, float]],
              air: tuple[str, float] | None, steps_left: int, push: _Push, limits: CaptureLimits) -> bool:
    """Whether some sequence of at most ``steps_left`` more steps captures ξ (greedy branches)."""
    standing = {s: pose for s, pose in feet.items() if air is None or s != air[0]}
    support = _support(standing, limits)
    t_end = max(t, push.end_s)
    if support.contains(*_advance(xi, support, t, t_end, push.shift, push.end_s, push.omega)):
        return True
    if steps_left == 0:
        return False
    if air is not None:
        side, elapsed = air
        foot = feet[side]
        for t_td, pose in _landings(t, xi, feet, side, (foot[0], foot[1]), max(limits.min_swing_s - elapsed, 0.0),
                                    push, limits):
            xi_td = _advance(xi, support, t, t_td, push.shift, push.end_s, push.omega)
            if _captured(t_td, xi_td, {**feet, side: pose}, None, steps_left - 1, push, limits):
                return True
        return False
    # double support: either foot lifts at once
    return any(_captured(t, xi, feet, (side, 0.0), steps_left, push, limits) for side in ("left", "right"))


def is_capturable(state: GaitState, delta_v_m_s: float, direction_rad: float, limits: CaptureLimits, *,
                  steps: int, push_duration_s: float = 0.1) -> bool:
    """Whether a push of ``delta_v_m_s`` along ``direction_rad`` is capturable with at most ``steps`` steps.

    Args:
        state: The robot when the push starts (heading frame).
        delta_v_m_s: ``Δv = J/m`` [m/s] (>= 0).
        direction_rad: Push direction relative to the heading (0 forward, +π/2 left) [rad].
        limits: The robot (:func:`limits_from_parameters`).
        steps: Most steps allowed (>= 0).
        push_duration_s: Push duration ``T`` [s]; 0 is an impulse.
    """
    omega = limits.omega
    ux, uy = math.cos(direction_rad), math.sin(direction_rad)
    xi = (state.com_x + state.com_vx / omega, state.com_y + state.com_vy / omega)
    if push_duration_s > 0.0:
        a = delta_v_m_s / push_duration_s / omega ** 2                  # a/ω² [m]
        push = _Push((a * ux, a * uy), float(push_duration_s), omega)
    else:
        xi = (xi[0] + delta_v_m_s / omega * ux, xi[1] + delta_v_m_s / omega * uy)
        push = _Push((0.0, 0.0), 0.0, omega)
    feet = {"left": tuple(map(float, state.left)), "right": tuple(map(float, state.right))}
    air = None
    if not (state.left_down and state.right_down):
        air = ("right" if state.left_down else "left", float(state.swing_elapsed_s))
    return _captured(0.0, xi, feet, air, int(steps), push, limits)


def plan_captures(state: GaitState, delta_v_m_s: float, direction_rad: float, limits: CaptureLimits,
                  plan: Sequence[tuple[str, float, float, float, float]], *, push_duration_s: float = 0.1) -> bool:
    """Whether one explicit step plan is feasible and captures the push (the check a brute force uses).

    Args:
        state, delta_v_m_s, direction_rad, limits, push_duration_s: As :func:`is_capturable`.
        plan: Steps ``(side, lift_s, touchdown_s, x, y)`` in order [s, m]: the foot lifts at ``lift_s``
            (ignored for the foot already lifted at the push) and lands at ``(x, y)`` at ``touchdown_s``.
            A step is feasible if it lifts after the previous touch-down, the landing is in the reach
            box of the other foot and the swing is long enough (minimum swing time, foot speed).

    Returns:
        False for an infeasible plan; otherwise whether ξ ends in the support after the push.
    """
    _, captured = _walk_plan(state, delta_v_m_s, direction_rad, limits, plan, push_duration_s)
    return captured


def plan_capture_points(state: GaitState, delta_v_m_s: float, direction_rad: float, limits: CaptureLimits,
                        plan: Sequence[tuple[str, float, float, float, float]], *,
                        push_duration_s: float = 0.1) -> list[tuple[float, float]]:
    """ξ [m] at each touch-down of an explicit step plan (as :func:`plan_captures` takes it), in the
    model of the bound: the ZMP at ξ's nearest point of the support (plus the push's shift while it
    acts). Stops at the first infeasible step (the list is then shorter than the plan)."""
    points, _ = _walk_plan(state, delta_v_m_s, direction_rad, limits, plan, push_duration_s)
    return points


def _walk_plan(state: GaitState, delta_v_m_s: float, direction_rad: float, limits: CaptureLimits,
               plan: Sequence[tuple[str, float, float, float, float]],
               push_duration_s: float) -> tuple[list[tuple[float, float]], bool]:
    """ξ at each feasible touch-down of ``plan`` and whether the whole plan is feasible and captures."""
    points: list[tuple[float, float]] = []
    omega = limits.omega
    ux, uy = math.cos(direction_rad), math.sin(direction_rad)
    xi = (state.com_x + state.com_vx / omega, state.com_y + state.com_vy / omega)
    if push_duration_s > 0.0:
        a = delta_v_m_s / push_duration_s / omega ** 2
        push = _Push((a * ux, a * uy), float(push_duration_s), omega)
    else:
        xi = (xi[0] + delta_v_m_s / omega * ux, xi[1] + delta_v_m_s / omega * uy)
        push = _Push((0.0, 0.0), 0.0, omega)
    feet = {"left": tuple(map(float, state.left)), "right": tuple(map(float, state.right))}
    air: tuple[str, float] | None = None        # (side, lift-off time)
    if not (state.left_down and state.right_down):
        air = ("right" if state.left_down else "left", -float(state.swing_elapsed_s))
    t = 0.0
    for side, lift_s, touchdown_s, x, y in plan:
        if air is None:
            if lift_s < t - 1e-12:
                return points, False
            xi = _advance(xi, _support(feet, limits), t, lift_s, push.shift, push.end_s, omega)
            t, air = lift_s, (side, lift_s)
        elif air[0] != side:
            return points, False
        stance = feet[_other(side)]
        legal = _clip_to_reach(side, (x, y), stance, limits)
        if math.hypot(legal[0] - x, legal[1] - y) > 1e-9:
            return points, False
        foot = feet[side]
        need = max(limits.min_swing_s - (t - air[1]), math.hypot(x - foot[0], y - foot[1]) / limits.max_foot_speed_m_s)
        if touchdown_s < t + need - 1e-9:
            return points, False
        xi = _advance(xi, _support({_other(side): stance}, limits), t, touchdown_s, push.shift, push.end_s, omega)
        feet[side] = legal
        t, air = touchdown_s, None
        points.append(xi)
    standing = {s: pose for s, pose in feet.items() if air is None or s != air[0]}
    support = _support(standing, limits)
    return points, support.contains(*_advance(xi, support, t, max(t, push.end_s), push.shift, push.end_s, omega))


def capture_bound_m_s(state: GaitState, direction_rad: float, limits: CaptureLimits, *, steps: int,
                      push_duration_s: float = 0.1, start_m_s: float = 0.0, scan_m_s: float = 0.05,
                      tolerance_m_s: float = 0.002, top_m_s: float = 4.0) -> float:
    """The largest Δv [m/s] such that every push from 0 up to it is ``steps``-step capturable.

    Scanned upward from ``start_m_s`` (assumed capturable; e.g. the bound for fewer steps) by
    ``scan_m_s``, then bisected to ``tolerance_m_s``; 0 if the unpushed state itself is not capturable.
    """
    def ok(dv: float) -> bool:
        return is_capturable(state, dv, direction_rad, limits, steps=steps, push_duration_s=push_duration_s)

    lo = float(start_m_s)
    if lo == 0.0 and not ok(0.0):
        return 0.0
    hi = lo + scan_m_s
    while ok(hi):
        lo, hi = hi, hi + scan_m_s
        if hi > top_m_s:
            return top_m_s
    while hi - lo > tolerance_m_s:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def capture_bounds(states: Sequence[GaitState], directions_rad: Sequence[float], limits: CaptureLimits, *,
                   steps: Sequence[int] = STEPS, push_duration_s: float = 0.1,
                   tolerance_m_s: float = 0.002) -> np.ndarray:
    """``(len(steps), D, P)`` bounds [m/s]: per step count, direction and state (phase).

    Each step count's scan starts from the bound of the one before (more steps never capture less).
    """
    order = sorted(range(len(steps)), key=lambda k: steps[k])
    out = np.zeros((len(steps), len(directions_rad), len(states)))
    for pi, st in enumerate(states):
        for di, th in enumerate(directions_rad):
            prev = 0.0
            for k in order:
                prev = capture_bound_m_s(st, float(th), limits, steps=int(steps[k]), push_duration_s=push_duration_s,
                                         start_m_s=prev, tolerance_m_s=tolerance_m_s)
                out[k, di, pi] = prev
    return out


def push_gain(omega: float, push_duration_s: float) -> float:
    """``g(ωT) = ωT e^{ωT} / (e^{ωT} − 1)``: a push of duration T needs g times the impulse's Δv (1 at T = 0)."""
    x = omega * push_duration_s
    return 1.0 if x == 0.0 else x * math.exp(x) / math.expm1(x)

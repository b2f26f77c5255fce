"""Keep a landing target within the leg's reach and clear of the support sole (docs/spec-notes.md §4.2)."""

from __future__ import annotations

import math

from morphwalk.engine.jit import njit
from morphwalk.parameters import RobotParameters
from morphwalk.support import soles_overlap_xy

#: Gap [m] kept between the soles when a target is pushed out of an overlap.
SOLE_CLEARANCE_M = 0.004


@njit
def wrap_angle(angle: float) -> float:
    """Angle wrapped to (−π, π] (as is when it already lies there, the usual case)."""
    if -math.pi < angle <= math.pi:
        return angle
    return math.atan2(math.sin(angle), math.cos(angle))


@njit
def limit_to_reach_of(side_sign: float, target_x: float, target_y: float, target_yaw: float,
                      support_x: float, support_y: float, support_yaw: float, max_step_backward: float,
                      max_step_forward: float, min_step_width: float, max_step_width: float, max_step_yaw: float,
                      sole_length: float, sole_width: float) -> tuple[float, float, float]:
    """:func:`limit_to_reach` with the side as a sign (``+1``: the left foot kicks) and the robot's
    reach as numbers [m, rad]."""
    return limit_to_reach_cs(side_sign, target_x, target_y, target_yaw, support_x, support_y, support_yaw,
                             math.cos(support_yaw), math.sin(support_yaw), max_step_backward, max_step_forward,
                             min_step_width, max_step_width, max_step_yaw, sole_length, sole_width)


@njit
def limit_to_reach_cs(side_sign: float, target_x: float, target_y: float, target_yaw: float, support_x: float,
                      support_y: float, support_yaw: float, c: float, s: float, max_step_backward: float,
                      max_step_forward: float, min_step_width: float, max_step_width: float, max_step_yaw: float,
                      sole_length: float, sole_width: float) -> tuple[float, float, float]:
    """:func:`limit_to_reach_of` with the cosine ``c`` and sine ``s`` of ``support_yaw`` given (the
    support foot's, kept while it stands: ``feet.controller.foot_axes``)."""
    x, y, yaw, _, _ = limit_to_reach_axes(side_sign, target_x, target_y, target_yaw, math.cos(target_yaw),
                                          math.sin(target_yaw), support_x, support_y, support_yaw, c, s,
                                          max_step_backward, max_step_forward, min_step_width, max_step_width,
                                          max_step_yaw, math.cos(max_step_yaw), math.sin(max_step_yaw),
                                          sole_length, sole_width)
    return x, y, yaw


@njit
def limit_to_reach_axes(side_sign: float, target_x: float, target_y: float, target_yaw: float, target_cos: float,
                        target_sin: float, support_x: float, support_y: float, support_yaw: float, c: float,
                        s: float, max_step_backward: float, max_step_forward: float, min_step_width: float,
                        max_step_width: float, max_step_yaw: float, cos_max_step_yaw: float,
                        sin_max_step_yaw: float, sole_length: float,
                        sole_width: float) -> tuple[float, float, float, float, float]:
    """:func:`limit_to_reach_cs` with the cosines and sines of the target's yaw and of the largest yaw
    step given too, returning the landing yaw's cosine and sine with the pose: ``(x, y, yaw, cos yaw,
    sin yaw)``. They are the target's when its yaw is within the step's limit (the landing yaw is the
    target's, or it less a whole turn), else those of the support yaw turned by ``±max_step_yaw`` by
    the angle-sum identity: no trigonometry (equal to the cosine and sine of the yaw to rounding)."""
    dx, dy = target_x - support_x, target_y - support_y
    forward = c * dx + s * dy
    lateral = -s * dx + c * dy
    side = side_sign
    forward = min(max(forward, -max_step_backward), max_step_forward)
    width = min(max(side * lateral, min_step_width), max_step_width)
    dyaw = wrap_angle(target_yaw - support_yaw)
    if dyaw > max_step_yaw:                          # the landing sole turns with the target only
        dyaw = max_step_yaw
        yaw_c, yaw_s = c * cos_max_step_yaw - s * sin_max_step_yaw, s * cos_max_step_yaw + c * sin_max_step_yaw
    elif dyaw < -max_step_yaw:
        dyaw = -max_step_yaw
        yaw_c, yaw_s = c * cos_max_step_yaw + s * sin_max_step_yaw, s * cos_max_step_yaw - c * sin_max_step_yaw
    else:
        yaw_c, yaw_s = target_cos, target_sin
    yaw = support_yaw + dyaw
    x, y = support_x, support_y
    for _ in range(64):
        x = support_x + c * forward - s * side * width
        y = support_y + s * forward + c * side * width
        if not soles_overlap_xy(x, y, yaw_c, yaw_s, support_x, support_y, c, s, sole_length, sole_width,
                                SOLE_CLEARANCE_M):
            break
        width += 0.002
    return x, y, yaw, yaw_c, yaw_s


def limit_to_reach(kicking_side: str, target_x: float, target_y: float, target_yaw: float,
                   support_x: float, support_y: float, support_yaw: float,
                   robot: RobotParameters) -> tuple[float, float, float]:
    """Clip a landing pose to the reach box of the support foot and keep the soles apart.

    In the support foot's frame the target must lie within ``[-max_step_backward, max_step_forward]``
    along its heading, at a lateral distance ``[min_step_width, max_step_width]`` on the kicking
    foot's side, with a yaw difference of at most ``max_step_yaw``; a target whose sole would touch
    the support sole is moved outward until they are ``SOLE_CLEARANCE_M`` apart.

    Returns:
        The landing pose ``(x, y, yaw)`` in ΣW.
    """
    x, y, yaw = limit_to_reach_of(
        1.0 if kicking_side == "left" else -1.0, float(target_x), float(target_y), float(target_yaw),
        float(support_x), float(support_y), float(support_yaw), robot.max_step_backward_m, robot.max_step_forward_m,
        robot.min_step_width_m, robot.max_step_width_m, robot.max_step_yaw_rad, robot.sole_length_m,
        robot.sole_width_m)
    return float(x), float(y), float(yaw)

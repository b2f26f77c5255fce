"""World frame ΣW ↔ moving frame ΣM, and the robot's state in ΣM (paper §II-B/C, docs/spec-notes.md §2).

ΣM has its origin at the COM; its u axis is the tangent, at the COM, of the arc concentric with the
path through the COM (walking direction) and w is u turned +90° (left). The referential point lies
on the path; the path is locally the arc of curvature κ through the referential point with the
referential heading.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from morphwalk.errors import GeometryError

#: Smallest admissible ``1 + κΔw`` (the COM's distance to the arc centre relative to the path's).
MIN_RADIUS_RATIO = 1e-6


class MovingFrameState(NamedTuple):
    """The robot's state in ΣM and the frame's heading.

    Attributes:
        delta_u: Arc length along the path from the COM's foot point to the referential point,
            positive when the reference is ahead [m].
        delta_w: Offset of the path from the COM along w, positive when the path is to the left [m].
        v_u: COM velocity along u [m/s].
        v_w: COM velocity along w [m/s].
        frame_heading: Heading of the u axis in ΣW [rad].
        radius_ratio: ``1 + κΔw`` = the COM's radius over the path's (> 0).
    """

    delta_u: float
    delta_w: float
    v_u: float
    v_w: float
    frame_heading: float
    radius_ratio: float


def rotate(x: float, y: float, angle: float) -> tuple[float, float]:
    """Rotate the vector ``(x, y)`` by ``angle`` [rad]."""
    c, s = math.cos(angle), math.sin(angle)
    return c * x - s * y, s * x + c * y


def moving_frame_coordinates(com_x: float, com_y: float, com_vx: float, com_vy: float,
                             ref_x: float, ref_y: float, ref_heading: float,
                             kappa: float) -> tuple[float, float, float, float, float, float]:
    """The fields of :func:`moving_frame_state` as a plain tuple, unchecked (``ratio`` may be ~0).

    Returns:
        ``(delta_u, delta_w, v_u, v_w, frame_heading, radius_ratio)``.
    """
    out = moving_frame_axes(com_x, com_y, com_vx, com_vy, ref_x, ref_y, ref_heading, kappa)
    return out[0], out[1], out[2], out[3], out[4], out[5]


def moving_frame_axes(com_x: float, com_y: float, com_vx: float, com_vy: float, ref_x: float, ref_y: float,
                      ref_heading: float,
                      kappa: float) -> tuple[float, float, float, float, float, float, float, float, float, float]:
    """:func:`moving_frame_coordinates` and the cosines and sines it computes on the way: of the frame's
    heading (for :func:`moving_to_world_cs` and :func:`world_to_moving_cs`) and of the referential
    heading (for :func:`morphwalk.paths.arcs.advance_on_arc_cs`).

    The frame's heading is the referential heading turned by φ, the angle of the COM about the arc's
    centre, whose cosine and sine are the sides of the triangle that gives φ over its hypotenuse
    ``1 + κΔw``: the frame's cosine and sine follow by the angle-sum identity (equal to those of the
    heading to rounding; the same numbers when φ = 0, as for κ = 0). φ itself, small over one control
    period, comes from :func:`small_atan2`.

    Returns:
        ``(delta_u, delta_w, v_u, v_w, frame_heading, radius_ratio, cos_heading, sin_heading,
        cos_ref_heading, sin_ref_heading)``.
    """
    return moving_frame_axes_cs(com_x, com_y, com_vx, com_vy, ref_x, ref_y, ref_heading, math.cos(ref_heading),
                                math.sin(ref_heading), kappa)


def moving_frame_axes_cs(com_x: float, com_y: float, com_vx: float, com_vy: float, ref_x: float, ref_y: float,
                         ref_heading: float, c: float, s: float,
                         kappa: float) -> tuple[float, float, float, float, float, float, float, float, float, float]:
    """:func:`moving_frame_axes` from the cosine ``c`` and sine ``s`` of the referential heading (kept
    by a caller whose heading did not change: the same numbers)."""
    dx, dy = com_x - ref_x, com_y - ref_y
    a = c * dx + s * dy          # COM ahead of the referential point, along its tangent [m]
    b = -s * dx + c * dy         # COM left of the referential point [m]
    ka, one_minus_kb = kappa * a, 1.0 - kappa * b
    ratio = math.sqrt(ka * ka + one_minus_kb * one_minus_kb)   # 1 + κΔw
    delta_w = (kappa * (a * a + b * b) - 2.0 * b) / (ratio + 1.0)
    phi = small_atan2(ka, one_minus_kb)          # angle of the COM about the centre, from the reference
    delta_u = -(a if kappa == 0.0 else phi / kappa)
    heading = ref_heading + phi
    if phi == 0.0 and math.copysign(1.0, heading) == math.copysign(1.0, ref_heading):
        ch, sh = c, s                            # the same angle (κ = 0, or the COM abreast of the reference)
    elif ratio > 0.0:                            # cos φ = (1 − κb)/ratio, sin φ = κa/ratio
        cos_phi, sin_phi = one_minus_kb / ratio, ka / ratio
        ch, sh = c * cos_phi - s * sin_phi, s * cos_phi + c * sin_phi
    else:
        ch, sh = math.cos(heading), math.sin(heading)
    v_u = ch * com_vx + sh * com_vy
    v_w = -sh * com_vx + ch * com_vy
    return delta_u, delta_w, v_u, v_w, heading, ratio, ch, sh, c, s


def small_atan2(y: float, x: float) -> float:
    """``atan2(y, x)`` [rad], by the series of ``atan(y/x)`` to the 7th power when ``x > 0`` and
    ``|y| < 10⁻³ x`` (the angle of the COM about the arc's centre over one control period: the next
    term is below 10⁻²⁴ of the angle, so the two agree to rounding), else by ``math.atan2``."""
    if x > 0.0 and abs(y) < 1e-3 * x:
        t = y / x
        t2 = t * t
        return t * (1.0 - t2 * (1.0 / 3.0 - t2 * (0.2 - t2 * (1.0 / 7.0))))
    return math.atan2(y, x)


def singular_radius_ratio(ratio: float) -> bool:
    """Whether ``1 + κΔw`` is too small (or not finite): the COM is at the centre of the path's arc."""
    return ratio < MIN_RADIUS_RATIO or not math.isfinite(ratio)


def singular_frame_message(ratio: float, kappa: float) -> str:
    """What :func:`moving_frame_state` says when the frame is singular."""
    return (f"1 + κΔw = {ratio:g} <= 0: the COM is at the centre of the path's arc (κ = {kappa:g} 1/m); "
            f"reduce the curvature")


def moving_frame_state(com_x: float, com_y: float, com_vx: float, com_vy: float,
                       ref_x: float, ref_y: float, ref_heading: float, kappa: float) -> MovingFrameState:
    """State (Δu, Δw, v_u, v_w) of the COM relative to the path through the referential point.

    Args:
        com_x, com_y: COM position in ΣW [m].
        com_vx, com_vy: COM velocity in ΣW [m/s].
        ref_x, ref_y: Referential point (on the path) in ΣW [m].
        ref_heading: Path tangent heading at the referential point in ΣW [rad].
        kappa: Path curvature at the referential point [1/m].

    Returns:
        The :class:`MovingFrameState`. κ = 0 is exact (no division by κ).

    Raises:
        GeometryError: if the COM is at the arc centre (``1 + κΔw`` ≈ 0).
    """
    out = moving_frame_coordinates(com_x, com_y, com_vx, com_vy, ref_x, ref_y, ref_heading, kappa)
    if singular_radius_ratio(out[5]):
        raise GeometryError(singular_frame_message(out[5], kappa))
    return MovingFrameState(*out)


def moving_to_world(u: float, w: float, com_x: float, com_y: float, frame_heading: float) -> tuple[float, float]:
    """A point of ΣM in ΣW [m]."""
    return moving_to_world_cs(u, w, com_x, com_y, math.cos(frame_heading), math.sin(frame_heading))


def moving_to_world_cs(u: float, w: float, com_x: float, com_y: float, cos_heading: float,
                       sin_heading: float) -> tuple[float, float]:
    """:func:`moving_to_world` from the cosine and sine of the frame's heading [m]."""
    c, s = cos_heading, sin_heading
    return com_x + c * u - s * w, com_y + s * u + c * w


def world_to_moving(x: float, y: float, com_x: float, com_y: float, frame_heading: float) -> tuple[float, float]:
    """A point of ΣW in ΣM [m]."""
    return world_to_moving_cs(x, y, com_x, com_y, math.cos(frame_heading), math.sin(frame_heading))


def world_to_moving_cs(x: float, y: float, com_x: float, com_y: float, cos_heading: float,
                       sin_heading: float) -> tuple[float, float]:
    """:func:`world_to_moving` from the cosine and sine of the frame's heading [m]."""
    c, s = cos_heading, sin_heading
    dx, dy = x - com_x, y - com_y
    return c * dx + s * dy, -s * dx + c * dy

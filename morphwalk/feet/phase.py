"""The ZMP phase: when the kicking foot lifts and lands, eqs. (32)–(35).

``c_Z`` maps the lateral motion of COM and ZMP onto the complex plane; on the straight limit cycle
it runs counter-clockwise on the circle ``|c_Z| = d̄``. Its real part is the ZMP's lateral offset
from the path. The inner edge of a sole (the edge facing the other foot) at offset ``a`` from the
path cuts the circle at the entry point ``c̄_0`` and the exit point ``c̄_1``; the phase φ runs from 0
(ZMP enters the sole: the other foot lifts) to 1 (ZMP leaves it: the other foot must be down).
"""

from __future__ import annotations

import math

import numpy as np

from morphwalk import _xp as xp
from morphwalk._xp import Real

TWO_PI = 2.0 * math.pi


def zmp_phase_coordinates(w_z: Real, delta_w: Real, v_w: Real, *, zeta: float, q_w: float) -> tuple[Real, Real]:
    """Real and imaginary parts of the ZMP phase point ``c_Z`` of eq. (32) [m] (see :func:`zmp_phase_point`)."""
    return w_z - delta_w, -(q_w + 1.0) * v_w / (zeta * xp.sqrt(q_w))


def zmp_phase_point(w_z: Real, delta_w: Real, v_w: Real, *, zeta: float, q_w: float) -> complex | np.ndarray:
    """ZMP phase point ``c_Z = (w_Z − Δw) − i (q_w+1) v_w / (ζ√q_w)``, eq. (32).

    Args:
        w_z: ZMP w coordinate relative to the COM in ΣM [m].
        delta_w: Offset of the path from the COM (left > 0) [m].
        v_w: COM velocity along w [m/s].
        zeta: ζ [1/s].
        q_w: Lateral pole ratio (> 0).

    Returns:
        ``c_Z`` [m] (complex, or a complex array for array input).
    """
    real, imag = zmp_phase_coordinates(w_z, delta_w, v_w, zeta=zeta, q_w=q_w)
    if xp.is_array(real, imag):
        return np.asarray(real) + 1j * np.asarray(imag)
    return complex(real, imag)


def ccw_angle(angle: float) -> float:
    """``angle % 2π`` [rad] for an angle in [−2π, 2π] (a sum or difference of two angles of [−π, π]):
    the counter-clockwise angle in [0, 2π), by one addition instead of a floating-point remainder
    (the same result: on that range the remainder is exact)."""
    if angle < 0.0:
        return angle + TWO_PI
    if angle >= TWO_PI:
        return angle - TWO_PI
    return angle


def zmp_phase_of(re: float, im: float, a: float, side_sign: float) -> float:
    """:func:`zmp_phase` of ``c_Z = re + i im`` for one sole, the side as a sign (``+1`` left, ``−1`` right)."""
    chord2 = re * re + im * im - a * a
    if chord2 <= 0.0:
        return math.nan
    if side_sign * (re - a) < 0.0:                       # not in the sole
        return 0.0 if side_sign * im < 0.0 else 1.0
    beta = math.atan2(math.sqrt(chord2), a)
    theta = math.atan2(im, re)
    if side_sign > 0.0:
        phi = ccw_angle(theta + beta) / (2.0 * beta)
    else:
        phi = ccw_angle(theta - beta) / (TWO_PI - 2.0 * beta)
    return 0.0 if phi < 0.0 else (1.0 if phi > 1.0 else phi)


_zmp_phase_elementwise = np.vectorize(zmp_phase_of, otypes=[float])


def zmp_phase(c_z: complex | np.ndarray, a: Real, side: str) -> Real:
    """Phase φ of ``c_Z`` across a sole whose inner edge lies at offset ``a`` from the path, eqs. (33)–(35).

    ``φ = arg(c_Z/c̄_0) / arg(c̄_1/c̄_0)`` with angles counter-clockwise in [0, 2π). For the left sole
    ``c̄_0 = a − i√(|c_Z|²−a²)``, ``c̄_1 = a + i√(|c_Z|²−a²)``; for the right sole they swap.

    Outside the sole (the ZMP has not reached the inner edge) φ is 0 before the entry and 1 after
    the exit (told apart by the sign of ``Im c_Z``); if the circle never meets the edge line the
    phase is undefined and NaN is returned.

    Args:
        c_z: ZMP phase point (32) [m].
        a: Inner edge offset from the path (``w_in − Δw``) [m].
        side: ``"left"`` or ``"right"``: the sole the ZMP is in (the supporting foot).

    Returns:
        φ in [0, 1], or NaN.
    """
    if side not in ("left", "right"):
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    sign = 1.0 if side == "left" else -1.0
    if isinstance(c_z, np.ndarray) or isinstance(a, np.ndarray):
        return _zmp_phase_elementwise(np.real(c_z), np.imag(c_z), np.asarray(a, dtype=float), sign)
    return zmp_phase_of(c_z.real, c_z.imag, a, sign)


def inner_edge_offset(side: str, sole_u: float, sole_w: float, sole_yaw_in_frame: float,
                      sole_width: float, zmp_u: float, delta_w: float) -> float:
    """Offset ``a = w_in − Δw`` [m] from the path of the inner edge of a sole, at the ZMP's u.

    Args:
        side: Which foot the sole belongs to (its inner edge faces the other foot).
        sole_u, sole_w: Sole centre in ΣM [m].
        sole_yaw_in_frame: Sole heading relative to the u axis [rad].
        sole_width: Sole width [m].
        zmp_u: ZMP u coordinate in ΣM [m].
        delta_w: Offset of the path from the COM [m].
    """
    return inner_edge_offset_cs(side, sole_u, sole_w, math.cos(sole_yaw_in_frame), math.sin(sole_yaw_in_frame),
                                sole_width, zmp_u, delta_w)


def inner_edge_offset_cs(side: str, sole_u: float, sole_w: float, c: float, s: float, sole_width: float,
                         zmp_u: float, delta_w: float) -> float:
    """:func:`inner_edge_offset` from the cosine ``c`` and sine ``s`` of the sole's heading relative to
    the u axis."""
    half = 0.5 * sole_width if side == "right" else -0.5 * sole_width   # inner edge: towards the other foot
    edge_u, edge_w = sole_u - s * half, sole_w + c * half              # a point of the inner edge
    if abs(c) < 1e-9:
        w_in = edge_w
    else:
        w_in = edge_w + (zmp_u - edge_u) * s / c
    return w_in - delta_w

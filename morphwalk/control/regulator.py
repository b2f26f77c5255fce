"""Regulator ZMP: the ZMP that would bring the robot to rest, eqs. (37)(38).

It is the desired ZMP of (28)(29) with ρ = 0 (best COM-ZMP regulator) and ``v_u^d = 0``. Landing a
foot on it satisfies the strong standing-stabilizability condition (paper §III-A).
"""

from __future__ import annotations

from morphwalk._xp import Real
from morphwalk.control._checks import radius_ratio


def regulator_zmp(delta_u: Real, delta_w: Real, v_u: Real, v_w: Real, *, kappa: Real, zeta: float,
                  q_u: float, q_w: float) -> tuple[Real, Real]:
    """Regulator ZMP ``(u_SP, w_SP)`` relative to the COM in ΣM [m], eqs. (37)(38).

    Args:
        delta_u: Arc length to the referential point (ahead > 0) [m].
        delta_w: Offset of the path from the COM (left > 0) [m].
        v_u: COM velocity along u [m/s].
        v_w: COM velocity along w [m/s].
        kappa: Path curvature κ [1/m].
        zeta: ζ [1/s].
        q_u: Longitudinal pole ratio.
        q_w: Lateral pole ratio.

    Returns:
        ``(u_sp, w_sp)`` [m].
    """
    ratio = radius_ratio(delta_w, kappa)
    zeta2 = zeta * zeta
    u_sp = (q_u + 1.0) / zeta * v_u - q_u * ratio * delta_u + 2.0 * kappa * v_u * v_w / (zeta2 * ratio)
    w_sp = (q_w + 1.0) / zeta * v_w - q_w * delta_w - kappa * v_u * v_u / (zeta2 * ratio)
    return u_sp, w_sp

"""Desired ZMP of the dynamics-morphing controller in the moving frame ΣM, eqs. (22)(26)(28)(29).

``(u_Z, w_Z)`` is the desired ZMP relative to the COM in ΣM. The last term of (28) cancels the
Coriolis acceleration and the last term of (29) the centrifugal one (docs/spec-notes.md §3 gives the signs; the
printed eqs. (19) and (25) have sign errors). κ = 0 reduces exactly to the straight controller (30)(31).
"""

from __future__ import annotations

from morphwalk import _xp as xp
from morphwalk._xp import Real
from morphwalk.control._checks import radius_ratio

#: ``e^x`` is finite for ``x`` below this (``math.exp`` overflows beyond about 709.78).
EXP_FINITE_BELOW = 709.0


def lateral_energy(delta_w: Real, v_w: Real, *, zeta: float, q_w: float) -> Real:
    """Energy-like radius ``d = sqrt(Δw² + v_w²/(ζ² q_w))`` [m] of the lateral state, eq. (26)."""
    return xp.sqrt(delta_w * delta_w + v_w * v_w / (zeta * zeta * q_w))


def morphing_gain(d: Real, *, q_w: float, k: float, dbar: float, rho: Real) -> Real:
    """Nonlinear damping factor ``γ(d) = 1 − ρ exp(k(1 − (q_w+1)² d²/d̄²))``, eq. (22).

    ``γ < 0`` inside the limit cycle (the oscillation grows), ``γ > 0`` outside (it decays).
    """
    ratio = (q_w + 1.0) * d / dbar
    exponent = k * (1.0 - ratio * ratio)
    if not xp.is_array(d, rho) and rho == 0.0 and exponent < EXP_FINITE_BELOW:
        return 1.0                             # standing: 1 − 0·e^x is 1 for any finite e^x (no exp)
    return 1.0 - rho * xp.exp(exponent)


def desired_zmp(delta_u: Real, delta_w: Real, v_u: Real, v_w: Real, *, v_ref: Real, kappa: Real,
                zeta: float, q_u: float, q_w: float, k: float, dbar: float, rho: Real) -> tuple[Real, Real]:
    """Desired ZMP ``(u_Z, w_Z)`` relative to the COM in ΣM [m], eqs. (28)(29) with (22)(26).

    Args:
        delta_u: Arc length from the COM's foot point to the referential point (ahead > 0) [m].
        delta_w: Offset of the path from the COM (path to the left > 0) [m].
        v_u: COM velocity along u [m/s].
        v_w: COM velocity along w [m/s] (relative to the path's own lateral motion, if any).
        v_ref: Desired speed along the path ``v_u^d`` [m/s].
        kappa: Path curvature κ [1/m].
        zeta: ζ = sqrt(g/z) [1/s].
        q_u: Longitudinal pole ratio (0: pure velocity follower).
        q_w: Lateral pole ratio (> 0).
        k: Sharpness of γ (> 0).
        dbar: ZMP swing amplitude d̄ [m].
        rho: 1 walking (limit cycle), 0 standing (best COM-ZMP regulator).

    Returns:
        ``(u_z, w_z)`` [m]; floats for float input, arrays (elementwise) for array input.

    Raises:
        GeometryError: if ``1 + κΔw <= 0``.
    """
    ratio = radius_ratio(delta_w, kappa)                        # 1 + κΔw
    zeta2 = zeta * zeta
    d = lateral_energy(delta_w, v_w, zeta=zeta, q_w=q_w)        # (26)
    gamma = morphing_gain(d, q_w=q_w, k=k, dbar=dbar, rho=rho)  # (22)
    u_z = (-q_u * ratio * delta_u
           + (q_u + 1.0) / zeta * (v_u - ratio * v_ref)
           + 2.0 * kappa * v_u * v_w / (zeta2 * ratio))          # (28): Coriolis cancelled
    w_z = (-q_w * delta_w
           + (q_w + 1.0) / zeta * gamma * v_w
           - kappa * v_u * v_u / (zeta2 * ratio))                # (29): centrifugal cancelled
    return u_z, w_z

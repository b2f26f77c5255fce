"""A point of ΣM seen from the centre of the locally circular path: appendix eqs. (46)–(51).

The path is locally an arc of signed curvature κ [1/m]; the COM sits at the origin of ΣM and the
path lies ``Δw`` to its left (``Δw > 0``: path on the COM's left). For a point ``P = (U, W)`` of ΣM:

- ``φ_P`` [rad] is the angle of P about the arc centre, measured from the COM's radial line, positive
  ahead (in the walking direction); ``tan φ_P = κU / (1 + κΔw − κW)`` (49).
- ``Δw_P`` [m] is the offset of the path from P along P's radial line, positive when the path lies to
  P's left; ``Δw_P = U tan(φ_P/2) + Δw − W`` (51).

κ = 0 is handled exactly (no 1/κ): ``φ_P = 0`` and ``Δw_P = Δw − W``.
"""

from __future__ import annotations

from morphwalk import _xp as xp
from morphwalk._xp import Real


def arc_angle_and_offset(u: Real, w: Real, delta_w: Real, kappa: Real) -> tuple[Real, Real]:
    """Angle ``φ_P`` [rad] and path offset ``Δw_P`` [m] of the point ``(u, w)`` of ΣM, eqs. (49)(51).

    Args:
        u: Point coordinate along u (forward) in ΣM [m].
        w: Point coordinate along w (left) in ΣM [m].
        delta_w: Offset Δw of the path from the COM, positive when the path is to the left [m].
        kappa: Signed path curvature κ [1/m] (> 0 turns left).

    Returns:
        ``(phi_p, delta_w_p)``.
    """
    y, x = kappa * u, 1.0 + kappa * delta_w - kappa * w       # tan φ_P = y/x, (49)
    phi_p = xp.atan2(y, x)
    tan_half = y / (xp.sqrt(x * x + y * y) + x)             # tan(φ_P/2) by the half-angle identity
    delta_w_p = u * tan_half + delta_w - w                  # (51)
    return phi_p, delta_w_p


def arc_axes_and_offset(u: Real, w: Real, delta_w: Real, kappa: Real) -> tuple[Real, Real, Real]:
    """Cosine and sine of ``φ_P`` and the path offset ``Δw_P`` [m] of the point ``(u, w)`` of ΣM: what
    :func:`arc_angle_and_offset` gives, without the angle (for a caller that needs only its cosine and
    sine): from (49), ``cos φ_P = x/r`` and ``sin φ_P = y/r`` with ``y = κU``, ``x = 1 + κΔw − κW`` and
    ``r = √(x² + y²)`` (equal to ``cos``, ``sin`` of ``φ_P`` to rounding; exactly 1 and 0 at κ = 0).

    Returns:
        ``(cos_phi_p, sin_phi_p, delta_w_p)``.
    """
    y, x = kappa * u, 1.0 + kappa * delta_w - kappa * w       # tan φ_P = y/x, (49)
    r = xp.sqrt(x * x + y * y)
    tan_half = y / (r + x)                                  # tan(φ_P/2) by the half-angle identity
    delta_w_p = u * tan_half + delta_w - w                  # (51)
    return x / r, y / r, delta_w_p


def arc_angle_and_axes(u: Real, w: Real, delta_w: Real, kappa: Real) -> tuple[Real, Real, Real]:
    """The angle ``φ_P`` [rad] of the point ``(u, w)`` of ΣM, eq. (49), with its cosine and sine
    (``x/r``, ``y/r`` as in :func:`arc_axes_and_offset`): for a caller that needs the angle and turns
    by it too.

    Returns:
        ``(phi_p, cos_phi_p, sin_phi_p)``.
    """
    y, x = kappa * u, 1.0 + kappa * delta_w - kappa * w       # tan φ_P = y/x, (49)
    r = xp.sqrt(x * x + y * y)
    return xp.atan2(y, x), x / r, y / r


def project_onto_path(u: Real, w: Real, delta_w: Real, kappa: Real) -> tuple[Real, Real, Real]:
    """The path point on the radial line of ``(u, w)``, in ΣM: eqs. (43)–(45).

    ``[u_d, w_d] = [u, w] + Δw_P (−sin φ_P, cos φ_P)``.

    Returns:
        ``(u_d, w_d, phi_p)``: the path point [m] and its angle about the centre [rad].
    """
    phi_p, delta_w_p = arc_angle_and_offset(u, w, delta_w, kappa)
    return u - delta_w_p * xp.sin(phi_p), w + delta_w_p * xp.cos(phi_p), phi_p


def arc_length_at_angle(phi: Real, u: Real, kappa: Real) -> Real:
    """Arc length along the path [m] from the COM's foot point to the path point at angle ``phi``.

    ``s = φ/κ``; for κ = 0 the angle is 0 and the arc length is the straight distance ``u``.
    """
    if xp.is_array(phi, u, kappa):
        import numpy as np

        kappa_arr = np.asarray(kappa, dtype=float)
        safe = np.where(kappa_arr == 0.0, 1.0, kappa_arr)
        return np.where(kappa_arr == 0.0, u, phi / safe)
    return u if kappa == 0.0 else phi / kappa

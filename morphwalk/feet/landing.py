"""Where the kicking foot lands: eqs. (37)–(42) with the collision rule of docs/spec-notes.md §4.2.

Each foot has a track, the arc concentric with the path at lateral offset +l/2 (left) or −l/2
(right). A landing foot may not land in the band between the tracks. If the regulator point SP lies
on the kicking foot's side beyond its track, the foot lands on SP (strong standing-stabilizability);
otherwise it lands on its track at the angle of SP:
``[u_KF, w_KF] = [u_SP, w_SP] + Δr_KF (−sin φ_SP, cos φ_SP)``, ``Δr_KF = ±l/2 + Δw_SP`` (39)–(42).
(The printed eq. (42) has the sign of ``Δw_SP`` wrong.)
"""

from __future__ import annotations

from morphwalk import _xp as xp
from morphwalk._xp import Real
from morphwalk.geometry.arc import arc_axes_and_offset


def landing_target(side: str, u_sp: Real, w_sp: Real, delta_w: Real, *, kappa: Real,
                   foot_distance: float) -> tuple[Real, Real]:
    """Landing point of the kicking foot in ΣM [m], eqs. (39)–(42) with the collision rule.

    Args:
        side: The kicking foot, ``"left"`` or ``"right"``.
        u_sp, w_sp: Regulator ZMP SP in ΣM, eqs. (37)(38) [m].
        delta_w: Offset of the path from the COM [m].
        kappa: Path curvature κ [1/m].
        foot_distance: Nominal distance l between the feet centres [m].

    Returns:
        ``(u_kf, w_kf)`` in ΣM [m]. The foot's heading there is the path tangent at angle φ_SP.
    """
    if side not in ("left", "right"):
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    return landing_target_on_side(1.0 if side == "left" else -1.0, u_sp, w_sp, delta_w, kappa=kappa,
                                  foot_distance=foot_distance)


def landing_target_on_side(side_sign: float, u_sp: Real, w_sp: Real, delta_w: Real, *, kappa: Real,
                           foot_distance: float) -> tuple[Real, Real]:
    """:func:`landing_target` with the side as a sign: ``+1`` the left foot kicks, ``−1`` the right."""
    cos_sp, sin_sp, delta_w_sp = arc_axes_and_offset(u_sp, w_sp, delta_w, kappa)    # of φ_SP
    if side_sign > 0.0:
        delta_r = xp.maximum(0.0, 0.5 * foot_distance + delta_w_sp)
    else:
        delta_r = xp.minimum(0.0, -0.5 * foot_distance + delta_w_sp)
    return u_sp - delta_r * sin_sp, w_sp + delta_r * cos_sp

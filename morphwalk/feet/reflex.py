"""Stepping reflex (beyond the paper): where the capture point will be when a reflex step lands.

With ``ω = ζ`` the COM-ZMP model ``ẍ = ω²(x − p)`` has the capture point ``ξ = x + ẋ/ω``, with
``ξ̇ = ω(ξ − p)``. While the ZMP is held at ``p`` the capture point runs away from it,

    ξ(t + T) = p + (ξ(t) − p) e^{ωT},

so a step that lands ``T`` from now should land where ξ will be then, not where it is now. The best
the ZMP can do meanwhile is to sit at the point of the support sole nearest ξ (the controller's ZMP
is clamped to that sole), which is the ``p`` used here. Elementwise: floats or numpy arrays.
"""

from __future__ import annotations

from morphwalk import _xp as xp
from morphwalk._xp import Real
from morphwalk.control.morphing import EXP_FINITE_BELOW


def predicted_capture_point(xi_x: Real, xi_y: Real, zmp_x: Real, zmp_y: Real, *, omega: Real,
                            horizon_s: Real) -> tuple[Real, Real]:
    """Capture point ``horizon_s`` from now with the ZMP held at ``(zmp_x, zmp_y)`` [m].

    Args:
        xi_x, xi_y: Capture point now, in ΣW [m].
        zmp_x, zmp_y: Where the ZMP is held, in ΣW [m].
        omega: ``ω = ζ = √(g/z)`` [1/s].
        horizon_s: Time ahead ``T`` [s] (>= 0).

    Returns:
        ``p + (ξ − p) e^{ωT}`` [m]. A capture point at ``p`` stays there: for floats, ``p + 0`` without
        the exponential while ``e^{ωT}`` is finite (the same numbers, sign of zero included).
    """
    if not xp.is_array(xi_x, xi_y, zmp_x, zmp_y, omega, horizon_s) and xi_x == zmp_x and xi_y == zmp_y \
            and omega * horizon_s < EXP_FINITE_BELOW:
        return zmp_x + 0.0, zmp_y + 0.0
    gain = xp.exp(omega * horizon_s)
    return zmp_x + (xi_x - zmp_x) * gain, zmp_y + (xi_y - zmp_y) * gain


def reflex_horizon_s(elapsed_s: Real, distance_m: Real, *, swing_floor_s: Real, max_foot_speed_m_s: Real) -> Real:
    """Time left [s] until a reflex swing can land: the rest of its time floor, or the time the foot
    needs to cover ``distance_m`` at its speed bound, whichever is longer.

    Args:
        elapsed_s: Time since lift-off [s].
        distance_m: Distance from the foot to its landing target [m].
        swing_floor_s: ``simulation.reflex_swing_s`` [s].
        max_foot_speed_m_s: ``robot.max_foot_speed_m_s`` [m/s].
    """
    return xp.maximum(swing_floor_s - elapsed_s, distance_m / max_foot_speed_m_s)

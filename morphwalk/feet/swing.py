"""Kicking-foot trajectory: lifting height, eq. (36), and the horizontal swing profile."""

from __future__ import annotations

import math

from morphwalk import _xp as xp
from morphwalk._xp import Real


def lift_height(phase: Real, c_z_magnitude: Real, *, max_height: float, dbar: float) -> Real:
    """Lifting height ``z_KF = ½ h_max (|c_Z|/d̄)(1 − cos 2πφ)`` capped at ``h_max`` [m], eq. (36).

    Args:
        phase: ZMP phase φ in [0, 1].
        c_z_magnitude: ``|c_Z|`` [m] (equal to d̄ on the limit cycle, larger after a push).
        max_height: ``h_max`` [m].
        dbar: d̄ [m].
    """
    return lift_height_of_cos(xp.cos(2.0 * math.pi * phase), c_z_magnitude, max_height=max_height, dbar=dbar)


def lift_height_of_cos(cos_2pi_phase: Real, c_z_magnitude: Real, *, max_height: float, dbar: float) -> Real:
    """:func:`lift_height` from ``cos 2πφ`` [m]."""
    z = 0.5 * max_height * (c_z_magnitude / dbar) * (1.0 - cos_2pi_phase)
    return xp.minimum(z, max_height)


def swing_fraction(phase: Real) -> Real:
    """Fraction of the horizontal swing done at phase φ: ``(1 − cos πφ)/2`` (zero speed at both ends)."""
    return swing_fraction_of_cos(xp.cos(math.pi * phase))


def swing_fraction_of_cos(cos_pi_phase: Real) -> Real:
    """:func:`swing_fraction` from ``cos πφ``."""
    return 0.5 * (1.0 - cos_pi_phase)

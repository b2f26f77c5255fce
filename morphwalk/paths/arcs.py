"""Exact motion along a circular arc, stable for κ → 0 (no 1/κ)."""

from __future__ import annotations

import math


def sinc(x: float) -> float:
    """``sin(x)/x`` with its series near 0."""
    if abs(x) < 1e-4:
        x2 = x * x
        return 1.0 - x2 / 6.0 + x2 * x2 / 120.0
    return math.sin(x) / x


def advance_on_arc(x: float, y: float, heading: float, kappa: float, ds: float) -> tuple[float, float, float]:
    """Pose after moving ``ds`` [m] along the arc of curvature ``kappa`` [1/m] from ``(x, y, heading)``.

    Uses the chord form ``ds·sinc(κds/2)`` along ``heading + κds/2``, exact for arcs and exact at κ = 0.
    """
    half = 0.5 * kappa * ds
    chord = ds * sinc(half)
    mid = heading + half
    return x + chord * math.cos(mid), y + chord * math.sin(mid), heading + 2.0 * half


def advance_on_arc_cs(x: float, y: float, heading: float, cos_heading: float, sin_heading: float, kappa: float,
                      ds: float) -> tuple[float, float, float]:
    """:func:`advance_on_arc` from the cosine and sine of ``heading`` (the moving frame computes them).

    The chord's direction ``heading + κds/2`` by the angle-sum identity, with the cosine and sine of
    the half turn ``κds/2`` from their series while it is small (below 10⁻⁴ rad, the usual case at one
    control period, where the series are exact to the last bit): equal to :func:`advance_on_arc` to
    rounding, and the same numbers at κ = 0.
    """
    half = 0.5 * kappa * ds
    if abs(half) < 1e-4:
        h2 = half * half
        sinc_half = 1.0 - h2 / 6.0 + h2 * h2 / 120.0          # as sinc() has it
        cos_half, sin_half = 1.0 - 0.5 * h2 + h2 * h2 / 24.0, half * sinc_half
    else:
        cos_half, sin_half = math.cos(half), math.sin(half)
        sinc_half = sin_half / half
    chord = ds * sinc_half
    cos_mid = cos_heading * cos_half - sin_heading * sin_half
    sin_mid = sin_heading * cos_half + cos_heading * sin_half
    return x + chord * cos_mid, y + chord * sin_mid, heading + 2.0 * half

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

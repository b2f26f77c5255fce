"""Lateral return after a catch step (beyond the paper): the ZMP kept from driving ξ off the stance.

After a reflex step the COM can be far beside the path and the regulator's return term of (29)
pulls it back faster than the feet can follow: the next swing cannot land beyond the stance foot,
and once the capture point ξ is at the stance sole's outer edge no ZMP on that sole brings it back
between the feet. So ξ must not pass a line ``L`` of the stance sole (its centre line) outward
before the swing lands. With the ZMP held at ``p`` over the rest ``τ`` of the swing,
``ξ(τ) = p + (ξ − p) e^{ζτ}``; along the sole's outward axis ``o`` this stays within ``L`` when
``p_o ≥ (ξ_o e^{ζτ} − L) / (e^{ζτ} − 1)``. The same formula on the mirrored axis gives the upper
bound that keeps ξ from overshooting a line on the other side (docs/spec-notes.md §12).
"""

from __future__ import annotations

import math


def lowest_holding_zmp(xi_o: float, edge_o: float, zeta: float, time_left_s: float) -> float:
    """The least ZMP coordinate along the outward axis [m] that keeps ξ within ``L`` for ``τ``.

    Args:
        xi_o: Capture point along the outward axis [m].
        edge_o: The line ``L`` along that axis [m].
        zeta: ζ [1/s].
        time_left_s: Time ``τ`` until the swing can land [s] (> 0).

    Returns:
        ``(ξ_o e^{ζτ} − L) / (e^{ζτ} − 1)`` [m]; −inf for ``τ <= 0`` (no bound).
    """
    if time_left_s <= 0.0:
        return -math.inf
    growth = math.exp(zeta * time_left_s)
    return (xi_o * growth - edge_o) / (growth - 1.0)

"""Run-time guard shared by the controller equations."""

from __future__ import annotations

from morphwalk import _xp as xp
from morphwalk._xp import Real
from morphwalk.errors import GeometryError


def radius_ratio(delta_w: Real, kappa: Real) -> Real:
    """``1 + κΔw`` (the COM's radius over the path's), refused when not positive."""
    ratio = 1.0 + kappa * delta_w
    if xp.any_true(ratio <= 0.0) or not xp.any_true(ratio == ratio):
        raise GeometryError(
            f"1 + κΔw must be > 0 (the COM may not reach the arc centre); got κ = {kappa}, Δw = {delta_w}")
    return ratio

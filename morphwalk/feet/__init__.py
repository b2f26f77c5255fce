"""Foot control consistent with the COM motion (paper §III-A): when to lift and where to land."""

from morphwalk.feet.landing import landing_target
from morphwalk.feet.phase import inner_edge_offset, zmp_phase, zmp_phase_point
from morphwalk.feet.swing import lift_height, swing_fraction

__all__ = ["inner_edge_offset", "landing_target", "lift_height", "swing_fraction", "zmp_phase",
           "zmp_phase_point"]

"""Reference paths: integrated from first-person commands, or given (κ(s) profile, polyline)."""

from morphwalk.paths.arcs import advance_on_arc, sinc
from morphwalk.paths.commanded import CommandedPath
from morphwalk.paths.given import CurvatureProfilePath, GivenPath, PolylinePath, figure_eight, slalom

__all__ = ["CommandedPath", "CurvatureProfilePath", "GivenPath", "PolylinePath", "advance_on_arc",
           "figure_eight", "sinc", "slalom"]

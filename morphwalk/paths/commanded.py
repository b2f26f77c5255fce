"""The reference path of first-person commands, generated where the robot is.

The referential point moves with the robot (docs/spec-notes.md §5): every control step it is moved along the
path to the COM's foot point. The path ahead of it is the arc of the applied curvature κ, so a
new command bends the path right where the robot is — the first-person behaviour of the paper.
A yaw rate turns the path about the referential point (turning on the spot); a lateral speed
shifts it sideways (side-steps).
"""

from __future__ import annotations

import math

from morphwalk.paths.arcs import advance_on_arc


class CommandedPath:
    """Referential pose on a path integrated from the commands.

    Attributes:
        x, y: Referential point in ΣW [m].
        heading: Path tangent heading there [rad].
        kappa: Curvature of the path ahead [1/m] (the applied command).
    """

    is_given = False

    def __init__(self, x: float = 0.0, y: float = 0.0, heading: float = 0.0) -> None:
        self.x, self.y, self.heading = float(x), float(y), float(heading)
        self.kappa = 0.0

    def reset_at(self, x: float, y: float, heading: float) -> None:
        """Restart the path at a pose (walking resumes from standing)."""
        self.x, self.y, self.heading = x, y, heading

    def set_curvature(self, kappa: float) -> None:
        self.kappa = kappa

    def move_along(self, ds: float) -> None:
        """Move the referential point ``ds`` [m] along the path."""
        self.x, self.y, self.heading = advance_on_arc(self.x, self.y, self.heading, self.kappa, ds)

    def turn(self, dpsi: float) -> None:
        """Turn the path about the referential point by ``dpsi`` [rad]."""
        self.heading += dpsi

    def shift(self, dlateral: float) -> None:
        """Shift the path sideways by ``dlateral`` [m] (> 0 to the left)."""
        self.x -= dlateral * math.sin(self.heading)
        self.y += dlateral * math.cos(self.heading)

    def at_end(self, margin_m: float = 0.0) -> bool:
        """A commanded path never ends."""
        return False

"""Geometry of the moving frame ΣM and of concentric arcs (paper §II-C and appendix)."""

from morphwalk.geometry.arc import arc_angle_and_offset, arc_length_at_angle, project_onto_path
from morphwalk.geometry.frames import (
    MovingFrameState,
    moving_frame_state,
    moving_to_world,
    rotate,
    world_to_moving,
)

__all__ = [
    "MovingFrameState",
    "arc_angle_and_offset",
    "arc_length_at_angle",
    "moving_frame_state",
    "moving_to_world",
    "project_onto_path",
    "rotate",
    "world_to_moving",
]

"""morphwalk: a biped walking along any smooth path at any speed, by dynamics morphing.

Implements the controller of Atsuta, Nozaki and Sugihara, "Smooth-Path-Tracking Control of a Biped
Robot at Variable Speed Based on Dynamics Morphing", on a point-mass (COM-ZMP) biped with two soles.
"""

from morphwalk.commands import Command, CommandFilter, CommandSchedule
from morphwalk.errors import (
    CommandError,
    GeometryError,
    MissingExtraError,
    MorphwalkError,
    ParameterError,
    ResourceError,
    ScenarioError,
)
from morphwalk.parameters import (
    CommandLimits,
    ControllerParameters,
    Parameters,
    RobotParameters,
    SimulationParameters,
)
from morphwalk.paths import CurvatureProfilePath, PolylinePath, figure_eight, slalom
from morphwalk.pushes import Push, random_pushes
from morphwalk.results import Event, Footprint, SimulationResult
from morphwalk.simulator import Simulator, simulate

__version__ = "0.1.0"

__all__ = [
    "Command", "CommandError", "CommandFilter", "CommandLimits", "CommandSchedule", "ControllerParameters",
    "CurvatureProfilePath", "Event", "Footprint", "GeometryError", "MissingExtraError", "MorphwalkError",
    "ParameterError", "Parameters", "PolylinePath", "Push", "ResourceError", "RobotParameters", "ScenarioError",
    "SimulationParameters", "SimulationResult", "Simulator", "__version__", "figure_eight", "random_pushes",
    "simulate", "slalom",
]

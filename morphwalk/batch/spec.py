"""What one robot of a batch is: parameters, commands, path, pushes and initial pose."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from morphwalk.commands import Command, CommandSchedule
from morphwalk.errors import CommandError, ParameterError
from morphwalk.parameters import Parameters
from morphwalk.paths.given import GivenPath
from morphwalk.pushes import Push
from morphwalk.simulator import check_run_inputs


@dataclass
class RobotSpec:
    """The inputs of one robot, as the arguments of :class:`morphwalk.Simulator`.

    Attributes:
        parameters: All parameters (defaults: spec-notes §8). Robots of one batch must share ``simulation.dt_s``.
        commands: A :class:`CommandSchedule` or a single :class:`Command` (callables are not
            supported in a batch: they would be called per robot and per step).
        path: A given path to follow, or ``None`` for first-person commands.
        pushes: External pushes on the COM.
        initial_pose: ``(x, y, heading)`` in ΣW [m, m, rad]; ``None``: the path's start or the origin.
        label: A free name for the run (shown in tables).
    """

    parameters: Parameters = field(default_factory=Parameters)
    commands: CommandSchedule | Command | None = None
    path: GivenPath | None = None
    pushes: Sequence[Push] = ()
    initial_pose: tuple[float, float, float] | None = None
    label: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.parameters, Parameters):
            raise ParameterError(f"parameters must be a Parameters, got {type(self.parameters).__name__}")
        if self.commands is None:
            self.commands = CommandSchedule([(0.0, Command())])
        elif isinstance(self.commands, Command):
            self.commands = CommandSchedule([(0.0, self.commands)])
        if not isinstance(self.commands, CommandSchedule):
            raise CommandError(f"a batch robot's commands must be a CommandSchedule or a Command, got "
                               f"{type(self.commands).__name__} (callable command sources need the single Simulator)")
        self.path, self.pushes, self.initial_pose = check_run_inputs(self.parameters, self.path, self.pushes,
                                                                     self.initial_pose)

    @property
    def schedule(self) -> CommandSchedule:
        """The commands as a :class:`CommandSchedule`."""
        assert isinstance(self.commands, CommandSchedule)
        return self.commands

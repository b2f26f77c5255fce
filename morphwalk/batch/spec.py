"""What one robot of a batch is: parameters, commands, path, pushes and initial pose."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from morphwalk.commands import Command, CommandSchedule
from morphwalk.errors import CommandError, ParameterError
from morphwalk.parameters import Parameters
from morphwalk.paths.given import GivenPath
from morphwalk.pushes import Push


@dataclass
class RobotSpec:
    """The inputs of one robot, as the arguments of :class:`morphwalk.Simulator`.

    Attributes:
        parameters: All parameters (defaults: SPEC §8). Robots of one batch must share ``simulation.dt_s``.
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
        if self.path is not None and not isinstance(self.path, GivenPath):
            raise ParameterError(f"path must be a GivenPath (e.g. CurvatureProfilePath), "
                                 f"got {type(self.path).__name__}")
        self.pushes = tuple(self.pushes)
        for p in self.pushes:
            if not isinstance(p, Push):
                raise ParameterError(f"pushes must be Push objects, got {p!r}")
        pose = self.initial_pose
        if pose is None:
            pose = self.path.start_pose if self.path is not None else (0.0, 0.0, 0.0)
        try:
            x0, y0, h0 = (float(v) for v in pose)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"initial_pose must be (x, y, heading), got {pose!r}") from exc
        if not all(math.isfinite(v) for v in (x0, y0, h0)):
            raise ParameterError(f"initial_pose must be finite, got {pose!r}")
        self.initial_pose = (x0, y0, h0)

    @property
    def schedule(self) -> CommandSchedule:
        """The commands as a :class:`CommandSchedule`."""
        assert isinstance(self.commands, CommandSchedule)
        return self.commands

"""Scenario files: TOML in, a validated :class:`Scenario` out, and the resolved scenario back to TOML.

A scenario says everything a run needs: parameters, commands, an optional given path, pushes,
initial pose, duration, seed and which outputs to write. Schema (every table and key optional
unless noted; unknown keys are errors)::

    name = "straight"                  # default: the file name without .toml
    description = "one line"
    duration_s = 20.0                  # simulated time [s] (default 10)
    seed = 0                           # seeds the random commands and pushes (default 0)

    [parameters.controller]            # any field of ControllerParameters; likewise
    q_w = 1.5                          # [parameters.robot], [parameters.limits], [parameters.simulation]

    [commands]                         # type = "schedule" (default): piecewise-constant commands
    entries = [{time_s = 0.0, speed = 0.2, curvature = 0.0},   # also yaw_rate, lateral_speed, step,
               {time_s = 15.0, step = false}]                  # or omega [rad/s] instead of curvature

    [commands]                         # type = "random": Simulation A
    type = "random"
    interval_s = [1.0, 3.0]            # also seed, speed_range, curvature_range, start_s, stop_at_s

    [path]                             # a given path: type = "curvature" (arc_length_m, curvature_1_m),
    type = "figure-eight"              # "polyline" (points, corner_radius_m, ramp_m), "figure-eight"
    radius_m = 0.5                     # (radius_m, lead_m, ramp_m), "slalom" (amplitude_1_m,
                                       # wavelength_m, periods); all but polyline take start_pose

    [[pushes]]                         # explicit pushes: start_s, duration_s, force_n or
    start_s = 5.0                      # delta_v_m_s, direction_rad or direction_deg
    delta_v_m_s = 0.2

    [pushes_random]                    # Simulation B: seed, every_s, first_s, delta_v_range_m_s,
    every_s = 5.0                      # push_duration_s

    [initial_pose]                     # x_m, y_m, heading_rad
    [outputs]                          # video, figures, speedup, fps, max_frames, compare_unpushed,
                                       # log_rate_hz, stream

Every mistake raises :class:`~morphwalk.errors.ScenarioError` with the file, the dotted key and
the reason. :meth:`Scenario.to_toml` writes the *resolved* scenario: every parameter value, the
commands and pushes as explicit lists (random ones expanded), so that running it again gives the
same trajectory bit for bit.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import tomllib
import zlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import tomli_w

from morphwalk.commands import Command, CommandFilter, CommandSchedule
from morphwalk.errors import CommandError, MorphwalkError, ParameterError, ScenarioError
from morphwalk.parameters import (
    PRESETS,
    CommandLimits,
    ControllerParameters,
    Parameters,
    RobotParameters,
    SimulationParameters,
)
from morphwalk.paths import CurvatureProfilePath, GivenPath, PolylinePath, figure_eight, slalom
from morphwalk.pushes import Push, random_pushes
from morphwalk.simulator import Simulator

#: Parameter sections of ``[parameters]`` and their dataclasses.
PARAMETER_SECTIONS: dict[str, type] = {"controller": ControllerParameters, "robot": RobotParameters,
                                       "limits": CommandLimits, "simulation": SimulationParameters}

DEFAULT_DURATION_S = 10.0

_TOP_KEYS = ("name", "description", "duration_s", "seed", "parameters", "commands", "path", "pushes",
             "pushes_random", "initial_pose", "outputs")
_ENTRY_KEYS = ("time_s", "speed", "curvature", "omega", "yaw_rate", "lateral_speed", "step")
_RANDOM_COMMAND_KEYS = ("type", "seed", "interval_s", "speed_range", "curvature_range", "start_s", "stop_at_s")
_PUSH_KEYS = ("start_s", "duration_s", "force_n", "delta_v_m_s", "direction_rad", "direction_deg")
_RANDOM_PUSH_KEYS = ("seed", "every_s", "first_s", "delta_v_range_m_s", "push_duration_s")
_POSE_KEYS = ("x_m", "y_m", "heading_rad")

#: Given paths: ``type`` -> (builder, keys with their defaults; ``...`` marks a required key).
_PATH_TYPES: dict[str, tuple[Callable[..., GivenPath], dict[str, Any]]] = {
    "curvature": (CurvatureProfilePath, {"arc_length_m": ..., "curvature_1_m": ...,
                                         "start_pose": [0.0, 0.0, 0.0], "resolution_m": 0.005}),
    "polyline": (PolylinePath, {"points": ..., "corner_radius_m": 0.3, "ramp_m": 0.05, "resolution_m": 0.005}),
    "figure-eight": (figure_eight, {"radius_m": 0.5, "lead_m": 0.3, "ramp_m": 0.1, "start_pose": [0.0, 0.0, 0.0]}),
    "slalom": (slalom, {"amplitude_1_m": 1.5, "wavelength_m": 2.0, "periods": 3, "start_pose": [0.0, 0.0, 0.0]}),
}


@dataclass(frozen=True)
class Outputs:
    """What a run writes besides the data files.

    Attributes:
        video: Render ``animation.mp4`` (or ``.gif`` without imageio-ffmpeg).
        figures: Draw the PNG figures.
        speedup: Simulated seconds per video second.
        fps: Video frames per second.
        max_frames: Most frames in the video (longer runs play faster).
        compare_unpushed: Also run the scenario without pushes and draw the comparison figure.
        log_rate_hz: Logged samples per simulated second [Hz], at most the control rate
            ``1/simulation.dt_s``; the control rate over it is rounded to a whole decimation (log one
            sample every that many control steps). ``None``: the default of :func:`default_log_rate_hz`.
        stream: Write the trajectory to disk as the run goes (``morphwalk run``; figures from decimated
            samples, no animation): ``True`` always, ``False`` never (the memory check then decides
            whether the run fits), ``None`` for runs over an hour simulated (``budget.STREAM_ABOVE_S``).
            ``--stream`` on the command line forces it.
    """

    video: bool = True
    figures: bool = True
    speedup: float = 1.0
    fps: int = 25
    max_frames: int = 1500
    compare_unpushed: bool = False
    log_rate_hz: float | None = None
    stream: bool | None = None


#: Runs up to this long log every control step by default [s] (an hour at 1 kHz: 1.1 GB of logs).
FULL_RATE_LOG_MAX_DURATION_S = 3600.0

#: Default log rate of longer runs [Hz]: about 34 samples per swing of the default gait (0.34 s), the
#: fastest motion the figures draw; a day of walking is then 8.6 M samples (2.6 GB in memory, or
#: streamed to disk in chunks).
LONG_RUN_LOG_RATE_HZ = 100.0


def default_log_rate_hz(duration_s: float, dt_s: float) -> float:
    """The log rate when ``outputs.log_rate_hz`` is not given [Hz].

    Every control step (the control rate ``1/dt``) for runs up to :data:`FULL_RATE_LOG_MAX_DURATION_S`,
    so today's figures, tests and the bit-exact reproduction of ``trajectory.csv`` are unchanged;
    :data:`LONG_RUN_LOG_RATE_HZ` beyond (or the control rate if that is lower).
    """
    control_rate = 1.0 / dt_s
    if duration_s <= FULL_RATE_LOG_MAX_DURATION_S:
        return control_rate
    return min(control_rate, LONG_RUN_LOG_RATE_HZ)


def log_decimation(log_rate_hz: float, dt_s: float) -> int:
    """Control steps per logged sample: ``round(control rate / log rate)``, at least 1.

    Args:
        log_rate_hz: Wanted log rate [Hz] (> 0, at most the control rate).
        dt_s: Control period [s].

    Returns:
        The decimation factor; the logged rate is ``1 / (dt_s × factor)``.
    """
    return max(1, round(1.0 / (dt_s * log_rate_hz)))


@dataclass(frozen=True)
class Scenario:
    """A validated scenario, ready to run.

    Attributes:
        name: Short name (used for the run directory).
        description: One line saying what the scenario shows.
        duration_s: Simulated time [s].
        seed: Seed of the random commands and pushes (already expanded here).
        parameters: All parameters.
        commands: The command schedule (explicit).
        path_spec: The given path as a resolved table (``type`` and every field), or ``None``.
        pushes: The pushes (explicit).
        initial_pose: ``(x, y, heading)`` [m, m, rad], or ``None`` for the default.
        outputs: Output options.
        source: The file the scenario was read from (for messages), if any.
    """

    name: str
    description: str
    duration_s: float
    seed: int
    parameters: Parameters
    commands: CommandSchedule
    path_spec: dict[str, Any] | None = None
    pushes: tuple[Push, ...] = ()
    initial_pose: tuple[float, float, float] | None = None
    outputs: Outputs = field(default_factory=Outputs)
    source: str | None = None

    def __repr__(self) -> str:
        path = self.path_spec["type"] if self.path_spec else "none"
        return (f"Scenario({self.name!r}, {self.duration_s:g} s, {len(self.commands)} commands, "
                f"path {path}, {len(self.pushes)} pushes)")

    def build_path(self) -> GivenPath | None:
        """A fresh given path object (paths carry a cursor, so each run gets its own)."""
        if self.path_spec is None:
            return None
        return _build_path(self.path_spec)

    def simulator(self, *, with_pushes: bool = True) -> Simulator:
        """A :class:`~morphwalk.simulator.Simulator` set up for this scenario.

        Args:
            with_pushes: ``False`` leaves the pushes out (the unpushed comparison run).
        """
        return Simulator(self.run_parameters(), self.commands, self.build_path(),
                         self.pushes if with_pushes else (), self.resolved_initial_pose())

    @property
    def log_rate_hz(self) -> float:
        """The log rate actually used [Hz]: the control rate over :attr:`log_decimation`."""
        return 1.0 / (self.parameters.simulation.dt_s * self.log_decimation)

    @property
    def log_decimation(self) -> int:
        """Control steps per logged sample (from ``outputs.log_rate_hz`` or its default)."""
        sim = self.parameters.simulation
        if self.outputs.log_rate_hz is None:
            if sim.log_every != 1:                      # the parameter said it already
                return sim.log_every
            return log_decimation(default_log_rate_hz(self.duration_s, sim.dt_s), sim.dt_s)
        return log_decimation(self.outputs.log_rate_hz, sim.dt_s)

    def run_parameters(self) -> Parameters:
        """The parameters a run uses: ``simulation.log_every`` set to :attr:`log_decimation`."""
        if self.parameters.simulation.log_every == self.log_decimation:
            return self.parameters
        return self.parameters.with_overrides({"simulation.log_every": self.log_decimation})

    def resolved_initial_pose(self) -> tuple[float, float, float]:
        """The initial pose actually used: the given one, the path's start, or the origin."""
        if self.initial_pose is not None:
            return self.initial_pose
        path = self.build_path()
        if path is not None:
            x, y, h = path.start_pose
            return (float(x), float(y), float(h))
        return (0.0, 0.0, 0.0)

    def to_dict(self) -> dict[str, Any]:
        """The resolved scenario as a plain nested dict (the schema of this module, all explicit)."""
        x, y, h = self.resolved_initial_pose()
        out: dict[str, Any] = {
            "name": self.name,
            "description": self.description,
            "duration_s": float(self.duration_s),
            "seed": int(self.seed),
            "parameters": self.parameters.to_dict(),
            "initial_pose": {"x_m": x, "y_m": y, "heading_rad": h},
            "commands": {"type": "schedule", "entries": self.commands.to_list()},
        }
        if self.path_spec is not None:
            out["path"] = dict(self.path_spec)
        out["pushes"] = [p.to_dict() for p in self.pushes]
        out["outputs"] = {**dataclasses.asdict(self.outputs), "log_rate_hz": self.log_rate_hz}
        if self.outputs.stream is None:              # automatic: TOML has no null
            del out["outputs"]["stream"]
        if not out["pushes"]:
            del out["pushes"]
        return out

    def to_toml(self, header: str | None = None) -> str:
        """The resolved scenario as TOML text (see :meth:`to_dict`), with an optional comment header."""
        text = tomli_w.dumps(self.to_dict())
        if header:
            comment = "".join(f"# {line}".rstrip() + "\n" for line in header.splitlines())
            text = comment + "\n" + text
        return text


# -- sources -------------------------------------------------------------------------------------


def builtin_names() -> list[str]:
    """Names of the built-in scenarios, sorted."""
    folder = resources.files("morphwalk.scenarios")
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def describe_builtins() -> list[dict[str, Any]]:
    """``[{name, description, duration_s}, ...]`` of the built-in scenarios."""
    out = []
    for name in builtin_names():
        text = (resources.files("morphwalk.scenarios") / f"{name}.toml").read_text(encoding="utf-8")
        data = tomllib.loads(text)
        out.append({"name": name, "description": data.get("description", ""),
                    "duration_s": data.get("duration_s", DEFAULT_DURATION_S)})
    return out


def read_source(source: str | Path) -> tuple[str, str, str]:
    """Find a scenario: a built-in name, a TOML file, or a run directory holding ``scenario.toml``.

    A bare built-in name means the built-in even if a file or folder of that name exists here
    (``./straight`` means the local one).

    Args:
        source: What the user typed.

    Returns:
        ``(text, file_for_messages, default_name)``.

    Raises:
        ScenarioError: Nothing by that name, or the file cannot be read.
    """
    text_source = str(source)
    names = builtin_names()
    if text_source in names:          # a bare built-in name wins; write ./NAME for a local file or folder
        text = (resources.files("morphwalk.scenarios") / f"{text_source}.toml").read_text(encoding="utf-8")
        return text, f"{text_source} (built-in)", text_source
    path = Path(text_source)
    if path.is_dir() and (path / "scenario.toml").is_file():
        path = path / "scenario.toml"
    if path.is_file():
        try:
            return path.read_text(encoding="utf-8"), str(path), path.stem
        except (OSError, UnicodeDecodeError) as exc:
            raise ScenarioError(str(path), None, f"cannot read the file: {exc}") from exc
    if path.is_dir():
        raise ScenarioError(text_source, None, "is a folder without a scenario.toml")
    if path.suffix == ".toml" or "/" in text_source:
        raise ScenarioError(text_source, None, "no such scenario file")
    raise ScenarioError(text_source, None, "not a file nor a built-in scenario" + _suggest(text_source, names)
                        + f" (built-ins: {', '.join(names)})")


def parse_toml(text: str, file: str | None) -> dict[str, Any]:
    """Parse TOML text; a syntax error becomes a :class:`ScenarioError` naming the line and column."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = str(exc)
        match = re.search(r"\s*\(at line (\d+), column (\d+)\)\s*$", message)
        if match:
            where = f"line {match.group(1)}, column {match.group(2)}"
            reason = message[: match.start()]
        elif message.endswith("(at end of document)"):
            where, reason = "end of document", message[: -len("(at end of document)")].rstrip()
        else:
            where, reason = None, message
        raise ScenarioError(file, where, f"invalid TOML: {reason}") from exc


# -- overrides -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Override:
    """One change to a scenario table before it is validated.

    Attributes:
        key: Dotted key in the scenario (``parameters.controller.q_w``, ``duration_s``, ...).
        value: The new value.
        origin: Where it came from, for messages (``--set``, ``--duration``, ``--seed``).
    """

    key: str
    value: Any
    origin: str = "--set"


def parse_override(text: str) -> Override:
    """Parse ``key=value`` from ``--set``; the value is a TOML literal (a bare word is a string).

    A key starting with a parameter section (``controller.q_w``) means ``parameters.controller.q_w``.

    Raises:
        ScenarioError: No ``=`` or an empty key.
    """
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError("--set", text, "expected key=value, e.g. controller.q_w=1.2 or duration_s=20")
    raw = raw.strip()
    try:
        value = tomllib.loads(f"value = {raw}")["value"]
    except tomllib.TOMLDecodeError:
        value = raw
    if key.split(".")[0] in PARAMETER_SECTIONS:
        key = f"parameters.{key}"
    return Override(key, value, "--set")


def apply_overrides(data: dict[str, Any], overrides: Iterable[Override]) -> dict[str, Any]:
    """A copy of the raw scenario table with the overrides written in (tables created as needed)."""
    out = _deep_copy(data)
    for ov in overrides:
        parts = ov.key.split(".")
        table = out
        for i, part in enumerate(parts[:-1]):
            nxt = table.setdefault(part, {})
            if not isinstance(nxt, dict):
                raise ScenarioError(ov.origin, ov.key, f"'{'.'.join(parts[: i + 1])}' is not a table; "
                                    "only keys inside tables can be set")
            table = nxt
        table[parts[-1]] = ov.value
    return out


def _deep_copy(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _deep_copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_deep_copy(v) for v in value]
    return value


# -- loading -------------------------------------------------------------------------------------


def load_scenario(source: str | Path, overrides: Sequence[Override] = ()) -> Scenario:
    """Read, override and validate a scenario.

    Args:
        source: A TOML file, a run directory, or a built-in name.
        overrides: Changes applied before validation (``--set``, ``--duration``, ``--seed``).

    Returns:
        The validated :class:`Scenario`.

    Raises:
        ScenarioError: Any mistake, with file, key and reason.
    """
    text, file, default_name = read_source(source)
    return loads_scenario(text, file=file, default_name=default_name, overrides=overrides)


def loads_scenario(text: str, *, file: str | None = None, default_name: str = "scenario",
                   overrides: Sequence[Override] = ()) -> Scenario:
    """Validate a scenario given as TOML text (see :func:`load_scenario`)."""
    data = parse_toml(text, file)
    if overrides:        # the file itself must be right, even where an override would replace a value
        parse_scenario(data, file=file, default_name=default_name)
    data = apply_overrides(data, overrides)
    try:
        return parse_scenario(data, file=file, default_name=default_name)
    except ScenarioError as exc:
        for ov in reversed(overrides):
            if exc.key and (exc.key == ov.key or exc.key.startswith((f"{ov.key}.", f"{ov.key}["))):
                raise ScenarioError(ov.origin, exc.key, exc.reason) from exc
        raise


def parse_scenario(data: Mapping[str, Any], *, file: str | None = None, default_name: str = "scenario") -> Scenario:
    """Validate a scenario given as a parsed table (see the module docstring for the schema)."""
    chk = _Checker(file)
    chk.keys(data, "", _TOP_KEYS)
    name = chk.string(data.get("name", default_name), "name")
    if not name.strip():
        raise ScenarioError(file, "name", "must not be empty")
    description = chk.string(data.get("description", ""), "description")
    duration_s = chk.number(data.get("duration_s", DEFAULT_DURATION_S), "duration_s", lo=0.0, lo_open=True,
                            hi=1e6)
    seed = chk.integer(data.get("seed", 0), "seed", lo=0)
    parameters = chk.parameters(data.get("parameters", {}))
    path_spec = chk.path(data["path"], parameters) if "path" in data else None
    commands = chk.commands(data.get("commands", {}), parameters, duration_s, seed, path_spec is not None)
    pushes = chk.pushes(data.get("pushes", []), data.get("pushes_random"), parameters, duration_s, seed)
    initial_pose = chk.pose(data["initial_pose"]) if "initial_pose" in data else None
    outputs = chk.outputs(data.get("outputs", {}))
    chk.log_rate(outputs, parameters)
    return Scenario(name=name, description=description, duration_s=duration_s, seed=seed, parameters=parameters,
                    commands=commands, path_spec=path_spec, pushes=pushes, initial_pose=initial_pose,
                    outputs=outputs, source=file)


def derived_seed(seed: int, stream: str) -> int:
    """A seed for one random stream (``"commands"``, ``"pushes"``) derived from the scenario seed."""
    return zlib.crc32(f"{seed}/{stream}".encode())


def _suggest(key: str, known: Iterable[str]) -> str:
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


def _type_name(value: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "an array",
            dict: "a table"}.get(type(value), type(value).__name__)


def _build_path(spec: Mapping[str, Any]) -> GivenPath:
    builder, _ = _PATH_TYPES[spec["type"]]
    kwargs = {k: v for k, v in spec.items() if k != "type"}
    if "start_pose" in kwargs:
        kwargs["start_pose"] = tuple(kwargs["start_pose"])
    return builder(**kwargs)


_CORE_PREFIX = re.compile(r"^([\w.\[\]]+) = ")


class _Checker:
    """Type and range checks that raise :class:`ScenarioError` with this file and the dotted key."""

    def __init__(self, file: str | None) -> None:
        self.file = file

    def fail(self, key: str | None, reason: str) -> ScenarioError:
        return ScenarioError(self.file, key or None, reason)

    # -- primitives ----------------------------------------------------------------------------
    def keys(self, table: Any, where: str, known: Sequence[str]) -> None:
        if not isinstance(table, Mapping):
            raise self.fail(where, f"must be a table, got {_type_name(table)}")
        for key in table:
            if key not in known:
                dotted = f"{where}.{key}" if where else key
                raise self.fail(dotted, f"unknown key '{key}'{_suggest(key, known)} (known: {', '.join(known)})")

    def string(self, value: Any, key: str) -> str:
        if not isinstance(value, str):
            raise self.fail(key, f"must be a string, got {_type_name(value)} {value!r}")
        return value

    def boolean(self, value: Any, key: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(key, f"must be true or false, got {_type_name(value)} {value!r}")
        return value

    def number(self, value: Any, key: str, *, lo: float = -math.inf, hi: float = math.inf,
               lo_open: bool = False, unit: str = "") -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, f"must be a number, got {_type_name(value)} {value!r}")
        try:
            value = float(value)
        except OverflowError:                         # a TOML integer beyond the float range
            raise self.fail(key, f"an integer of {len(str(abs(value)))} digits is out of range") from None
        if not math.isfinite(value):
            raise self.fail(key, f"must be a finite number, got {value!r}")
        u = f" {unit}" if unit else ""
        if value < lo or (lo_open and value == lo):
            raise self.fail(key, f"{value:g}{u} is out of range: must be {'>' if lo_open else '>='} {lo:g}{u}")
        if value > hi:
            raise self.fail(key, f"{value:g}{u} is out of range: must be <= {hi:g}{u}")
        return value

    def integer(self, value: Any, key: str, *, lo: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, f"must be an integer, got {_type_name(value)} {value!r}")
        if lo is not None and value < lo:
            raise self.fail(key, f"{value} is out of range: must be >= {lo}")
        return value

    def numbers(self, value: Any, key: str, *, length: int | None = None, min_length: int = 0) -> list[float]:
        if not isinstance(value, list):
            raise self.fail(key, f"must be an array of numbers, got {_type_name(value)} {value!r}")
        if length is not None and len(value) != length:
            raise self.fail(key, f"must have exactly {length} numbers, got {len(value)}")
        if len(value) < min_length:
            raise self.fail(key, f"must have at least {min_length} numbers, got {len(value)}")
        return [self.number(v, f"{key}[{i}]") for i, v in enumerate(value)]

    def interval(self, value: Any, key: str, *, lo: float = -math.inf, lo_open: bool = False) -> tuple[float, float]:
        a, b = self.numbers(value, key, length=2)
        self.number(a, f"{key}[0]", lo=lo, lo_open=lo_open)
        if b < a:
            raise self.fail(key, f"[{a:g}, {b:g}] is not an interval: the first value must be <= the second")
        return a, b

    def core(self, exc: MorphwalkError, default_key: str, prefix: str = "") -> ScenarioError:
        """Re-raise a core error with the key it names (``controller.q_w = ...``) or ``default_key``."""
        message = str(exc)
        match = _CORE_PREFIX.match(message)
        if match:
            return self.fail(prefix + match.group(1), message[match.end():])
        return self.fail(default_key, message)

    # -- sections ------------------------------------------------------------------------------
    def parameters(self, table: Any) -> Parameters:
        self.keys(table, "parameters", (*PARAMETER_SECTIONS, "preset"))
        base: dict[str, dict[str, Any]] = {}
        if "preset" in table:
            name = table["preset"]
            if not isinstance(name, str) or name not in PRESETS:
                raise self.fail("parameters.preset", f"unknown preset {name!r}; known: {', '.join(PRESETS)}")
            base = Parameters.preset_sections(name)
        sections = {}
        for name, cls in PARAMETER_SECTIONS.items():
            values = table.get(name, {})
            where = f"parameters.{name}"
            self.keys(values, where, tuple(f.name for f in dataclasses.fields(cls)))
            try:
                sections[name] = cls(**{**base.get(name, {}), **values})
            except ParameterError as exc:   # the core names the field: "controller.q_w = -1 is out of range"
                raise self.core(exc, where, "parameters.") from exc
        try:
            return Parameters(**sections)
        except ParameterError as exc:
            raise self.fail("parameters", str(exc)) from exc

    def _command(self, row: Any, where: str, command_filter: CommandFilter, given_path: bool) -> tuple[float, Command]:
        self.keys(row, where, _ENTRY_KEYS)
        if "time_s" not in row:
            raise self.fail(f"{where}.time_s", "missing: every entry needs a time_s")
        time_s = self.number(row["time_s"], f"{where}.time_s", lo=0.0, unit="s")
        for key in ("speed", "curvature", "omega", "yaw_rate", "lateral_speed"):
            if key in row:
                self.number(row[key], f"{where}.{key}")
        if "step" in row:
            self.boolean(row["step"], f"{where}.step")
        fields = {k: v for k, v in row.items() if k not in ("time_s", "omega")}
        if "omega" in row and "curvature" in row:
            raise self.fail(f"{where}.omega", "give either curvature or omega (κ = ω/v), not both")
        turning = [k for k in ("curvature", "omega", "yaw_rate") if k in row and row[k] != 0.0]
        if given_path and turning:
            bad = turning[0]
            raise self.fail(f"{where}.{bad}", "the [path] sets the curvature; with a given path a command only "
                            "sets the speed (remove this key)")
        try:
            if "omega" in row:
                speed = fields.pop("speed", 0.0)
                command = Command.from_twist(speed, row["omega"], **fields)
            else:
                command = Command(**fields)
            command_filter.validate(command)
        except CommandError as exc:
            key = "omega" if "omega" in row else "curvature"
            raise self.fail(f"{where}.{key}", str(exc)) from exc
        return time_s, command

    def commands(self, table: Any, parameters: Parameters, duration_s: float, seed: int,
                 given_path: bool) -> CommandSchedule:
        if not isinstance(table, Mapping):
            raise self.fail("commands", f"must be a table, got {_type_name(table)}")
        kind = self.string(table.get("type", "schedule"), "commands.type")
        command_filter = CommandFilter(parameters)
        if kind == "schedule":
            self.keys(table, "commands", ("type", "entries"))
            rows = table.get("entries", [])
            if not isinstance(rows, list):
                raise self.fail("commands.entries", f"must be an array of tables, got {_type_name(rows)}")
            entries = [self._command(row, f"commands.entries[{i}]", command_filter, given_path)
                       for i, row in enumerate(rows)]
            for i in range(1, len(entries)):
                if entries[i][0] < entries[i - 1][0]:
                    raise self.fail(f"commands.entries[{i}].time_s",
                                    f"{entries[i][0]:g} s is before the previous entry ({entries[i - 1][0]:g} s); "
                                    "times must not decrease")
            try:
                return CommandSchedule(entries)
            except CommandError as exc:  # pragma: no cover - checked above
                raise self.fail("commands.entries", str(exc)) from exc
        if kind == "random":
            self.keys(table, "commands", _RANDOM_COMMAND_KEYS)
            rseed = self.integer(table["seed"], "commands.seed", lo=0) if "seed" in table \
                else derived_seed(seed, "commands")
            interval = self.interval(table.get("interval_s", [1.0, 3.0]), "commands.interval_s", lo=0.0,
                                     lo_open=True)
            speed_range = self.interval(table.get("speed_range", [-0.1, 0.3]), "commands.speed_range")
            kappa_range = self.interval(table.get("curvature_range", [-2.0, 2.0]), "commands.curvature_range")
            start_s = self.number(table.get("start_s", 0.0), "commands.start_s", lo=0.0, unit="s")
            stop_at_s = self.number(table["stop_at_s"], "commands.stop_at_s", lo=0.0, unit="s") \
                if "stop_at_s" in table else None
            kmax = parameters.max_curvature_1_m
            if max(abs(kappa_range[0]), abs(kappa_range[1])) > kmax:
                raise self.fail("commands.curvature_range", f"[{kappa_range[0]:g}, {kappa_range[1]:g}] 1/m is out "
                                f"of range: |κ| must be <= {kmax:g} 1/m (see limits.curvature_margin and "
                                "robot.foot_distance_m)")
            if given_path and kappa_range != (0.0, 0.0):
                raise self.fail("commands.curvature_range", "the [path] sets the curvature; use [0, 0]")
            try:
                return CommandSchedule.random(rseed, duration_s=duration_s, interval_s=interval,
                                              speed_range=speed_range, curvature_range=kappa_range,
                                              start_s=start_s, stop_at_s=stop_at_s)
            except CommandError as exc:
                raise self.fail("commands", str(exc)) from exc
        raise self.fail("commands.type", f"unknown type '{kind}'{_suggest(kind, ('schedule', 'random'))} "
                        "(known: schedule, random)")

    def path(self, table: Any, parameters: Parameters) -> dict[str, Any]:
        if not isinstance(table, Mapping):
            raise self.fail("path", f"must be a table, got {_type_name(table)}")
        if "type" not in table:
            raise self.fail("path.type", f"missing: one of {', '.join(_PATH_TYPES)}")
        kind = self.string(table["type"], "path.type")
        if kind not in _PATH_TYPES:
            raise self.fail("path.type", f"unknown type '{kind}'{_suggest(kind, _PATH_TYPES)} "
                            f"(known: {', '.join(_PATH_TYPES)})")
        _, defaults = _PATH_TYPES[kind]
        self.keys(table, "path", ("type", *defaults))
        spec: dict[str, Any] = {"type": kind}
        for key, default in defaults.items():
            if key not in table and default is ...:
                raise self.fail(f"path.{key}", f"missing: a '{kind}' path needs {key}")
            value = table.get(key, default)
            where = f"path.{key}"
            if key == "start_pose":
                value = self.numbers(value, where, length=3)
            elif key == "points":
                if not isinstance(value, list) or len(value) < 2:
                    raise self.fail(where, "must be an array of at least two [x, y] points")
                value = [self.numbers(p, f"{where}[{i}]", length=2) for i, p in enumerate(value)]
            elif key in ("arc_length_m", "curvature_1_m"):
                value = self.numbers(value, where, min_length=2)
            elif key == "periods":
                value = self.integer(value, where, lo=1)
            elif key == "amplitude_1_m":
                value = self.number(value, where)
            elif key == "ramp_m" and kind == "polyline":
                value = self.number(value, where, lo=0.0, unit="m")
            else:
                value = self.number(value, where, lo=0.0, lo_open=True)
            spec[key] = value
        if kind == "figure-eight":
            if spec["lead_m"] <= spec["ramp_m"]:
                raise self.fail("path.lead_m", f"{spec['lead_m']:g} m is out of range: must be > path.ramp_m "
                                f"= {spec['ramp_m']:g} m")
            if spec["ramp_m"] >= math.pi * spec["radius_m"]:
                raise self.fail("path.ramp_m", f"{spec['ramp_m']:g} m is out of range: must be < π·radius_m")
        try:
            path = _build_path(spec)
        except ParameterError as exc:
            raise self.core(exc, "path") from exc  # the core's messages start with "path.<key> = "
        kmax = parameters.max_curvature_1_m
        worst = max(abs(k) for k in path.kappas)
        if worst > kmax:
            raise self.fail("path", f"the path's curvature reaches {worst:.3g} 1/m, beyond the largest admissible "
                            f"|κ| = {kmax:g} 1/m (1 - limits.curvature_margin)/robot.foot_distance_m; "
                            "make its turns wider")
        return spec

    def pushes(self, rows: Any, random_table: Any, parameters: Parameters, duration_s: float,
               seed: int) -> tuple[Push, ...]:
        if not isinstance(rows, list):
            raise self.fail("pushes", f"must be an array of tables ([[pushes]]), got {_type_name(rows)}")
        mass = parameters.robot.mass_kg
        out: list[Push] = []
        for i, row in enumerate(rows):
            where = f"pushes[{i}]"
            self.keys(row, where, _PUSH_KEYS)
            if "start_s" not in row:
                raise self.fail(f"{where}.start_s", "missing: every push needs a start time")
            start = self.number(row["start_s"], f"{where}.start_s", lo=0.0, unit="s")
            dur = self.number(row.get("duration_s", 0.1), f"{where}.duration_s", lo=0.0, lo_open=True, unit="s")
            if ("force_n" in row) == ("delta_v_m_s" in row):
                raise self.fail(where, "give exactly one of force_n [N] and delta_v_m_s [m/s]")
            if "direction_rad" in row and "direction_deg" in row:
                raise self.fail(f"{where}.direction_deg", "give either direction_rad or direction_deg, not both")
            if "direction_deg" in row:
                direction = math.radians(self.number(row["direction_deg"], f"{where}.direction_deg"))
            else:
                direction = self.number(row.get("direction_rad", 0.0), f"{where}.direction_rad")
            if "force_n" in row:
                force = self.number(row["force_n"], f"{where}.force_n", lo=0.0, unit="N")
                out.append(Push(start, dur, force, direction))
            else:
                dv = self.number(row["delta_v_m_s"], f"{where}.delta_v_m_s", unit="m/s")
                out.append(Push.from_velocity_change(start, dv, direction, mass, dur))
        if random_table is not None:
            self.keys(random_table, "pushes_random", _RANDOM_PUSH_KEYS)
            t = random_table
            rseed = self.integer(t["seed"], "pushes_random.seed", lo=0) if "seed" in t else derived_seed(seed, "pushes")
            every = self.number(t.get("every_s", 5.0), "pushes_random.every_s", lo=0.0, lo_open=True, unit="s")
            first = self.number(t.get("first_s", 5.0), "pushes_random.first_s", lo=0.0, unit="s")
            dv_range = self.interval(t.get("delta_v_range_m_s", [0.1, 0.3]), "pushes_random.delta_v_range_m_s",
                                     lo=0.0)
            dur = self.number(t.get("push_duration_s", 0.1), "pushes_random.push_duration_s", lo=0.0, lo_open=True,
                              unit="s")
            out += random_pushes(rseed, duration_s=duration_s, every_s=every, first_s=first,
                                 delta_v_range_m_s=dv_range, push_duration_s=dur, mass_kg=mass)
        out.sort(key=lambda p: p.start_s)
        return tuple(out)

    def pose(self, table: Any) -> tuple[float, float, float]:
        self.keys(table, "initial_pose", _POSE_KEYS)
        x, y, h = (self.number(table.get(k, 0.0), f"initial_pose.{k}") for k in _POSE_KEYS)
        return (x, y, h)

    def log_rate(self, outputs: Outputs, parameters: Parameters) -> None:
        """``outputs.log_rate_hz`` against the control rate and ``simulation.log_every``."""
        rate = outputs.log_rate_hz
        if rate is None:
            return
        sim = parameters.simulation
        control_rate = 1.0 / sim.dt_s
        if rate > control_rate * (1.0 + 1e-9):
            raise self.fail("outputs.log_rate_hz", f"{rate:g} Hz is out of range: must be <= the control rate "
                                                   f"1/simulation.dt_s = {control_rate:g} Hz")
        if sim.log_every != 1 and log_decimation(rate, sim.dt_s) != sim.log_every:
            raise self.fail("outputs.log_rate_hz",
                            f"{rate:g} Hz logs every {log_decimation(rate, sim.dt_s)} control steps, but "
                            f"parameters.simulation.log_every = {sim.log_every} says otherwise: set only one of them")

    def outputs(self, table: Any) -> Outputs:
        known = tuple(f.name for f in dataclasses.fields(Outputs))
        self.keys(table, "outputs", known)
        defaults = Outputs()
        values: dict[str, Any] = {}
        for key in known:
            if key not in table:
                continue
            value, where = table[key], f"outputs.{key}"
            default = getattr(defaults, key)
            if key == "log_rate_hz":
                values[key] = self.number(value, where, lo=0.0, lo_open=True)
            elif key == "stream" or isinstance(default, bool):
                values[key] = self.boolean(value, where)
            elif isinstance(default, int):
                values[key] = self.integer(value, where, lo=1)
            else:
                values[key] = self.number(value, where, lo=0.0, lo_open=True)
        return Outputs(**values)


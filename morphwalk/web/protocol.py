"""The live-view protocol: client messages validated by hand, and the state frames sent back.

Every message is one JSON object in a WebSocket text frame, with a ``type``. A client sends::

    {"type": "command", "speed": 0.2, "curvature": 0.5}     # absolute targets; also yaw_rate,
                                                            # lateral_speed, step (true/false/null)
    {"type": "stop"}                                        # stop and stand
    {"type": "push", "direction": "left", "delta_v_m_s": 0.2}   # or direction_rad; frame "robot"/"world"
    {"type": "reset"}                                       # back to the start pose
    {"type": "take_control"} / {"type": "release_control"}
    {"type": "ping", "id": 7}                               # answered by {"type": "pong", "id": 7}

The server answers a message it cannot accept with ``{"type": "error", "code": ..., "message": ...}``
and one whose numbers it had to clamp to the limits with ``{"type": "warning", "code": "clamped", ...}``;
a command whose yaw rate or lateral speed the joint limits of the command filter lower gets
``{"type": "warning", "code": "jointly-limited", ...}`` (see :func:`joint_limit_cuts`).
It never lets a message reach the simulator unchecked. The server sends ``hello`` (once, with the
limits, the joint limits and the robot's dimensions), ``state`` (at display rate, see :func:`state_frame`),
``control`` (who controls), ``notice`` (push, fall, reset) and ``pong``.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass, field
from typing import Any

from morphwalk.commands import Command, filter_step
from morphwalk.errors import MorphwalkError
from morphwalk.parameters import Parameters

PROTOCOL_VERSION = 1

#: Largest client message accepted [bytes of UTF-8]; larger ones get a ``too-large`` error.
MAX_MESSAGE_BYTES = 4096

#: Push directions by name, relative to the robot heading (``frame = "robot"``) [rad].
PUSH_DIRECTIONS_RAD = {"forward": 0.0, "left": 0.5 * math.pi, "backward": math.pi, "right": -0.5 * math.pi}

#: Fields allowed in each message type (besides ``type``).
MESSAGE_FIELDS: dict[str, tuple[str, ...]] = {
    "command": ("speed", "curvature", "yaw_rate", "lateral_speed", "step"),
    "stop": (),
    "push": ("direction", "direction_rad", "frame", "delta_v_m_s", "duration_s"),
    "reset": (),
    "take_control": (),
    "release_control": (),
    "ping": ("id",),
}


class ProtocolError(MorphwalkError, ValueError):
    """A client message that cannot be accepted.

    Attributes:
        code: Short machine-readable reason (``bad-json``, ``not-an-object``, ``unknown-type``,
            ``unknown-field``, ``bad-type``, ``not-finite``, ``too-large``, ...).
    """

    def __init__(self, code: str, message: str) -> None:
        super().__init__(message)
        self.code = code

    def to_message(self) -> dict[str, Any]:
        """The ``error`` message sent back to the client."""
        return {"type": "error", "code": self.code, "message": str(self)}


@dataclass(frozen=True)
class Limits:
    """Ranges of the numbers a client may send; larger magnitudes are clamped.

    Attributes:
        max_speed_m_s: ``|speed|`` bound [m/s].
        max_curvature_1_m: ``|curvature|`` bound [1/m] (the geometric bound of the parameters).
        max_yaw_rate_rad_s: ``|yaw_rate|`` bound [rad/s].
        max_lateral_speed_m_s: ``|lateral_speed|`` bound [m/s].
        max_push_delta_v_m_s: Largest velocity change of one push [m/s].
        min_push_delta_v_m_s: Smallest velocity change of one push [m/s] (smaller ones are raised to it:
            a push too weak to see must not cost a slot of the bounded number of active pushes).
        push_duration_range_s: ``(shortest, longest)`` push [s].
        default_push_delta_v_m_s: Velocity change of a push that gives none [m/s].
        default_push_duration_s: Duration of a push that gives none [s].
        joint_limits: The joint limits the command filter holds on the applied command, as plain data
            (:meth:`~morphwalk.parameters.CommandLimits.joint_limits`): each field may reach its bound
            alone, not all together (e.g. the whole lateral speed only at rest).
    """

    max_speed_m_s: float
    max_curvature_1_m: float
    max_yaw_rate_rad_s: float
    max_lateral_speed_m_s: float
    max_push_delta_v_m_s: float = 0.5
    min_push_delta_v_m_s: float = 0.02
    push_duration_range_s: tuple[float, float] = (0.02, 0.5)
    default_push_delta_v_m_s: float = 0.2
    default_push_duration_s: float = 0.1
    joint_limits: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)

    @classmethod
    def from_parameters(cls, parameters: Parameters) -> Limits:
        """The command limits of ``parameters``."""
        lim = parameters.limits
        return cls(max_speed_m_s=lim.max_speed_m_s, max_curvature_1_m=parameters.max_curvature_1_m,
                   max_yaw_rate_rad_s=lim.max_yaw_rate_rad_s, max_lateral_speed_m_s=lim.max_lateral_speed_m_s,
                   joint_limits=lim.joint_limits())

    def to_dict(self) -> dict[str, Any]:
        return {"max_speed_m_s": self.max_speed_m_s, "max_curvature_1_m": self.max_curvature_1_m,
                "max_yaw_rate_rad_s": self.max_yaw_rate_rad_s, "max_lateral_speed_m_s": self.max_lateral_speed_m_s,
                "max_push_delta_v_m_s": self.max_push_delta_v_m_s, "min_push_delta_v_m_s": self.min_push_delta_v_m_s,
                "default_push_delta_v_m_s": self.default_push_delta_v_m_s,
                "joint_limits": copy.deepcopy(self.joint_limits)}


@dataclass(frozen=True)
class PushRequest:
    """A push asked for by a client (applied now by the server).

    Attributes:
        direction_rad: Direction [rad] in ``frame``.
        frame: ``"robot"`` (relative to the robot heading, 0 = forward) or ``"world"``.
        delta_v_m_s: Velocity change of the COM [m/s].
        duration_s: Duration of the force [s].
    """

    direction_rad: float
    frame: str
    delta_v_m_s: float
    duration_s: float


@dataclass(frozen=True)
class ClientMessage:
    """A validated client message.

    Attributes:
        kind: The message ``type``.
        command: For ``command`` (and ``stop``): the :class:`Command` to follow.
        push: For ``push``: what to apply.
        ping_id: For ``ping``: the id to echo.
        clamped: Fields whose values were clamped to the limits, as ``{field: (sent, used)}``.
    """

    kind: str
    command: Command | None = None
    push: PushRequest | None = None
    ping_id: int | str | None = None
    clamped: dict[str, tuple[float, float]] = field(default_factory=dict)

    def warning(self) -> dict[str, Any] | None:
        """The ``warning`` message about clamped values, or ``None`` if nothing was clamped."""
        if not self.clamped:
            return None
        parts = [f"{name} = {sent:g} clamped to {used:g}" for name, (sent, used) in self.clamped.items()]
        return {"type": "warning", "code": "clamped", "message": "; ".join(parts),
                "fields": {name: used for name, (_, used) in self.clamped.items()}}


#: Smallest cut [same unit as the field] the joint limits must make to be reported (rounding is not a cut).
JOINT_CUT_TOLERANCE = 1e-9


def settled_command(command: Command, parameters: Parameters, delta_w_m: float = 0.0
                    ) -> tuple[float, float, float, float]:
    """The applied ``(speed, curvature, yaw_rate, lateral_speed)`` the command filter settles on for ``command``.

    :func:`~morphwalk.commands.filter_step` with unbounded rates, i.e. the bounds of
    :meth:`~morphwalk.commands.CommandFilter.update` once the rate limits have caught up: speed bound;
    turn rate ``|κ v| <= ω_max`` and the geometric bound ``|κ| max(|Δw|, l) <= 1 − margin``; the
    heading-rate joint limit on the yaw rate (:func:`~morphwalk.commands.yaw_rate_bounds`) and the
    lateral ellipsoid on the lateral speed (:func:`~morphwalk.commands.lateral_speed_bound`).

    Args:
        command: The target (its fields already within their own bounds, as :func:`parse_message` leaves them).
        parameters: The run's parameters.
        delta_w_m: Lateral offset Δw of the COM from the reference [m] (only the geometric bound on κ uses it).

    Returns:
        Speed [m/s], curvature [1/m], yaw rate [rad/s], lateral speed [m/s].
    """
    lim, inf = parameters.limits, math.inf
    return filter_step(0.0, 0.0, 0.0, 0.0, command.speed, command.curvature, command.yaw_rate,
                       command.lateral_speed, delta_w_m, max_speed=lim.max_speed_m_s,
                       max_turn_rate=lim.max_turn_rate_rad_s, max_yaw_rate=lim.max_yaw_rate_rad_s,
                       max_lateral_speed=lim.max_lateral_speed_m_s, curvature_margin=lim.curvature_margin,
                       foot_distance=parameters.robot.foot_distance_m, dv=inf, dk=inf, dyaw=inf, dlat=inf)


def joint_limit_cuts(command: Command, parameters: Parameters, delta_w_m: float = 0.0
                     ) -> dict[str, tuple[float, float]]:
    """Fields the joint limits lower below their own bounds: ``{field: (requested, applied)}``.

    Only ``yaw_rate`` (heading rate ``|κ v + yaw_rate| <= ω_max``) and ``lateral_speed`` (the
    ellipsoid) can be cut; a field is listed when its settled value (:func:`settled_command`) is
    smaller in magnitude than the one requested, by more than :data:`JOINT_CUT_TOLERANCE`.

    Args:
        command: The target, within the per-field bounds (see :func:`parse_message`).
        parameters: The run's parameters.
        delta_w_m: Lateral offset Δw [m] (see :func:`settled_command`).
    """
    _, _, yaw_rate, lateral = settled_command(command, parameters, delta_w_m)
    cuts: dict[str, tuple[float, float]] = {}
    for name, applied in (("yaw_rate", yaw_rate), ("lateral_speed", lateral)):
        requested = getattr(command, name)
        if abs(requested) - abs(applied) > JOINT_CUT_TOLERANCE:
            cuts[name] = (requested, applied)
    return cuts


#: Which joint limit (a key of :meth:`~morphwalk.parameters.CommandLimits.joint_limits`) lowers each field.
JOINT_LIMIT_OF_FIELD = {"yaw_rate": "heading_rate", "lateral_speed": "lateral_ellipsoid"}


def joint_limit_warning(cuts: dict[str, tuple[float, float]]) -> dict[str, Any] | None:
    """The ``jointly-limited`` warning for :func:`joint_limit_cuts`, or ``None`` if nothing was cut.

    ``fields`` holds the applied values, ``requested`` the values asked for and ``limits`` the joint
    limit that lowered each field (a key of ``hello.limits.joint_limits``).
    """
    if not cuts:
        return None
    parts = [f"{name} = {sent:g} lowered to {used:.4g} by the joint limit {JOINT_LIMIT_OF_FIELD[name]}"
             for name, (sent, used) in cuts.items()]
    return {"type": "warning", "code": "jointly-limited", "message": "; ".join(parts),
            "fields": {name: used for name, (_, used) in cuts.items()},
            "requested": {name: sent for name, (sent, _) in cuts.items()},
            "limits": {name: JOINT_LIMIT_OF_FIELD[name] for name in cuts}}


def _reject_constant(name: str) -> Any:
    raise ProtocolError("not-finite", f"{name} is not a finite number; send finite numbers only")


def _number(data: dict[str, Any], name: str, default: float) -> float:
    value = data.get(name, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProtocolError("bad-type", f"{name} must be a number, got {type(value).__name__} {_short(value)}")
    try:
        value = float(value)
    except OverflowError:                       # an integer too large for a float
        value = math.inf if value > 0 else -math.inf
    if math.isnan(value):
        raise ProtocolError("not-finite", f"{name} must be a finite number, got NaN")
    return value + 0.0                          # -0.0 -> 0.0


def _clamp(name: str, value: float, lo: float, hi: float, clamped: dict[str, tuple[float, float]]) -> float:
    used = min(max(value, lo), hi)
    if used != value:
        clamped[name] = (value, used)
    return used


def _short(value: Any, limit: int = 40) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def parse_message(text: str | bytes, limits: Limits) -> ClientMessage:
    """Validate one client message.

    Args:
        text: The frame's payload (``bytes`` are refused: the protocol is text).
        limits: Ranges for clamping.

    Returns:
        The validated :class:`ClientMessage` (out-of-range numbers already clamped).

    Raises:
        ProtocolError: Binary payload, too large, not JSON, not an object, unknown ``type`` or
            field, wrong types, NaN or infinity where no clamp makes sense.
    """
    if isinstance(text, (bytes, bytearray)):
        raise ProtocolError("binary", "binary frames are not accepted; send JSON text")
    if not isinstance(text, str):
        raise ProtocolError("bad-json", f"expected JSON text, got {type(text).__name__}")
    size = len(text.encode("utf-8", errors="replace"))
    if size > MAX_MESSAGE_BYTES:
        raise ProtocolError("too-large", f"message of {size} bytes is too large: at most {MAX_MESSAGE_BYTES} bytes")
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except ProtocolError:
        raise
    except (ValueError, RecursionError) as exc:
        raise ProtocolError("bad-json", f"not valid JSON: {str(exc).splitlines()[0][:120]}") from None
    if not isinstance(data, dict):
        raise ProtocolError("not-an-object", f"a message must be a JSON object with a type, got {type(data).__name__}")
    kind = data.get("type")
    if not isinstance(kind, str) or kind not in MESSAGE_FIELDS:
        raise ProtocolError("unknown-type", f"unknown message type {_short(kind)}; known: {', '.join(MESSAGE_FIELDS)}")
    known = MESSAGE_FIELDS[kind]
    unknown = sorted(str(k) for k in data if k != "type" and k not in known)
    if unknown:
        listing = ", ".join(k if len(k) <= 24 else k[:21] + "..." for k in unknown[:5])
        raise ProtocolError("unknown-field", f"unknown field(s) in '{kind}': {listing}; known: "
                            f"{', '.join(known) or 'none'}")
    if kind == "command":
        return _parse_command(data, limits)
    if kind == "stop":
        return ClientMessage("stop", command=Command.stop())
    if kind == "push":
        return _parse_push(data, limits)
    if kind == "ping":
        ping_id = data.get("id")
        if ping_id is not None and (isinstance(ping_id, bool) or not isinstance(ping_id, (int, str))
                                    or (isinstance(ping_id, str) and len(ping_id) > 64)
                                    or (isinstance(ping_id, int) and abs(ping_id) > 2 ** 53)):
            raise ProtocolError("bad-type", "ping id must be an integer or a short string")
        return ClientMessage("ping", ping_id=ping_id)
    return ClientMessage(kind)


def _parse_command(data: dict[str, Any], limits: Limits) -> ClientMessage:
    clamped: dict[str, tuple[float, float]] = {}
    bounds = {"speed": limits.max_speed_m_s, "curvature": limits.max_curvature_1_m,
              "yaw_rate": limits.max_yaw_rate_rad_s, "lateral_speed": limits.max_lateral_speed_m_s}
    values = {}
    for name, bound in bounds.items():
        values[name] = _clamp(name, _number(data, name, 0.0), -bound, bound, clamped)
    step = data.get("step")
    if step is not None and not isinstance(step, bool):
        raise ProtocolError("bad-type", f"step must be true, false or null, got {_short(step)}")
    return ClientMessage("command", command=Command(step=step, **values), clamped=clamped)


def _parse_push(data: dict[str, Any], limits: Limits) -> ClientMessage:
    clamped: dict[str, tuple[float, float]] = {}
    frame = data.get("frame", "robot")
    if frame not in ("robot", "world"):
        raise ProtocolError("bad-value", f"frame must be 'robot' or 'world', got {_short(frame)}")
    if "direction" in data and "direction_rad" in data:
        raise ProtocolError("bad-value", "give either direction (a name) or direction_rad, not both")
    if "direction_rad" in data:
        direction = _number(data, "direction_rad", 0.0)
        if not math.isfinite(direction):
            raise ProtocolError("not-finite", "direction_rad must be a finite number")
        direction = math.remainder(direction, 2.0 * math.pi)
    else:
        name = data.get("direction", "forward")
        if not isinstance(name, str) or name not in PUSH_DIRECTIONS_RAD:
            raise ProtocolError("bad-value", f"direction must be one of {', '.join(PUSH_DIRECTIONS_RAD)}, "
                                f"got {_short(name)}")
        direction = PUSH_DIRECTIONS_RAD[name]
    dv = _number(data, "delta_v_m_s", limits.default_push_delta_v_m_s)
    if dv <= 0.0:
        raise ProtocolError("bad-value", "delta_v_m_s must be > 0 m/s for a push")
    dv = _clamp("delta_v_m_s", dv, limits.min_push_delta_v_m_s, limits.max_push_delta_v_m_s, clamped)
    lo, hi = limits.push_duration_range_s
    duration = _clamp("duration_s", _number(data, "duration_s", limits.default_push_duration_s), lo, hi, clamped)
    return ClientMessage("push", push=PushRequest(direction, frame, dv, duration), clamped=clamped)


# -- server -> client --------------------------------------------------------------------------------


def _r(value: float, digits: int = 5) -> float | None:
    """A float rounded for the wire (``None`` for NaN or infinity, which JSON cannot carry)."""
    return round(value, digits) if math.isfinite(value) else None


def _pt(p: tuple[float, float]) -> list[float | None]:
    return [_r(p[0]), _r(p[1])]


def dumps(message: dict[str, Any]) -> str:
    """A server message as compact JSON (never NaN: those are ``null`` already)."""
    return json.dumps(message, separators=(",", ":"), allow_nan=False)


def path_ahead(simulator: Any, horizon_s: float = 1.0, samples: int = 25, min_length_m: float = 0.3) -> list[list]:
    """Points of the reference path ahead of the robot, in ΣW.

    With a given path: the path from the referential point on, over ``max(v·horizon, min_length)``.
    Otherwise the current applied command (speed, curvature, yaw rate, side speed) integrated
    ``horizon_s`` ahead (at least ``min_length_m`` along the current curvature, so the heading shows).

    Args:
        simulator: The :class:`~morphwalk.simulator.Simulator`.
        horizon_s: Look-ahead time [s].
        samples: Number of points.
        min_length_m: Shortest drawn length [m].
    """
    v, kappa, yaw_rate, lateral = simulator.applied
    path = simulator.path
    if getattr(path, "is_given", False):
        length = max(abs(v) * horizon_s, min_length_m)
        sign = -1.0 if v < 0 else 1.0
        out = []
        for i in range(samples):
            s = min(max(path.s + sign * length * i / (samples - 1), 0.0), path.length_m)
            x, y, _, _ = path.pose_at(s)
            out.append([_r(x), _r(y)])
        return out
    if simulator.mode == "standing":
        x, y, h = simulator.stand_x, simulator.stand_y, simulator.stand_heading
    else:
        x, y, h = path.x, path.y, path.heading
    out = [[_r(x), _r(y)]]
    speed = abs(v) + abs(lateral)
    if speed * horizon_s < min_length_m:        # slow: draw the curvature over min_length_m
        dt = min_length_m / (samples - 1)
        v_step, lat_step, yaw_step = math.copysign(1.0, v) if v else 1.0, 0.0, 0.0
    else:
        dt = horizon_s / (samples - 1)
        v_step, lat_step, yaw_step = v, lateral, yaw_rate
    for _ in range(samples - 1):
        h += (kappa * v_step + yaw_step) * dt
        x += (v_step * math.cos(h) - lat_step * math.sin(h)) * dt
        y += (v_step * math.sin(h) + lat_step * math.cos(h)) * dt
        out.append([_r(x), _r(y)])
    return out


def robot_heading(simulator: Any) -> float:
    """Heading of the robot [rad]: the mean yaw of its two feet."""
    left, right = simulator.feet.left, simulator.feet.right
    return math.atan2(math.sin(left.yaw) + math.sin(right.yaw), math.cos(left.yaw) + math.cos(right.yaw))


def state_frame(simulator: Any, *, steps: int, footprints: int = 40, extra: dict[str, Any] | None = None
                ) -> dict[str, Any]:
    """The ``state`` message: what the page draws, read from the simulator's public state.

    Args:
        simulator: The :class:`~morphwalk.simulator.Simulator`.
        steps: Touch-downs so far.
        footprints: How many recent footprints to include.
        extra: More fields (session statistics, control) merged in.
    """
    sim = simulator
    fc = sim.feet
    feet = {}
    for foot in (fc.left, fc.right):
        feet[foot.side] = {"x": _r(foot.x), "y": _r(foot.y), "yaw": _r(foot.yaw), "z": _r(foot.z),
                           "contact": fc.in_contact(foot), "sole": [_pt(p) for p in fc.sole(foot)]}
    raw = sim.raw
    v_d, kappa_applied, yaw_applied, lateral_applied = sim.applied
    if sim.mode == "standing":
        ref = (sim.stand_x, sim.stand_y, sim.stand_heading)
    else:
        ref = (sim.path.x, sim.path.y, sim.path.heading)
    h = ref[2]
    achieved = sim.com_vx * math.cos(h) + sim.com_vy * math.sin(h)     # COM velocity along the path [m/s]
    frame: dict[str, Any] = {
        "type": "state",
        "time_s": _r(sim.time_s, 4),
        "mode": "fallen" if sim.fell else sim.mode,
        "fell": sim.fell,
        "fall_reason": sim.fall_reason,
        "com": [_r(sim.com_x), _r(sim.com_y)],
        "com_velocity": [_r(sim.com_vx), _r(sim.com_vy)],
        "zmp": _pt(sim.zmp),
        "zmp_desired": _pt(sim.zmp_desired),
        "heading_rad": _r(robot_heading(sim)),
        "reference": [_r(ref[0]), _r(ref[1]), _r(ref[2])],
        "feet": feet,
        "phase": {0: "double", 1: "left", 2: "right"}.get(fc.phase, str(fc.phase)),
        "support_polygon": [_pt(p) for p in sim.support_polygon()],
        "footprints": [[_r(f.time_s, 3), f.side, _r(f.x), _r(f.y), _r(f.yaw)] for f in sim.footprints[-footprints:]],
        "path_ahead": path_ahead(sim),
        "commanded": {"speed": raw.speed, "curvature": raw.curvature, "yaw_rate": raw.yaw_rate,
                      "lateral_speed": raw.lateral_speed, "step": raw.step},
        "applied": {"speed": _r(v_d), "curvature": _r(kappa_applied), "yaw_rate": _r(yaw_applied),
                    "lateral_speed": _r(lateral_applied)},
        "achieved": {"speed": _r(achieved)},
        "reference_curvature": _r(sim.kappa),
        "push_force": _pt(sim.push_force),
        "steps": steps,
    }
    if extra:
        frame.update(extra)
    return frame

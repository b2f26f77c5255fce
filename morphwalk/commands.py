"""First-person motion commands, schedules, and the limits applied before they reach the controller.

A :class:`Command` holds the desired speed along the path ``v_u^d`` [m/s] and the curvature κ [1/m]
(paper §II-C), plus what the paper cannot express (docs/spec-notes.md §6, §10): a yaw rate for turning on the spot
and a lateral speed for side-steps. Commands may change abruptly at any time;
:class:`CommandFilter` rate-limits them (docs/spec-notes.md §6–§7) so the controller stays smooth.
"""

from __future__ import annotations

import bisect
import math
import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from morphwalk.errors import CommandError
from morphwalk.parameters import CommandLimits, Parameters

#: Below this speed [m/s] a (v, ω) twist is a turn on the spot.
TWIST_SPEED_EPS = 1e-3


@dataclass(frozen=True)
class Command:
    """A motion command.

    Attributes:
        speed: Desired speed along the path ``v_u^d`` [m/s] (negative walks backward).
        curvature: Path curvature κ [1/m] (> 0 turns left).
        yaw_rate: Turning on the spot [rad/s]: turns the reference heading (added to κ·v).
        lateral_speed: Side-step speed [m/s] (> 0 to the left).
        step: ``True`` steps even with zero speed (stepping in place), ``False`` stands,
            ``None`` (default) walks whenever some motion is commanded.
    """

    speed: float = 0.0
    curvature: float = 0.0
    yaw_rate: float = 0.0
    lateral_speed: float = 0.0
    step: bool | None = None

    def __post_init__(self) -> None:
        for name in ("speed", "curvature", "yaw_rate", "lateral_speed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise CommandError(f"command.{name} = {value!r} must be a number")
            if not math.isfinite(value):
                raise CommandError(f"command.{name} = {value!r} must be finite")
            object.__setattr__(self, name, float(value))
        if self.step is not None and not isinstance(self.step, bool):
            raise CommandError(f"command.step = {self.step!r} must be true, false or absent")

    @classmethod
    def stop(cls) -> Command:
        """Stop and stand."""
        return cls(step=False)

    @classmethod
    def from_twist(cls, v: float, omega: float, **kwargs: Any) -> Command:
        """From the familiar ``(v, ω)``: ``κ = ω/v``; at ``v ≈ 0`` a turn on the spot at ``ω``."""
        if abs(v) < TWIST_SPEED_EPS:
            return cls(speed=v, yaw_rate=omega, **kwargs)
        return cls(speed=v, curvature=omega / v, **kwargs)

    @property
    def wants_to_walk(self) -> bool:
        """Whether this command asks for stepping."""
        if self.step is not None:
            return self.step
        return self.speed != 0.0 or self.yaw_rate != 0.0 or self.lateral_speed != 0.0

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"speed": self.speed, "curvature": self.curvature}
        if self.yaw_rate:
            out["yaw_rate"] = self.yaw_rate
        if self.lateral_speed:
            out["lateral_speed"] = self.lateral_speed
        if self.step is not None:
            out["step"] = self.step
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Command:
        known = {"speed", "curvature", "yaw_rate", "lateral_speed", "step"}
        unknown = set(data) - known
        if unknown:
            raise CommandError(f"unknown command field(s) {sorted(unknown)}; known: {sorted(known)}")
        return cls(**data)


CommandSource = Callable[[float, Any], Command]


class CommandSchedule:
    """Piecewise-constant commands: ``[(time_s, Command), ...]``; callable as ``schedule(t)``."""

    def __init__(self, entries: Sequence[tuple[float, Command]]) -> None:
        if not entries:
            entries = [(0.0, Command())]
        times: list[float] = []
        commands: list[Command] = []
        for i, entry in enumerate(entries):
            try:
                t, cmd = entry
            except (TypeError, ValueError) as exc:
                raise CommandError(f"schedule entry {i} must be (time_s, Command), got {entry!r}") from exc
            if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t) or t < 0:
                raise CommandError(f"schedule entry {i}: time {t!r} must be a finite number >= 0 s")
            if not isinstance(cmd, Command):
                raise CommandError(f"schedule entry {i}: {cmd!r} is not a Command")
            if times and t < times[-1]:
                raise CommandError(f"schedule entry {i}: time {t:g} s is before the previous entry "
                                   f"({times[-1]:g} s); times must not decrease")
            times.append(float(t))
            commands.append(cmd)
        if times[0] > 0.0:
            times.insert(0, 0.0)
            commands.insert(0, Command())
        self.times_s = times
        self.commands = commands

    def __call__(self, time_s: float, observation: Any = None) -> Command:
        return self.commands[bisect.bisect_right(self.times_s, time_s) - 1]

    def __len__(self) -> int:
        return len(self.times_s)

    def __repr__(self) -> str:
        return f"CommandSchedule({len(self)} entries, last at {self.times_s[-1]:g} s)"

    def to_list(self) -> list[dict[str, Any]]:
        return [{"time_s": t, **c.to_dict()} for t, c in zip(self.times_s, self.commands, strict=False)]

    @classmethod
    def from_list(cls, rows: Sequence[dict[str, Any]]) -> CommandSchedule:
        entries = []
        for i, row in enumerate(rows):
            row = dict(row)
            if "time_s" not in row:
                raise CommandError(f"schedule entry {i} has no time_s")
            t = row.pop("time_s")
            entries.append((t, Command.from_dict(row)))
        return cls(entries)

    @classmethod
    def random(cls, seed: int, *, duration_s: float, interval_s: tuple[float, float] = (1.0, 3.0),
               speed_range: tuple[float, float] = (-0.1, 0.3), curvature_range: tuple[float, float] = (-2.0, 2.0),
               start_s: float = 0.0, stop_at_s: float | None = None) -> CommandSchedule:
        """Random speed/curvature commands changed every ``interval_s`` seconds (Simulation A).

        With ``stop_at_s`` the robot is told to stop at that time.
        """
        rng = random.Random(seed)
        entries: list[tuple[float, Command]] = []
        if start_s > 0:
            entries.append((0.0, Command(step=True)))
        t = start_s
        end = duration_s if stop_at_s is None else stop_at_s
        while t < end:
            entries.append((t, Command(speed=rng.uniform(*speed_range), curvature=rng.uniform(*curvature_range))))
            t += rng.uniform(*interval_s)
        if stop_at_s is not None:
            entries.append((stop_at_s, Command.stop()))
        return cls(entries)


#: Weight of the heading rate in the joint lateral limit (:func:`lateral_speed_bound`).
TURN_WEIGHT = CommandLimits.TURN_WEIGHT


def lateral_speed_bound(speed: float, turn_rate: float, *, max_speed: float, max_lateral_speed: float,
                        max_turn_rate: float) -> float:
    """Largest |lateral speed| [m/s] allowed with ``speed`` [m/s] and the heading rate ``κ v + yaw_rate`` [rad/s].

    The joint limit is the ellipsoid ``(v/v_max)² + (v_w/v_w,max)² + (ω/ω_max)² <= 1`` solved for
    ``v_w``: a forward step and a side-step share the reach of the swing leg and the time of one swing,
    so at full speed no side-step is left and at rest the whole ``v_w,max``; turning takes its share
    the same way (measured: ``docs/sidestep.md``).
    """
    ratio = speed / max_speed
    turn = turn_rate / max_turn_rate
    rest = 1.0 - ratio * ratio - TURN_WEIGHT * turn * turn
    return max_lateral_speed * math.sqrt(rest) if rest > 0.0 else 0.0


def yaw_rate_bounds(turn_rate: float, *, max_turn_rate: float, max_yaw_rate: float) -> tuple[float, float]:
    """Range ``(lo, hi)`` [rad/s] of the yaw rate with the path already turning at ``κ v`` [rad/s].

    The heading of the reference turns at ``κ v + yaw_rate``; the joint limit keeps that total within
    ``±max_turn_rate`` (and the yaw rate within ``±max_yaw_rate``). Since ``|κ v| <= max_turn_rate``
    the range always holds 0.
    """
    lo = -max_turn_rate - turn_rate
    hi = max_turn_rate - turn_rate
    lo = 0.0 if lo > 0.0 else (lo if lo > -max_yaw_rate else -max_yaw_rate)   # 0 stays in against rounding
    hi = 0.0 if hi < 0.0 else (hi if hi < max_yaw_rate else max_yaw_rate)
    return lo, hi


def _approach(current: float, target: float, max_step: float) -> float:
    if target > current + max_step:
        return current + max_step
    if target < current - max_step:
        return current - max_step
    return target


#: Speed, as a fraction of ``max_speed``, above which the heading-rate bound shrinks (:func:`turn_rate_bound`).
TURN_KNEE = CommandLimits.TURN_KNEE
#: Heading-rate bound at full speed, as a fraction of ``max_turn_rate`` (:func:`turn_rate_bound`).
FULL_SPEED_TURN = CommandLimits.FULL_SPEED_TURN


def turn_rate_bound(speed: float, *, max_speed: float, max_turn_rate: float) -> float:
    """Largest heading rate ``|κ v + yaw_rate|`` [rad/s] allowed at ``speed`` [m/s].

    ``max_turn_rate`` up to ``TURN_KNEE · max_speed``, then falling linearly to
    ``FULL_SPEED_TURN · max_turn_rate`` at ``max_speed``: near full speed a gait disturbed by a
    change of command does not recover while it also turns fast (``docs/sidestep.md``, "Changing commands").
    """
    knee = TURN_KNEE * max_speed
    a = abs(speed)
    if a <= knee:
        return max_turn_rate
    a = a if a < max_speed else max_speed
    return max_turn_rate * (1.0 - (1.0 - FULL_SPEED_TURN) * (a - knee) / (max_speed - knee))


def target_heading_rate(speed: float, curvature: float, yaw_rate: float, *, max_speed: float,
                        max_turn_rate: float, max_yaw_rate: float) -> float:
    """Heading rate ``κ v + yaw_rate`` [rad/s] of the target once it is inside the turn-rate bounds."""
    bound = turn_rate_bound(speed, max_speed=max_speed, max_turn_rate=max_turn_rate)
    if abs(curvature * speed) > bound:
        curvature = math.copysign(bound / abs(speed), curvature)
    lo, hi = yaw_rate_bounds(curvature * speed, max_turn_rate=bound, max_yaw_rate=max_yaw_rate)
    return curvature * speed + (hi if yaw_rate > hi else (lo if yaw_rate < lo else yaw_rate))


def heading_rate_cap(speed: float, kappa: float, yaw_rate: float, cap: float) -> tuple[float, float]:
    """κ [1/m] and yaw rate [rad/s] cut toward 0 so that ``|κ v + yaw_rate| <= cap`` [rad/s].

    The field adding to the excess is cut: κ when ``κ v`` has the sign of the heading rate (to 0 at
    most; if the yaw rate alone is beyond the cap, it is cut to the cap too), else the yaw rate (which
    then has the heading rate's sign and stays on it).
    """
    turn = kappa * speed + yaw_rate
    if abs(turn) <= cap:
        return kappa, yaw_rate
    bound = math.copysign(cap, turn)
    if kappa * speed * turn > 0.0:
        kv = bound - yaw_rate
        if kv * kappa * speed > 0.0:
            return kv / speed, yaw_rate
        return 0.0, bound
    return kappa, bound - kappa * speed


def ellipsoid_room(first: float, second: float) -> float:
    """``√(1 − a² − b²)`` (0 when negative): what the joint lateral ellipsoid leaves to its third field, as
    a fraction of that field's bound, with the other two at the fractions ``first`` and ``second``."""
    rest = 1.0 - first * first - second * second
    return math.sqrt(rest) if rest > 0.0 else 0.0


def sidestep_ending(lateral_now: float, lateral_target: float) -> bool:
    """Whether the applied side-step ``lateral_now`` [m/s] is being cut back: its target ``lateral_target``
    [m/s] (already inside the joint limits) is smaller in magnitude, or has the other sign.

    While it is, the speed may not grow (:func:`filter_step`): a side-step's sway is wider than walking's,
    and a speed that rose while the side-step wound down made the gait fall at full speed
    (``docs/sidestep.md``, "Changing commands").
    """
    if lateral_now == 0.0:
        return False
    return abs(lateral_target) < abs(lateral_now) or (lateral_target < 0.0) != (lateral_now < 0.0)


def filter_step(speed_now: float, curvature_now: float, yaw_now: float, lateral_now: float, speed: float,
                curvature: float, yaw_rate: float, lateral_speed: float, delta_w: float, *, max_speed: float,
                max_turn_rate: float, max_yaw_rate: float, max_lateral_speed: float, curvature_margin: float,
                foot_distance: float, dv: float, dk: float, dyaw: float, dlat: float
                ) -> tuple[float, float, float, float]:
    """One control step of the command filter (docs/spec-notes.md §6–§7): the applied command moved
    toward the targets. The one rule of :class:`CommandFilter` and of the compiled engine.

    Speed: bound, then acceleration; while a side-step is applied, it may not grow beyond what the
    lateral ellipsoid leaves with the applied lateral speed and heading rate (the side-step gives way
    first, at its own rate), and not at all while the side-step is being cut back
    (:func:`sidestep_ending`). Curvature: rate, then the turn rate ``|κ v| <= ω(v)``
    (:func:`turn_rate_bound`) and the geometric bound ``|κ| max(|Δw|, l) <= 1 − margin``. Yaw rate: the
    heading-rate joint limit ``|κ v + yaw| <= ω(v)`` (:func:`yaw_rate_bounds`) on target and applied
    value. Heading rate: never beyond both the applied one and the target's (:func:`heading_rate_cap`;
    a large κ left from walking slowly must not turn the robot fast as it speeds up), and while a
    side-step is applied not beyond what the ellipsoid leaves. Lateral speed: inside the ellipsoid of
    :func:`lateral_speed_bound`, with the target speed and the target's own heading rate
    (:func:`target_heading_rate`; so a side-step gives way as soon as more speed or turn is asked for,
    at its own acceleration limit), then with the applied values.
    ``docs/sidestep.md`` ("Changing commands") measures why each rule is there.

    Args:
        speed_now, curvature_now, yaw_now, lateral_now: Applied command [m/s, 1/m, rad/s, m/s].
        speed, curvature, yaw_rate, lateral_speed: Targets [m/s, 1/m, rad/s, m/s].
        delta_w: Lateral offset Δw of the path from the COM [m].
        max_speed, max_turn_rate, max_yaw_rate, max_lateral_speed: Bounds [m/s, rad/s, rad/s, m/s].
        curvature_margin: Margin of the geometric bound on ``1 + κΔw``.
        foot_distance: Nominal distance l between the feet [m].
        dv, dk, dyaw, dlat: Largest change per step of each field [m/s, 1/m, rad/s, m/s].

    Returns:
        The applied speed [m/s], curvature [1/m], yaw rate [rad/s] and lateral speed [m/s].
    """
    turn_before = curvature_now * speed_now + yaw_now
    speed = max_speed if speed > max_speed else (-max_speed if speed < -max_speed else speed)
    if lateral_speed != 0.0:                   # (a bound, >= 0, leaves 0 as it is)
        lmax = lateral_speed_bound(speed, target_heading_rate(speed, curvature, yaw_rate, max_speed=max_speed,
                                                              max_turn_rate=max_turn_rate, max_yaw_rate=max_yaw_rate),
                                   max_speed=max_speed, max_lateral_speed=max_lateral_speed,
                                   max_turn_rate=max_turn_rate)
        lateral_speed = lmax if lateral_speed > lmax else (-lmax if lateral_speed < -lmax else lateral_speed)
    speed_before = speed_now
    speed_now = _approach(speed_now, speed, dv)
    sidestep = lateral_now != 0.0
    if sidestep:
        room = max_speed * ellipsoid_room(lateral_now / max_lateral_speed,
                                          math.sqrt(TURN_WEIGHT) * turn_before / max_turn_rate)
        room = 0.0 if sidestep_ending(lateral_now, lateral_speed) else room
        room = room if room > abs(speed_before) else abs(speed_before)
        if abs(speed_now) > room:
            speed_now = math.copysign(room, speed_now)
    kappa = _approach(curvature_now, curvature, dk)
    v_abs = abs(speed_now)
    bound = turn_rate_bound(speed_now, max_speed=max_speed, max_turn_rate=max_turn_rate)
    if v_abs * abs(kappa) > bound:
        kappa = math.copysign(bound / v_abs, kappa)
    kgeo = (1.0 - curvature_margin) / max(abs(delta_w), foot_distance)
    if abs(kappa) > kgeo:
        kappa = math.copysign(kgeo, kappa)
    ylo, yhi = yaw_rate_bounds(kappa * speed_now, max_turn_rate=bound, max_yaw_rate=max_yaw_rate)
    yaw_rate = yhi if yaw_rate > yhi else (ylo if yaw_rate < ylo else yaw_rate)
    yaw_now = _approach(yaw_now, yaw_rate, dyaw)
    yaw_now = yhi if yaw_now > yhi else (ylo if yaw_now < ylo else yaw_now)
    turn_target = target_heading_rate(speed, curvature, yaw_rate, max_speed=max_speed, max_turn_rate=max_turn_rate,
                                      max_yaw_rate=max_yaw_rate)
    cap = max(abs(turn_before), abs(turn_target))
    if sidestep:
        room = max_turn_rate / math.sqrt(TURN_WEIGHT) * ellipsoid_room(lateral_now / max_lateral_speed,
                                                                       speed_now / max_speed)
        room = room if room > abs(turn_before) else abs(turn_before)
        cap = cap if cap < room else room
    kappa, yaw_now = heading_rate_cap(speed_now, kappa, yaw_now, cap)
    lat_now = _approach(lateral_now, lateral_speed, dlat)
    if lat_now != 0.0:
        lmax = lateral_speed_bound(speed_now, kappa * speed_now + yaw_now, max_speed=max_speed,
                                   max_lateral_speed=max_lateral_speed, max_turn_rate=max_turn_rate)
        lat_now = lmax if lat_now > lmax else (-lmax if lat_now < -lmax else lat_now)
    return speed_now, kappa, yaw_now, lat_now


class CommandFilter:
    """Rate and magnitude limits between the raw command and the controller (docs/spec-notes.md §6–§7).

    Applied: speed bound and acceleration limit; curvature rate limit, the turn-rate limit
    ``|κ v| <= ω_max`` and the geometric bound ``|κ| max(|Δw|, l) <= 1 − margin``; yaw rate bound and
    acceleration; lateral speed bound and acceleration. Two joint limits (``docs/sidestep.md``) hold
    on the applied values: the heading turns at most at ω_max, ``|κ v + yaw_rate| <= ω_max``
    (:func:`yaw_rate_bounds`), and the lateral speed lies in the ellipse
    ``(v/v_max)² + (v_w/v_w,max)² + (ω/ω_max)² <= 1`` with ω = κ v + yaw_rate
    (:func:`lateral_speed_bound`). Each joint limit clips the
    target and then the applied value, so it holds at every control step; with no yaw rate and no
    lateral speed commanded they change nothing.
    """

    def __init__(self, parameters: Parameters) -> None:
        self.parameters = parameters
        lim = parameters.limits
        dt = parameters.simulation.dt_s
        self._dv = lim.max_acceleration_m_s2 * dt
        self._dk = lim.max_curvature_rate_1_m_s * dt
        self._dyaw = lim.max_yaw_acceleration_rad_s2 * dt
        self._dlat = lim.max_lateral_acceleration_m_s2 * dt
        self.speed = 0.0
        self.curvature = 0.0
        self.yaw_rate = 0.0
        self.lateral_speed = 0.0

    def validate(self, command: Command) -> None:
        """Refuse a command the geometry cannot accept (|κ| l >= 1 − margin)."""
        kmax = self.parameters.max_curvature_1_m
        if abs(command.curvature) > kmax:
            lim = self.parameters.limits
            raise CommandError(
                f"command curvature κ = {command.curvature:g} 1/m is out of range: |κ| must be <= "
                f"(1 - limits.curvature_margin)/robot.foot_distance_m = (1 - {lim.curvature_margin:g})/"
                f"{self.parameters.robot.foot_distance_m:g} = {kmax:g} 1/m, or 1 + κΔw would reach 0")

    def reset(self) -> None:
        """All applied commands to zero (the robot stands)."""
        self.speed = self.curvature = self.yaw_rate = self.lateral_speed = 0.0

    def update(self, speed: float, curvature: float, yaw_rate: float, lateral_speed: float,
               delta_w: float) -> tuple[float, float, float, float]:
        """Move the applied command one control step toward the targets; returns the applied values."""
        lim = self.parameters.limits
        self.speed, self.curvature, self.yaw_rate, self.lateral_speed = filter_step(
            self.speed, self.curvature, self.yaw_rate, self.lateral_speed, speed, curvature, yaw_rate,
            lateral_speed, delta_w, max_speed=lim.max_speed_m_s, max_turn_rate=lim.max_turn_rate_rad_s,
            max_yaw_rate=lim.max_yaw_rate_rad_s, max_lateral_speed=lim.max_lateral_speed_m_s,
            curvature_margin=lim.curvature_margin, foot_distance=self.parameters.robot.foot_distance_m,
            dv=self._dv, dk=self._dk, dyaw=self._dyaw, dlat=self._dlat)
        return self.speed, self.curvature, self.yaw_rate, self.lateral_speed

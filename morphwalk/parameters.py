"""Parameters of the controller, the robot, the command limits and the simulation.

All are frozen dataclasses validated when built: a bad value raises :class:`ParameterError` whose
message names the parameter, the value and the valid range. Defaults follow docs/spec-notes.md §8 (the paper's
robot "mighty"); values the paper leaves open were chosen by evaluation (see ``docs/parameters.md``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

from morphwalk.errors import ParameterError

INF = math.inf


def _p(default: Any, lo: float = -INF, hi: float = INF, *, lo_open: bool = False, hi_open: bool = False,
       unit: str = "", doc: str = "") -> Any:
    """A dataclass field with a valid range ``[lo, hi]`` (or open ends) and a unit."""
    return field(default=default, metadata={"lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open,
                                            "unit": unit, "doc": doc})


def _range_text(meta: dict[str, Any]) -> str:
    lo, hi = meta["lo"], meta["hi"]
    left = "(" if meta["lo_open"] else "["
    right = ")" if meta["hi_open"] else "]"
    lo_s = "-inf" if lo == -INF else f"{lo:g}"
    hi_s = "inf" if hi == INF else f"{hi:g}"
    if lo != -INF and hi == INF:
        return f"> {lo_s}" if meta["lo_open"] else f">= {lo_s}"
    if hi != INF and lo == -INF:
        return f"< {hi_s}" if meta["hi_open"] else f"<= {hi_s}"
    return f"in {left}{lo_s}, {hi_s}{right}"


def _out_of_range(value: float, meta: dict[str, Any]) -> str | None:
    """Why ``value`` is outside the range of a field's metadata (``"0.5 m is out of range: must be > 0.1 m"``,
    the unit included), or None when it is inside."""
    too_low = value < meta["lo"] or (meta["lo_open"] and value == meta["lo"])
    too_high = value > meta["hi"] or (meta["hi_open"] and value == meta["hi"])
    if not (too_low or too_high):
        return None
    unit = f" {meta['unit']}" if meta["unit"] else ""
    return f"{value:g}{unit} is out of range: must be {_range_text(meta)}{unit}"


class _Validated:
    """Mixin: check every field against its metadata range in ``__post_init__``."""

    section: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            name = f"{self.section}.{f.name}"
            default = f.default
            if isinstance(default, bool):
                if not isinstance(value, bool):
                    raise ParameterError(f"{name} = {value!r} must be true or false")
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f"{name} = {value!r} must be a number")
            try:
                float(value)
            except OverflowError:                     # an int beyond the float range
                raise ParameterError(f"{name} = an integer of {len(str(abs(value)))} digits is out of range: must "
                                     f"be {_range_text(f.metadata)}") from None
            if isinstance(default, int) and not isinstance(value, int):
                if float(value).is_integer():
                    object.__setattr__(self, f.name, int(value))
                    value = int(value)
                else:
                    raise ParameterError(f"{name} = {value!r} must be a whole number")
            if isinstance(default, float) and isinstance(value, int):
                object.__setattr__(self, f.name, float(value))
                value = float(value)
            if math.isnan(value):
                raise ParameterError(f"{name} = nan is not a number; valid range {_range_text(f.metadata)}")
            meta = f.metadata
            if not meta:
                continue
            reason = _out_of_range(value, meta)
            if reason is not None:
                raise ParameterError(f"{name} = {reason}")
        self._check()

    def _check(self) -> None:
        """Cross-field checks (override)."""


@dataclass(frozen=True)
class ControllerParameters(_Validated):
    """Gains of the dynamics-morphing COM controller, eqs. (22)(26)(28)(29)."""

    section: ClassVar[str] = "controller"
    com_height_m: float = _p(0.26, 0.01, 10.0, unit="m", doc="COM height z")
    gravity_m_s2: float = _p(9.80665, 0.0, 100.0, lo_open=True, unit="m/s^2", doc="gravity g")
    q_u: float = _p(0.5, 0.0, 100.0, doc="longitudinal pole ratio q_u (0: pure velocity follower)")
    q_w: float = _p(1.5, 0.0, 100.0, lo_open=True, doc="lateral pole ratio q_w; sets the step period")
    k: float = _p(1.0, 0.0, 50.0, lo_open=True, doc="sharpness k of the nonlinear term gamma(d)")
    dbar_m: float = _p(0.05, 0.0, 1.0, lo_open=True, unit="m", doc="ZMP swing amplitude d-bar")

    @property
    def zeta(self) -> float:
        """ζ = sqrt(g/z) [1/s]."""
        return math.sqrt(self.gravity_m_s2 / self.com_height_m)

    @property
    def lateral_period_s(self) -> float:
        """Period of the lateral limit cycle 2π/(ζ√q_w) [s] (two steps)."""
        return 2.0 * math.pi / (self.zeta * math.sqrt(self.q_w))

    @property
    def limit_cycle_amplitude_m(self) -> float:
        """Lateral COM sway amplitude on the limit cycle, d̄/(q_w+1) [m] (eq. 8)."""
        return self.dbar_m / (self.q_w + 1.0)


@dataclass(frozen=True)
class RobotParameters(_Validated):
    """Body of the point-mass biped: mass, soles, nominal foot distance, swing and reach limits."""

    section: ClassVar[str] = "robot"
    mass_kg: float = _p(6.0, 0.0, 1000.0, lo_open=True, unit="kg", doc="total mass (pushes)")
    sole_length_m: float = _p(0.10, 0.0, 1.0, lo_open=True, unit="m")
    sole_width_m: float = _p(0.072, 0.0, 1.0, lo_open=True, unit="m")
    foot_distance_m: float = _p(0.10, 0.0, 1.0, lo_open=True, unit="m",
                                doc="nominal distance l between the feet centres")
    max_lift_height_m: float = _p(0.02, 0.0, 0.5, unit="m", doc="h_max of eq. (36)")
    contact_tolerance_m: float = _p(0.001, 0.0, 0.05, unit="m", doc="a foot higher than this is lifted")
    max_step_forward_m: float = _p(0.16, 0.0, 2.0, lo_open=True, unit="m", doc="reach ahead of the support foot")
    max_step_backward_m: float = _p(0.16, 0.0, 2.0, lo_open=True, unit="m", doc="reach behind the support foot")
    min_step_width_m: float = _p(0.08, 0.0, 2.0, lo_open=True, unit="m",
                                 doc="least lateral distance to the support foot")
    max_step_width_m: float = _p(0.24, 0.0, 2.0, lo_open=True, unit="m",
                                 doc="largest lateral distance to the support foot")
    max_step_yaw_rad: float = _p(0.45, 0.0, math.pi / 2, lo_open=True, unit="rad", doc="largest yaw between the feet")
    max_foot_speed_m_s: float = _p(1.0, 0.0, 100.0, lo_open=True, unit="m/s",
                                   doc="horizontal speed bound of the kicking foot")
    max_foot_yaw_rate_rad_s: float = _p(6.0, 0.0, 1000.0, lo_open=True, unit="rad/s",
                                        doc="yaw rate bound of the kicking foot")
    max_swing_s: float = _p(0.6, 0.0, 10.0, lo_open=True, unit="s",
                            doc="longest swing: the swing progress is at least the time since lift-off over this "
                                "(about 1.4x the nominal 0.34 s), so a swing always ends even when the ZMP phase is "
                                "undefined")

    def _check(self) -> None:
        if self.min_step_width_m < self.sole_width_m:
            raise ParameterError(
                f"robot.min_step_width_m = {self.min_step_width_m:g} m is out of range: must be >= "
                f"robot.sole_width_m = {self.sole_width_m:g} m, or the soles would overlap")
        if self.max_step_width_m < self.min_step_width_m:
            raise ParameterError(
                f"robot.max_step_width_m = {self.max_step_width_m:g} m is out of range: must be >= "
                f"robot.min_step_width_m = {self.min_step_width_m:g} m")
        if not self.min_step_width_m <= self.foot_distance_m <= self.max_step_width_m:
            raise ParameterError(
                f"robot.foot_distance_m = {self.foot_distance_m:g} m is out of range: must be in "
                f"[robot.min_step_width_m, robot.max_step_width_m] = [{self.min_step_width_m:g}, "
                f"{self.max_step_width_m:g}] m")


@dataclass(frozen=True)
class CommandLimits(_Validated):
    """Limits on the commands reaching the controller (docs/spec-notes.md §6–§7)."""

    section: ClassVar[str] = "limits"
    max_speed_m_s: float = _p(0.30, 0.0, 5.0, lo_open=True, unit="m/s", doc="|v_u^d| bound")
    max_acceleration_m_s2: float = _p(0.5, 0.0, 100.0, lo_open=True, unit="m/s^2", doc="rate limit of v_u^d")
    max_curvature_rate_1_m_s: float = _p(4.0, 0.0, 1000.0, lo_open=True, unit="1/(m s)", doc="rate limit of κ")
    max_turn_rate_rad_s: float = _p(0.8, 0.0, 20.0, lo_open=True, unit="rad/s",
                                    doc="bound of |κ v + yaw_rate| up to 5/6 max_speed, 1/4 of it at max_speed "
                                        "(turn_rate_bound)")
    curvature_margin: float = _p(0.2, 0.0, 1.0, lo_open=True, hi_open=True,
                                 doc="keep |κ|·max(|Δw|, l) <= 1 - margin")
    max_yaw_rate_rad_s: float = _p(0.6, 0.0, 20.0, lo_open=True, unit="rad/s",
                                   doc="turning on the spot; jointly |κv + yaw_rate| <= max_turn_rate")
    max_yaw_acceleration_rad_s2: float = _p(2.0, 0.0, 1000.0, lo_open=True, unit="rad/s^2")
    max_lateral_speed_m_s: float = _p(0.1, 0.0, 5.0, lo_open=True, unit="m/s",
                                      doc="side-step speed bound at rest; jointly (v/max_speed)² + (v_w/this)² + "
                                          "((κv + yaw_rate)/max_turn_rate)² <= 1 (docs/sidestep.md)")
    max_lateral_acceleration_m_s2: float = _p(0.1, 0.0, 100.0, lo_open=True, unit="m/s^2",
                                              doc="rate limit of the lateral speed (0.5 fell on abrupt "
                                                  "changes: docs/sidestep.md)")

    #: Weight of the heading rate in the joint lateral-speed limit (see :meth:`joint_limits`).
    TURN_WEIGHT: ClassVar[float] = 1.0
    #: Above this fraction of ``max_speed`` the heading-rate bound shrinks linearly ...
    TURN_KNEE: ClassVar[float] = 5.0 / 6.0
    #: ... to this fraction of ``max_turn_rate`` at ``max_speed`` (``docs/sidestep.md``, "Changing commands").
    FULL_SPEED_TURN: ClassVar[float] = 0.25

    def turn_rate_bound(self, speed_m_s: float) -> float:
        """Largest heading rate ``|κ v + yaw_rate|`` [rad/s] at ``speed_m_s``
        (:func:`morphwalk.commands.turn_rate_bound`)."""
        from morphwalk.commands import turn_rate_bound
        return turn_rate_bound(speed_m_s, max_speed=self.max_speed_m_s, max_turn_rate=self.max_turn_rate_rad_s)

    def joint_limits(self) -> dict[str, Any]:
        """The joint limits the command filter holds on the applied commands, as plain data.

        ``heading_rate``: ``|κ v + yaw_rate| <=`` :meth:`turn_rate_bound` (``max_turn_rate`` up to
        ``knee · max_speed``, ``full_speed_turn · max_turn_rate`` at ``max_speed``); ``lateral_ellipsoid``:
        ``(v/max_speed)² + (v_w/max_lateral_speed)² + turn_weight ((κ v + yaw_rate)/max_turn_rate)² <= 1``,
        held by lowering the lateral speed (``docs/sidestep.md``).
        """
        return {
            "heading_rate": {
                "expression": "abs(curvature*speed + yaw_rate) <= max_turn_rate * (1 - (1 - full_speed_turn)"
                              " * max(0, min(abs(speed), max_speed) - knee*max_speed) / (max_speed - knee*max_speed))",
                "max_turn_rate_rad_s": self.max_turn_rate_rad_s, "max_speed_m_s": self.max_speed_m_s,
                "knee": self.TURN_KNEE, "full_speed_turn": self.FULL_SPEED_TURN,
                "at_max_speed_rad_s": self.turn_rate_bound(self.max_speed_m_s)},
            "lateral_ellipsoid": {
                "expression": "(speed/max_speed)^2 + (lateral_speed/max_lateral_speed)^2 "
                              "+ turn_weight*((curvature*speed + yaw_rate)/max_turn_rate)^2 <= 1",
                "max_speed_m_s": self.max_speed_m_s, "max_lateral_speed_m_s": self.max_lateral_speed_m_s,
                "max_turn_rate_rad_s": self.max_turn_rate_rad_s, "turn_weight": self.TURN_WEIGHT,
                "reduces": "lateral_speed"},
        }


@dataclass(frozen=True)
class SimulationParameters(_Validated):
    """Integration, start/stop logic, fall detection and logging."""

    section: ClassVar[str] = "simulation"
    dt_s: float = _p(0.001, 0.0, 0.02, lo_open=True, unit="s", doc="control period")
    log_every: int = _p(1, 1, 100000, doc="log one sample every this many control steps")
    constrain_zmp: bool = _p(True, doc="clamp the ZMP to the support region (false: ideal LIPM)")
    start_zmp_shift_m: float = _p(-0.005, -0.05, 0.05, unit="m",
                                  doc="lateral ZMP shift (w) held briefly when walking starts, to leave the rest point")
    start_zmp_shift_duration_s: float = _p(0.05, 0.0, 1.0, unit="s")
    stop_speed_threshold_m_s: float = _p(0.05, 0.0, 10.0, lo_open=True, unit="m/s",
                                         doc="|v_u| below which a stop may switch to standing")
    fall_capture_margin_m: float = _p(0.06, 0.0, 10.0, lo_open=True, unit="m",
                                      doc="capture point this far outside the support region ...")
    fall_time_s: float = _p(0.4, 0.0, 10.0, lo_open=True, unit="s", doc="... for this long is a fall")
    fall_com_distance_m: float = _p(0.3, 0.0, 10.0, lo_open=True, unit="m",
                                    doc="COM this far from the support region is a fall at once")
    stepping_reflex: bool = _p(True, doc="stepping reflex (beyond the paper): step towards the capture point when "
                                          "it leaves the support region (see docs/spec-notes.md)")
    reflex_margin_m: float = _p(0.005, 0.0, 1.0, unit="m",
                                doc="capture point this far outside the (planned) support region triggers the reflex")
    reflex_swing_s: float = _p(0.15, 0.0, 10.0, lo_open=True, unit="s",
                               doc="swing time floor of a reflex step: its progress is at least the time since "
                                   "lift-off over this")
    standing_steps: bool = _p(True, doc="beyond the paper: a standing robot pushed beyond what its ankles can hold "
                                         "steps (reflex steps), then stands again (see docs/spec-notes.md)")
    stand_alignment_m: float = _p(0.03, 0.0, 1.0, lo_open=True, unit="m",
                                  doc="after steps from standing, stand again once the feet are abreast within "
                                      "this along the stance heading")


#: Named starting points for the parameters (``Parameters.preset``; ``preset = "paper"`` in a scenario's
#: ``[parameters]``): dotted keys and their values over the defaults. ``paper`` is the controller of the
#: paper alone: no stepping reflex, and a standing robot never steps (docs/pushmap.md).
PRESETS: dict[str, dict[str, Any]] = {
    "default": {},
    "paper": {"simulation.stepping_reflex": False, "simulation.standing_steps": False},
}

_SECTIONS = {"controller": ControllerParameters, "robot": RobotParameters, "limits": CommandLimits,
             "simulation": SimulationParameters}


@dataclass(frozen=True)
class Parameters:
    """All parameters of a run, grouped by role."""

    controller: ControllerParameters = field(default_factory=ControllerParameters)
    robot: RobotParameters = field(default_factory=RobotParameters)
    limits: CommandLimits = field(default_factory=CommandLimits)
    simulation: SimulationParameters = field(default_factory=SimulationParameters)

    def __post_init__(self) -> None:
        for name, cls in _SECTIONS.items():
            if not isinstance(getattr(self, name), cls):
                raise ParameterError(f"Parameters.{name} must be a {cls.__name__}")
        ctrl, robot = self.controller, self.robot
        period = ctrl.lateral_period_s
        vw_reach = (robot.max_step_width_m - robot.foot_distance_m) / period
        vw_swing = 4.0 * (ctrl.dbar_m - 0.5 * (robot.foot_distance_m - robot.sole_width_m)) / period
        vw_max = self.limits.max_lateral_speed_m_s
        if vw_max > min(vw_reach, vw_swing):
            raise ParameterError(
                f"limits.max_lateral_speed_m_s = {vw_max:g} m/s is out of range: must be <= both "
                f"(robot.max_step_width_m - robot.foot_distance_m)/T = {vw_reach:.4g} m/s (the wide stance "
                f"l + |v_w| T of a side-step fits the reach box) and 4(controller.dbar_m - (robot.foot_distance_m "
                f"- robot.sole_width_m)/2)/T = {vw_swing:.4g} m/s (the ZMP swing still reaches the soles), with "
                f"T = {period:.4g} s the lateral period 2π/(ζ√q_w) set by controller.com_height_m, "
                f"controller.gravity_m_s2 and controller.q_w (docs/sidestep.md)")
        margin = self.limits.curvature_margin
        if self.max_curvature_1_m <= 0.0:  # pragma: no cover - guarded by the ranges above
            raise ParameterError(f"limits.curvature_margin = {margin:g} leaves no admissible curvature")

    @property
    def max_curvature_1_m(self) -> float:
        """Largest admissible |κ| [1/m]: |κ|·l <= 1 - margin (docs/spec-notes.md §7)."""
        return (1.0 - self.limits.curvature_margin) / self.robot.foot_distance_m

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Nested plain dict ``{section: {field: value}}``."""
        return {name: {f.name: getattr(getattr(self, name), f.name)
                       for f in dataclasses.fields(getattr(self, name))} for name in _SECTIONS}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Parameters:
        """Build from a nested dict; unknown sections or fields raise :class:`ParameterError`."""
        if not isinstance(data, dict):
            raise ParameterError(f"parameters must be a table of sections, got {type(data).__name__}")
        sections: dict[str, Any] = {}
        for name, values in data.items():
            if name not in _SECTIONS:
                raise ParameterError(f"unknown parameter section '{name}'; known: {', '.join(_SECTIONS)}")
            if not isinstance(values, dict):
                raise ParameterError(f"parameter section '{name}' must be a table")
            sec_cls = _SECTIONS[name]
            known = {f.name for f in dataclasses.fields(sec_cls)}
            for key in values:
                if key not in known:
                    raise ParameterError(f"unknown parameter '{name}.{key}'; known: {', '.join(sorted(known))}")
            sections[name] = sec_cls(**values)
        return cls(**sections)

    @staticmethod
    def preset_sections(name: str) -> dict[str, dict[str, Any]]:
        """The values a named preset (:data:`PRESETS`) sets, as ``{section: {field: value}}``.

        Raises:
            ParameterError: An unknown name.
        """
        if not isinstance(name, str) or name not in PRESETS:
            raise ParameterError(f"unknown parameter preset {name!r}; known: {', '.join(PRESETS)}")
        out: dict[str, dict[str, Any]] = {}
        for dotted, value in PRESETS[name].items():
            section, _, key = dotted.partition(".")
            out.setdefault(section, {})[key] = value
        return out

    @classmethod
    def preset(cls, name: str) -> Parameters:
        """The parameters of a named preset (:data:`PRESETS`: ``"default"``, ``"paper"``).

        Raises:
            ParameterError: An unknown name.
        """
        return cls.from_dict(cls.preset_sections(name))

    def with_overrides(self, overrides: dict[str, Any]) -> Parameters:
        """A copy with dotted keys replaced, e.g. ``{"controller.q_w": 1.2}``."""
        data = self.to_dict()
        for dotted, value in overrides.items():
            section, _, key = dotted.partition(".")
            if section not in data or not key:
                raise ParameterError(f"unknown parameter '{dotted}'; use section.field with a section in "
                                     f"{', '.join(_SECTIONS)}")
            if key not in data[section]:
                raise ParameterError(f"unknown parameter '{dotted}'; known in '{section}': "
                                     f"{', '.join(sorted(data[section]))}")
            data[section][key] = value
        return Parameters.from_dict(data)

    @staticmethod
    def describe() -> dict[str, list[dict[str, Any]]]:
        """Every field with its default, unit, range and doc (for docs and the CLI)."""
        out: dict[str, list[dict[str, Any]]] = {}
        for name, cls in _SECTIONS.items():
            rows = []
            for f in dataclasses.fields(cls):
                meta = f.metadata
                rows.append({"name": f"{name}.{f.name}", "default": f.default, "unit": meta.get("unit", ""),
                             "range": ("true or false" if isinstance(f.default, bool)
                                       else _range_text(meta) if "lo" in meta else ""),
                             "doc": meta.get("doc", "")})
            out[name] = rows
        return out

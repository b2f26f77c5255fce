"""External horizontal pushes on the COM (paper §IV, Simulation B)."""

from __future__ import annotations

import math
import random
from dataclasses import asdict, dataclass
from typing import Any

from morphwalk.errors import ParameterError


def _finite(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"push.{name} = {value!r} must be a finite number")
    return float(value)


@dataclass(frozen=True)
class Push:
    """A constant horizontal force on the COM.

    Attributes:
        start_s: Start time [s].
        duration_s: Duration [s] (> 0).
        force_n: Magnitude [N] (>= 0).
        direction_rad: Direction in the world frame [rad], 0 = +x, π/2 = +y.
    """

    start_s: float
    duration_s: float
    force_n: float
    direction_rad: float

    def __post_init__(self) -> None:
        for name in ("start_s", "duration_s", "force_n", "direction_rad"):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        if self.start_s < 0.0:
            raise ParameterError(f"push.start_s = {self.start_s:g} s is out of range: must be >= 0 s")
        if self.duration_s <= 0.0:
            raise ParameterError(f"push.duration_s = {self.duration_s:g} s is out of range: must be > 0 s")
        if self.force_n < 0.0:
            raise ParameterError(f"push.force_n = {self.force_n:g} N is out of range: must be >= 0 N "
                                 f"(use direction_rad for the direction)")

    @classmethod
    def from_velocity_change(cls, start_s: float, delta_v_m_s: float, direction_rad: float, mass_kg: float,
                             duration_s: float = 0.1) -> Push:
        """A push that changes the COM velocity by ``delta_v_m_s`` [m/s] (impulse J = m Δv)."""
        _finite("delta_v_m_s", delta_v_m_s)
        if _finite("mass_kg", mass_kg) <= 0.0:
            raise ParameterError(f"mass_kg = {mass_kg:g} kg is out of range: must be > 0 kg")
        if _finite("duration_s", duration_s) <= 0.0:
            raise ParameterError(f"push.duration_s = {duration_s:g} s is out of range: must be > 0 s")
        return cls(start_s, duration_s, mass_kg * abs(delta_v_m_s) / duration_s,
                   direction_rad + (math.pi if delta_v_m_s < 0 else 0.0))

    @property
    def impulse_n_s(self) -> float:
        """Impulse J = F·T [N s]."""
        return self.force_n * self.duration_s

    @property
    def end_s(self) -> float:
        """End time [s]."""
        return self.start_s + self.duration_s

    def velocity_change(self, mass_kg: float) -> float:
        """Δv = J/m [m/s] for a robot of mass ``mass_kg``."""
        return self.impulse_n_s / mass_kg

    def force_in_world(self) -> tuple[float, float]:
        """Force vector [N] in the world frame."""
        return self.force_n * math.cos(self.direction_rad), self.force_n * math.sin(self.direction_rad)

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


def random_pushes(seed: int, *, duration_s: float, every_s: float = 5.0, first_s: float = 5.0,
                  delta_v_range_m_s: tuple[float, float] = (0.1, 0.3), push_duration_s: float = 0.1,
                  mass_kg: float = 6.0) -> list[Push]:
    """Pushes of random direction and magnitude every ``every_s`` seconds (Simulation B)."""
    rng = random.Random(seed)
    pushes = []
    t = first_s
    while t + push_duration_s < duration_s:
        dv = rng.uniform(*delta_v_range_m_s)
        direction = rng.uniform(-math.pi, math.pi)
        pushes.append(Push.from_velocity_change(t, dv, direction, mass_kg, push_duration_s))
        t += every_s
    return pushes

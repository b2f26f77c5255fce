"""Foot-level stabilisation of a position-controlled robot: ZMP distribution and ankle admittance.

The COM-level stabiliser (:mod:`morphwalk.body.stabilizer`: state blend, bias, lead, DCM feedback
onto the COM command) decides where the COM should go. Where the ZMP actually goes is decided at
the feet: a position servo in the ankle holds its angle, and the centre of pressure under the sole
is whatever the rest of the body makes it. Following Kajita et al. 2010 ("Biped walking
stabilization based on linear inverted pendulum tracking") and Caron et al. 2019 ("Stair climbing
stabilization of the HRP-4 humanoid robot using whole-body admittance control"), this module

1. **distributes the desired ZMP** over the feet (:func:`distribute_zmp`): in single support the
   foot's centre of pressure is the ZMP; in double support the ZMP is projected on the segment
   between the sole centres, ``α`` (left share) is where it falls, and each foot keeps the
   perpendicular offset;
2. **ankle admittance (damping control)** (:class:`AnkleAdmittance`): the ankle torque error of a
   loaded foot, ``τ = F (cop_desired − cop_measured)`` about the foot's pitch and roll axes, drives
   the ankle angle offsets, ``δ̇ = τ / D − δ / T_leak`` with ``D = kp · T_response``. Pressing the
   toes down (a pitch rotation about the foot's +y axis) moves the centre of pressure forward;
   lowering the +y edge (a negative roll) moves it to the left. The offsets are added to the
   ankle servo targets of the IK, clipped to ``max_offset_rad``; an unloaded foot's offsets decay.

Only the foot force sensors (force and centre of pressure per foot) and the encoders are used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from morphwalk.errors import ParameterError


@dataclass(frozen=True)
class AnkleAdmittanceGains:
    """Gains of the ankle admittance.

    Attributes:
        response_s: Time constant of the centre-of-pressure loop in [s] (``D = kp · response_s``;
            0 turns the admittance off).
        leak_s: Time constant with which the offsets return to zero in [s].
        max_offset_rad: Largest ankle offset in [rad].
    """

    response_s: float = 0.0  # [s] (off: see docs/robots.md)
    leak_s: float = 0.5  # [s]
    max_offset_rad: float = 0.15  # [rad]

    def __post_init__(self) -> None:
        for name, low, high in (("response_s", 0.0, 10.0), ("leak_s", 1e-3, 100.0), ("max_offset_rad", 0.0, 1.0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
                raise ParameterError(f"ankle.{name} = {value!r} is out of range: must be in [{low:g}, {high:g}]")


def distribute_zmp(zmp: tuple[float, float], left_center: tuple[float, float], right_center: tuple[float, float],
                   left_support: bool, right_support: bool
                   ) -> tuple[float, tuple[float, float], tuple[float, float]]:
    """Split a desired ZMP (x, y) [m] over the feet.

    Args:
        zmp: Desired ZMP in the world in [m].
        left_center: Left sole centre (x, y) in [m].
        right_center: Right sole centre (x, y) in [m].
        left_support: Whether the left foot supports.
        right_support: Whether the right foot supports.

    Returns:
        ``(alpha, left_cop, right_cop)``: the left foot's share of the weight (0..1) and the desired
        centres of pressure (x, y) in [m].
    """
    if left_support and not right_support:
        return 1.0, zmp, zmp
    if right_support and not left_support:
        return 0.0, zmp, zmp
    ex, ey = left_center[0] - right_center[0], left_center[1] - right_center[1]
    length2 = ex * ex + ey * ey
    if length2 <= 1e-12:
        return 0.5, zmp, zmp
    alpha = ((zmp[0] - right_center[0]) * ex + (zmp[1] - right_center[1]) * ey) / length2
    alpha = min(1.0, max(0.0, alpha))
    on_x, on_y = right_center[0] + alpha * ex, right_center[1] + alpha * ey
    dx, dy = zmp[0] - on_x, zmp[1] - on_y
    return alpha, (left_center[0] + dx, left_center[1] + dy), (right_center[0] + dx, right_center[1] + dy)


def cop_error_in_foot(desired: tuple[float, float], measured: tuple[float, float], yaw: float) -> tuple[float, float]:
    """``desired − measured`` centre of pressure in the foot's heading frame (forward, left) in [m]."""
    dx, dy = desired[0] - measured[0], desired[1] - measured[1]
    c, s = math.cos(yaw), math.sin(yaw)
    return c * dx + s * dy, -s * dx + c * dy


class AnkleAdmittance:
    """Ankle pitch and roll offsets of both feet (see the module docstring).

    Args:
        gains: The gains.
        ankle_kp: Servo stiffness of the ankle pitch and roll joints in [N m/rad].
        dt: Control period in [s].
    """

    def __init__(self, gains: AnkleAdmittanceGains, ankle_kp: float, dt: float) -> None:
        self.gains = gains
        self.dt = dt
        self._rate = 0.0 if gains.response_s <= 0.0 else 1.0 / (ankle_kp * gains.response_s)  # 1/D [rad/(N m s)]
        self._leak = min(1.0, dt / gains.leak_s)
        self.pitch_rad = [0.0, 0.0]
        self.roll_rad = [0.0, 0.0]

    def update(self, side: int, force_n: float, error_in_foot: tuple[float, float] | None) -> tuple[float, float]:
        """One control period for a foot (0 left, 1 right): returns its (pitch, roll) offsets in [rad].

        Args:
            side: 0 left, 1 right.
            force_n: Normal force on the foot in [N].
            error_in_foot: Desired − measured centre of pressure (forward, left) in [m]; None when the
                foot is not loaded (the offsets decay).
        """
        pitch, roll = self.pitch_rad[side], self.roll_rad[side]
        if error_in_foot is not None and self._rate > 0.0:
            ex, ey = error_in_foot
            pitch += self.dt * self._rate * force_n * ex
            roll -= self.dt * self._rate * force_n * ey
        pitch -= self._leak * pitch
        roll -= self._leak * roll
        m = self.gains.max_offset_rad
        pitch, roll = min(m, max(-m, pitch)), min(m, max(-m, roll))
        self.pitch_rad[side], self.roll_rad[side] = pitch, roll
        return pitch, roll


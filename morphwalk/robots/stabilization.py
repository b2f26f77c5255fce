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
   ankle servo targets of the IK, clipped to ``max_offset_rad``; an unloaded foot's offsets decay;
3. **foot force difference control** (:class:`ForceDifferenceControl`, Kajita et al. 2010): in
   double support the difference of the feet's target heights follows the difference between the
   measured and the desired normal forces, with a gain from the legs' vertical stiffness
   (:func:`leg_vertical_stiffness`);
4. **swing-foot leveling** (:class:`SwingLeveling`): the swing ankle turns against the swing foot's
   measured tilt (:func:`sole_tilt`), so that it lands flat.

:func:`distribute_zmp_over_soles` is another split (by the distance to the soles). Only the foot force
sensors (force and centre of pressure per foot), the IMU and the encoders are used.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from morphwalk.errors import ParameterError, require_in_ranges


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
        require_in_ranges(self, "ankle", (("response_s", 0.0, 10.0), ("leak_s", 1e-3, 100.0),
                                          ("max_offset_rad", 0.0, 1.0)))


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


def nearest_point_on_sole(point: tuple[float, float], center: tuple[float, float], yaw: float,
                          length: float, width: float) -> tuple[float, float]:
    """The point of a rectangular sole nearest to ``point`` (x, y) [m]: ``point`` itself when inside.

    Args:
        point: A point on the floor in [m].
        center: Sole centre (x, y) in [m].
        yaw: Sole heading in [rad].
        length: Sole length (along the heading) in [m].
        width: Sole width in [m].
    """
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = point[0] - center[0], point[1] - center[1]
    u, w = c * dx + s * dy, -s * dx + c * dy
    if abs(u) <= 0.5 * length and abs(w) <= 0.5 * width:
        return point
    u = min(0.5 * length, max(-0.5 * length, u))
    w = min(0.5 * width, max(-0.5 * width, w))
    return center[0] + c * u - s * w, center[1] + s * u + c * w


def distribute_zmp_over_soles(zmp: tuple[float, float], left_pose: tuple[float, float, float],
                              right_pose: tuple[float, float, float], sole_length: float, sole_width: float,
                              left_support: bool, right_support: bool
                              ) -> tuple[float, tuple[float, float], tuple[float, float]]:
    """Split a desired ZMP (x, y) [m] over the feet by its distance to the soles (Kajita et al. 2010).

    A ZMP inside a supporting sole is carried by that sole alone (its centre of pressure is the ZMP);
    between the soles, each foot's centre of pressure is its sole's point nearest to the ZMP and the
    left share is ``α = d_R / (d_L + d_R)`` (``d_f``: the ZMP's distance to sole f), so that the load
    moves from one foot to the other only while the ZMP crosses the gap between them, and a foot that
    is about to lift has already been unloaded (whereas :func:`distribute_zmp`, along the segment
    between the sole centres, still gives the other foot 39/95 = 41 % of the weight when the ZMP is on
    the inner edge of one of the OP3's soles, 78 mm wide with their centres 95 mm apart). Both centres
    of pressure are shifted by the same small amount so that ``α cop_L + (1 − α) cop_R`` is the ZMP
    (the shift is zero when the ZMP lies on the segment between the nearest points, as between two
    parallel feet).

    Args:
        zmp: Desired ZMP in the world in [m].
        left_pose: Left sole (x, y, yaw) in [m, m, rad].
        right_pose: Right sole (x, y, yaw) in [m, m, rad].
        sole_length: Sole length in [m].
        sole_width: Sole width in [m].
        left_support: Whether the left foot supports.
        right_support: Whether the right foot supports.

    Returns:
        ``(alpha, left_cop, right_cop)`` as :func:`distribute_zmp`.
    """
    if left_support and not right_support:
        return 1.0, zmp, zmp
    if right_support and not left_support:
        return 0.0, zmp, zmp
    near_l = nearest_point_on_sole(zmp, left_pose[:2], left_pose[2], sole_length, sole_width)
    near_r = nearest_point_on_sole(zmp, right_pose[:2], right_pose[2], sole_length, sole_width)
    d_l = math.hypot(zmp[0] - near_l[0], zmp[1] - near_l[1])
    d_r = math.hypot(zmp[0] - near_r[0], zmp[1] - near_r[1])
    if d_l <= 0.0 and d_r <= 0.0:             # inside both (overlapping soles): the nearer centre
        closer_left = math.hypot(zmp[0] - left_pose[0], zmp[1] - left_pose[1]) <= math.hypot(
            zmp[0] - right_pose[0], zmp[1] - right_pose[1])
        return (1.0, zmp, near_r) if closer_left else (0.0, near_l, zmp)
    alpha = d_r / (d_l + d_r)
    rx = zmp[0] - (alpha * near_l[0] + (1.0 - alpha) * near_r[0])
    ry = zmp[1] - (alpha * near_l[1] + (1.0 - alpha) * near_r[1])
    return alpha, (near_l[0] + rx, near_l[1] + ry), (near_r[0] + rx, near_r[1] + ry)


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


@dataclass(frozen=True)
class ForceDifferenceGains:
    """Gains of the foot force difference control.

    Attributes:
        response_s: Time constant with which the measured difference of the feet's normal forces follows
            the desired one in double support, in [s] (0 turns the control off).
        leak_s: Time constant with which the height offset returns to zero in [s].
        max_offset_m: Largest height difference between the feet's targets in [m].
    """

    response_s: float = 0.0  # [s]
    leak_s: float = 0.1  # [s]
    max_offset_m: float = 0.01  # [m]

    def __post_init__(self) -> None:
        require_in_ranges(self, "force_difference", (("response_s", 0.0, 10.0), ("leak_s", 1e-3, 100.0),
                                                     ("max_offset_m", 0.0, 0.1)))

    @property
    def active(self) -> bool:
        """Whether the control acts (``response_s > 0``)."""
        return self.response_s > 0.0


class ForceDifferenceControl:
    """Foot force difference control (Kajita et al. 2010, eq. 19) of a position-controlled robot.

    With both feet on the floor the share of the weight each one carries is not set by the ZMP alone:
    a leg that is a fraction of a millimetre longer than planned takes more of it. The control
    changes the height difference of the feet's targets, ``Δz = z_L − z_R``, so that the measured
    force difference ``ΔF = F_L − F_R`` follows the desired one ``ΔF_d = (2α − 1)(F_L + F_R)``
    (``α``: the left share of :func:`distribute_zmp_over_soles`):

        Δż = −(ΔF_d − ΔF) / (k · T_response) − Δz / T_leak

    where ``k`` [N/m] is how much ``ΔF`` changes per metre of ``Δz`` (the legs' vertical stiffness,
    :func:`leg_vertical_stiffness`), so ``ΔF`` settles with the time constant ``T_response``. A foot
    that must carry more is lowered (its target below the floor: its leg pushes), the other raised
    by as much. Outside double support the offset leaks away.

    Args:
        gains: The gains.
        stiffness_n_m: ``k`` in [N/m].
        dt: Control period in [s].
    """

    def __init__(self, gains: ForceDifferenceGains, stiffness_n_m: float, dt: float) -> None:
        if not (math.isfinite(stiffness_n_m) and stiffness_n_m > 0.0):
            raise ParameterError(f"force difference control: stiffness {stiffness_n_m!r} N/m must be > 0")
        self.gains = gains
        self.dt = dt
        self._rate = 0.0 if gains.response_s <= 0.0 else 1.0 / (stiffness_n_m * gains.response_s)  # [m/(N s)]
        self._leak = min(1.0, dt / gains.leak_s)
        self.offset_m = 0.0

    def update(self, alpha: float, left_force_n: float, right_force_n: float, double_support: bool) -> float:
        """One control period: returns ``Δz = z_L − z_R`` in [m] (add ``Δz/2`` to the left foot's target
        height and subtract it from the right's).

        Args:
            alpha: Desired left share of the weight (0..1).
            left_force_n: Measured normal force on the left foot in [N].
            right_force_n: Measured normal force on the right foot in [N].
            double_support: Whether both feet are planned and measured on the floor (else the offset decays).
        """
        dz = self.offset_m
        if double_support and self._rate > 0.0:
            total = left_force_n + right_force_n
            error = (2.0 * alpha - 1.0) * total - (left_force_n - right_force_n)
            dz -= self.dt * self._rate * error
        dz -= self._leak * dz
        m = self.gains.max_offset_m
        self.offset_m = min(m, max(-m, dz))
        return self.offset_m


def leg_vertical_stiffness(vertical_jacobian: Sequence[float], servo_kp: Sequence[float]) -> float:
    """Vertical stiffness [N/m] of a leg held by position servos: ``1 / Σ_i J_i² / kp_i``.

    Args:
        vertical_jacobian: ``∂z_sole / ∂q_i`` of the leg's joints in [m/rad] (base held).
        servo_kp: The joints' servo stiffnesses in [N m/rad].
    """
    compliance = sum(j * j / kp for j, kp in zip(vertical_jacobian, servo_kp, strict=True))
    return 1.0 / compliance if compliance > 0.0 else math.inf


def sole_tilt(rotation: Sequence[float]) -> tuple[float, float]:
    """Pitch and roll of a foot from its orientation [rad]: ``(pitch, roll)``, pitch > 0 toes down (a
    rotation about the foot's +y axis), roll > 0 the foot's +y edge up (about its +x axis).

    Args:
        rotation: The foot body's rotation matrix in the world (9 numbers, row-major, as MuJoCo's ``xmat``).
    """
    x_z, y_z = float(rotation[6]), float(rotation[7])      # world z of the foot's x and y axes
    return -math.asin(max(-1.0, min(1.0, x_z))), math.asin(max(-1.0, min(1.0, y_z)))


@dataclass(frozen=True)
class SwingLevelingGains:
    """Gains of the swing-foot leveling.

    Attributes:
        pitch_gain: Ankle pitch offset per radian of the swing foot's measured pitch [rad/rad] (0: off).
        roll_gain: Ankle roll offset per radian of the swing foot's measured roll [rad/rad] (0: off).
        leak_s: Time constant with which the offsets return to zero once the foot supports, in [s].
        max_offset_rad: Largest ankle offset in [rad].
    """

    pitch_gain: float = 0.0  # [rad/rad]
    roll_gain: float = 0.0  # [rad/rad]
    leak_s: float = 0.1  # [s]
    max_offset_rad: float = 0.15  # [rad]

    def __post_init__(self) -> None:
        require_in_ranges(self, "swing_leveling", (("pitch_gain", 0.0, 10.0), ("roll_gain", 0.0, 10.0),
                                                   ("leak_s", 1e-3, 100.0), ("max_offset_rad", 0.0, 1.0)))

    @property
    def active(self) -> bool:
        """Whether the leveling acts (a gain > 0)."""
        return self.pitch_gain > 0.0 or self.roll_gain > 0.0


class SwingLeveling:
    """Keeps the swing foot's sole flat so that it lands flat (foot orientation feedback).

    The swing leg's servos lag and deflect differently along the leg (the knee at its torque limit
    while it lifts the foot, the others not), so the foot the IK keeps flat swings tilted: on the OP3
    walking at 0.2 m/s by up to 1.5° (0.28° on average) just before the planned touch-down
    (``scripts/physics_diagnose.py``), and a sole that lands on its toe or heel rocks. The foot's tilt
    is known from the IMU and the encoders (forward kinematics); while the foot swings free (planned in
    the air, no measured load), its ankle pitch and roll targets move against it, ``δ = −k tilt``
    (proportional: the unloaded ankle servo itself lags by D/kp, 51 ms on the OP3, which an integral
    correction turns into an oscillation); once the foot supports or touches, the offsets leak away
    with ``T_leak``.

    Args:
        gains: The gains.
        dt: Control period in [s].
    """

    def __init__(self, gains: SwingLevelingGains, dt: float) -> None:
        self.gains = gains
        self._leak = min(1.0, dt / gains.leak_s)
        self.pitch_rad = [0.0, 0.0]
        self.roll_rad = [0.0, 0.0]

    def update(self, side: int, tilt: tuple[float, float] | None) -> tuple[float, float]:
        """One control period for a foot (0 left, 1 right): its (pitch, roll) ankle offsets in [rad].

        Args:
            side: 0 left, 1 right.
            tilt: The swinging foot's (pitch, roll) in [rad] (:func:`sole_tilt`); None when it supports
                (the offsets leak away).
        """
        if tilt is None:
            pitch = self.pitch_rad[side] * (1.0 - self._leak)
            roll = self.roll_rad[side] * (1.0 - self._leak)
        else:
            pitch, roll = -self.gains.pitch_gain * tilt[0], -self.gains.roll_gain * tilt[1]
        m = self.gains.max_offset_rad
        pitch, roll = min(m, max(-m, pitch)), min(m, max(-m, roll))
        self.pitch_rad[side], self.roll_rad[side] = pitch, roll
        return pitch, roll

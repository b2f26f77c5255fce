"""Torso attitude feedback: the hip servos hold the torso upright against their own compliance.

A position servo of stiffness ``kp`` holding a torque ``τ`` gives way by ``τ / kp``; the servo
feedforward (:mod:`morphwalk.robots.feedforward`) predicts ``τ`` from the planned motion, but what it
misses (the swing leg lagging its plan, impacts, a push) tilts the torso, and the tilt turns the
swing leg with it, so that the swing foot lands toe or heel first.

The IMU on the base measures the tilt (pitch ``θ`` and roll ``φ`` in the frame that turns with the
heading, and their rates); the hip pitch and roll targets move against it::

    supporting leg:  δq_pitch = s_pitch (k_θ θ + k_ω θ̇)      δq_roll = s_roll (k_φ φ + k_ω φ̇)
    swing leg:       δq_pitch = s_pitch k_swing θ             δq_roll = s_roll k_swing φ

``s`` is the sign of the joint's axis along the world's y (pitch) or x (roll) axis, so that a
positive offset turns the thigh the way the torso tilted, i.e. turns the torso back over a
supporting leg: the torso's attitude loop becomes ``1 + k`` times stiffer without touching the
servo. On the swing leg, ``k_swing = 1`` keeps the thigh where the whole-body IK wants it in the
world whatever the torso does. Offsets are clipped to ``max_offset_rad``. Only the IMU is used
(orientation and angular velocity), as on a real robot.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from morphwalk.errors import require_in_ranges


@dataclass(frozen=True)
class TorsoFeedbackGains:
    """Gains of the torso attitude feedback on the hip servos (all zero: off, the default).

    Attributes:
        pitch_gain: ``k_θ``, hip pitch offset of a supporting leg per torso pitch [rad/rad].
        roll_gain: ``k_φ``, hip roll offset of a supporting leg per torso roll [rad/rad].
        rate_gain_s: ``k_ω``, hip offset of a supporting leg per torso angular rate in [s].
        swing_gain: ``k_swing``, hip pitch and roll offsets of the swing leg per torso tilt [rad/rad].
        max_offset_rad: Largest offset of a hip target in [rad].
    """

    pitch_gain: float = 0.0
    roll_gain: float = 0.0
    rate_gain_s: float = 0.0  # [s]
    swing_gain: float = 0.0
    max_offset_rad: float = 0.2  # [rad]

    def __post_init__(self) -> None:
        require_in_ranges(self, "torso_feedback", (("pitch_gain", 0.0, 10.0), ("roll_gain", 0.0, 10.0),
                                                   ("rate_gain_s", 0.0, 1.0), ("swing_gain", 0.0, 2.0),
                                                   ("max_offset_rad", 0.0, 1.0)))

    @property
    def active(self) -> bool:
        """Whether any gain is set."""
        return any(g > 0.0 for g in (self.pitch_gain, self.roll_gain, self.rate_gain_s, self.swing_gain))


def torso_tilt_in_heading_frame(quaternion_wxyz: Sequence[float], heading_rad: float) -> tuple[float, float]:
    """Pitch and roll [rad] of a body's up axis in the frame that turns with the heading.

    Args:
        quaternion_wxyz: The body's orientation in the world (w, x, y, z), unit norm.
        heading_rad: The heading (yaw) of the frame the tilt is measured in [rad].

    Returns:
        ``(pitch, roll)``: positive pitch leans the body forward along the heading (a rotation about
        the heading frame's +y axis), positive roll leans it to the right (about its +x axis).
    """
    w, x, y, z = (float(v) for v in quaternion_wxyz)
    up_x = 2.0 * (x * z + w * y)                      # the body's z axis in the world
    up_y = 2.0 * (y * z - w * x)
    up_z = 1.0 - 2.0 * (x * x + y * y)
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    forward = c * up_x + s * up_y
    left = -s * up_x + c * up_y
    return math.atan2(forward, up_z), math.atan2(-left, up_z)


def rate_in_heading_frame(angular_velocity_in_body: Sequence[float], quaternion_wxyz: Sequence[float],
                          heading_rad: float) -> tuple[float, float]:
    """Pitch and roll rates [rad/s] in the heading frame from a gyro's angular velocity in the body frame [rad/s]."""
    w, x, y, z = (float(v) for v in quaternion_wxyz)
    gx, gy, gz = (float(v) for v in angular_velocity_in_body)
    wx = (1 - 2 * (y * y + z * z)) * gx + 2 * (x * y - w * z) * gy + 2 * (x * z + w * y) * gz
    wy = 2 * (x * y + w * z) * gx + (1 - 2 * (x * x + z * z)) * gy + 2 * (y * z - w * x) * gz
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    return -s * wx + c * wy, c * wx + s * wy


def hip_offsets(pitch_rad: float, roll_rad: float, pitch_rate_rad_s: float, roll_rate_rad_s: float,
                gains: TorsoFeedbackGains, *, swing: bool = False) -> tuple[float, float]:
    """Hip pitch and roll target offsets [rad] of one leg (before the joints' axis signs).

    Args:
        pitch_rad: Torso pitch in the heading frame [rad] (:func:`torso_tilt_in_heading_frame`).
        roll_rad: Torso roll in the heading frame [rad].
        pitch_rate_rad_s: Its rate [rad/s] (:func:`rate_in_heading_frame`).
        roll_rate_rad_s: Its rate [rad/s].
        gains: The gains.
        swing: The leg is swinging (its foot is lifted in the plan).
    """
    if swing:
        pitch, roll = gains.swing_gain * pitch_rad, gains.swing_gain * roll_rad
    else:
        pitch = gains.pitch_gain * pitch_rad + gains.rate_gain_s * pitch_rate_rad_s
        roll = gains.roll_gain * roll_rad + gains.rate_gain_s * roll_rate_rad_s
    limit = gains.max_offset_rad
    return max(-limit, min(limit, pitch)), max(-limit, min(limit, roll))

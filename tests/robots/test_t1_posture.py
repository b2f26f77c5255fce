"""Torso attitude feedback (morphwalk.robots.posture) and the robot-file tables the T1 uses."""

from __future__ import annotations

import math

import pytest
from robot_files import HUMANOID_FILE

from morphwalk.errors import ParameterError
from morphwalk.robots import RobotFileError, load_robot_file, loads_robot_file
from morphwalk.robots.posture import (
    TorsoFeedbackGains,
    hip_offsets,
    rate_in_heading_frame,
    torso_tilt_in_heading_frame,
)


def _quaternion(axis: tuple[float, float, float], angle: float) -> tuple[float, float, float, float]:
    s = math.sin(0.5 * angle)
    return (math.cos(0.5 * angle), axis[0] * s, axis[1] * s, axis[2] * s)


def _multiply(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, float, float, float]:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def test_tilt_of_a_pitched_and_a_rolled_body() -> None:
    pitch, roll = torso_tilt_in_heading_frame(_quaternion((0.0, 1.0, 0.0), 0.1), 0.0)
    assert pitch == pytest.approx(0.1, abs=1e-12) and roll == pytest.approx(0.0, abs=1e-12)
    pitch, roll = torso_tilt_in_heading_frame(_quaternion((1.0, 0.0, 0.0), -0.07), 0.0)
    assert pitch == pytest.approx(0.0, abs=1e-12) and roll == pytest.approx(-0.07, abs=1e-12)
    assert torso_tilt_in_heading_frame((1.0, 0.0, 0.0, 0.0), 1.3) == pytest.approx((0.0, 0.0), abs=1e-12)


@pytest.mark.parametrize("heading", [0.0, 0.8, -2.5, math.pi])
def test_tilt_and_rate_are_measured_in_the_heading_frame(heading: float) -> None:
    # yawed by the heading, then pitched 0.12 rad about its own y axis: a pure pitch in the heading frame
    body = _multiply(_quaternion((0.0, 0.0, 1.0), heading), _quaternion((0.0, 1.0, 0.0), 0.12))
    pitch, roll = torso_tilt_in_heading_frame(body, heading)
    assert pitch == pytest.approx(0.12, abs=1e-12) and roll == pytest.approx(0.0, abs=1e-12)
    # a gyro turning about the body's y axis reads a pitch rate; about its x axis a roll rate (pitch 0.12
    # tilts the body's x axis, so the roll rate is cos(0.12) of it and it leaks no pitch rate)
    upright = _quaternion((0.0, 0.0, 1.0), heading)
    assert rate_in_heading_frame((0.0, 0.5, 0.0), upright, heading) == pytest.approx((0.5, 0.0), abs=1e-12)
    assert rate_in_heading_frame((-0.3, 0.0, 0.0), upright, heading) == pytest.approx((0.0, -0.3), abs=1e-12)
    pitch_rate, roll_rate = rate_in_heading_frame((0.2, 0.0, 0.0), body, heading)
    assert pitch_rate == pytest.approx(0.0, abs=1e-12) and roll_rate == pytest.approx(0.2 * math.cos(0.12), abs=1e-12)


def test_hip_offsets_are_proportional_clipped_and_the_swing_leg_has_its_own_gain() -> None:
    gains = TorsoFeedbackGains(pitch_gain=1.0, roll_gain=2.0, rate_gain_s=0.05, swing_gain=0.5, max_offset_rad=0.1)
    assert hip_offsets(0.02, -0.01, 0.4, 0.2, gains) == pytest.approx((0.02 + 0.05 * 0.4, -0.02 + 0.05 * 0.2))
    assert hip_offsets(0.02, -0.01, 0.4, 0.2, gains, swing=True) == pytest.approx((0.01, -0.005))
    assert hip_offsets(0.3, -0.3, 0.0, 0.0, gains) == pytest.approx((0.1, -0.1))          # clipped
    off = TorsoFeedbackGains()
    assert not off.active and hip_offsets(0.2, 0.1, 1.0, 1.0, off) == (0.0, 0.0)
    assert gains.active


def test_bad_gains_name_the_key() -> None:
    with pytest.raises(ParameterError, match=r"torso_feedback.pitch_gain = -1 is out of range"):
        TorsoFeedbackGains(pitch_gain=-1)
    with pytest.raises(ParameterError, match=r"torso_feedback.rate_gain_s"):
        TorsoFeedbackGains(rate_gain_s=True)


GOOD = 'name = "mine"\n' + HUMANOID_FILE


def test_robot_file_tables_for_torso_feedback_and_sensing() -> None:
    plain = loads_robot_file(GOOD)
    assert plain.torso_feedback == () and plain.contact_force_fraction is None
    mine = loads_robot_file(GOOD + "[torso_feedback]\npitch_gain = 1.5\n[sensing]\ncontact_force_fraction = 0.25\n")
    assert dict(mine.torso_feedback) == {"pitch_gain": 1.5} and mine.contact_force_fraction == 0.25
    t1 = load_robot_file("t1")
    assert dict(t1.torso_feedback) == {"pitch_gain": 1.4, "roll_gain": 1.0, "rate_gain_s": 0.08}
    assert t1.contact_force_fraction == 0.3


@pytest.mark.parametrize(("extra", "key", "reason"), [
    ("[torso_feedback]\npitch_gain = -0.5\n", "torso_feedback.pitch_gain", "out of range"),
    ("[torso_feedback]\nyaw_gain = 1.0\n", "torso_feedback", "yaw_gain"),
    ("[sensing]\ncontact_force_fraction = 1.5\n", "sensing.contact_force_fraction", "must be < 1"),
    ("[sensing]\ncontact_force_fraction = 0\n", "sensing.contact_force_fraction", "must be > 0"),
])
def test_mistakes_in_the_tables_name_file_key_and_reason(extra: str, key: str, reason: str) -> None:
    with pytest.raises(RobotFileError) as info:
        loads_robot_file(GOOD + extra, file="bad.toml")
    message = str(info.value)
    assert "bad.toml" in message and key in message and reason in message, message

"""Short physics runs of the Booster T1 with its actuators as published (kp 75, kv 5) and its robot file."""

from __future__ import annotations

import importlib.util
import math
import os

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.robots.file import ASSET_PACKAGE

pytest.importorskip("mujoco", reason="physics needs the [mujoco] extra")
pytest.importorskip("mink", reason="the whole-body IK needs mink (extra [robots])")

from morphwalk.robots import load_robot
from morphwalk.robots.physics import RobotPhysicsSettings, run_robot_physics
from morphwalk.robots.posture import TorsoFeedbackGains

LONG = os.environ.get("MORPHWALK_LONG") == "1"


@pytest.fixture(scope="module")
def t1():
    if importlib.util.find_spec(ASSET_PACKAGE) is None:
        pytest.skip(f"the Menagerie models need {ASSET_PACKAGE} (extra [robots])")
    return load_robot("t1")


def _within_limits(result) -> None:
    for name, peak in result.peak_joint_torque_n_m.items():
        assert peak <= result.torque_limit_n_m[name] + 1e-9, name


def test_the_t1_file_turns_on_the_torso_feedback_and_the_loaded_foot_threshold(t1) -> None:
    assert t1.torso_feedback == TorsoFeedbackGains(pitch_gain=1.4, roll_gain=1.0, rate_gain_s=0.08)
    assert t1.contact_force_fraction == 0.3
    assert t1.describe()["torso_feedback"] == {"pitch_gain": 1.4, "roll_gain": 1.0, "rate_gain_s": 0.08}
    # the loop's loaded-foot threshold: the file's unless a setting names one (0.02 too, the default's value)
    from morphwalk.robots.physics import DEFAULT_CONTACT_FORCE_FRACTION
    assert RobotPhysicsSettings().contact_fraction_of(t1) == 0.3
    assert RobotPhysicsSettings(contact_force_fraction=0.02).contact_fraction_of(t1) == 0.02
    assert RobotPhysicsSettings().contact_fraction_of(load_robot("humanoid")) == DEFAULT_CONTACT_FORCE_FRACTION
    # the published servos, untouched: kp 75, kv 5 on every leg joint
    assert {j.kp_n_m_rad for j in t1.legs} == {75.0} and {j.kv_n_m_s_rad for j in t1.legs} == {5.0}


def test_t1_steps_in_place_with_its_servos(t1) -> None:
    result = run_robot_physics(t1, None, mw.Command(step=True), duration_s=3.0,
                               settings=RobotPhysicsSettings(video_fps=0.0))
    assert not result.fell, result.fall_reason
    assert result.steps >= 3
    _within_limits(result)
    assert result.com_rms_difference_m < 0.02
    assert float(np.max(result.torso_tilt_rad)) < math.radians(5.0)


def test_t1_walks_at_0_2_m_s_and_the_torso_feedback_holds_the_torso(t1) -> None:
    command = mw.Command(speed=0.2)
    result = run_robot_physics(t1, None, command, duration_s=4.0, settings=RobotPhysicsSettings(video_fps=0.0))
    assert not result.fell, result.fall_reason
    assert result.steps >= 5
    _within_limits(result)
    # the same run without the feedback (everything else from the file): the torso tilts further and the
    # robot falls on its third or fourth step
    off = run_robot_physics(t1, None, command, duration_s=4.0,
                            settings=RobotPhysicsSettings(video_fps=0.0, torso_feedback=TorsoFeedbackGains()))
    assert off.fell
    n = min(result.n, off.n, round(2.0 / result.parameters.simulation.dt_s))   # the first 2 s of both
    with_rms = float(np.sqrt(np.mean(result.torso_tilt_rad[:n] ** 2)))
    without_rms = float(np.sqrt(np.mean(off.torso_tilt_rad[:n] ** 2)))
    assert with_rms < without_rms


def test_the_t1_file_sets_its_acceleration_and_top_speed(t1) -> None:
    assert t1.file.controller == (("limits.max_acceleration_m_s2", 0.2), ("controller.q_w", 1.7))
    assert t1.describe()["controller_file"] == {"limits.max_acceleration_m_s2": 0.2, "controller.q_w": 1.7}
    parameters = t1.parameters()
    assert parameters.limits.max_acceleration_m_s2 == 0.2 and parameters.controller.q_w == 1.7
    assert parameters.limits.max_speed_m_s == 0.3 == t1.max_speed_m_s           # measured, below the derived 0.45
    # the lateral period 2 pi / (zeta sqrt(q_w)) at the T1's 0.585 m COM: 1.177 s (1.253 s at the default 1.5)
    assert parameters.controller.lateral_period_s == pytest.approx(1.177, abs=5e-4)
    # everything else as derived from the model
    assert parameters.controller.k == mw.Parameters().controller.k
    assert parameters.robot.max_lift_height_m == pytest.approx(0.1 * t1.leg_length_m, abs=1e-4)


@pytest.mark.long
def test_t1_walks_straight_at_0_3_m_s(t1) -> None:
    """0.3 m/s with the published actuators: 30 s with MORPHWALK_LONG=1, else its first 6 s (the speed-up and
    the first steps at full speed, where it fell at 2.9 s with the torso feedback's pitch gain 1, no rate term
    and the default 0.5 m/s^2)."""
    duration = 30.0 if LONG else 6.0
    result = run_robot_physics(t1, None, mw.Command(speed=0.3), duration_s=duration,
                               settings=RobotPhysicsSettings(video_fps=0.0))
    assert not result.fell, result.fall_reason
    assert result.steps >= (40 if LONG else 7)
    _within_limits(result)
    # the plan speeds up at the file's 0.2 m/s^2: below 0.15 m/s in the first second (at the default
    # 0.5 m/s^2 the point mass is at 0.23 m/s after 1 s)
    speed = result.com_velocity_point_mass_in_world[:, 0]
    dt = result.parameters.simulation.dt_s
    assert float(np.max(speed[result.time_s < 1.0])) < 0.15
    # and walks at the commanded speed: the measured COM covers 0.3 m/s over the last 2 s (two gait cycles
    # of 1.25 s would be exact; 2 s leaves at most a quarter cycle of sway)
    last = round(2.0 / dt)
    com = result.com_measured_in_world
    assert (com[-1, 0] - com[-last, 0]) / (last * dt) == pytest.approx(0.3, abs=0.03)

"""Short physics runs of the Booster T1 with its actuators as published (kp 75, kv 5) and its robot file."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.robots.file import ASSET_PACKAGE

pytest.importorskip("mujoco", reason="physics needs the [mujoco] extra")
pytest.importorskip("mink", reason="the whole-body IK needs mink (extra [robots])")

from morphwalk.robots import load_robot
from morphwalk.robots.physics import RobotPhysicsSettings, run_robot_physics
from morphwalk.robots.posture import TorsoFeedbackGains


@pytest.fixture(scope="module")
def t1():
    if importlib.util.find_spec(ASSET_PACKAGE) is None:
        pytest.skip(f"the Menagerie models need {ASSET_PACKAGE} (extra [robots])")
    return load_robot("t1")


def _within_limits(result) -> None:
    for name, peak in result.peak_joint_torque_n_m.items():
        assert peak <= result.torque_limit_n_m[name] + 1e-9, name


def test_the_t1_file_turns_on_the_torso_feedback_and_the_loaded_foot_threshold(t1) -> None:
    assert t1.torso_feedback == TorsoFeedbackGains(pitch_gain=1.0, roll_gain=1.0)
    assert t1.contact_force_fraction == 0.3
    assert t1.describe()["torso_feedback"] == {"pitch_gain": 1.0, "roll_gain": 1.0}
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

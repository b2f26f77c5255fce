"""Tests of morphwalk.body.mjcf that need no MuJoCo: the XML says what the numpy model says."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from morphwalk.body import (
    LEG_JOINT_NAMES,
    SIDES,
    default_humanoid,
    humanoid_mjcf,
    mujoco_qpos,
    walking_posture,
    write_mjcf,
)

MODEL = default_humanoid()


def floats(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.split()])


@pytest.fixture(scope="module")
def root() -> ET.Element:
    return ET.fromstring(humanoid_mjcf(MODEL))


def test_twelve_hinges_with_the_model_axes_and_limits(root: ET.Element) -> None:
    """The 12 hinges follow hip yaw(z), roll(x), pitch(y), knee(y), ankle pitch(y), roll(x) with the model's limits."""
    joints = {joint.get("name"): joint for joint in root.find("worldbody").iter("joint")}
    expected_axes = ([0, 0, 1], [1, 0, 0], [0, 1, 0], [0, 1, 0], [0, 1, 0], [1, 0, 0])
    assert len(joints) == 12
    for side in SIDES:
        limits = MODEL.joint_limits(side)
        for i, name in enumerate(LEG_JOINT_NAMES):
            joint = joints[f"{side}_{name}"]
            assert joint.get("type") == "hinge"
            np.testing.assert_array_equal(floats(joint.get("axis")), expected_axes[i])
            np.testing.assert_array_equal(floats(joint.get("range")), limits[i])
    assert len(list(root.iter("freejoint"))) == 1


def test_actuators_have_the_torque_limits(root: ET.Element) -> None:
    """One position actuator per joint, kp from the model, forcerange = +-torque limit, ctrlrange = joint range."""
    actuators = list(root.find("actuator"))
    assert [a.get("joint") for a in actuators] == [f"{s}_{n}" for s in SIDES for n in LEG_JOINT_NAMES]
    torque = MODEL.torque_limits()
    for k, actuator in enumerate(actuators):
        assert actuator.tag == "position"
        np.testing.assert_array_equal(floats(actuator.get("forcerange")), [-torque[k % 6], torque[k % 6]])
        side = SIDES[k // 6]
        np.testing.assert_array_equal(floats(actuator.get("ctrlrange")), MODEL.joint_limits(side)[k % 6])
    assert float(root.find("default/position").get("kp")) == MODEL.position_gain


def test_inertials_add_up_to_the_model_mass(root: ET.Element) -> None:
    """Every body has an explicit inertial; the masses add up to the model's 6.00 kg exactly."""
    bodies = list(root.iter("body"))
    assert len(bodies) == 5 + 12
    assert all(body.find("inertial") is not None for body in bodies)
    total = sum(float(body.find("inertial").get("mass")) for body in bodies)
    assert total == pytest.approx(MODEL.total_mass, abs=1e-12)
    thigh = next(body for body in bodies if body.get("name") == "left_thigh").find("inertial")
    np.testing.assert_array_equal(floats(thigh.get("diaginertia")), MODEL.leg_links[2].inertia_diagonal)


def test_soles_collide_and_carry_sites_and_sensors(root: ET.Element) -> None:
    """Sole boxes of 0.10 x 0.072 m collide; the other geoms do not; sole sites and sensors exist."""
    geoms = {geom.get("name"): geom for geom in root.find("worldbody").iter("geom")}
    for side in SIDES:
        sole = geoms[f"{side}_sole"]
        np.testing.assert_allclose(floats(sole.get("size"))[:2] * 2, [0.10, 0.072], rtol=1e-15)
        assert sole.get("class") == "sole"
        site = next(s for s in root.iter("site") if s.get("name") == f"{side}_sole")
        np.testing.assert_array_equal(floats(site.get("pos")), MODEL.leg_geometry(side).sole_in_ankle)
    others = [g for name, g in geoms.items() if name not in ("floor", "left_sole", "right_sole")]
    assert others and all(g.get("class") == "visual" for g in others)
    sensor_names = [s.get("name") for s in root.find("sensor")]
    for side in SIDES:
        assert f"{side}_sole_touch" in sensor_names and f"{side}_ankle_force" in sensor_names
    assert "com" in sensor_names


def test_keyframe_holds_the_walking_posture(root: ET.Element) -> None:
    """The 'walking' keyframe's qpos and ctrl are the walking posture (pelvis 0.2116 m high, knees 1.2 rad)."""
    key = root.find("keyframe/key")
    assert key.get("name") == "walking"
    posture = walking_posture(MODEL)
    np.testing.assert_array_equal(floats(key.get("qpos")), mujoco_qpos(posture))
    np.testing.assert_array_equal(floats(key.get("ctrl")), posture.joint_angles)
    assert floats(key.get("qpos"))[2] == pytest.approx(0.2116, abs=1e-4)


def test_write_mjcf(tmp_path: Path) -> None:
    """write_mjcf writes the same text that humanoid_mjcf returns."""
    path = write_mjcf(tmp_path / "humanoid.xml", MODEL, timestep=0.002)
    assert path.read_text(encoding="utf-8") == humanoid_mjcf(MODEL, timestep=0.002)
    assert 'timestep="0.002"' in path.read_text(encoding="utf-8")


def test_loading_without_mujoco_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without MuJoCo, compiling the model raises MissingExtraError that says which extra to install."""
    import sys

    from morphwalk.body import load_mujoco_model
    from morphwalk.errors import MissingExtraError

    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(MissingExtraError, match=r'pip install "morphwalk\[mujoco\]"'):
        load_mujoco_model(MODEL)

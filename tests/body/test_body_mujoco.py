"""Cross-checks of the numpy kinematics against MuJoCo's (skipped when the 'mujoco' extra is absent)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from morphwalk.body import (
    LEG_JOINT_NAMES,
    LEG_LINK_NAMES,
    SIDES,
    Pose,
    Posture,
    default_humanoid,
    leg_forward_kinematics,
    load_mujoco_model,
    mujoco_qpos,
    rotation_from_rpy,
    walking_posture,
    whole_body_com,
)

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is an optional extra: pip install 'morphwalk[mujoco]'")

MODEL = default_humanoid()


@pytest.fixture(scope="module")
def mj_model():
    return load_mujoco_model(MODEL)


def random_posture(rng: np.random.Generator) -> Posture:
    pelvis = Pose(rng.uniform(-1.0, 1.0, 3), rotation_from_rpy(*rng.uniform(-math.pi, math.pi, 3)))
    angles = [rng.uniform(MODEL.joint_limits(side)[:, 0], MODEL.joint_limits(side)[:, 1]) for side in SIDES]
    return Posture(pelvis, angles[0], angles[1])


def test_total_and_body_masses_match(mj_model) -> None:
    """MuJoCo's total mass and each body's mass and principal inertia equal the model's."""
    assert mujoco.mj_getTotalmass(mj_model) == pytest.approx(MODEL.total_mass, abs=1e-12)
    for side in SIDES:
        for i, link_name in enumerate(LEG_LINK_NAMES):
            body_id = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, f"{side}_{link_name}")
            assert mj_model.body_mass[body_id] == pytest.approx(MODEL.leg_links[i].mass, abs=1e-15)
            np.testing.assert_allclose(mj_model.body_inertia[body_id], MODEL.leg_links[i].inertia_diagonal,
                                       rtol=1e-12)
            np.testing.assert_allclose(mj_model.body_ipos[body_id], MODEL.leg_geometry(side).link_coms[i], atol=1e-15)


def test_joint_limits_and_torques_match(mj_model) -> None:
    """MuJoCo's joint ranges and actuator force ranges are the model's limits."""
    for side in SIDES:
        for i, name in enumerate(LEG_JOINT_NAMES):
            joint_id = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, f"{side}_{name}")
            np.testing.assert_array_equal(mj_model.jnt_range[joint_id], MODEL.joint_limits(side)[i])
            actuator_id = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{side}_{name}")
            limit = MODEL.torque_limits()[i]
            np.testing.assert_array_equal(mj_model.actuator_forcerange[actuator_id], [-limit, limit])


def test_forward_kinematics_and_com_match_mujoco(mj_model) -> None:
    """For 200 random poses and joint angles every link frame, both sole sites and the whole-body COM
    (MuJoCo's subtree COM of the pelvis) agree with the numpy model to 1e-9."""
    data = mujoco.MjData(mj_model)
    rng = np.random.default_rng(42)
    pelvis_id = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, "pelvis")
    worst = 0.0
    for _ in range(200):
        posture = random_posture(rng)
        data.qpos[:] = mujoco_qpos(posture)
        mujoco.mj_kinematics(mj_model, data)
        mujoco.mj_comPos(mj_model, data)
        for side, angles in (("left", posture.left_leg_joint_angles), ("right", posture.right_leg_joint_angles)):
            frames = leg_forward_kinematics(MODEL, side, posture.pelvis_pose, angles)
            for i, link_name in enumerate(LEG_LINK_NAMES):
                body_id = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, f"{side}_{link_name}")
                worst = max(worst, float(np.max(np.abs(data.xpos[body_id] - frames.link_positions_in_world[i]))),
                            float(np.max(np.abs(data.xmat[body_id].reshape(3, 3) - frames.link_rotations_in_world[i]))))
            site_id = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_SITE, f"{side}_sole")
            worst = max(worst, float(np.max(np.abs(data.site_xpos[site_id] - frames.sole_pose.position))))
        com = whole_body_com(MODEL, posture.pelvis_pose, posture.left_leg_joint_angles, posture.right_leg_joint_angles)
        worst = max(worst, float(np.max(np.abs(data.subtree_com[pelvis_id] - com))))
    assert worst < 1e-9


def test_standing_in_the_walking_posture(mj_model) -> None:
    """Held by its position servos for 3 s, the robot stands still: the soles carry its weight (touch sensors
    sum to m g within 1 %), the COM sags less than 3 mm below 0.26 m and stays between the feet."""
    data = mujoco.MjData(mj_model)
    mujoco.mj_resetDataKeyframe(mj_model, data, 0)
    steps = round(3.0 / mj_model.opt.timestep)
    for _ in range(steps):
        mujoco.mj_step(mj_model, data)
    weight = MODEL.total_mass * 9.80665  # [N]
    touch = sum(data.sensor(f"{side}_sole_touch").data[0] for side in SIDES)
    assert touch == pytest.approx(weight, rel=0.01)
    com = data.sensor("com").data
    assert com[2] == pytest.approx(0.26, abs=0.003)
    assert abs(com[0]) < 0.01 and abs(com[1]) < 1e-9
    assert np.max(np.abs(data.qvel)) < 1e-3  # [m/s, rad/s] at rest


def test_walking_posture_com_in_mujoco(mj_model) -> None:
    """MuJoCo's COM sensor at the walking keyframe is 0.25995 m high, like the numpy model."""
    data = mujoco.MjData(mj_model)
    mujoco.mj_resetDataKeyframe(mj_model, data, 0)
    mujoco.mj_forward(mj_model, data)
    posture = walking_posture(MODEL)
    expected = whole_body_com(MODEL, posture.pelvis_pose, posture.left_leg_joint_angles,
                              posture.right_leg_joint_angles)
    np.testing.assert_allclose(data.sensor("com").data, expected, atol=1e-12)
    assert expected[2] == pytest.approx(0.25995, abs=1e-5)

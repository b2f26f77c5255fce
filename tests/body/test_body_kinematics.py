"""Tests of morphwalk.body.kinematics: FK, closed-form IK, reach errors, clamping and the Jacobian."""

from __future__ import annotations

import math

import numpy as np
import pytest

from morphwalk.body import (
    SIDES,
    HumanoidModel,
    Pose,
    UnreachableError,
    default_humanoid,
    leg_forward_kinematics,
    leg_inverse_kinematics,
    leg_jacobian,
    quaternion_from_rotation,
    rotation_from_rpy,
    rotation_z,
)
from morphwalk.errors import MorphwalkError, ParameterError

MODEL = default_humanoid()
SAMPLES_PER_LEG = 300  # 600 in total
MARGIN = 0.02  # [rad] keep random angles this far inside the limits (and the knee off its straight singularity)


def random_pelvis(rng: np.random.Generator) -> Pose:
    roll, pitch = rng.uniform(-0.6, 0.6, 2)
    return Pose(rng.uniform(-1.0, 1.0, 3), rotation_from_rpy(roll, pitch, rng.uniform(-math.pi, math.pi)))


def random_angles(rng: np.random.Generator, side: str) -> np.ndarray:
    limits = MODEL.joint_limits(side)
    return rng.uniform(limits[:, 0] + MARGIN, limits[:, 1] - MARGIN)


def test_zero_angles_give_a_straight_vertical_leg() -> None:
    """At zero angles every link is aligned with the pelvis and the sole is 0.25 m below the hip."""
    pelvis = Pose([0.1, 0.2, 0.3], np.eye(3))
    for side, sign in (("left", 1.0), ("right", -1.0)):
        frames = leg_forward_kinematics(MODEL, side, pelvis, np.zeros(6))
        np.testing.assert_allclose(frames.hip_position_in_world, [0.1, 0.2 + sign * 0.05, 0.3], atol=1e-15)
        np.testing.assert_allclose(frames.knee_position_in_world, [0.1, 0.2 + sign * 0.05, 0.19], atol=1e-15)
        np.testing.assert_allclose(frames.ankle_position_in_world, [0.1, 0.2 + sign * 0.05, 0.08], atol=1e-15)
        np.testing.assert_allclose(frames.sole_pose.position, [0.1, 0.2 + sign * 0.05, 0.05], atol=1e-15)
        np.testing.assert_allclose(frames.link_rotations_in_world, np.broadcast_to(np.eye(3), (6, 3, 3)), atol=0)


def test_knee_and_pitch_signs() -> None:
    """Negative hip pitch swings the thigh forward, a positive knee folds the shank back, +roll moves the foot out."""
    pelvis = Pose(np.zeros(3), np.eye(3))
    frames = leg_forward_kinematics(MODEL, "left", pelvis, [0.0, 0.0, -0.6, 1.2, -0.6, 0.0])
    assert frames.knee_position_in_world[0] == pytest.approx(0.11 * math.sin(0.6), abs=1e-15)
    assert frames.ankle_position_in_world[0] == pytest.approx(0.0, abs=1e-15)
    np.testing.assert_allclose(frames.sole_pose.rotation, np.eye(3), atol=1e-15)
    frames = leg_forward_kinematics(MODEL, "left", pelvis, [0.0, 0.3, 0.0, 0.0, 0.0, 0.0])
    assert frames.ankle_position_in_world[1] == pytest.approx(0.05 + 0.22 * math.sin(0.3), abs=1e-15)


def test_right_leg_is_the_mirror_of_the_left_leg() -> None:
    """Mirroring the angles (roll and yaw negated) mirrors every frame position in the pelvis x-z plane."""
    rng = np.random.default_rng(7)
    pelvis = Pose(np.zeros(3), np.eye(3))
    mirror_angles = np.array([-1.0, -1.0, 1.0, 1.0, 1.0, -1.0])
    for _ in range(50):
        angles = random_angles(rng, "left")
        left = leg_forward_kinematics(MODEL, "left", pelvis, angles)
        right = leg_forward_kinematics(MODEL, "right", pelvis, angles * mirror_angles)
        np.testing.assert_allclose(right.link_positions_in_world, left.link_positions_in_world * [1, -1, 1], atol=1e-15)


@pytest.mark.parametrize("side", SIDES)
def test_angles_fk_ik_give_the_same_angles(side: str) -> None:
    """Joint angles -> FK -> IK returns the same angles to 1e-9 rad over random configurations."""
    rng = np.random.default_rng(20240 + (side == "right"))
    worst = 0.0
    for _ in range(SAMPLES_PER_LEG):
        angles = random_angles(rng, side)
        pelvis = random_pelvis(rng)
        sole = leg_forward_kinematics(MODEL, side, pelvis, angles).sole_pose
        solution = leg_inverse_kinematics(MODEL, side, pelvis, sole)
        assert not solution.clamped
        worst = max(worst, float(np.max(np.abs(solution.joint_angles - angles))))
    assert worst < 1e-9


@pytest.mark.parametrize("side", SIDES)
def test_pose_ik_fk_gives_the_same_pose(side: str) -> None:
    """Random flat sole poses -> IK -> FK returns the pose to 1e-9 m and rad; at least 300 of them are reachable."""
    rng = np.random.default_rng(31 + (side == "right"))
    sign = 1.0 if side == "left" else -1.0
    reached = 0
    for _ in range(600):
        yaw = rng.uniform(-math.pi, math.pi)
        pelvis = Pose(np.append(rng.uniform(-0.5, 0.5, 2), 0.21), rotation_z(yaw))
        offset_in_pelvis = np.array([rng.uniform(-0.1, 0.1), sign * rng.uniform(-0.03, 0.15),
                                     rng.uniform(-0.21, -0.08)])
        target = Pose.from_yaw(pelvis.position + pelvis.rotation @ offset_in_pelvis, yaw + rng.uniform(-0.5, 0.5))
        try:
            solution = leg_inverse_kinematics(MODEL, side, pelvis, target)
        except UnreachableError:
            continue
        reached += 1
        sole = leg_forward_kinematics(MODEL, side, pelvis, solution.joint_angles).sole_pose
        np.testing.assert_allclose(sole.position, target.position, rtol=0, atol=1e-9)
        np.testing.assert_allclose(sole.rotation, target.rotation, rtol=0, atol=1e-9)
        limits = MODEL.joint_limits(side)
        assert np.all(solution.joint_angles >= limits[:, 0]) and np.all(solution.joint_angles <= limits[:, 1])
    assert reached >= 300


def test_ik_accepts_a_full_rotation_and_x_y_z_yaw() -> None:
    """A tilted sole target is reached exactly, and (x, y, z, yaw) equals Pose.from_yaw."""
    pelvis = Pose([0.0, 0.0, 0.21], np.eye(3))
    tilted = Pose([0.02, 0.06, 0.01], rotation_from_rpy(0.1, -0.2, 0.3))
    solution = leg_inverse_kinematics(MODEL, "left", pelvis, tilted)
    sole = leg_forward_kinematics(MODEL, "left", pelvis, solution.joint_angles).sole_pose
    np.testing.assert_allclose(sole.rotation, tilted.rotation, atol=1e-12)
    np.testing.assert_allclose(sole.position, tilted.position, atol=1e-12)
    by_tuple = leg_inverse_kinematics(MODEL, "left", pelvis, (0.02, 0.06, 0.0, 0.3)).joint_angles
    by_pose = leg_inverse_kinematics(MODEL, "left", pelvis, Pose.from_yaw([0.02, 0.06, 0.0], 0.3)).joint_angles
    np.testing.assert_array_equal(by_tuple, by_pose)


def test_ik_of_the_walking_posture() -> None:
    """Soles flat under the hips at the walking pelvis height give hip and ankle pitch = -knee/2."""
    pelvis = Pose([0.0, 0.0, MODEL.walking_pelvis_height], np.eye(3))
    solution = leg_inverse_kinematics(MODEL, "left", pelvis, (0.0, 0.05, 0.0, 0.0))
    np.testing.assert_allclose(solution.joint_angles, [0.0, 0.0, -0.6, 1.2, -0.6, 0.0], atol=1e-12)


def test_too_far_target_raises_a_message_with_target_and_reach() -> None:
    """A sole 0.30 m below the hip is out of the 0.22 m reach; the message names target and reach."""
    pelvis = Pose([0.0, 0.0, 0.3], np.eye(3))
    expected = (
        r"^left sole target \[0.0000, 0.0500, -0.0300\] m in world is out of reach: the hip-to-ankle distance "
        r"0.3000 m is outside the leg's reach \[0.0797, 0.2200\] m \(thigh 0.1100 m, shank 0.1100 m, knee limits "
        r"\[0.0000, 2.4000\] rad\); pass clamp=True for the nearest reachable configuration$"
    )
    with pytest.raises(UnreachableError, match=expected) as info:
        leg_inverse_kinematics(MODEL, "left", pelvis, (0.0, 0.05, -0.03, 0.0))
    assert isinstance(info.value, MorphwalkError)
    assert info.value.hip_to_ankle_distance == pytest.approx(0.30, abs=1e-15)
    assert info.value.reach == pytest.approx((0.0797187, 0.22), abs=1e-7)
    assert info.value.side == "left"


def test_too_close_target_raises() -> None:
    """A sole whose ankle would be 0.05 m from the hip needs more than the knee's 2.4 rad."""
    pelvis = Pose([0.0, 0.0, 0.08], np.eye(3))
    with pytest.raises(UnreachableError, match=r"hip-to-ankle distance 0.0500 m is outside the leg's reach"):
        leg_inverse_kinematics(MODEL, "right", pelvis, (0.0, -0.05, 0.0, 0.0))


def test_joint_limit_violation_raises_a_message_naming_the_joint() -> None:
    """A foot turned 1.0 rad inward needs hip yaw -1.0 rad, beyond the -0.8 rad limit."""
    pelvis = Pose([0.0, 0.0, 0.21], np.eye(3))
    expected = (
        r"^left sole target \[0.0000, 0.0500, 0.0000\] m in world is out of reach: it needs left hip_yaw = "
        r"-1.0000 rad, outside its limits \[-0.8000, 0.8000\] rad"
    )
    with pytest.raises(UnreachableError, match=expected):
        leg_inverse_kinematics(MODEL, "left", pelvis, (0.0, 0.05, 0.0, -1.0))


def test_clamp_returns_the_nearest_reachable_configuration() -> None:
    """Clamping a target 0.08 m too low stretches the leg to the 0.22 m reach: 0.08 m short, angles in limits."""
    pelvis = Pose([0.0, 0.0, 0.3], np.eye(3))
    solution = leg_inverse_kinematics(MODEL, "left", pelvis, (0.0, 0.05, -0.03, 0.0), clamp=True)
    assert solution.clamped
    np.testing.assert_allclose(solution.joint_angles, np.zeros(6), atol=1e-12)
    assert solution.sole_position_error == pytest.approx(0.08, abs=1e-12)
    assert solution.sole_rotation_error == pytest.approx(0.0, abs=1e-12)
    # Joint-limit clamp: hip yaw stops at -0.8 rad, the sole is 0.2 rad off in yaw.
    solution = leg_inverse_kinematics(MODEL, "left", Pose([0.0, 0.0, 0.21], np.eye(3)), (0.0, 0.05, 0.0, -1.0),
                                      clamp=True)
    assert solution.clamped
    assert solution.joint_angles[0] == pytest.approx(-0.8, abs=1e-15)
    assert solution.sole_rotation_error == pytest.approx(0.2, abs=1e-12)


def test_clamped_results_respect_joint_limits() -> None:
    """With clamp=True every result, for random far-off targets too, lies within the joint limits."""
    rng = np.random.default_rng(5)
    for side in SIDES:
        limits = MODEL.joint_limits(side)
        for _ in range(200):
            pelvis = random_pelvis(rng)
            target = Pose(pelvis.position + rng.uniform(-0.4, 0.4, 3), rotation_from_rpy(*rng.uniform(-1.5, 1.5, 3)))
            angles = leg_inverse_kinematics(MODEL, side, pelvis, target, clamp=True).joint_angles
            assert np.all(angles >= limits[:, 0]) and np.all(angles <= limits[:, 1])


def test_ik_with_hip_and_sole_offsets() -> None:
    """The closed form also holds with a hip point below/behind the pelvis origin and an off-centre sole."""
    model = HumanoidModel(hip_offset_in_pelvis=(-0.01, 0.045, -0.03), sole_center_offset=(0.012, -0.004),
                          thigh_length=0.12, shank_length=0.105)
    rng = np.random.default_rng(11)
    for side in SIDES:
        limits = model.joint_limits(side)
        for _ in range(100):
            angles = rng.uniform(limits[:, 0] + MARGIN, limits[:, 1] - MARGIN)
            pelvis = random_pelvis(rng)
            sole = leg_forward_kinematics(model, side, pelvis, angles).sole_pose
            np.testing.assert_allclose(leg_inverse_kinematics(model, side, pelvis, sole).joint_angles, angles,
                                       rtol=0, atol=1e-9)


def test_jacobian_matches_finite_differences() -> None:
    """The geometric Jacobian equals central differences of the sole position and orientation."""
    rng = np.random.default_rng(3)
    step = 1e-6  # [rad]
    for side in SIDES:
        for _ in range(20):
            angles = random_angles(rng, side)
            pelvis = random_pelvis(rng)
            jacobian = leg_jacobian(MODEL, side, pelvis, angles)
            rotation = leg_forward_kinematics(MODEL, side, pelvis, angles).sole_pose.rotation
            numeric = np.empty((6, 6))
            for j in range(6):
                plus, minus = angles.copy(), angles.copy()
                plus[j] += step
                minus[j] -= step
                sole_plus = leg_forward_kinematics(MODEL, side, pelvis, plus).sole_pose
                sole_minus = leg_forward_kinematics(MODEL, side, pelvis, minus).sole_pose
                numeric[:3, j] = (sole_plus.position - sole_minus.position) / (2 * step)
                skew = (sole_plus.rotation - sole_minus.rotation) / (2 * step) @ rotation.T  # skew(angular velocity)
                numeric[3:, j] = [skew[2, 1], skew[0, 2], skew[1, 0]]
            np.testing.assert_allclose(jacobian, numeric, rtol=0, atol=1e-8)


def test_pose_validation_messages() -> None:
    """Poses reject bad shapes and non-rotations with a message saying what is expected."""
    with pytest.raises(ParameterError, match=r"must be 3 finite numbers \[m\]"):
        Pose([0.0, 0.0], np.eye(3))
    with pytest.raises(ParameterError, match=r"^pose rotation is not a rotation matrix .*det = \+1$"):
        Pose(np.zeros(3), np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ParameterError, match=r"must be a Pose or \(x, y, z, yaw\)"):
        leg_inverse_kinematics(MODEL, "left", Pose(np.zeros(3), np.eye(3)), (0.0, 0.05, 0.0))
    with pytest.raises(ParameterError, match=r"left leg joint angles must be 6 finite numbers"):
        leg_forward_kinematics(MODEL, "left", Pose(np.zeros(3), np.eye(3)), np.zeros(5))


def test_quaternion_round_trip() -> None:
    """quaternion_from_rotation gives a unit (w, x, y, z) quaternion with w >= 0 that rebuilds the matrix."""
    rng = np.random.default_rng(2)
    for _ in range(200):
        rotation = rotation_from_rpy(*rng.uniform(-math.pi, math.pi, 3))
        w, x, y, z = quaternion_from_rotation(rotation)
        rebuilt = np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ])
        assert w >= 0.0
        np.testing.assert_allclose(rebuilt, rotation, atol=1e-14)

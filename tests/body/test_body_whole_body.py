"""Tests of morphwalk.body.whole_body: whole-body COM and the COM-and-feet inverse kinematics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from morphwalk.body import (
    ConvergenceError,
    Pose,
    UnreachableError,
    default_humanoid,
    leg_forward_kinematics,
    leg_inverse_kinematics,
    rotation_from_rpy,
    solve_whole_body,
    walking_posture,
    whole_body_com,
)
from morphwalk.errors import ParameterError

MODEL = default_humanoid()


def reference_com(pelvis: Pose, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """COM summed body by body from the link frames, independently of the module's vectorised sum."""
    total = np.zeros(3)
    for body in MODEL.upper_bodies:
        total += body.link.mass * (pelvis.position + pelvis.rotation @ body.com_in_pelvis)
    for side, angles in (("left", left), ("right", right)):
        frames = leg_forward_kinematics(MODEL, side, pelvis, angles)
        sign = 1.0 if side == "left" else -1.0
        for i, link in enumerate(MODEL.leg_links):
            com_in_link = np.array(link.com_in_link) * [1.0, sign, 1.0]
            total += link.mass * (frames.link_positions_in_world[i] + frames.link_rotations_in_world[i] @ com_in_link)
    return total / MODEL.total_mass


def walking_case(rng: np.random.Generator) -> tuple[np.ndarray, Pose, Pose, float]:
    """A COM and feet typical of walking, anywhere on the floor and at any heading.

    Feet 0.10 m apart sideways and up to 0.10 m apart fore-aft, one of them up to 0.02 m above the
    floor, feet yawed +-0.15 rad from the heading; COM 0.26 m high, fore-aft anywhere between the
    feet and up to 0.05 m to either side of the middle (over either foot).
    """
    heading = rng.uniform(-math.pi, math.pi)
    origin = rng.uniform(-2.0, 2.0, 2)
    cos_h, sin_h = math.cos(heading), math.sin(heading)

    def world(x: float, y: float) -> np.ndarray:
        return origin + np.array([cos_h * x - sin_h * y, sin_h * x + cos_h * y])

    stride = rng.uniform(-0.1, 0.1)  # [m] left foot ahead of the right one when > 0
    lift_left, lift_right = (rng.uniform(0.0, 0.02), 0.0) if rng.random() < 0.5 else (0.0, rng.uniform(0.0, 0.02))
    left = Pose.from_yaw([*world(0.5 * stride, 0.05), lift_left], heading + rng.uniform(-0.15, 0.15))
    right = Pose.from_yaw([*world(-0.5 * stride, -0.05), lift_right], heading + rng.uniform(-0.15, 0.15))
    com = np.array([*world(rng.uniform(-0.5, 0.5) * abs(stride), rng.uniform(-0.05, 0.05)), 0.26])
    return com, left, right, heading + rng.uniform(-0.1, 0.1)


def test_whole_body_com_matches_a_body_by_body_sum() -> None:
    """The COM is the mass-weighted mean of all 17 link COMs, for random pelvis poses and angles."""
    rng = np.random.default_rng(8)
    for _ in range(100):
        pelvis = Pose(rng.uniform(-1, 1, 3), rotation_from_rpy(*rng.uniform(-math.pi, math.pi, 3)))
        left = rng.uniform(MODEL.joint_limits("left")[:, 0], MODEL.joint_limits("left")[:, 1])
        right = rng.uniform(MODEL.joint_limits("right")[:, 0], MODEL.joint_limits("right")[:, 1])
        np.testing.assert_allclose(whole_body_com(MODEL, pelvis, left, right), reference_com(pelvis, left, right),
                                   rtol=0, atol=1e-15)


def test_solve_reaches_walking_com_targets() -> None:
    """Over 300 random walking configurations the COM residual is < 1e-9 m within 7 iterations, and the
    legs reach their soles exactly with joint angles within limits."""
    rng = np.random.default_rng(2026)
    worst_residual, worst_iterations = 0.0, 0
    for _ in range(300):
        com, left, right, yaw = walking_case(rng)
        solution = solve_whole_body(MODEL, com, left, right, yaw)
        worst_residual = max(worst_residual, solution.com_residual)
        worst_iterations = max(worst_iterations, solution.iterations)
        reached = whole_body_com(MODEL, solution.posture.pelvis_pose, solution.posture.left_leg_joint_angles,
                                 solution.posture.right_leg_joint_angles)
        np.testing.assert_allclose(reached, com, rtol=0, atol=1e-9)
        np.testing.assert_allclose(solution.pelvis_rotation_in_world, rotation_from_rpy(0.0, 0.0, yaw), atol=1e-15)
        for side, pose, angles in (("left", left, solution.posture.left_leg_joint_angles),
                                   ("right", right, solution.posture.right_leg_joint_angles)):
            sole = leg_forward_kinematics(MODEL, side, solution.posture.pelvis_pose, angles).sole_pose
            np.testing.assert_allclose(sole.position, pose.position, rtol=0, atol=1e-12)
            limits = MODEL.joint_limits(side)
            assert np.all(angles >= limits[:, 0]) and np.all(angles <= limits[:, 1])
    assert worst_residual < 1e-9
    assert worst_iterations <= 7


def test_solve_with_fixed_pelvis_height_matches_x_and_y() -> None:
    """With the pelvis height given the COM's x and y are met; the pelvis stays at that height."""
    rng = np.random.default_rng(4)
    for _ in range(50):
        com, left, right, yaw = walking_case(rng)
        solution = solve_whole_body(MODEL, com, left, right, yaw, pelvis_height=0.205)
        assert solution.pelvis_position_in_world[2] == 0.205
        np.testing.assert_allclose(solution.com_position_in_world[:2], com[:2], rtol=0, atol=1e-9)
        assert solution.com_residual == pytest.approx(float(np.linalg.norm(solution.com_error_in_world[:2])), abs=0)


def test_warm_start_from_the_previous_solution() -> None:
    """In a 1 kHz control loop (COM moving 0.15 mm per step) reusing the last solution's pelvis and
    Jacobian takes at most 3 updates and fewer in total than cold starts, landing on the same pelvis."""
    left, right = (0.03, 0.05, 0.0, 0.0), (-0.03, -0.05, 0.01, 0.0)
    previous = None
    warm_iterations, cold_iterations = [], []
    for k in range(100):
        com = np.array([-0.03 + 0.00015 * k, 0.03 * math.sin(k / 30), 0.26])
        cold = solve_whole_body(MODEL, com, left, right, 0.0)
        warm = solve_whole_body(MODEL, com, left, right, 0.0, initial_pelvis=previous)
        np.testing.assert_allclose(warm.pelvis_position_in_world, cold.pelvis_position_in_world, rtol=0, atol=1e-8)
        assert warm.com_residual < 1e-9
        warm_iterations.append(warm.iterations)
        cold_iterations.append(cold.iterations)
        previous = warm
    assert max(warm_iterations[1:]) <= 3
    assert sum(warm_iterations) < 0.8 * sum(cold_iterations)
    by_position = solve_whole_body(MODEL, com, left, right, 0.0, initial_pelvis=previous.pelvis_position_in_world)
    assert by_position.com_residual < 1e-9


def test_walking_posture_is_a_fixed_point() -> None:
    """Asking for the walking posture's own COM with its feet returns the walking posture."""
    posture = walking_posture(MODEL, pelvis_xy=(0.3, -0.2), pelvis_yaw=0.4)
    com = whole_body_com(MODEL, posture.pelvis_pose, posture.left_leg_joint_angles, posture.right_leg_joint_angles)
    feet = [leg_forward_kinematics(MODEL, side, posture.pelvis_pose, angles).sole_pose
            for side, angles in (("left", posture.left_leg_joint_angles), ("right", posture.right_leg_joint_angles))]
    solution = solve_whole_body(MODEL, com, feet[0], feet[1], 0.4)
    np.testing.assert_allclose(solution.pelvis_position_in_world, posture.pelvis_pose.position, atol=1e-9)
    np.testing.assert_allclose(solution.joint_angles, posture.joint_angles, atol=1e-7)


def test_unreachable_com_raises_with_the_targets() -> None:
    """A COM 0.32 m high cannot be reached with both feet on the floor (legs 0.22 m + ankles 0.03 m)."""
    with pytest.raises(UnreachableError, match=r"^COM target \[0.0000, 0.0000, 0.3200\] m in world cannot be "
                       r"reached with the left sole at \[0.0000, 0.0500, 0.0000\] m and the right sole at "
                       r"\[0.0000, -0.0500, 0.0000\] m .*out of reach: the hip-to-ankle distance .* is outside the "
                       r"leg's reach \[0.0797, 0.2200\] m"):
        solve_whole_body(MODEL, [0.0, 0.0, 0.32], (0.0, 0.05, 0.0, 0.0), (0.0, -0.05, 0.0, 0.0), 0.0)
    with pytest.raises(UnreachableError):
        solve_whole_body(MODEL, [0.0, 0.25, 0.26], (0.0, 0.05, 0.0, 0.0), (0.0, -0.05, 0.0, 0.0), 0.0)


def test_convergence_error_keeps_the_last_iterate() -> None:
    """With one update allowed from a poor guess the solve fails and hands back its last iterate."""
    with pytest.raises(ConvergenceError, match=r"did not converge: residual .* m > tolerance 1e-12 m after 1 "
                       r"iterations") as info:
        solve_whole_body(MODEL, [0.02, 0.03, 0.26], (0.05, 0.05, 0.0, 0.0), (-0.05, -0.05, 0.0, 0.0), 0.0,
                         initial_pelvis=[0.0, 0.0, 0.205], tolerance=1e-12, max_iterations=1)
    assert info.value.last_solution.iterations == 1
    assert info.value.last_solution.com_residual < 1e-3


def test_solve_validates_its_inputs() -> None:
    """Bad inputs raise ParameterError naming the argument."""
    feet = ((0.0, 0.05, 0.0, 0.0), (0.0, -0.05, 0.0, 0.0))
    with pytest.raises(ParameterError, match=r"^com_target_in_world = \[0.0, 0.26\] must be 3 finite numbers"):
        solve_whole_body(MODEL, [0.0, 0.26], *feet, 0.0)
    with pytest.raises(ParameterError, match=r"^tolerance = 0.0 must be > 0 \[m\]$"):
        solve_whole_body(MODEL, [0.0, 0.0, 0.26], *feet, 0.0, tolerance=0.0)
    with pytest.raises(ParameterError, match=r"^pelvis_yaw = nan must be finite \[rad\]$"):
        solve_whole_body(MODEL, [0.0, 0.0, 0.26], *feet, math.nan)


def test_leg_ik_and_whole_body_agree() -> None:
    """The joint angles of a solution are the closed-form IK of each sole from the solved pelvis."""
    solution = solve_whole_body(MODEL, [0.01, -0.02, 0.26], (0.04, 0.05, 0.015, 0.1), (-0.04, -0.05, 0.0, 0.0), 0.05)
    left = leg_inverse_kinematics(MODEL, "left", solution.posture.pelvis_pose, (0.04, 0.05, 0.015, 0.1))
    np.testing.assert_array_equal(left.joint_angles, solution.posture.left_leg_joint_angles)

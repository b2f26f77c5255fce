"""Whole-body COM and the inverse kinematics from a desired COM and feet.

The point-mass controller gives a desired COM and two sole poses; :func:`solve_whole_body` finds the
pelvis position (torso upright, heading ``pelvis_yaw``) whose legs, solved in closed form to reach
the soles, put the whole-body COM at the desired point. The COM is a smooth function of the pelvis
position with a nearly constant Jacobian (moving the pelvis moves the upper body rigidly and the legs
partly), so a Newton iteration converges to 1e-9 m in a few steps. It starts from the Jacobian of the
walking posture (central differences, computed once per model and turned to the pelvis heading)
and refines it with Broyden's rank-one updates.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from morphwalk.errors import MorphwalkError, ParameterError

from .kinematics import (
    Pose,
    UnreachableError,
    _chains,
    _format_vector,
    _leg_ik,
    as_pose,
    leg_forward_kinematics,
    rotation_z,
)
from .model import HumanoidModel


class ConvergenceError(MorphwalkError):
    """The whole-body solve did not reach its tolerance; ``last_solution`` holds the last iterate."""

    def __init__(self, message: str, last_solution: WholeBodySolution) -> None:
        super().__init__(message)
        self.last_solution = last_solution


@dataclass(frozen=True, eq=False)
class Posture:
    """Configuration of the whole robot.

    Attributes:
        pelvis_pose: Pose of the pelvis frame in the world.
        left_leg_joint_angles: Six left-leg joint angles in [rad].
        right_leg_joint_angles: Six right-leg joint angles in [rad].
    """

    pelvis_pose: Pose
    left_leg_joint_angles: np.ndarray
    right_leg_joint_angles: np.ndarray

    def __post_init__(self) -> None:
        if not isinstance(self.pelvis_pose, Pose):
            raise ParameterError(f"pelvis_pose = {self.pelvis_pose!r} must be a Pose")
        for name in ("left_leg_joint_angles", "right_leg_joint_angles"):
            angles = np.array(_check_angles(name, getattr(self, name)))
            angles.flags.writeable = False
            object.__setattr__(self, name, angles)

    @property
    def joint_angles(self) -> np.ndarray:
        """The twelve leg joint angles, left leg first, in [rad], shape (12,)."""
        return np.concatenate([self.left_leg_joint_angles, self.right_leg_joint_angles])

    def __repr__(self) -> str:
        return f"Posture(pelvis_pose={self.pelvis_pose!r})"


@dataclass(frozen=True, eq=False)
class WholeBodySolution:
    """Result of :func:`solve_whole_body`.

    Attributes:
        posture: Pelvis pose and joint angles.
        com_position_in_world: Whole-body COM reached in [m], shape (3,).
        com_target_in_world: Desired COM in [m], shape (3,).
        com_residual: Norm of the COM error over the solved coordinates in [m] (x, y and z; x and y
            only when the pelvis height was given).
        iterations: Number of Newton updates of the pelvis position.
        com_jacobian: The solver's final estimate of d COM / d pelvis position (dimensionless) over
            the solved coordinates, shape (3, 3) or (2, 2); passing this solution as
            ``initial_pelvis`` of the next solve reuses it.
    """

    posture: Posture
    com_position_in_world: np.ndarray
    com_target_in_world: np.ndarray
    com_residual: float
    iterations: int
    com_jacobian: np.ndarray

    @property
    def joint_angles(self) -> np.ndarray:
        """The twelve leg joint angles, left leg first, in [rad], shape (12,)."""
        return self.posture.joint_angles

    @property
    def pelvis_position_in_world(self) -> np.ndarray:
        """Pelvis origin in the world in [m], shape (3,)."""
        return self.posture.pelvis_pose.position

    @property
    def pelvis_rotation_in_world(self) -> np.ndarray:
        """Pelvis orientation in the world, shape (3, 3)."""
        return self.posture.pelvis_pose.rotation

    @property
    def com_error_in_world(self) -> np.ndarray:
        """Reached minus desired COM in [m], shape (3,)."""
        return self.com_position_in_world - self.com_target_in_world

    def __repr__(self) -> str:
        return (f"WholeBodySolution(pelvis={_format_vector(self.pelvis_position_in_world)} m, "
                f"com_residual={self.com_residual:.3g} m, iterations={self.iterations})")


def _com(model: HumanoidModel, pelvis_position: np.ndarray, pelvis_rotation: np.ndarray,
         left_joint_angles: np.ndarray, right_joint_angles: np.ndarray) -> np.ndarray:
    """Whole-body COM in the world [m]: both legs' chains at once; no input checks."""
    joint_offsets, link_coms, link_masses = model.stacked_leg_arrays
    positions, rotations = _chains(joint_offsets, pelvis_position, pelvis_rotation,
                                   np.stack([left_joint_angles, right_joint_angles]))
    link_coms_in_world = positions + np.einsum("lkij,lkj->lki", rotations, link_coms)  # [m]
    moment = np.einsum("lk,lki->i", link_masses, link_coms_in_world)  # [kg m]
    moment += model.upper_body_mass * (pelvis_position + pelvis_rotation @ model.upper_body_com_in_pelvis)
    return moment / model.total_mass


@functools.lru_cache(maxsize=16)
def _walking_reference(model: HumanoidModel) -> tuple[np.ndarray, np.ndarray]:
    """At the walking posture: COM minus pelvis position [m] (3,) and d COM / d pelvis, feet fixed (3, 3)."""
    posture = walking_posture(model)
    pelvis, rotation = posture.pelvis_pose.position, posture.pelvis_pose.rotation
    soles = [leg_forward_kinematics(model, side, posture.pelvis_pose, angles).sole_pose
             for side, angles in (("left", posture.left_leg_joint_angles), ("right", posture.right_leg_joint_angles))]
    step = 1e-6  # [m]
    jacobian = np.empty((3, 3))
    for j in range(3):
        columns = []
        for sign in (1.0, -1.0):
            shifted = pelvis.copy()
            shifted[j] += sign * step
            left, right = (_leg_ik(model, side, model.leg_geometry(side), shifted, rotation, sole.position,
                                   sole.rotation, True)[0]
                           for side, sole in zip(("left", "right"), soles, strict=True))
            columns.append(_com(model, shifted, rotation, left, right))
        jacobian[:, j] = (columns[0] - columns[1]) / (2.0 * step)
    offset = posture_com(model, posture) - pelvis  # [m]
    offset.flags.writeable = False
    jacobian.flags.writeable = False
    return offset, jacobian


def _check_angles(name: str, value: ArrayLike) -> np.ndarray:
    angles = np.asarray(value, dtype=float)
    if angles.shape != (6,) or not np.all(np.isfinite(angles)):
        raise ParameterError(f"{name} must be 6 finite joint angles [rad], got shape {angles.shape}")
    return angles


def _check_point(name: str, value: ArrayLike) -> np.ndarray:
    point = np.array(value, dtype=float)
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        raise ParameterError(f"{name} = {value!r} must be 3 finite numbers (x, y, z) [m]")
    return point


def whole_body_com(model: HumanoidModel, pelvis_pose: Pose, left_leg_joint_angles: ArrayLike,
                   right_leg_joint_angles: ArrayLike) -> np.ndarray:
    """Whole-body centre of mass from all link masses.

    Args:
        model: The humanoid.
        pelvis_pose: Pose of the pelvis frame in the world.
        left_leg_joint_angles: Six left-leg joint angles in [rad].
        right_leg_joint_angles: Six right-leg joint angles in [rad].

    Returns:
        The COM in the world in [m], shape (3,).
    """
    left = _check_angles("left_leg_joint_angles", left_leg_joint_angles)
    right = _check_angles("right_leg_joint_angles", right_leg_joint_angles)
    return _com(model, pelvis_pose.position, pelvis_pose.rotation, left, right)


def posture_com(model: HumanoidModel, posture: Posture) -> np.ndarray:
    """Whole-body COM of a :class:`Posture` in the world in [m], shape (3,)."""
    return whole_body_com(model, posture.pelvis_pose, posture.left_leg_joint_angles, posture.right_leg_joint_angles)


def walking_posture(model: HumanoidModel, pelvis_xy: tuple[float, float] = (0.0, 0.0),
                    pelvis_yaw: float = 0.0) -> Posture:
    """The model's walking posture: upright pelvis, knees bent, soles flat on the floor under the hips.

    Args:
        model: The humanoid.
        pelvis_xy: Horizontal position of the pelvis in [m].
        pelvis_yaw: Heading of the pelvis in [rad].

    Returns:
        The posture; its COM height is :func:`posture_com` ``[2]`` (0.2600 m for the default model).
    """
    angles = model.walking_leg_joint_angles
    position = np.array([pelvis_xy[0], pelvis_xy[1], model.walking_pelvis_height])
    return Posture(Pose(position, rotation_z(pelvis_yaw)), angles.copy(), angles.copy())


def solve_whole_body(model: HumanoidModel, com_target_in_world: ArrayLike, left_foot_pose: Pose | ArrayLike,
                     right_foot_pose: Pose | ArrayLike, pelvis_yaw: float, pelvis_height: float | None = None,
                     initial_pelvis: ArrayLike | WholeBodySolution | None = None, *, tolerance: float = 1e-9,
                     max_iterations: int = 30) -> WholeBodySolution:
    """Pelvis position and leg joint angles that put the whole-body COM at a target.

    The pelvis is kept upright with heading ``pelvis_yaw``; its position is iterated (Newton steps
    with the walking posture's COM Jacobian refined by Broyden updates), solving both legs'
    closed-form IK at every iterate, until the COM error is below ``tolerance``.

    Args:
        model: The humanoid.
        com_target_in_world: Desired whole-body COM (x, y, z) in [m].
        left_foot_pose: Desired left sole pose: a :class:`Pose` or ``(x, y, z, yaw)`` [m, m, m, rad].
        right_foot_pose: Desired right sole pose, same form.
        pelvis_yaw: Heading of the pelvis in [rad].
        pelvis_height: Fixed pelvis height in [m]; then only the COM's x and y are matched. None to
            solve the pelvis height as well, so that the COM height is matched too.
        initial_pelvis: First guess of the pelvis position (x, y, z) in [m], or the previous control
            step's :class:`WholeBodySolution` (its pelvis position and COM Jacobian are reused: the
            fastest warm start); the z of the guess is ignored when ``pelvis_height`` is given. None:
            the walking posture's COM offset from the pelvis gives the guess.
        tolerance: Largest COM error accepted over the solved coordinates in [m].
        max_iterations: Largest number of Newton updates.

    Returns:
        The posture, the COM reached, its residual and the number of iterations.

    Raises:
        UnreachableError: A leg cannot reach its sole at the solution (the COM target is too far from
            the feet, too high or too low).
        ConvergenceError: The tolerance was not met in ``max_iterations`` updates.
    """
    target = _check_point("com_target_in_world", com_target_in_world)
    left_pose = as_pose(left_foot_pose, "left_foot_pose")
    right_pose = as_pose(right_foot_pose, "right_foot_pose")
    if not math.isfinite(pelvis_yaw):
        raise ParameterError(f"pelvis_yaw = {pelvis_yaw!r} must be finite [rad]")
    if pelvis_height is not None and not math.isfinite(pelvis_height):
        raise ParameterError(f"pelvis_height = {pelvis_height!r} must be finite [m] or None")
    if not tolerance > 0.0:
        raise ParameterError(f"tolerance = {tolerance!r} must be > 0 [m]")
    if not (isinstance(max_iterations, int) and max_iterations >= 1):
        raise ParameterError(f"max_iterations = {max_iterations!r} must be an integer >= 1")
    pelvis_rotation = rotation_z(pelvis_yaw)
    solved = slice(0, 3) if pelvis_height is None else slice(0, 2)

    jacobian = None  # d COM / d pelvis over the solved coordinates, dimensionless
    com_offset_in_pelvis, walking_jacobian = _walking_reference(model)  # [m], dimensionless
    if initial_pelvis is None:
        pelvis = target - pelvis_rotation @ com_offset_in_pelvis
    elif isinstance(initial_pelvis, WholeBodySolution):
        pelvis = np.array(initial_pelvis.pelvis_position_in_world)
        if initial_pelvis.com_jacobian.shape == (solved.stop, solved.stop):
            # The previous Jacobian was in the previous heading: turn it to the new one.
            turn = (pelvis_rotation @ initial_pelvis.pelvis_rotation_in_world.T)[solved, solved]
            jacobian = turn @ initial_pelvis.com_jacobian @ turn.T
    else:
        pelvis = _check_point("initial_pelvis", initial_pelvis)
    if pelvis_height is not None:
        pelvis[2] = pelvis_height
    if jacobian is None:
        # The walking posture's Jacobian turned to the heading; Broyden's updates then adapt it.
        jacobian = (pelvis_rotation @ walking_jacobian @ pelvis_rotation.T)[solved, solved]

    left_geometry, right_geometry = model.leg_geometry("left"), model.leg_geometry("right")

    def evaluate(pelvis_position: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]:
        left, left_clamped, _ = _leg_ik(model, "left", left_geometry, pelvis_position, pelvis_rotation,
                                        left_pose.position, left_pose.rotation, True)
        right, right_clamped, _ = _leg_ik(model, "right", right_geometry, pelvis_position, pelvis_rotation,
                                          right_pose.position, right_pose.rotation, True)
        com = _com(model, pelvis_position, pelvis_rotation, left, right)
        return com, (com - target)[solved], left, right, left_clamped or right_clamped

    com, error, left, right, clamped = evaluate(pelvis)
    iterations = 0
    while float(np.linalg.norm(error)) > tolerance and iterations < max_iterations:
        delta = -np.linalg.solve(jacobian, error)  # [m]
        pelvis = pelvis.copy()
        pelvis[solved] += delta
        new_com, new_error, left, right, clamped = evaluate(pelvis)
        # Broyden's update: make the Jacobian map the last step onto the last change of the error.
        jacobian += np.outer(new_error - error - jacobian @ delta, delta) / float(delta @ delta)
        com, error = new_com, new_error
        iterations += 1

    residual = float(np.linalg.norm(error))
    jacobian.flags.writeable = False
    solution = WholeBodySolution(Posture(Pose(pelvis, pelvis_rotation), left, right), com, target, residual,
                                 iterations, jacobian)
    if clamped:
        for side, pose, geometry in (("left", left_pose, left_geometry), ("right", right_pose, right_geometry)):
            # Re-run the failing leg without clamping: it raises the precise reach error.
            try:
                _leg_ik(model, side, geometry, pelvis, pelvis_rotation, pose.position, pose.rotation, False)
            except UnreachableError as exc:
                raise UnreachableError(
                    f"COM target {_format_vector(target)} m in world cannot be reached with the left sole at "
                    f"{_format_vector(left_pose.position)} m and the right sole at "
                    f"{_format_vector(right_pose.position)} m (pelvis at {_format_vector(pelvis)} m): {exc}",
                    side=exc.side, target_position_in_world=exc.target_position_in_world,
                    hip_to_ankle_distance=exc.hip_to_ankle_distance, reach=exc.reach) from exc
    if residual > tolerance:
        raise ConvergenceError(
            f"whole-body solve for COM target {_format_vector(target)} m did not converge: residual "
            f"{residual:.3g} m > tolerance {tolerance:.3g} m after {iterations} iterations", solution)
    return solution

"""Leg kinematics: forward kinematics, closed-form inverse kinematics and the Jacobian.

The leg is ``pelvis -Rz(q0)- Rx(q1)- Ry(q2) -thigh- Ry(q3) -shank- Ry(q4)- Rx(q5) -foot``, so the foot
orientation is ``R_foot = R_pelvis Rz(q0) Rx(q1) Ry(q2 + q3 + q4) Rx(q5)``. Because the hip axes meet
at the hip point and the ankle axes at the ankle point, the inverse kinematics is closed-form: the
hip-to-ankle distance gives the knee, the hip seen from the ankle gives the two ankle angles, and
the remaining hip rotation ``Rz Rx Ry`` gives the three hip angles.

Branch. The solution returned has the knee bent forward (knee in [0, pi)), the ankle roll in
(-pi/2, pi/2] and the hip roll in (-pi/2, pi/2); the model's joint limits (validated by
:class:`~morphwalk.body.model.HumanoidModel`) lie inside this branch, so within the limits the
solution is unique.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from morphwalk.errors import MorphwalkError, ParameterError

from .model import LEG_JOINT_AXIS_INDEX, LEG_JOINT_NAMES, HumanoidModel, LegGeometry, check_side

#: Tolerance on the joint limits [rad]: angles this close outside a limit are put on the limit.
JOINT_LIMIT_TOLERANCE = 1e-9
_ROTATION_TOLERANCE = 1e-6


class UnreachableError(MorphwalkError, ValueError):
    """A foot (or COM) target cannot be reached within the leg's length and joint limits.

    Attributes:
        side: ``"left"`` or ``"right"``.
        target_position_in_world: The requested sole position in [m].
        hip_to_ankle_distance: Distance the leg would have to span in [m].
        reach: ``(min, max)`` hip-to-ankle distance allowed by the knee limits in [m].
    """

    def __init__(self, message: str, *, side: str, target_position_in_world: np.ndarray,
                 hip_to_ankle_distance: float, reach: tuple[float, float]) -> None:
        super().__init__(message)
        self.side = side
        self.target_position_in_world = target_position_in_world
        self.hip_to_ankle_distance = hip_to_ankle_distance
        self.reach = reach


# ---------------------------------------------------------------------- rotations
def rotation_x(angle: float) -> np.ndarray:
    """Rotation matrix about x by ``angle`` in [rad], shape (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_y(angle: float) -> np.ndarray:
    """Rotation matrix about y by ``angle`` in [rad], shape (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotation_z(angle: float) -> np.ndarray:
    """Rotation matrix about z by ``angle`` in [rad], shape (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` from angles in [rad], shape (3, 3)."""
    return rotation_z(yaw) @ rotation_y(pitch) @ rotation_x(roll)


def yaw_of(rotation: ArrayLike) -> float:
    """Heading in [rad] of a rotation matrix: the angle of its x axis projected on the floor."""
    matrix = np.asarray(rotation, dtype=float)
    return math.atan2(matrix[1, 0], matrix[0, 0])


def quaternion_from_rotation(rotation: ArrayLike) -> np.ndarray:
    """Unit quaternion (w, x, y, z) with w >= 0 of a rotation matrix (MuJoCo's convention)."""
    m = np.asarray(rotation, dtype=float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = np.array([0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s])
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = np.array([(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s])
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = np.array([(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s])
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = np.array([(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s])
    q /= np.linalg.norm(q)
    return -q if q[0] < 0.0 else q


def rotation_angle_between(rotation_a: ArrayLike, rotation_b: ArrayLike) -> float:
    """Angle in [rad] of the rotation that takes ``rotation_a`` to ``rotation_b``."""
    relative = np.asarray(rotation_a, dtype=float).T @ np.asarray(rotation_b, dtype=float)
    cos_angle = 0.5 * (np.trace(relative) - 1.0)
    sin_angle = 0.5 * np.linalg.norm([relative[2, 1] - relative[1, 2], relative[0, 2] - relative[2, 0],
                                      relative[1, 0] - relative[0, 1]])
    return math.atan2(sin_angle, cos_angle)


# ---------------------------------------------------------------------- poses
@dataclass(frozen=True, eq=False)
class Pose:
    """Position and orientation of a frame in the world.

    Attributes:
        position: Origin of the frame in the world in [m], shape (3,).
        rotation: Orientation of the frame in the world (columns are its axes), shape (3, 3).
    """

    position: np.ndarray
    rotation: np.ndarray

    def __post_init__(self) -> None:
        position = np.array(self.position, dtype=float)
        rotation = np.array(self.rotation, dtype=float)
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            raise ParameterError(f"pose position {self.position!r} must be 3 finite numbers [m]")
        if rotation.shape != (3, 3) or not np.all(np.isfinite(rotation)):
            raise ParameterError(f"pose rotation must be a finite 3x3 matrix, got shape {rotation.shape}")
        orthogonality = float(np.max(np.abs(rotation.T @ rotation - np.eye(3))))
        if orthogonality > _ROTATION_TOLERANCE or np.linalg.det(rotation) <= 0.0:
            raise ParameterError(
                f"pose rotation is not a rotation matrix (|R^T R - I| = {orthogonality:.3g}, "
                f"det = {np.linalg.det(rotation):.6g}); expected an orthonormal matrix with det = +1"
            )
        position.flags.writeable = False
        rotation.flags.writeable = False
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "rotation", rotation)

    @classmethod
    def from_yaw(cls, position: ArrayLike, yaw: float = 0.0) -> Pose:
        """A level pose (roll = pitch = 0) at ``position`` [m] heading ``yaw`` [rad]."""
        return cls(np.asarray(position, dtype=float), rotation_z(float(yaw)))

    @property
    def yaw(self) -> float:
        """Heading of the frame's x axis on the floor in [rad]."""
        return yaw_of(self.rotation)

    def __repr__(self) -> str:
        x, y, z = self.position
        return f"Pose(position=[{x:.4f}, {y:.4f}, {z:.4f}] m, yaw={self.yaw:.4f} rad)"


def as_pose(value: Pose | ArrayLike, name: str = "pose") -> Pose:
    """Accept a :class:`Pose` or ``(x, y, z, yaw)`` in [m, m, m, rad] and return a :class:`Pose`."""
    if isinstance(value, Pose):
        return value
    array = np.asarray(value, dtype=float)
    if array.shape != (4,):
        raise ParameterError(f"{name} = {value!r} must be a Pose or (x, y, z, yaw) in [m, m, m, rad]")
    return Pose.from_yaw(array[:3], float(array[3]))


def _check_joint_angles(joint_angles: ArrayLike, side: str) -> np.ndarray:
    angles = np.asarray(joint_angles, dtype=float)
    if angles.shape != (6,) or not np.all(np.isfinite(angles)):
        raise ParameterError(
            f"{side} leg joint angles must be 6 finite numbers {list(LEG_JOINT_NAMES)} [rad], got shape {angles.shape}"
        )
    return angles


# ---------------------------------------------------------------------- forward kinematics
@dataclass(frozen=True, eq=False)
class LegFrames:
    """All frames of one leg from forward kinematics, in the world.

    Attributes:
        side: ``"left"`` or ``"right"``.
        joint_angles: The six joint angles in [rad].
        link_positions_in_world: Origin of each link frame (hip yaw link ... foot) in [m], shape (6, 3).
        link_rotations_in_world: Orientation of each link frame, shape (6, 3, 3).
        sole_pose: Pose of the sole frame (centre of the sole's bottom face).
    """

    side: str
    joint_angles: np.ndarray
    link_positions_in_world: np.ndarray
    link_rotations_in_world: np.ndarray
    sole_pose: Pose

    @property
    def hip_position_in_world(self) -> np.ndarray:
        """The hip point in [m], shape (3,)."""
        return self.link_positions_in_world[0]

    @property
    def knee_position_in_world(self) -> np.ndarray:
        """The knee in [m], shape (3,)."""
        return self.link_positions_in_world[3]

    @property
    def ankle_position_in_world(self) -> np.ndarray:
        """The ankle point in [m], shape (3,)."""
        return self.link_positions_in_world[5]

    @property
    def joint_axes_in_world(self) -> np.ndarray:
        """Unit axis of each joint in the world, shape (6, 3)."""
        axes = np.empty((6, 3))
        for i, axis in enumerate(LEG_JOINT_AXIS_INDEX):
            axes[i] = self.link_rotations_in_world[i][:, axis]
        return axes

    def __repr__(self) -> str:
        return f"LegFrames(side={self.side!r}, sole_pose={self.sole_pose!r})"


def _rotation_patterns(axis_indices: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Constant, cosine and sine parts of each joint's rotation: ``R(q) = B + cos(q) C + sin(q) S``."""
    constant = np.zeros((len(axis_indices), 3, 3))
    cosine = np.zeros_like(constant)
    sine = np.zeros_like(constant)
    for k, axis in enumerate(axis_indices):
        first, second = (axis + 1) % 3, (axis + 2) % 3  # the plane the rotation turns
        constant[k, axis, axis] = 1.0
        cosine[k, first, first] = cosine[k, second, second] = 1.0
        sine[k, second, first], sine[k, first, second] = 1.0, -1.0
    return constant, cosine, sine


_ROTATION_CONSTANT, _ROTATION_COSINE, _ROTATION_SINE = _rotation_patterns(LEG_JOINT_AXIS_INDEX)


def _chains(joint_offsets: np.ndarray, pelvis_position: np.ndarray, pelvis_rotation: np.ndarray,
            joint_angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Forward kinematics of L legs at once; no input checks.

    Args:
        joint_offsets: Shape (L, 6, 3) [m], see :class:`~morphwalk.body.model.LegGeometry`.
        pelvis_position: Shape (3,) [m].
        pelvis_rotation: Shape (3, 3).
        joint_angles: Shape (L, 6) [rad].

    Returns:
        Link origins (L, 6, 3) [m] and orientations (L, 6, 3, 3) in the world.
    """
    cosines = np.cos(joint_angles)[..., None, None]
    sines = np.sin(joint_angles)[..., None, None]
    local = _ROTATION_CONSTANT + cosines * _ROTATION_COSINE + sines * _ROTATION_SINE  # (L, 6, 3, 3)
    legs = joint_angles.shape[0]
    rotations = np.empty((legs, 7, 3, 3))
    rotations[:, 0] = pelvis_rotation
    for i in range(6):
        rotations[:, i + 1] = rotations[:, i] @ local[:, i]
    # Joint i sits at joint_offsets[i] in the frame of its parent (rotation i of the array above).
    steps = np.einsum("lkij,lkj->lki", rotations[:, :6], joint_offsets)  # [m]
    positions = pelvis_position + np.cumsum(steps, axis=1)
    return positions, rotations[:, 1:]


def _leg_chain(geometry: LegGeometry, pelvis_position: np.ndarray, pelvis_rotation: np.ndarray,
               joint_angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Link origins (6, 3) [m] and orientations (6, 3, 3) of one leg in the world; no input checks."""
    positions, rotations = _chains(geometry.joint_offsets[None], pelvis_position, pelvis_rotation,
                                   np.asarray(joint_angles, dtype=float)[None])
    return positions[0], rotations[0]


def leg_forward_kinematics(model: HumanoidModel, side: str, pelvis_pose: Pose,
                           joint_angles: ArrayLike) -> LegFrames:
    """Frames of one leg given the pelvis pose and the leg's joint angles.

    Args:
        model: The humanoid.
        side: ``"left"`` or ``"right"``.
        pelvis_pose: Pose of the pelvis frame in the world.
        joint_angles: ``(hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll)`` in [rad].

    Returns:
        Every link frame and the sole pose, in the world.
    """
    geometry = model.leg_geometry(side)
    angles = _check_joint_angles(joint_angles, side)
    positions, rotations = _leg_chain(geometry, pelvis_pose.position, pelvis_pose.rotation, angles)
    sole_position_in_world = positions[5] + rotations[5] @ geometry.sole_in_ankle
    return LegFrames(side, angles, positions, rotations, Pose(sole_position_in_world, rotations[5]))


def leg_jacobian(model: HumanoidModel, side: str, pelvis_pose: Pose, joint_angles: ArrayLike) -> np.ndarray:
    """Geometric Jacobian of the sole frame with respect to the leg joints, the pelvis held fixed.

    Args:
        model: The humanoid.
        side: ``"left"`` or ``"right"``.
        pelvis_pose: Pose of the pelvis frame in the world.
        joint_angles: The six joint angles in [rad].

    Returns:
        Shape (6, 6): rows 0-2 map joint velocities [rad/s] to the sole's linear velocity in the
        world [m/s], rows 3-5 to its angular velocity in the world [rad/s].
    """
    frames = leg_forward_kinematics(model, side, pelvis_pose, joint_angles)
    axes = frames.joint_axes_in_world
    lever = frames.sole_pose.position - frames.link_positions_in_world  # [m] joint -> sole
    jacobian = np.empty((6, 6))
    jacobian[:3] = np.cross(axes, lever).T
    jacobian[3:] = axes.T
    return jacobian


# ---------------------------------------------------------------------- inverse kinematics
@dataclass(frozen=True, eq=False)
class LegIKSolution:
    """Result of :func:`leg_inverse_kinematics`.

    Attributes:
        side: ``"left"`` or ``"right"``.
        joint_angles: ``(hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll)`` in [rad].
        clamped: True if the target was out of reach and the nearest reachable configuration was
            returned instead (only with ``clamp=True``).
        hip_to_ankle_distance: Distance from the hip point to the requested ankle point in [m].
        sole_position_error: Distance between the reached and the requested sole position in [m]
            (0.0 when not clamped: the closed-form solution is exact).
        sole_rotation_error: Angle between the reached and the requested sole orientation in [rad]
            (0.0 when not clamped).
    """

    side: str
    joint_angles: np.ndarray
    clamped: bool
    hip_to_ankle_distance: float
    sole_position_error: float = 0.0
    sole_rotation_error: float = 0.0

    def __repr__(self) -> str:
        angles = ", ".join(f"{angle:.4f}" for angle in self.joint_angles)
        return (f"LegIKSolution(side={self.side!r}, joint_angles=[{angles}] rad, clamped={self.clamped}, "
                f"sole_position_error={self.sole_position_error:.3g} m)")


def _format_vector(vector: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:.4f}" for v in vector) + "]"


def _leg_ik(model: HumanoidModel, side: str, geometry: LegGeometry, pelvis_position: np.ndarray,
            pelvis_rotation: np.ndarray, sole_position: np.ndarray, sole_rotation: np.ndarray,
            clamp: bool) -> tuple[np.ndarray, bool, float]:
    """Closed-form leg IK on raw arrays: (joint angles [rad], clamped, hip-to-ankle distance [m])."""
    thigh, shank = model.thigh_length, model.shank_length
    hip_in_world = pelvis_position + pelvis_rotation @ geometry.hip_in_pelvis  # [m]
    ankle_in_world = sole_position - sole_rotation @ geometry.sole_in_ankle  # [m]
    hip_from_ankle_in_foot = sole_rotation.T @ (hip_in_world - ankle_in_world)  # [m]
    distance = float(np.linalg.norm(hip_from_ankle_in_foot))
    min_reach, max_reach = model.min_leg_reach, model.max_leg_reach
    clamped = False
    if not min_reach <= distance <= max_reach:
        if not clamp:
            raise UnreachableError(
                f"{side} sole target {_format_vector(sole_position)} m in world is out of reach: the "
                f"hip-to-ankle distance {distance:.4f} m is outside the leg's reach "
                f"[{min_reach:.4f}, {max_reach:.4f}] m (thigh {thigh:.4f} m, shank {shank:.4f} m, knee "
                f"limits [{geometry.lower_limits[3]:.4f}, {geometry.upper_limits[3]:.4f}] rad); pass "
                "clamp=True for the nearest reachable configuration",
                side=side, target_position_in_world=np.array(sole_position), hip_to_ankle_distance=distance,
                reach=(min_reach, max_reach))
        clamped = True
        # Keep the direction from the ankle to the hip (the foot's z axis if they coincide) and
        # bring the distance into the reach: the nearest reachable hip-ankle vector.
        direction = hip_from_ankle_in_foot / distance if distance > 0.0 else np.array([0.0, 0.0, 1.0])
        hip_from_ankle_in_foot = direction * min(max(distance, min_reach), max_reach)
    r_x, r_y, r_z = hip_from_ankle_in_foot
    knee, ankle_pitch, ankle_roll = knee_and_ankle_angles(float(r_x), float(r_y), float(r_z), thigh, shank)
    # Hip rotation Rz(yaw) Rx(roll) Ry(pitch) = R_pelvis^T R_sole Rx(-ankle_roll) Ry(-ankle_pitch - knee).
    hip = pelvis_rotation.T @ sole_rotation @ rotation_x(-ankle_roll) @ rotation_y(-ankle_pitch - knee)
    hip_yaw = math.atan2(-hip[0, 1], hip[1, 1])
    hip_roll = math.atan2(hip[2, 1], math.hypot(hip[0, 1], hip[1, 1]))
    hip_pitch = math.atan2(-hip[2, 0], hip[2, 2])
    angles = np.array([hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll])

    lower, upper = geometry.lower_limits, geometry.upper_limits
    outside = (angles < lower - JOINT_LIMIT_TOLERANCE) | (angles > upper + JOINT_LIMIT_TOLERANCE)
    if np.any(outside):
        if not clamp:
            i = int(np.flatnonzero(outside)[0])
            raise UnreachableError(
                f"{side} sole target {_format_vector(sole_position)} m in world is out of reach: it needs "
                f"{side} {LEG_JOINT_NAMES[i]} = {angles[i]:.4f} rad, outside its limits "
                f"[{lower[i]:.4f}, {upper[i]:.4f}] rad (hip-to-ankle distance {distance:.4f} m, reach "
                f"[{min_reach:.4f}, {max_reach:.4f}] m); pass clamp=True for the nearest reachable configuration",
                side=side, target_position_in_world=np.array(sole_position), hip_to_ankle_distance=distance,
                reach=(min_reach, max_reach))
        clamped = True
    return np.clip(angles, lower, upper), clamped, distance


def knee_and_ankle_angles(r_x: float, r_y: float, r_z: float, thigh: float, shank: float) -> tuple[float, float, float]:
    """Knee, ankle pitch and ankle roll [rad] from the hip seen from the ankle in the sole frame [m].

    The knee closes the triangle hip-knee-ankle (law of cosines); the ankle roll turns the sole's z axis
    toward the hip; the ankle pitch is the direction of the ankle->hip line less the angle at the ankle
    between the shank and that line.
    """
    cos_knee = (r_x * r_x + r_y * r_y + r_z * r_z - thigh * thigh - shank * shank) / (2.0 * thigh * shank)
    knee = math.acos(min(max(cos_knee, -1.0), 1.0))
    ankle_roll = math.atan2(r_y, r_z)
    if ankle_roll > math.pi / 2:
        ankle_roll -= math.pi
    elif ankle_roll <= -math.pi / 2:
        ankle_roll += math.pi
    ankle_pitch_offset = math.atan2(thigh * math.sin(knee), shank + thigh * math.cos(knee))
    ankle_pitch = -math.atan2(r_x, math.copysign(math.hypot(r_y, r_z), r_z)) - ankle_pitch_offset
    return knee, ankle_pitch, ankle_roll


def leg_inverse_kinematics(model: HumanoidModel, side: str, pelvis_pose: Pose, foot_pose: Pose | ArrayLike, *,
                           clamp: bool = False) -> LegIKSolution:
    """Closed-form joint angles that put one sole at ``foot_pose`` given the pelvis pose.

    Args:
        model: The humanoid.
        side: ``"left"`` or ``"right"``.
        pelvis_pose: Pose of the pelvis frame in the world.
        foot_pose: Desired pose of the sole frame (centre of the sole's bottom face) in the world:
            a :class:`Pose` (any orientation) or ``(x, y, z, yaw)`` [m, m, m, rad] for a flat foot.
        clamp: If False, an unreachable target raises :class:`UnreachableError`. If True, the
            hip-to-ankle distance is brought into the leg's reach (keeping its direction) and the
            angles are clipped to the joint limits; the result reports ``clamped`` and the remaining
            sole position and orientation errors.

    Returns:
        The joint angles (knee-forward branch), within the joint limits.

    Raises:
        UnreachableError: The target is out of the leg's reach or needs a joint beyond its limits
            (only when ``clamp`` is False).
    """
    geometry = model.leg_geometry(check_side(side))
    target = as_pose(foot_pose, "foot_pose")
    angles, clamped, distance = _leg_ik(model, side, geometry, pelvis_pose.position, pelvis_pose.rotation,
                                        target.position, target.rotation, clamp)
    if not clamped:
        return LegIKSolution(side, angles, False, distance)
    reached = leg_forward_kinematics(model, side, pelvis_pose, angles).sole_pose
    return LegIKSolution(side, angles, True, distance,
                         float(np.linalg.norm(reached.position - target.position)),
                         rotation_angle_between(reached.rotation, target.rotation))

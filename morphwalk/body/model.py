"""The humanoid's description: link lengths, masses, inertias, joint limits and actuators.

:class:`HumanoidModel` is a small humanoid sized like the paper's robot "mighty" (COM height
0.26 m, soles 0.10 m x 0.072 m, feet 0.10 m apart). It has a pelvis that carries the torso, the head
and both arms as rigid bodies (no waist or arm joints), and two 6-DOF legs whose joints are, from the
pelvis down::

    hip yaw (z) -> hip roll (x) -> hip pitch (y) -> knee (y) -> ankle pitch (y) -> ankle roll (x)

The three hip axes meet at the hip point and the two ankle axes at the ankle point, which makes the
leg's inverse kinematics closed-form (:mod:`morphwalk.body.kinematics`).

Frames. Every frame is x forward, y left, z up when the robot stands with straight legs. The pelvis
frame has its origin at the midpoint of the two hip points. Each leg link's frame has its origin at
the joint that moves it (the hip point for the three hip links, the knee for the shank, the ankle
point for the two ankle links) and coincides in orientation with the pelvis frame at zero joint
angles. The sole frame sits at the centre of the sole's bottom face, ``ankle_height`` below the
ankle point, with the orientation of the foot link. Numbers are given for the left leg; the right
leg is its mirror image in the pelvis x-z plane (y and the roll/yaw joint limits change sign).

Masses and inertias. Each link is modelled as a uniform solid box (``box_size``, full edge lengths)
whose centre is the link's centre of mass; its inertia about the COM is
``m/12 (b² + c²)`` etc., aligned with the link frame. The default numbers (total 6.00 kg):

=============================  =========  ====================  ====================
body (frame origin in pelvis)  mass [kg]  COM in its frame [m]  inertia box [m]
=============================  =========  ====================  ====================
pelvis (0, 0, 0)               0.90       (0, 0, 0.020)         0.07 x 0.14 x 0.06
torso (0, 0, 0.077)            1.54       (0, 0, 0.120)         0.08 x 0.15 x 0.22
head (0, 0, 0.307)             0.30       (0, 0, 0.025)         0.07 x 0.07 x 0.05
arm, each (0, +-0.095, 0.257)  0.30       (0, 0, -0.080)        0.04 x 0.04 x 0.18
hip yaw link                   0.10       (0, 0, 0.020)         0.04 x 0.03 x 0.03
hip roll link                  0.25       (0, 0, -0.005)        0.05 x 0.04 x 0.04
thigh                          0.35       (0, 0, -0.055)        0.045 x 0.04 x 0.11
shank                          0.30       (0, 0, -0.050)        0.045 x 0.04 x 0.11
ankle pitch link               0.12       (0, 0, 0)             0.04 x 0.04 x 0.03
foot (with sole plate)         0.21       (0, 0, -0.018)        0.10 x 0.072 x 0.024
=============================  =========  ====================  ====================

Joints (right leg: hip yaw, hip roll and ankle roll limits mirrored, e.g. hip roll [-0.8, 0.5]);
positive hip roll moves the left foot outward, negative hip pitch swings the thigh forward and a
positive knee angle folds the shank backward. Position servos: 60 N m/rad, joint damping
2.0 N m s/rad (standing in MuJoCo comes to rest within 3 s), armature 0.005 kg m².

================  ====  ============  ==================
joint (left leg)  axis  limits [rad]  torque limit [N m]
================  ====  ============  ==================
hip yaw           z     [-0.8, 0.8]   2.0
hip roll          x     [-0.5, 0.8]   4.0
hip pitch         y     [-1.8, 0.6]   4.0
knee              y     [0, 2.4]      6.0
ankle pitch       y     [-1.2, 1.0]   4.0
ankle roll        x     [-0.6, 0.6]   3.0
================  ====  ============  ==================

Each leg weighs 1.33 kg, the upper body (pelvis, torso, head, arms) 3.34 kg, whose COM is 0.1578 m
above the pelvis origin; the robot is about 0.57 m tall. In the walking posture
(:attr:`HumanoidModel.walking_knee_angle` = 1.2 rad, hip pitch = ankle pitch = -0.6 rad, soles flat
under the hips) the pelvis is 0.2116 m and the whole-body COM 0.25995 m above the floor, 7.0 mm in
front of the pelvis (see :func:`morphwalk.body.whole_body.walking_posture`). The knees are bent that
far so that the legs (0.22 m from hip to ankle) keep the COM at 0.26 m while it moves 0.05 m sideways
over a foot with the feet 0.10 m apart fore-aft.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np

from morphwalk.errors import ParameterError

SIDES: tuple[str, str] = ("left", "right")
LEG_JOINT_NAMES: tuple[str, ...] = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
LEG_LINK_NAMES: tuple[str, ...] = ("hip_yaw_link", "hip_roll_link", "thigh", "shank", "ankle_pitch_link", "foot")
#: Joint axis of each leg joint as an index into (x, y, z) of the parent link frame.
LEG_JOINT_AXIS_INDEX: tuple[int, ...] = (2, 0, 1, 1, 1, 0)
#: Joints whose limits change sign on the right leg (their axis is x or z: mirror-odd).
_MIRRORED_JOINTS = frozenset({"hip_yaw", "hip_roll", "ankle_roll"})

Vector3 = tuple[float, float, float]


def check_side(side: str) -> str:
    """Return ``side`` if it is ``"left"`` or ``"right"``, else raise :class:`ParameterError`."""
    if side not in SIDES:
        raise ParameterError(f"side = {side!r} is not a leg: expected 'left' or 'right'")
    return side


def _check_vector3(name: str, value: Vector3) -> None:
    if len(value) != 3 or not all(math.isfinite(float(v)) for v in value):
        raise ParameterError(f"{name} = {value!r} must be 3 finite numbers [m]")


@dataclass(frozen=True)
class LinkSpec:
    """A rigid link: mass and a uniform box that gives its inertia.

    Attributes:
        name: Link name, e.g. ``"thigh"``.
        mass: Mass in [kg].
        com_in_link: Centre of mass in the link frame in [m] (left leg for leg links).
        box_size: Full edge lengths (x, y, z) in [m] of the uniform box whose inertia the link has.
    """

    name: str
    mass: float  # [kg]
    com_in_link: Vector3  # [m]
    box_size: Vector3  # [m]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mass) and self.mass > 0.0):
            raise ParameterError(f"{self.name}.mass = {self.mass!r} must be > 0 [kg]")
        _check_vector3(f"{self.name}.com_in_link", self.com_in_link)
        _check_vector3(f"{self.name}.box_size", self.box_size)
        if min(self.box_size) <= 0.0:
            raise ParameterError(f"{self.name}.box_size = {self.box_size!r} must be > 0 along each axis [m]")

    @property
    def inertia_diagonal(self) -> np.ndarray:
        """Principal moments of inertia about the COM, axes of the link frame, in [kg m²]."""
        sx, sy, sz = self.box_size
        return self.mass / 12.0 * np.array([sy * sy + sz * sz, sx * sx + sz * sz, sx * sx + sy * sy])


@dataclass(frozen=True)
class RigidBodySpec:
    """A body rigidly attached to the pelvis (torso, head, arms, or the pelvis itself).

    Attributes:
        link: Mass, COM and inertia box of the body (COM in the body's own frame).
        position_in_pelvis: Origin of the body's frame in the pelvis frame in [m]; its axes are the
            pelvis axes.
    """

    link: LinkSpec
    position_in_pelvis: Vector3 = (0.0, 0.0, 0.0)  # [m]

    def __post_init__(self) -> None:
        _check_vector3(f"{self.link.name}.position_in_pelvis", self.position_in_pelvis)

    @property
    def com_in_pelvis(self) -> np.ndarray:
        """Centre of mass of the body in the pelvis frame in [m]."""
        return np.add(self.position_in_pelvis, self.link.com_in_link)


@dataclass(frozen=True)
class JointSpec:
    """A leg joint: limits (for the left leg) and actuator torque limit.

    Attributes:
        name: One of :data:`LEG_JOINT_NAMES`.
        lower: Lower position limit in [rad] (left leg).
        upper: Upper position limit in [rad] (left leg).
        torque_limit: Largest actuator torque in [N m].
    """

    name: str
    lower: float  # [rad]
    upper: float  # [rad]
    torque_limit: float  # [N m]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lower) and math.isfinite(self.upper) and self.lower < self.upper):
            raise ParameterError(
                f"{self.name} limits [{self.lower!r}, {self.upper!r}] rad must be finite with lower < upper"
            )
        if not (math.isfinite(self.torque_limit) and self.torque_limit > 0.0):
            raise ParameterError(f"{self.name}.torque_limit = {self.torque_limit!r} must be > 0 [N m]")


class LegGeometry(NamedTuple):
    """Arrays of one leg used by the kinematics (read-only).

    Attributes:
        hip_in_pelvis: Hip point in the pelvis frame, shape (3,) [m].
        joint_offsets: Origin of joint i's child frame in its parent's frame, shape (6, 3) [m]
            (row 0 in the pelvis frame).
        axis_index: Axis of each joint as 0 (x), 1 (y) or 2 (z), shape (6,).
        sole_in_ankle: Sole centre in the foot (ankle roll) frame, shape (3,) [m].
        link_masses: Mass of each leg link, shape (6,) [kg].
        link_coms: COM of each leg link in its frame, shape (6, 3) [m].
        lower_limits: Lower joint limits, shape (6,) [rad].
        upper_limits: Upper joint limits, shape (6,) [rad].
    """

    hip_in_pelvis: np.ndarray
    joint_offsets: np.ndarray
    axis_index: np.ndarray
    sole_in_ankle: np.ndarray
    link_masses: np.ndarray
    link_coms: np.ndarray
    lower_limits: np.ndarray
    upper_limits: np.ndarray


def _default_upper_bodies() -> tuple[RigidBodySpec, ...]:
    return (
        RigidBodySpec(LinkSpec("pelvis", 0.90, (0.0, 0.0, 0.020), (0.07, 0.14, 0.06))),
        RigidBodySpec(LinkSpec("torso", 1.54, (0.0, 0.0, 0.120), (0.08, 0.15, 0.22)), (0.0, 0.0, 0.077)),
        RigidBodySpec(LinkSpec("head", 0.30, (0.0, 0.0, 0.025), (0.07, 0.07, 0.05)), (0.0, 0.0, 0.307)),
        RigidBodySpec(LinkSpec("left_arm", 0.30, (0.0, 0.0, -0.080), (0.04, 0.04, 0.18)), (0.0, 0.095, 0.257)),
        RigidBodySpec(LinkSpec("right_arm", 0.30, (0.0, 0.0, -0.080), (0.04, 0.04, 0.18)), (0.0, -0.095, 0.257)),
    )


def _default_leg_links() -> tuple[LinkSpec, ...]:
    return (
        LinkSpec("hip_yaw_link", 0.10, (0.0, 0.0, 0.020), (0.04, 0.03, 0.03)),
        LinkSpec("hip_roll_link", 0.25, (0.0, 0.0, -0.005), (0.05, 0.04, 0.04)),
        LinkSpec("thigh", 0.35, (0.0, 0.0, -0.055), (0.045, 0.04, 0.11)),
        LinkSpec("shank", 0.30, (0.0, 0.0, -0.050), (0.045, 0.04, 0.11)),
        LinkSpec("ankle_pitch_link", 0.12, (0.0, 0.0, 0.0), (0.04, 0.04, 0.03)),
        LinkSpec("foot", 0.21, (0.0, 0.0, -0.018), (0.10, 0.072, 0.024)),
    )


def _default_leg_joints() -> tuple[JointSpec, ...]:
    # Left leg. Positive hip roll moves the left foot outward (+y); negative hip pitch swings the
    # thigh forward; positive knee folds the shank backward.
    return (
        JointSpec("hip_yaw", -0.8, 0.8, 2.0),
        JointSpec("hip_roll", -0.5, 0.8, 4.0),
        JointSpec("hip_pitch", -1.8, 0.6, 4.0),
        JointSpec("knee", 0.0, 2.4, 6.0),
        JointSpec("ankle_pitch", -1.2, 1.0, 4.0),
        JointSpec("ankle_roll", -0.6, 0.6, 3.0),
    )


@dataclass(frozen=True)
class HumanoidModel:
    """A small humanoid with two 6-DOF legs and a rigid upper body (see the module docstring).

    Attributes:
        hip_offset_in_pelvis: Left hip point in the pelvis frame in [m] (right: y mirrored).
        thigh_length: Hip point to knee in [m].
        shank_length: Knee to ankle point in [m].
        ankle_height: Ankle point above the sole's bottom face in [m].
        sole_center_offset: (x, y) of the sole centre from the point below the ankle, in the foot
            frame, in [m] (left foot; right: y mirrored).
        sole_length: Sole size along the foot's x axis in [m].
        sole_width: Sole size along the foot's y axis in [m].
        sole_thickness: Thickness of the sole plate (contact box) in [m].
        upper_bodies: Bodies rigidly attached to the pelvis; the first one is the pelvis itself.
        leg_links: The six links of the left leg, in joint order (right: mirrored).
        leg_joints: The six joints of the left leg, in order (right: roll and yaw limits mirrored).
        walking_knee_angle: Knee angle of the walking posture in [rad]; hip and ankle pitch are
            minus half of it (upright pelvis, flat feet).
        position_gain: Stiffness of the joints' position servos in [N m/rad].
        joint_damping: Viscous damping of each joint in [N m s/rad].
        joint_armature: Reflected rotor inertia of each joint in [kg m²].
    """

    hip_offset_in_pelvis: Vector3 = (0.0, 0.05, 0.0)  # [m]
    thigh_length: float = 0.11  # [m]
    shank_length: float = 0.11  # [m]
    ankle_height: float = 0.03  # [m]
    sole_center_offset: tuple[float, float] = (0.0, 0.0)  # [m]
    sole_length: float = 0.10  # [m]
    sole_width: float = 0.072  # [m]
    sole_thickness: float = 0.008  # [m]
    upper_bodies: tuple[RigidBodySpec, ...] = field(default_factory=_default_upper_bodies)
    leg_links: tuple[LinkSpec, ...] = field(default_factory=_default_leg_links)
    leg_joints: tuple[JointSpec, ...] = field(default_factory=_default_leg_joints)
    walking_knee_angle: float = 1.2  # [rad]
    position_gain: float = 60.0  # [N m/rad]
    joint_damping: float = 2.0  # [N m s/rad]
    joint_armature: float = 0.005  # [kg m²]

    def __post_init__(self) -> None:
        _check_vector3("hip_offset_in_pelvis", self.hip_offset_in_pelvis)
        if self.hip_offset_in_pelvis[1] <= 0.0:
            raise ParameterError(
                f"hip_offset_in_pelvis = {self.hip_offset_in_pelvis!r}: its y (the left hip) must be > 0 [m]"
            )
        for name in ("thigh_length", "shank_length", "ankle_height", "sole_length", "sole_width",
                     "sole_thickness", "position_gain"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise ParameterError(f"{name} = {value!r} must be > 0")
        for name in ("joint_damping", "joint_armature"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"{name} = {value!r} must be >= 0")
        if len(self.sole_center_offset) != 2 or not all(math.isfinite(v) for v in self.sole_center_offset):
            raise ParameterError(f"sole_center_offset = {self.sole_center_offset!r} must be 2 finite numbers [m]")
        if not self.upper_bodies or self.upper_bodies[0].link.name != "pelvis":
            raise ParameterError("upper_bodies must be non-empty and start with the body named 'pelvis'")
        if tuple(link.name for link in self.leg_links) != LEG_LINK_NAMES:
            raise ParameterError(
                f"leg_links are {[link.name for link in self.leg_links]}: expected {list(LEG_LINK_NAMES)}"
            )
        if tuple(joint.name for joint in self.leg_joints) != LEG_JOINT_NAMES:
            raise ParameterError(
                f"leg_joints are {[joint.name for joint in self.leg_joints]}: expected {list(LEG_JOINT_NAMES)}"
            )
        joints = {joint.name: joint for joint in self.leg_joints}
        knee = joints["knee"]
        if not 0.0 <= knee.lower < knee.upper < math.pi:
            raise ParameterError(
                f"knee limits [{knee.lower!r}, {knee.upper!r}] rad must lie in [0, pi): the inverse "
                "kinematics uses the knee-forward branch"
            )
        for name in ("hip_roll", "ankle_roll"):
            joint = joints[name]
            if not -math.pi / 2 < joint.lower < joint.upper < math.pi / 2:
                raise ParameterError(
                    f"{name} limits [{joint.lower!r}, {joint.upper!r}] rad must lie in (-pi/2, pi/2) so that "
                    "the inverse kinematics has a single branch"
                )
        if not knee.lower <= self.walking_knee_angle <= knee.upper:
            raise ParameterError(
                f"walking_knee_angle = {self.walking_knee_angle!r} rad must be within the knee limits "
                f"[{knee.lower}, {knee.upper}] rad"
            )

    # ------------------------------------------------------------------ derived values
    @property
    def total_mass(self) -> float:
        """Mass of the whole robot in [kg]."""
        return self.upper_body_mass + 2.0 * self.leg_mass

    @property
    def leg_mass(self) -> float:
        """Mass of one leg in [kg]."""
        return float(sum(link.mass for link in self.leg_links))

    @property
    def upper_body_mass(self) -> float:
        """Mass of the pelvis with everything rigidly attached to it in [kg]."""
        return float(sum(body.link.mass for body in self.upper_bodies))

    @cached_property
    def upper_body_com_in_pelvis(self) -> np.ndarray:
        """COM of the pelvis and its rigid attachments in the pelvis frame, shape (3,) [m]."""
        weighted = sum(body.link.mass * body.com_in_pelvis for body in self.upper_bodies)  # [kg m]
        com = np.asarray(weighted, dtype=float) / self.upper_body_mass
        com.flags.writeable = False
        return com

    @property
    def max_leg_reach(self) -> float:
        """Largest hip-point to ankle-point distance allowed by the knee limits in [m]."""
        return self._hip_ankle_distance(self.joint("knee").lower)

    @property
    def min_leg_reach(self) -> float:
        """Smallest hip-point to ankle-point distance allowed by the knee limits in [m]."""
        return self._hip_ankle_distance(self.joint("knee").upper)

    def _hip_ankle_distance(self, knee_angle: float) -> float:
        a, b = self.thigh_length, self.shank_length
        return math.sqrt(max(a * a + b * b + 2.0 * a * b * math.cos(knee_angle), 0.0))

    @property
    def walking_leg_joint_angles(self) -> np.ndarray:
        """Joint angles of either leg in the walking posture, shape (6,) [rad]."""
        knee = self.walking_knee_angle
        return np.array([0.0, 0.0, -0.5 * knee, knee, -0.5 * knee, 0.0])

    @property
    def walking_pelvis_height(self) -> float:
        """Pelvis height above the floor in the walking posture (soles flat on the floor) in [m]."""
        half_knee = 0.5 * self.walking_knee_angle
        # Thigh and shank make angles -half_knee and +half_knee with the vertical.
        return (self.ankle_height - self.hip_offset_in_pelvis[2]
                + (self.thigh_length + self.shank_length) * math.cos(half_knee))

    def joint(self, name: str) -> JointSpec:
        """The left-leg :class:`JointSpec` called ``name`` (one of :data:`LEG_JOINT_NAMES`)."""
        for joint in self.leg_joints:
            if joint.name == name:
                return joint
        raise ParameterError(f"unknown joint {name!r}: expected one of {list(LEG_JOINT_NAMES)}")

    def joint_limits(self, side: str) -> np.ndarray:
        """Joint limits of one leg, shape (6, 2): columns lower, upper in [rad]."""
        geometry = self.leg_geometry(side)
        return np.stack([geometry.lower_limits, geometry.upper_limits], axis=1)

    def torque_limits(self) -> np.ndarray:
        """Actuator torque limits of the six leg joints (same for both legs), shape (6,) [N m]."""
        return np.array([joint.torque_limit for joint in self.leg_joints])

    def leg_geometry(self, side: str) -> LegGeometry:
        """The read-only arrays of the ``"left"`` or ``"right"`` leg used by the kinematics."""
        return self._leg_geometries[check_side(side)]

    @cached_property
    def stacked_leg_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint offsets (2, 6, 3) [m], link COMs (2, 6, 3) [m] and link masses (2, 6) [kg], left leg first."""
        left, right = self._leg_geometries["left"], self._leg_geometries["right"]
        arrays = (np.stack([left.joint_offsets, right.joint_offsets]), np.stack([left.link_coms, right.link_coms]),
                  np.stack([left.link_masses, right.link_masses]))
        for array in arrays:
            array.flags.writeable = False
        return arrays

    @cached_property
    def _leg_geometries(self) -> dict[str, LegGeometry]:
        geometries = {}
        for side, sign in (("left", 1.0), ("right", -1.0)):
            mirror = np.array([1.0, sign, 1.0])
            hip = np.asarray(self.hip_offset_in_pelvis, dtype=float) * mirror
            offsets = np.zeros((6, 3))
            offsets[0] = hip
            offsets[3] = (0.0, 0.0, -self.thigh_length)
            offsets[4] = (0.0, 0.0, -self.shank_length)
            sole = np.array([self.sole_center_offset[0], sign * self.sole_center_offset[1], -self.ankle_height])
            lower = np.empty(6)
            upper = np.empty(6)
            for i, joint in enumerate(self.leg_joints):
                if sign < 0.0 and joint.name in _MIRRORED_JOINTS:
                    lower[i], upper[i] = -joint.upper, -joint.lower
                else:
                    lower[i], upper[i] = joint.lower, joint.upper
            arrays = LegGeometry(
                hip_in_pelvis=hip,
                joint_offsets=offsets,
                axis_index=np.array(LEG_JOINT_AXIS_INDEX),
                sole_in_ankle=sole,
                link_masses=np.array([link.mass for link in self.leg_links]),
                link_coms=np.array([link.com_in_link for link in self.leg_links], dtype=float) * mirror,
                lower_limits=lower,
                upper_limits=upper,
            )
            for array in arrays:
                array.flags.writeable = False
            geometries[side] = arrays
        return geometries


def default_humanoid() -> HumanoidModel:
    """The default humanoid sized like the paper's robot "mighty" (6.00 kg, COM 0.26 m high)."""
    return HumanoidModel()

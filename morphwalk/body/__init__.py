"""Whole-body kinematics of a small humanoid sized like the paper's robot "mighty".

- :mod:`~morphwalk.body.model`: :class:`HumanoidModel` (dimensions, masses, inertias, limits) and
  :func:`default_humanoid`.
- :mod:`~morphwalk.body.kinematics`: leg forward kinematics, closed-form inverse kinematics, Jacobian.
- :mod:`~morphwalk.body.whole_body`: whole-body COM and :func:`solve_whole_body` (pelvis and joints
  from a desired COM and two sole poses).
- :mod:`~morphwalk.body.mjcf`: the same robot as a MuJoCo model (MuJoCo is the optional extra
  ``mujoco``, imported only when a model is compiled).

Only numpy is needed.
"""

from .kinematics import (
    LegFrames,
    LegIKSolution,
    Pose,
    UnreachableError,
    leg_forward_kinematics,
    leg_inverse_kinematics,
    leg_jacobian,
    quaternion_from_rotation,
    rotation_from_rpy,
    rotation_x,
    rotation_y,
    rotation_z,
    yaw_of,
)
from .mjcf import humanoid_mjcf, load_mujoco_model, mujoco_qpos, write_mjcf
from .model import (
    LEG_JOINT_NAMES,
    LEG_LINK_NAMES,
    SIDES,
    HumanoidModel,
    JointSpec,
    LinkSpec,
    RigidBodySpec,
    default_humanoid,
)
from .whole_body import (
    ConvergenceError,
    Posture,
    WholeBodySolution,
    posture_com,
    solve_whole_body,
    walking_posture,
    whole_body_com,
)

__all__ = [
    "LEG_JOINT_NAMES",
    "LEG_LINK_NAMES",
    "SIDES",
    "ConvergenceError",
    "HumanoidModel",
    "JointSpec",
    "LegFrames",
    "LegIKSolution",
    "LinkSpec",
    "Pose",
    "Posture",
    "RigidBodySpec",
    "UnreachableError",
    "WholeBodySolution",
    "default_humanoid",
    "humanoid_mjcf",
    "leg_forward_kinematics",
    "leg_inverse_kinematics",
    "leg_jacobian",
    "load_mujoco_model",
    "mujoco_qpos",
    "posture_com",
    "quaternion_from_rotation",
    "rotation_from_rpy",
    "rotation_x",
    "rotation_y",
    "rotation_z",
    "solve_whole_body",
    "walking_posture",
    "whole_body_com",
    "write_mjcf",
    "yaw_of",
]

"""Whole-body kinematics of a small humanoid sized like the paper's robot "mighty".

- :mod:`~morphwalk.body.model`: :class:`HumanoidModel` (dimensions, masses, inertias, limits) and
  :func:`default_humanoid`.
- :mod:`~morphwalk.body.kinematics`: leg forward kinematics, closed-form inverse kinematics, Jacobian.
- :mod:`~morphwalk.body.whole_body`: whole-body COM and :func:`solve_whole_body` (pelvis and joints
  from a desired COM and two sole poses).
- :mod:`~morphwalk.body.mjcf`: the same robot as a MuJoCo model (MuJoCo is the optional extra
  ``mujoco``, imported only when a model is compiled).
- :mod:`~morphwalk.body.render`: kinematic playback of a point-mass run through the whole-body IK
  (:func:`body_trajectory`) and MP4 videos (:func:`render_body_video`, MuJoCo offscreen rendering).
- :mod:`~morphwalk.body.physics`: physics mode, the humanoid in MuJoCo with contacts walking with the
  point-mass controller (:func:`run_physics`, :class:`PhysicsResult`, :func:`plot_physics`), with
  :mod:`~morphwalk.body.stabilizer` (:class:`Stabilizer`), :mod:`~morphwalk.body.zmp` (measured ZMP)
  and :mod:`~morphwalk.body.tracking` (the fast 1 kHz whole-body solve).

Importing needs only numpy; MuJoCo, matplotlib and imageio-ffmpeg are imported when used.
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
from .physics import PhysicsResult, PhysicsSettings, physics_humanoid, plot_physics, run_physics
from .render import BodyTrajectory, RenderingError, body_trajectory, gl_backend, render_body_video
from .stabilizer import Stabilizer
from .tracking import WholeBodyTracker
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
    "BodyTrajectory",
    "ConvergenceError",
    "HumanoidModel",
    "JointSpec",
    "LegFrames",
    "LegIKSolution",
    "LinkSpec",
    "PhysicsResult",
    "PhysicsSettings",
    "Pose",
    "Posture",
    "RenderingError",
    "RigidBodySpec",
    "Stabilizer",
    "UnreachableError",
    "WholeBodySolution",
    "WholeBodyTracker",
    "body_trajectory",
    "default_humanoid",
    "gl_backend",
    "humanoid_mjcf",
    "leg_forward_kinematics",
    "leg_inverse_kinematics",
    "leg_jacobian",
    "load_mujoco_model",
    "mujoco_qpos",
    "physics_humanoid",
    "plot_physics",
    "posture_com",
    "quaternion_from_rotation",
    "render_body_video",
    "rotation_from_rpy",
    "rotation_x",
    "rotation_y",
    "rotation_z",
    "run_physics",
    "solve_whole_body",
    "walking_posture",
    "whole_body_com",
    "write_mjcf",
    "yaw_of",
]

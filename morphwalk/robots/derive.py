"""Load a robot file's MJCF and derive what the controller needs from the model itself.

:func:`load_robot` compiles the MJCF with MuJoCo (``mujoco.MjSpec``), checks every name the robot
file gives against it (file, key and reason on a mistake), adds what morphwalk needs and the model
may lack (a floor, a site at each sole centre with a touch sensor over the sole, an IMU site on the
base with orientation and angular-velocity sensors), and derives:

- the **mass** (sum of the body masses);
- the **soles**: the footprint of each foot body's collision geoms (or the rectangle of the file),
  with its centre on the bottom face, in the foot body's frame;
- the **foot distance**: lateral distance of the sole centres at the model's zero posture (or the file's);
- the **stance** (whole-body IK, :class:`~morphwalk.robots.ik.WholeBodyIK`): soles flat on the floor
  at the foot distance, the COM over their midpoint, the torso upright, and either the COM height of
  the file or the height at which the knees bend by ``knee_bend_rad`` (secant search on the height);
- the **leg length** (first leg joint to the sole centre, legs straight at the zero posture) and from
  it the reach: ``r = sqrt((0.98 L)² − h_hip²)`` is how far a sole can be from below the hip at the
  stance's hip height ``h_hip``; a step reaches ``2 r`` ahead or behind, the step width runs from
  the sole width + 1 cm to the foot distance + ``r``; the foot lift is 10 % of the leg length;
- **joint and torque limits** and servo gains of the leg joints (joint ranges, actuator force ranges,
  ``kp`` and ``kv`` of the position actuators), untouched.

:meth:`Robot.parameters` turns these into controller :class:`~morphwalk.parameters.Parameters`:
``controller.com_height_m``, ``robot.*`` (mass, soles, foot distance, step limits, lift height),
``controller.dbar_m`` = half the foot distance (the lateral ZMP swing scales with the stance width),
and ``limits.max_speed_m_s`` = the file's, else the point mass's 0.3 m/s scaled by the Froude number
(``0.3 · sqrt(h / 0.26 m)``); then the robot file's ``[controller]`` table over them (gait and command
settings chosen for the robot, e.g. the T1's ``max_acceleration_m_s2``; they replace a scenario's values
as the derived ones do).
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from morphwalk.errors import require_extra
from morphwalk.feet.sidestep import max_sidestep_speed
from morphwalk.parameters import CommandLimits, ControllerParameters, Parameters

from .file import OWN_HUMANOID, RobotFile, RobotFileError, load_robot_file

if TYPE_CHECKING:
    from morphwalk.body.stabilizer import Stabilizer

#: Names of what :func:`load_robot` adds to a model.
SOLE_SITES = ("morphwalk_left_sole", "morphwalk_right_sole")
TOUCH_SITES = ("morphwalk_left_touch", "morphwalk_right_touch")
TOUCH_SENSORS = ("morphwalk_left_touch", "morphwalk_right_touch")
IMU_SITE = "morphwalk_imu"
IMU_ORIENTATION = "morphwalk_imu_orientation"
IMU_GYRO = "morphwalk_imu_gyro"
FLOOR = "morphwalk_floor"
#: The point mass's reference: default COM height [m] and top speed [m/s] (Froude scaling of the cap).
REFERENCE_COM_HEIGHT_M = 0.26
REFERENCE_MAX_SPEED_M_S = 0.3
#: Fraction of the straight leg's length a step may stretch it to.
REACH_FRACTION = 0.98


@dataclass(frozen=True)
class LegJoint:
    """A leg joint as the model has it.

    Attributes:
        name: Joint name.
        range_rad: Joint range (lo, hi) in [rad]; None when the joint is not limited.
        torque_limit_n_m: Servo torque limit in [N m] (inf when unlimited).
        kp_n_m_rad: Servo stiffness in [N m/rad].
        kv_n_m_s_rad: Servo damping in [N m s/rad] (the actuator's, not the joint's).
        damping_n_m_s_rad: Joint damping in [N m s/rad].
        armature_kg_m2: Joint armature in [kg m^2].
        frictionloss_n_m: Joint friction loss in [N m].
        axis_in_world: Joint axis at the zero posture (unit vector).
        stance_rad: Angle at the stance in [rad].
    """

    name: str
    range_rad: tuple[float, float] | None
    torque_limit_n_m: float
    kp_n_m_rad: float
    kv_n_m_s_rad: float
    damping_n_m_s_rad: float
    armature_kg_m2: float
    frictionloss_n_m: float
    axis_in_world: tuple[float, float, float]
    stance_rad: float


@dataclass(frozen=True)
class Robot:
    """A robot file with its compiled model and everything derived from it.

    Attributes:
        file: The robot file.
        mjcf_path: The MJCF file loaded.
        mj_model: The compiled ``mujoco.MjModel`` with morphwalk's floor, sites and sensors.
        mass_kg: Total mass in [kg].
        com_height_m: COM height at the stance in [m].
        sole_length_m: Sole length in [m].
        sole_width_m: Sole width in [m].
        sole_centers_in_foot: Sole centres (bottom face) in the left and right foot body frames in [m].
        foot_distance_m: Lateral distance of the sole centres in [m].
        leg_length_m: First leg joint to sole centre, legs straight, in [m].
        hip_height_m: Height of the first leg joint at the stance in [m].
        reach_m: How far a sole can be horizontally from below its hip at the stance in [m].
        knee_bend_rad: Knee bend at the stance in [rad].
        stance_qpos: The stance configuration (``nq`` values, base at the origin).
        legs: The leg joints (left then right, hip to ankle).
        stance_com_residual_m: COM residual of the stance IK in [m].
        stance_sole_residual_m: Sole residual of the stance IK in [m].
    """

    file: RobotFile
    mjcf_path: Path
    mj_model: Any = field(repr=False)
    mass_kg: float
    com_height_m: float
    sole_length_m: float
    sole_width_m: float
    sole_centers_in_foot: tuple[tuple[float, float, float], tuple[float, float, float]]
    foot_distance_m: float
    leg_length_m: float
    hip_height_m: float
    reach_m: float
    knee_bend_rad: float
    stance_qpos: np.ndarray = field(repr=False)
    legs: tuple[LegJoint, ...]
    stance_com_residual_m: float
    stance_sole_residual_m: float

    @property
    def name(self) -> str:
        """The robot's name."""
        return self.file.name

    @property
    def max_speed_m_s(self) -> float:
        """Top walking speed in [m/s]: the file's, else the point mass's scaled by the Froude number."""
        if self.file.max_speed_m_s is not None:
            return self.file.max_speed_m_s
        return round(REFERENCE_MAX_SPEED_M_S * math.sqrt(self.com_height_m / REFERENCE_COM_HEIGHT_M), 3)

    @property
    def stabilizer(self) -> Stabilizer:
        """The COM-level stabiliser gains of this robot: :class:`~morphwalk.body.stabilizer.Stabilizer`'s
        defaults with the robot file's ``[stabilizer]`` table."""
        from morphwalk.body.stabilizer import Stabilizer

        return Stabilizer(**dict(self.file.stabilizer))

    @property
    def torso_feedback(self) -> Any:
        """The torso attitude feedback gains of this robot (:class:`~morphwalk.robots.posture.TorsoFeedbackGains`):
        its file's ``[torso_feedback]`` table, off when it has none."""
        from .posture import TorsoFeedbackGains

        return TorsoFeedbackGains(**dict(self.file.torso_feedback))

    @property
    def force_difference(self) -> Any:
        """The foot force difference control gains of this robot
        (:class:`~morphwalk.robots.stabilization.ForceDifferenceGains`): its file's ``[force_difference]``
        table, off when it has none."""
        from .stabilization import ForceDifferenceGains

        return ForceDifferenceGains(**dict(self.file.force_difference))

    @property
    def swing_leveling(self) -> Any:
        """The swing-foot leveling gains of this robot (:class:`~morphwalk.robots.stabilization.SwingLevelingGains`):
        its file's ``[swing_leveling]`` table, off when it has none."""
        from .stabilization import SwingLevelingGains

        return SwingLevelingGains(**dict(self.file.swing_leveling))

    @property
    def contact_force_fraction(self) -> float | None:
        """Share of the weight above which a foot counts as loaded, from the file's ``[sensing]`` (None: the
        loop's default)."""
        return self.file.contact_force_fraction

    def max_lateral_speed_m_s(self, controller: ControllerParameters | None = None) -> float:
        """Side-step speed bound in [m/s]: the point mass's 0.1 m/s, or less where this robot's reach box
        or ZMP swing cannot carry it (:func:`morphwalk.feet.sidestep.max_sidestep_speed`, 5 % margin), or
        the file's ``limits.max_lateral_speed_m_s`` where that is lower (a measured limit)."""
        ctrl = ControllerParameters() if controller is None else controller
        zeta = math.sqrt(ctrl.gravity_m_s2 / self.com_height_m)                # [1/s] at this robot's COM height
        period = 2.0 * math.pi / (zeta * math.sqrt(ctrl.q_w))                  # [s] lateral limit cycle
        bound = max_sidestep_speed(foot_distance=round(self.foot_distance_m, 4),
                                   max_step_width=round(self.foot_distance_m + self.reach_m, 4),
                                   sole_width=round(self.sole_width_m, 4), dbar=round(0.5 * self.foot_distance_m, 4),
                                   lateral_period_s=period)
        derived = min(CommandLimits().max_lateral_speed_m_s, math.floor(950.0 * bound) / 1000.0)
        measured = self.file.max_lateral_speed_m_s                             # the file's, where it holds less
        return derived if measured is None else min(derived, measured)

    def controller_overrides(self, controller: ControllerParameters | None = None) -> dict[str, float]:
        """The controller parameters of this robot (dotted keys of :class:`Parameters`): those derived from
        the model, then the robot file's ``[controller]`` table over them.

        Args:
            controller: The controller parameters the overrides go onto (None: the defaults); the side-step
                bound is computed with their lateral period, the file's ``[controller]`` values included.
        """
        ctrl = ControllerParameters() if controller is None else controller
        chosen = dict(self.file.controller)
        own = {key.split(".", 1)[1]: value for key, value in chosen.items() if key.startswith("controller.")}
        if own:
            ctrl = replace(ctrl, **own)
        return {**self._derived_overrides(ctrl), **chosen}

    def _derived_overrides(self, ctrl: ControllerParameters) -> dict[str, float]:
        """The controller parameters derived from the model, with ``ctrl``'s lateral period for the side-steps."""
        min_width = self.sole_width_m + 0.01
        return {
            "controller.com_height_m": round(self.com_height_m, 4),
            "controller.dbar_m": round(0.5 * self.foot_distance_m, 4),
            "robot.mass_kg": round(self.mass_kg, 4),
            "robot.sole_length_m": round(self.sole_length_m, 4),
            "robot.sole_width_m": round(self.sole_width_m, 4),
            "robot.foot_distance_m": round(self.foot_distance_m, 4),
            "robot.max_lift_height_m": round(0.1 * self.leg_length_m, 4),
            "robot.max_step_forward_m": round(2.0 * self.reach_m, 4),
            "robot.max_step_backward_m": round(2.0 * self.reach_m, 4),
            "robot.min_step_width_m": round(min(min_width, self.foot_distance_m), 4),
            "robot.max_step_width_m": round(self.foot_distance_m + self.reach_m, 4),
            "limits.max_speed_m_s": self.max_speed_m_s,
            "limits.max_lateral_speed_m_s": self.max_lateral_speed_m_s(ctrl),
        }

    def parameters(self, base: Parameters | None = None) -> Parameters:
        """Controller parameters for this robot: ``base`` (None: defaults) with :meth:`controller_overrides`."""
        base = Parameters() if base is None else base
        return base.with_overrides(self.controller_overrides(base.controller))

    def describe(self) -> dict[str, Any]:
        """Everything derived, as plain data (``morphwalk robot show``)."""
        return {
            "name": self.name, "description": self.file.description, "mjcf": str(self.mjcf_path),
            "base": self.file.base, "torso": self.file.torso,
            "mass_kg": self.mass_kg, "com_height_m": self.com_height_m, "knee_bend_rad": self.knee_bend_rad,
            "sole_length_m": self.sole_length_m, "sole_width_m": self.sole_width_m,
            "sole_center_in_foot_m": {"left": list(self.sole_centers_in_foot[0]),
                                      "right": list(self.sole_centers_in_foot[1])},
            "foot_distance_m": self.foot_distance_m, "leg_length_m": self.leg_length_m,
            "hip_height_m": self.hip_height_m, "reach_m": self.reach_m,
            "stance_ik_com_residual_m": self.stance_com_residual_m,
            "stance_ik_sole_residual_m": self.stance_sole_residual_m,
            "leg_joints": [{"name": j.name, "range_rad": list(j.range_rad) if j.range_rad else None,
                            "torque_limit_n_m": j.torque_limit_n_m, "kp_n_m_rad": j.kp_n_m_rad,
                            "kv_n_m_s_rad": j.kv_n_m_s_rad, "damping_n_m_s_rad": j.damping_n_m_s_rad,
                            "armature_kg_m2": j.armature_kg_m2, "frictionloss_n_m": j.frictionloss_n_m,
                            "stance_rad": j.stance_rad} for j in self.legs],
            "controller": self.controller_overrides(),          # derived, and the file's [controller]
            "stabilizer": dict(self.file.stabilizer),
            "torso_feedback": dict(self.file.torso_feedback),
            "contact_force_fraction": self.file.contact_force_fraction,
            "controller_file": dict(self.file.controller),
        }


def _fail(robot: RobotFile, key: str, reason: str) -> RobotFileError:
    return RobotFileError(robot.source, key, reason)


def _own_humanoid_mjcf(timestep: float) -> Path:
    from morphwalk.body import default_humanoid, write_mjcf

    folder = Path(tempfile.gettempdir()) / "morphwalk-robots"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "humanoid.xml"
    write_mjcf(path, default_humanoid(), timestep=timestep)
    return path


def _names(mj_model: Any, kind: Any, count: int) -> list[str]:
    import mujoco

    return [mujoco.mj_id2name(mj_model, kind, i) or "" for i in range(count)]


def _sole_from_geoms(mj_model: Any, body_id: int) -> tuple[tuple[float, float, float], float, float] | None:
    """Centre (bottom face) and size of the footprint of a body's collision geoms, in the body frame."""
    import mujoco

    corners = []
    for g in range(mj_model.ngeom):
        if mj_model.geom_bodyid[g] != body_id or not (mj_model.geom_contype[g] or mj_model.geom_conaffinity[g]):
            continue
        if mj_model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
            center, half = np.zeros(3), np.array(mj_model.geom_size[g])
        else:                                      # the geom's bounding box in its own frame
            center, half = np.array(mj_model.geom_aabb[g, :3]), np.array(mj_model.geom_aabb[g, 3:])
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, mj_model.geom_quat[g])
        rotation = rotation.reshape(3, 3)
        for sx in (-1, 1):
            for sy in (-1, 1):
                for sz in (-1, 1):
                    local = center + half * np.array([sx, sy, sz])
                    corners.append(mj_model.geom_pos[g] + rotation @ local)
    if not corners:
        return None
    points = np.array(corners)
    lo, hi = points.min(axis=0), points.max(axis=0)
    return ((float(0.5 * (lo[0] + hi[0])), float(0.5 * (lo[1] + hi[1])), float(lo[2])),
            float(hi[0] - lo[0]), float(hi[1] - lo[1]))


def _build(robot: RobotFile, path: Path, timestep: float, soles: list[tuple[Any, float, float]] | None) -> Any:
    mujoco = require_extra("mujoco", "mujoco")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:              # MuJoCo raises ValueError with the parser's message
        raise _fail(robot, "model.mjcf", f"MuJoCo cannot load {path}: {exc}") from None
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    has_floor = any(g.type == mujoco.mjtGeom.mjGEOM_PLANE for g in spec.worldbody.geoms)
    if not has_floor:
        texture = spec.add_texture(name="morphwalk_grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                                   builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=256, height=256,
                                   rgb1=[0.85, 0.85, 0.85], rgb2=[0.7, 0.7, 0.7])
        material = spec.add_material(name="morphwalk_grid", texrepeat=[8, 8])
        material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = texture.name
        spec.worldbody.add_geom(name=FLOOR, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
                                material="morphwalk_grid")
        spec.worldbody.add_light(pos=[0, 0, 3], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    if soles is not None:
        base = spec.body(robot.base)
        base.add_site(name=IMU_SITE)
        spec.add_sensor(name=IMU_ORIENTATION, type=mujoco.mjtSensor.mjSENS_FRAMEQUAT,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=IMU_SITE)
        spec.add_sensor(name=IMU_GYRO, type=mujoco.mjtSensor.mjSENS_GYRO, objtype=mujoco.mjtObj.mjOBJ_SITE,
                        objname=IMU_SITE)
        for foot, (center, length, width), sole_site, touch_site, sensor in zip(
                (robot.left_foot, robot.right_foot), soles, SOLE_SITES, TOUCH_SITES, TOUCH_SENSORS, strict=True):
            body = spec.body(foot.body)
            body.add_site(name=sole_site, pos=list(center), size=[0.005, 0.005, 0.005], group=5)
            body.add_site(name=touch_site, type=mujoco.mjtGeom.mjGEOM_BOX, group=5,
                          pos=[center[0], center[1], center[2]], size=[0.5 * length + 0.005, 0.5 * width + 0.005,
                                                                        0.01])
            spec.add_sensor(name=sensor, type=mujoco.mjtSensor.mjSENS_TOUCH, objtype=mujoco.mjtObj.mjOBJ_SITE,
                            objname=touch_site)
    try:
        return spec.compile()
    except Exception as exc:
        raise _fail(robot, "model.mjcf", f"MuJoCo cannot compile {path}: {exc}") from None


def _check_names(robot: RobotFile, mj_model: Any) -> None:
    import mujoco

    bodies = _names(mj_model, mujoco.mjtObj.mjOBJ_BODY, mj_model.nbody)
    joints = _names(mj_model, mujoco.mjtObj.mjOBJ_JOINT, mj_model.njnt)
    from .file import _suggest

    for key, name in (("model.base", robot.base), ("model.torso", robot.torso),
                      ("feet.left.body", robot.left_foot.body), ("feet.right.body", robot.right_foot.body)):
        if name not in bodies:
            raise _fail(robot, key, f"no body named {name!r} in the model{_suggest(name, bodies)}")
    base = mj_model.body(robot.base).id
    if base != 1 or mj_model.jnt_type[mj_model.body_jntadr[base]] != mujoco.mjtJoint.mjJNT_FREE:
        raise _fail(robot, "model.base", f"{robot.base!r} must be the model's first body, with a free joint")
    for side, leg in (("left", robot.left_leg), ("right", robot.right_leg)):
        for i, name in enumerate(leg):
            key = f"legs.{side}[{i}]"
            if name not in joints:
                raise _fail(robot, key, f"no joint named {name!r} in the model{_suggest(name, joints)}")
            j = mj_model.joint(name).id
            if mj_model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
                raise _fail(robot, key, f"joint {name!r} must be a hinge")
            actuators = [a for a in range(mj_model.nu) if mj_model.actuator_trnid[a, 0] == j
                         and mj_model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT]
            if not actuators:
                raise _fail(robot, key, f"joint {name!r} has no actuator")
            a = actuators[0]
            if (mj_model.actuator_biastype[a] != mujoco.mjtBias.mjBIAS_AFFINE
                    or mj_model.actuator_gainprm[a, 0] <= 0.0
                    or abs(mj_model.actuator_biasprm[a, 1] + mj_model.actuator_gainprm[a, 0]) > 1e-9):
                raise _fail(robot, key, f"the actuator of joint {name!r} is not a position servo (kp > 0)")


def _actuator_of(mj_model: Any, joint_id: int) -> int:
    return next(a for a in range(mj_model.nu) if mj_model.actuator_trnid[a, 0] == joint_id)


def _leg_joint(mj_model: Any, data: Any, name: str, stance: np.ndarray) -> LegJoint:
    j = mj_model.joint(name).id
    a = _actuator_of(mj_model, j)
    rng = (float(mj_model.jnt_range[j, 0]), float(mj_model.jnt_range[j, 1])) if mj_model.jnt_limited[j] else None
    if mj_model.actuator_forcelimited[a]:
        torque = float(max(abs(mj_model.actuator_forcerange[a, 0]), abs(mj_model.actuator_forcerange[a, 1])))
    elif mj_model.jnt_actfrclimited[j]:
        torque = float(max(abs(mj_model.jnt_actfrcrange[j, 0]), abs(mj_model.jnt_actfrcrange[j, 1])))
    else:
        torque = math.inf
    dof = mj_model.jnt_dofadr[j]
    axis = data.xaxis[j]
    return LegJoint(name=name, range_rad=rng, torque_limit_n_m=torque,
                    kp_n_m_rad=float(mj_model.actuator_gainprm[a, 0]),
                    kv_n_m_s_rad=0.0 - float(mj_model.actuator_biasprm[a, 2]),
                    damping_n_m_s_rad=float(mj_model.dof_damping[dof]),
                    armature_kg_m2=float(mj_model.dof_armature[dof]),
                    frictionloss_n_m=float(mj_model.dof_frictionloss[dof]),
                    axis_in_world=(float(axis[0]), float(axis[1]), float(axis[2])),
                    stance_rad=float(stance[mj_model.jnt_qposadr[j]]))


def knee_joints(robot: RobotFile, mj_model: Any, data: Any) -> tuple[tuple[int, float], tuple[int, float]]:
    """``(qpos address, sign)`` of each knee: the middle of a leg's pitch joints (axis along ±y at zero posture).

    The sign makes a positive knee bend move the foot backward (rotation about +y).
    """
    out = []
    for side, leg in (("left", robot.left_leg), ("right", robot.right_leg)):
        pitch = [n for n in leg if abs(float(data.xaxis[mj_model.joint(n).id][1])) > 0.9]
        if len(pitch) < 3:
            raise _fail(robot, f"legs.{side}", f"needs hip, knee and ankle pitch joints (axis along y); found {pitch}")
        knee = mj_model.joint(pitch[1]).id
        out.append((int(mj_model.jnt_qposadr[knee]), 1.0 if data.xaxis[knee][1] > 0 else -1.0))
    return out[0], out[1]


def load_robot(source: str | RobotFile, *, timestep: float = 0.001) -> Robot:
    """Load a robot (built-in name, robot file path or :class:`RobotFile`) and derive its parameters.

    Args:
        source: ``op3``, ``t1``, ``humanoid`` or a robot TOML file (or a parsed one).
        timestep: MuJoCo time step of the compiled model in [s].

    Raises:
        RobotFileError: A mistake in the file or a name the model does not have.
        MissingExtraError: ``mujoco`` or ``mink`` (extra ``[robots]``), or the model's package, is missing.
    """
    mujoco = require_extra("mujoco", "mujoco")
    robot = source if isinstance(source, RobotFile) else load_robot_file(source)
    path = _own_humanoid_mjcf(timestep) if robot.mjcf == OWN_HUMANOID else robot.resolve_mjcf()
    plain = _build(robot, path, timestep, None)
    _check_names(robot, plain)
    soles = []
    for side, foot in (("left", robot.left_foot), ("right", robot.right_foot)):
        if foot.sole.from_geoms:
            sole = _sole_from_geoms(plain, plain.body(foot.body).id)
            if sole is None:
                raise _fail(robot, f"feet.{side}.sole", f"body {foot.body!r} has no collision geoms: give "
                                                       "{ center = [x, y, z], size = [length, width] }")
        else:
            sole = (foot.sole.center_in_foot, foot.sole.length_m, foot.sole.width_m)
        soles.append(sole)
    mj_model = _build(robot, path, timestep, soles)
    data = mujoco.MjData(mj_model)
    mujoco.mj_kinematics(mj_model, data)
    sole_ids = [mj_model.site(s).id for s in SOLE_SITES]
    zero_soles = np.array([data.site_xpos[i] for i in sole_ids])
    hips = [mj_model.joint(leg[0]).id for leg in (robot.left_leg, robot.right_leg)]
    leg_length = float(np.mean([np.linalg.norm(data.xanchor[h] - zero_soles[k]) for k, h in enumerate(hips)]))
    model_distance = float(abs(zero_soles[0, 1] - zero_soles[1, 1]))
    foot_distance = robot.foot_distance_m if robot.foot_distance_m is not None else model_distance
    knees = knee_joints(robot, mj_model, data)
    mass = float(np.sum(mj_model.body_mass))

    from .ik import WholeBodyIK

    q0 = np.array(mj_model.qpos0, dtype=float)
    q0[:3] = (0.0, 0.0, float(q0[2] - zero_soles[:, 2].min()))      # soles on the floor, base at x = y = 0
    feet = ((0.0, 0.5 * foot_distance, 0.0, 0.0), (0.0, -0.5 * foot_distance, 0.0, 0.0))

    def stance_at(height: float, start: np.ndarray) -> tuple[np.ndarray, WholeBodyIK]:
        ik = WholeBodyIK(mj_model, robot.torso, SOLE_SITES, start, posture_cost=1e-3)
        ik.set_targets((0.0, 0.0, height), feet, 0.0)
        return ik.converge(dt=0.05, max_iterations=400, tolerance_m=1e-7).copy(), ik

    def bend(q: np.ndarray) -> float:
        return 0.5 * sum(sign * q[adr] for adr, sign in knees)

    start = q0.copy()
    for adr, sign in knees:                              # a slight bend, so that the IK bends the right way
        start[adr] = sign * 0.3
    mujoco.mj_kinematics(mj_model, data)
    data.qpos[:] = start
    mujoco.mj_kinematics(mj_model, data)
    mujoco.mj_comPos(mj_model, data)
    straight_com = float(data.subtree_com[1][2]) + float(q0[2] - start[2])
    if robot.com_height_m is not None:
        height = robot.com_height_m
        q, ik = stance_at(height, start)
    else:
        target = float(robot.knee_bend_rad)
        lo_h, hi_h = 0.5 * straight_com, straight_com
        q, ik = stance_at(0.5 * (lo_h + hi_h), start)
        for _ in range(40):                                 # bisection on the COM height: the knee bends more lower
            height = 0.5 * (lo_h + hi_h)
            q, ik = stance_at(height, q)
            if bend(q) > target:
                lo_h = height
            else:
                hi_h = height
            if hi_h - lo_h < 1e-7:
                break
    data.qpos[:] = q
    mujoco.mj_kinematics(mj_model, data)
    mujoco.mj_comPos(mj_model, data)
    com_height = float(data.subtree_com[1][2])
    hip_height = float(np.mean([data.xanchor[h][2] for h in hips]))
    reach = math.sqrt(max(0.0, (REACH_FRACTION * leg_length) ** 2 - hip_height ** 2))
    if reach < 0.05 * leg_length:
        key = "stance.com_height_m" if robot.com_height_m is not None else "stance.knee_bend_rad"
        raise _fail(robot, key, f"the stance is too straight to step: the hips are {hip_height:.3f} m high and the "
                                f"legs {leg_length:.3f} m long, so a sole reaches only {reach * 1e3:.0f} mm from "
                                "below its hip; stand lower (more knee bend)")
    legs = tuple(_leg_joint(mj_model, data, n, q) for n in (*robot.left_leg, *robot.right_leg))
    (lc, ll, lw), (rc, rl, rw) = soles
    loaded = Robot(file=robot, mjcf_path=path, mj_model=mj_model, mass_kg=mass, com_height_m=com_height,
                   sole_length_m=float(min(ll, rl)), sole_width_m=float(min(lw, rw)),
                   sole_centers_in_foot=(tuple(map(float, lc)), tuple(map(float, rc))),
                   foot_distance_m=foot_distance, leg_length_m=leg_length, hip_height_m=hip_height, reach_m=reach,
                   knee_bend_rad=bend(q), stance_qpos=q, legs=legs, stance_com_residual_m=ik.com_residual_m,
                   stance_sole_residual_m=ik.sole_residual_m)
    if robot.controller:                  # the file's [controller] with the derived values: a valid whole
        from morphwalk.errors import ParameterError

        try:
            loaded.parameters()
        except ParameterError as exc:
            raise _fail(robot, "controller", f"with the values derived from the model: {exc}") from None
    return loaded

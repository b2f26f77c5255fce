"""Physics mode for any robot file: the point-mass controller walks a MuJoCo model with its own servos.

Block diagram of one control period (``parameters.simulation.dt_s``, 1 ms)::

    sense     IMU (orientation, angular velocity), encoders, foot forces and centres of pressure,
              measured ZMP                                               (morphwalk.robots.sensing)
    estimate  COM by leg odometry (IMU + encoders + which feet are loaded)  (morphwalk.robots.estimation)
              → COM state blend, bias, footholds                    (morphwalk.body.stabilizer, COM level)
    control   Simulator.step(): dynamics morphing, foot control → planned COM, soles, desired ZMP
    stabilise COM target = plan + lead + DCM feedback               (morphwalk.body.stabilizer)
              desired ZMP → per-foot shares and centres of pressure → ankle admittance offsets,
              foot force difference control (the feet's target heights, double support), swing-foot
              leveling (the swing ankle against the foot's measured tilt), if the robot file asks
                                                                      (morphwalk.robots.stabilization)
              IMU tilt → supporting hip offsets, if the robot file asks    (morphwalk.robots.posture)
    IK        whole-body IK every ``ik_every`` periods → joint targets        (morphwalk.robots.ik)
    servos    targets (+ ankle offsets) → the model's own position actuators, as published
    physics   pushes as a force on the base, mj_step
    log       the channels of :class:`~morphwalk.body.physics.PhysicsResult`, fall check

Nothing of the model (actuators, gains, torque limits, joint damping, armature, friction) is
changed; only the MuJoCo time step (1 ms) and integrator (implicitfast) are set. The robot has
fallen when its base drops below ``fall_height_fraction`` of its stance height, tilts more than
``fall_tilt_rad``, or the point-mass controller reports a fall.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from morphwalk.body.physics import (
    PhysicsResult,
    PhysicsSettings,
    fall_reason,
    physics_log_buffer,
    push_force,
    record_outcome,
)
from morphwalk.body.stabilizer import Stabilizer, StabilizerState
from morphwalk.commands import Command, CommandSchedule
from morphwalk.errors import ParameterError, require_extra, require_in_ranges
from morphwalk.parameters import Parameters
from morphwalk.pushes import Push

from .derive import IMU_GYRO, IMU_ORIENTATION, SOLE_SITES, TOUCH_SENSORS, Robot, load_robot
from .estimation import GroundTruthEstimator, KinematicEstimator
from .feedforward import ServoFeedforward
from .feedforward import _torque_limit as actuator_torque_limit
from .ik import WholeBodyIK
from .posture import TorsoFeedbackGains, hip_offsets, rate_in_heading_frame, torso_tilt_in_heading_frame
from .sensing import FootForceSensor
from .stabilization import (
    AnkleAdmittance,
    AnkleAdmittanceGains,
    ForceDifferenceControl,
    ForceDifferenceGains,
    SwingLeveling,
    SwingLevelingGains,
    cop_error_in_foot,
    distribute_zmp,
    distribute_zmp_over_soles,
    leg_vertical_stiffness,
    sole_tilt,
)

ESTIMATORS = ("kinematic", "ground-truth")
#: How the desired ZMP is split over the feet in double support (``RobotPhysicsSettings.zmp_distribution``).
ZMP_DISTRIBUTIONS = ("centres", "soles")
#: An actuator whose torque reaches this fraction of its limit counts as saturated (``saturated_time_s``).
SATURATION_FRACTION = 0.99
#: Default share of the weight above which a foot counts as loaded (``RobotPhysicsSettings.contact_force_fraction``).
DEFAULT_CONTACT_FORCE_FRACTION = 0.02


@dataclass(frozen=True)
class RobotPhysicsSettings:
    """Settings of a robot's physics run.

    Attributes:
        timestep_s: MuJoCo time step in [s].
        stabilizer: COM-level stabiliser gains (:class:`~morphwalk.body.stabilizer.Stabilizer`);
            None: the robot's (:attr:`~morphwalk.robots.derive.Robot.stabilizer`, its file's
            ``[stabilizer]`` table over the defaults).
        ankle: Ankle admittance gains.
        feedforward: Add the servo deflection of the expected joint torques to the targets
            (:class:`~morphwalk.robots.feedforward.ServoFeedforward`).
        estimator: ``"kinematic"`` (leg odometry from IMU, encoders and foot forces: what a real
            robot has; the default) or ``"ground-truth"`` (MuJoCo's subtree COM; for comparison).
        ik_every: Solve the whole-body IK every this many control periods (the servo update rate).
        settle_s: Time the robot stands in MuJoCo before the controller starts in [s].
        fall_height_fraction: The base has fallen below this fraction of its stance height.
        fall_tilt_rad: Largest torso tilt in [rad].
        contact_force_fraction: A foot carrying more than this fraction of the weight is loaded (the leg
            odometry anchors it, the footholds follow it); None: the robot's (its file's ``[sensing]
            contact_force_fraction``, else :data:`DEFAULT_CONTACT_FORCE_FRACTION`).
        log_every: Log one sample every this many control periods.
        video_fps: Rate of the recorded MuJoCo states for videos in [1/s] (0: none).
        max_speed_m_s: Top speed the controller is limited to in [m/s]; None: the robot's
            (:attr:`~morphwalk.robots.derive.Robot.max_speed_m_s`).
        parameter_overrides: Controller parameters set over the ones derived from the robot, as
            ``(dotted key, value)`` pairs (e.g. ``(("robot.max_lift_height_m", 0.018),)``; for experiments).
        torso_feedback: Torso attitude feedback from the IMU onto the hip servos
            (:mod:`morphwalk.robots.posture`); None: the robot's (its file's ``[torso_feedback]`` table;
            off when it has none).
        zmp_distribution: How the desired ZMP is split over the feet in double support, for the servo
            feedforward, the force difference control and the ankle admittance: ``"centres"`` along the
            segment between the sole centres (:func:`~morphwalk.robots.stabilization.distribute_zmp`,
            the default) or ``"soles"`` by its distance to the soles
            (:func:`~morphwalk.robots.stabilization.distribute_zmp_over_soles`).
        force_difference: Foot force difference control in double support
            (:class:`~morphwalk.robots.stabilization.ForceDifferenceControl`); None: the robot's (its
            file's ``[force_difference]`` table; off when it has none).
        swing_leveling: Swing-foot orientation feedback onto the swing ankle
            (:class:`~morphwalk.robots.stabilization.SwingLeveling`); None: the robot's (its file's
            ``[swing_leveling]`` table; off when it has none).
    """

    timestep_s: float = 0.001
    stabilizer: Stabilizer | None = None
    ankle: AnkleAdmittanceGains = field(default_factory=AnkleAdmittanceGains)
    feedforward: bool = True
    estimator: str = "kinematic"
    ik_every: int = 4
    settle_s: float = 0.5
    fall_height_fraction: float = 0.6
    fall_tilt_rad: float = math.radians(30.0)
    contact_force_fraction: float | None = None
    log_every: int = 1
    video_fps: float = 30.0
    max_speed_m_s: float | None = None
    parameter_overrides: tuple[tuple[str, Any], ...] = ()
    torso_feedback: TorsoFeedbackGains | None = None
    zmp_distribution: str = "centres"
    force_difference: ForceDifferenceGains | None = None
    swing_leveling: SwingLevelingGains | None = None

    def __post_init__(self) -> None:
        if self.estimator not in ESTIMATORS:
            raise ParameterError(f"estimator = {self.estimator!r} must be one of {', '.join(ESTIMATORS)}")
        if self.zmp_distribution not in ZMP_DISTRIBUTIONS:
            raise ParameterError(f"zmp_distribution = {self.zmp_distribution!r} must be one of "
                                 f"{', '.join(ZMP_DISTRIBUTIONS)}")
        for name in ("ik_every", "log_every"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ParameterError(f"{name} = {value!r} must be an integer >= 1")
        if not (isinstance(self.timestep_s, (int, float)) and 1e-4 <= self.timestep_s <= 0.01):
            raise ParameterError(f"timestep_s = {self.timestep_s!r} is out of range: must be in [0.0001, 0.01] s")
        require_in_ranges(self, "", (("settle_s", 0.0, 10.0), ("fall_height_fraction", 0.0, 1.0),
                                     ("fall_tilt_rad", 0.0, math.pi), ("contact_force_fraction", 0.0, 1.0),
                                     ("video_fps", 0.0, 1000.0)), optional=("contact_force_fraction",))

    def contact_fraction_of(self, robot: Robot) -> float:
        """The loaded-foot threshold for ``robot``, as a share of its weight: this setting, else the robot
        file's ``[sensing] contact_force_fraction``, else :data:`DEFAULT_CONTACT_FORCE_FRACTION`."""
        if self.contact_force_fraction is not None:
            return self.contact_force_fraction
        return robot.contact_force_fraction or DEFAULT_CONTACT_FORCE_FRACTION


def _heading_between(left_yaw: float, right_yaw: float) -> float:
    return math.atan2(math.sin(left_yaw) + math.sin(right_yaw), math.cos(left_yaw) + math.cos(right_yaw))


def _pitch_roll_servos(robot: Robot, mj_model: Any, which: int, name: str) -> list[tuple[int, float, int, float]]:
    """Per leg (left, right): (ctrl index, sign) of a pitch and of a roll servo: the leg's ``which``-th
    joint (0: the first, −1: the last) with its axis along ±y at the zero posture, and its ``which``-th
    along ±x; the sign turns a rotation about the world's +y (+x) axis into the joint angle.
    ``name`` names the joints in the error (``"an ankle"``, ``"a hip"``)."""
    out = []
    ctrl = {int(mj_model.actuator_trnid[a, 0]): a for a in range(mj_model.nu)}
    count = len(robot.file.left_leg)
    for leg in (robot.legs[:count], robot.legs[count:]):
        pitch = [j for j in leg if abs(j.axis_in_world[1]) > 0.9]
        roll = [j for j in leg if abs(j.axis_in_world[0]) > 0.9]
        if not pitch or not roll:
            raise ParameterError(f"robot {robot.name}: a leg needs {name} pitch and {name} roll joint")
        p, r = pitch[which], roll[which]
        out.append((int(ctrl[mj_model.joint(p.name).id]), 1.0 if p.axis_in_world[1] > 0 else -1.0,
                    int(ctrl[mj_model.joint(r.name).id]), 1.0 if r.axis_in_world[0] > 0 else -1.0))
    return out


def _ankle_joints(robot: Robot, mj_model: Any) -> list[tuple[int, float, int, float]]:
    """Per foot: (ctrl index, sign) of the ankle pitch and roll servos: the leg's last joints along ±y, ±x."""
    return _pitch_roll_servos(robot, mj_model, -1, "an ankle")


def _hip_joints(robot: Robot, mj_model: Any) -> list[tuple[int, float, int, float]]:
    """Per leg: (ctrl index, sign) of the hip pitch and roll servos: the leg's first joints along ±y, ±x."""
    return _pitch_roll_servos(robot, mj_model, 0, "a hip")


def legs_vertical_stiffness(robot: Robot, mj_model: Any, qpos: np.ndarray) -> float:
    """Mean vertical stiffness [N/m] of the two legs at the posture ``qpos``, held by their servos
    (:func:`~morphwalk.robots.stabilization.leg_vertical_stiffness` of the sole site's vertical Jacobian)."""
    import mujoco

    data = mujoco.MjData(mj_model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(mj_model, data)
    mujoco.mj_comPos(mj_model, data)
    jac = np.zeros((3, mj_model.nv))
    count = len(robot.file.left_leg)
    kp = {int(mj_model.actuator_trnid[a, 0]): float(mj_model.actuator_gainprm[a, 0]) for a in range(mj_model.nu)}
    out = []
    for site, leg in zip(SOLE_SITES, (robot.legs[:count], robot.legs[count:]), strict=True):
        mujoco.mj_jacSite(mj_model, data, jac, None, mj_model.site(site).id)
        joints = [mj_model.joint(j.name).id for j in leg]
        out.append(leg_vertical_stiffness([float(jac[2, mj_model.jnt_dofadr[j]]) for j in joints],
                                          [kp[j] for j in joints]))
    return float(np.mean(out))


def _robot_pushes(pushes: Sequence[Push], parameters: Parameters, robot: Robot) -> tuple[Push, ...]:
    """Pushes defined for the parameters' mass, scaled to the robot's mass (the same Δv)."""
    scale = robot.mass_kg / parameters.robot.mass_kg
    return tuple(Push(p.start_s, p.duration_s, p.force_n * scale, p.direction_rad) for p in pushes)


def run_robot_physics(robot: Robot | str, parameters: Parameters | None, commands: CommandSchedule | Command | Any, *,
                      path: Any = None, pushes: Sequence[Push] = (), duration_s: float,
                      initial_pose: tuple[float, float, float] | None = None,
                      settings: RobotPhysicsSettings | None = None,
                      progress: Callable[[float], None] | None = None,
                      scale_pushes: bool = True,
                      observer: Callable[[float, Any, Any], None] | None = None) -> PhysicsResult:
    """Walk a robot in MuJoCo with the point-mass controller (see the module docstring).

    Args:
        robot: A loaded :class:`~morphwalk.robots.derive.Robot` or a robot name / file.
        parameters: Controller parameters; the robot's derived values replace theirs
            (:meth:`~morphwalk.robots.derive.Robot.parameters`). None: defaults.
        commands: What :class:`~morphwalk.simulator.Simulator` accepts.
        path: A given path or None.
        pushes: Pushes on the base (the controller is not told).
        duration_s: Simulated time in [s] after settling.
        initial_pose: ``(x, y, heading)`` in [m, m, rad]; None as in the Simulator.
        settings: Loop settings; None for the defaults.
        progress: Called with the fraction done, about a hundred times.
        scale_pushes: Scale the pushes' forces by robot mass / ``parameters.robot.mass_kg``, so a push
            given as a velocity change keeps its Δv.
        observer: Called after every control period with the time [s], the ``mujoco.MjData`` and the
            :class:`~morphwalk.simulator.Simulator` (diagnostics: read only).

    Returns:
        The :class:`~morphwalk.body.physics.PhysicsResult` (``robot`` is the robot's name).
    """
    mujoco = require_extra("mujoco", "mujoco")
    from morphwalk.simulator import Simulator

    settings = RobotPhysicsSettings() if settings is None else settings
    robot = robot if isinstance(robot, Robot) else load_robot(robot, timestep=settings.timestep_s)
    base_parameters = Parameters() if parameters is None else parameters
    if isinstance(duration_s, bool) or not isinstance(duration_s, (int, float)) or not duration_s > 0:
        raise ParameterError(f"duration_s = {duration_s!r} is out of range: must be a finite number > 0 s")
    parameters = robot.parameters(base_parameters)
    cap = settings.max_speed_m_s
    if cap is not None:
        parameters = parameters.with_overrides({"limits.max_speed_m_s": cap})
    if settings.parameter_overrides:
        parameters = parameters.with_overrides(dict(settings.parameter_overrides))
    pushes = _robot_pushes(pushes, base_parameters, robot) if scale_pushes else tuple(pushes)
    dt = parameters.simulation.dt_s
    substeps = round(dt / settings.timestep_s)
    if substeps < 1 or abs(substeps * settings.timestep_s - dt) > 1e-9:
        raise ParameterError(f"the control period {dt:g} s must be a whole multiple of timestep_s = "
                             f"{settings.timestep_s:g} s")
    m = robot.mj_model
    m.opt.timestep = settings.timestep_s
    data = mujoco.MjData(m)
    sim = Simulator(parameters, commands, path, (), initial_pose)
    weight_n = robot.mass_kg * parameters.controller.gravity_m_s2
    contact_n = settings.contact_fraction_of(robot) * weight_n

    # -- the start: the stance under the controller's feet ------------------------------------------
    left, right = sim.feet.left, sim.feet.right
    heading = _heading_between(left.yaw, right.yaw)
    ik = WholeBodyIK(m, robot.file.torso, SOLE_SITES, robot.stance_qpos)
    q = np.array(robot.stance_qpos)
    c, s = math.cos(heading), math.sin(heading)
    mid = (0.5 * (left.x + right.x), 0.5 * (left.y + right.y))
    q[0], q[1] = mid[0] + c * q[0] - s * q[1], mid[1] + s * q[0] + c * q[1]
    q[3:7] = (math.cos(0.5 * heading), 0.0, 0.0, math.sin(0.5 * heading))
    ik.reset(q)
    feet = ((left.x, left.y, 0.0, left.yaw), (right.x, right.y, 0.0, right.yaw))
    ik.set_targets((sim.com_x, sim.com_y, robot.com_height_m), feet, heading)
    q = ik.converge(dt=0.05, max_iterations=200, tolerance_m=1e-7).copy()
    ik.posture_task.set_target(q)
    actuated = {int(m.actuator_trnid[a, 0]): a for a in range(m.nu)}
    ctrl_qpos = np.array([m.jnt_qposadr[int(m.actuator_trnid[a, 0])] for a in range(m.nu)])
    feedforward = ServoFeedforward(m, SOLE_SITES) if settings.feedforward else None
    deflection = np.zeros(m.nu)
    if feedforward is not None:                  # the servos' deflection under the weight, on both feet
        stance_cops = ((left.x, left.y), (right.x, right.y))
        for _ in range(2):                      # twice: the second call has zero velocity and acceleration
            deflection = feedforward.deflection(q, dt, robot.mass_kg, (0.0, 0.0, parameters.controller.gravity_m_s2),
                                                (0.5, 0.5), stance_cops)
    data.qpos[:] = q
    data.ctrl[:] = q[ctrl_qpos] + deflection
    mujoco.mj_forward(m, data)
    for _ in range(round(settings.settle_s / settings.timestep_s)):
        mujoco.mj_step(m, data)
    mujoco.mj_forward(m, data)
    del actuated

    sole_ids = tuple(m.site(n).id for n in SOLE_SITES)
    touch = [int(m.sensor(n).adr[0]) for n in TOUCH_SENSORS]
    quat_adr = int(m.sensor(IMU_ORIENTATION).adr[0])
    gyro_adr = int(m.sensor(IMU_GYRO).adr[0])
    base = m.body(robot.file.base).id
    torso = m.body(robot.file.torso).id
    foot_bodies = (m.body(robot.file.left_foot.body).id, m.body(robot.file.right_foot.body).id)
    forces_sensor = FootForceSensor(m, foot_bodies)
    sole_start = np.array([data.site_xpos[i] for i in sole_ids])
    if settings.estimator == "kinematic":
        estimator: Any = KinematicEstimator(m, sole_ids, sole_start, dt, contact_n)
    else:
        estimator = GroundTruthEstimator(m, data)

    def measure(forces: Any) -> tuple[float, float, float, float]:
        if settings.estimator == "kinematic":
            com = estimator.update(data.sensordata[quat_adr:quat_adr + 4], data.qpos[7:],
                                   (forces.left_force_n, forces.right_force_n))
        else:
            com = estimator.update()
        v = estimator.velocity_in_world
        return float(com[0]), float(com[1]), float(v[0]), float(v[1])

    forces = forces_sensor.read(data)
    measured = measure(forces)
    sim.set_estimated_state(measured[0], measured[1], 0.0, 0.0)
    gains = robot.stabilizer if settings.stabilizer is None else settings.stabilizer
    stabilizer = StabilizerState(gains, parameters.controller.zeta, dt)
    foot_blend = gains.foot_blend
    ankles = _ankle_joints(robot, m)
    torso_gains = robot.torso_feedback if settings.torso_feedback is None else settings.torso_feedback
    hips = _hip_joints(robot, m) if torso_gains.active else []
    ankle_kp = float(np.mean([j.kp_n_m_rad for j in robot.legs]))
    admittance = AnkleAdmittance(settings.ankle, ankle_kp, dt)
    difference_gains = robot.force_difference if settings.force_difference is None else settings.force_difference
    force_difference = ForceDifferenceControl(difference_gains, legs_vertical_stiffness(robot, m, q), dt) \
        if difference_gains.active else None
    height_offset = 0.0
    leveling_gains = robot.swing_leveling if settings.swing_leveling is None else settings.swing_leveling
    leveling = SwingLeveling(leveling_gains, dt) if leveling_gains.active else None
    # the feet's orientation: forward kinematics from the IMU and the encoders (the leg odometry's), or MuJoCo's
    kinematics = estimator.data if settings.estimator == "kinematic" else data
    stance_base_height = float(data.qpos[2])
    by_soles = settings.zmp_distribution == "soles"
    sole_length, sole_width = parameters.robot.sole_length_m, parameters.robot.sole_width_m
    fall_height = settings.fall_height_fraction * stance_base_height

    n_steps, every, buffer = physics_log_buffer(duration_s, dt, settings.log_every)
    row = 0
    push_windows = [(p.start_s, p.end_s, *p.force_in_world()) for p in pushes]
    report_every = max(1, n_steps // 100)
    video_every = max(1, round(1.0 / (settings.video_fps * dt))) if settings.video_fps > 0 else 0
    video_times: list[float] = []
    video_qpos: list[np.ndarray] = []
    peak_torque = np.zeros(m.nu)
    saturated = np.zeros(m.nu, dtype=int)         # control periods at the torque limit, per actuator
    torque_limit = np.array([actuator_torque_limit(m, i) for i in range(m.nu)])
    actuator_dof = np.array([m.jnt_dofadr[int(m.actuator_trnid[a, 0])] for a in range(m.nu)], dtype=int)
    joint_targets = data.ctrl.copy()
    target = (sim.com_x, sim.com_y)
    wall0, cpu0 = _time.perf_counter(), _time.process_time()
    fall: tuple[float, str] | None = None
    sides = (sim.feet.left, sim.feet.right)
    for k in range(n_steps):
        t = sim.time_s
        # sense and estimate
        predicted = (sim.com_x, sim.com_y, sim.com_vx, sim.com_vy)
        filtered = stabilizer.filter(measured)
        sim.set_estimated_state(*stabilizer.estimate(predicted, filtered))
        if foot_blend > 0.0:
            kick = sim.feet.kicking
            for side_index, foot in enumerate(sides):
                force = forces.left_force_n if side_index == 0 else forces.right_force_n
                if foot is not kick and foot.z <= 0.0 and force > contact_n:
                    position = estimator.sole_in_world(side_index) if settings.estimator == "kinematic" \
                        else data.site_xpos[sole_ids[side_index]]
                    sim.set_foothold(foot.side, foot.x + foot_blend * (float(position[0]) - foot.x),
                                     foot.y + foot_blend * (float(position[1]) - foot.y))
        # control
        sim.step()
        if sim.fell and fall is None:
            fall = (t, f"point-mass controller: {sim.fall_reason}")
        planned = (sim.com_x, sim.com_y, sim.com_vx, sim.com_vy)
        target = stabilizer.command(planned, filtered)
        left, right = sim.feet.left, sim.feet.right
        left_foot = (left.x, left.y, left.z, left.yaw)
        right_foot = (right.x, right.y, right.z, right.yaw)
        heading = _heading_between(left.yaw, right.yaw)
        # IK at the servo rate
        if k % settings.ik_every == 0:
            half = 0.5 * height_offset
            ik.set_targets((target[0], target[1], robot.com_height_m),
                           ((left.x, left.y, left.z + half, left.yaw), (right.x, right.y, right.z - half, right.yaw)),
                           heading)
            qi = ik.step(dt * settings.ik_every)
            joint_targets = qi[ctrl_qpos]
        # ankle admittance: the desired ZMP over the supporting feet, each foot's CoP error → ankle offsets
        support = (sim.feet.in_contact(left), sim.feet.in_contact(right))
        if by_soles:
            alpha, cop_l, cop_r = distribute_zmp_over_soles(sim.zmp, (left.x, left.y, left.yaw),
                                                            (right.x, right.y, right.yaw), sole_length, sole_width,
                                                            *support)
        else:
            alpha, cop_l, cop_r = distribute_zmp(sim.zmp, (left.x, left.y), (right.x, right.y), *support)
        if feedforward is not None and k % settings.ik_every == 0:
            zeta2 = parameters.controller.zeta ** 2
            ax, ay = zeta2 * (sim.com_x - sim.zmp[0]), zeta2 * (sim.com_y - sim.zmp[1])
            acceleration = (ax, ay, parameters.controller.gravity_m_s2)
            deflection = feedforward.deflection(ik.qpos, dt * settings.ik_every, robot.mass_kg, acceleration,
                                                (alpha, 1.0 - alpha), (cop_l, cop_r))
        if force_difference is not None:
            both = support[0] and support[1] and forces.left_force_n > contact_n and forces.right_force_n > contact_n
            height_offset = force_difference.update(alpha, forces.left_force_n, forces.right_force_n, both)
        ctrl = joint_targets + deflection
        for side_index, (foot, cop_desired, cop_measured, force) in enumerate((
                (left, cop_l, forces.left_cop_in_world, forces.left_force_n),
                (right, cop_r, forces.right_cop_in_world, forces.right_force_n))):
            loaded = support[side_index] and force > contact_n and math.isfinite(cop_measured[0])
            error = cop_error_in_foot(cop_desired, cop_measured, foot.yaw) if loaded else None
            pitch, roll = admittance.update(side_index, force, error)
            if leveling is not None:
                free = not support[side_index] and force <= contact_n   # swinging, and not scraping the floor
                tilt = sole_tilt(kinematics.xmat[foot_bodies[side_index]]) if free else None
                level_pitch, level_roll = leveling.update(side_index, tilt)
                pitch, roll = pitch + level_pitch, roll + level_roll
            pa, ps, ra, rs = ankles[side_index]
            ctrl[pa] += ps * pitch
            ctrl[ra] += rs * roll
        if hips:                     # torso attitude feedback from the IMU onto the hip pitch and roll servos
            quaternion = data.sensordata[quat_adr:quat_adr + 4]
            pitch, roll = torso_tilt_in_heading_frame(quaternion, heading)
            pitch_rate, roll_rate = rate_in_heading_frame(data.sensordata[gyro_adr:gyro_adr + 3], quaternion, heading)
            for side_index, (pa, ps, ra, rs) in enumerate(hips):
                offset_pitch, offset_roll = hip_offsets(pitch, roll, pitch_rate, roll_rate, torso_gains,
                                                        swing=not support[side_index])
                ctrl[pa] += ps * offset_pitch
                ctrl[ra] += rs * offset_roll
        data.ctrl[:] = ctrl
        # pushes on the base (averaged over the control period)
        fx, fy = push_force(push_windows, t, dt)
        data.xfrc_applied[base, 0], data.xfrc_applied[base, 1] = fx, fy
        for _ in range(substeps):
            mujoco.mj_step(m, data)
        forces = forces_sensor.read(data)
        measured = measure(forces)
        applied = np.abs(data.qfrc_actuator[actuator_dof])                                  # after joint clamps
        np.maximum(peak_torque, applied, out=peak_torque)
        saturated += applied >= SATURATION_FRACTION * torque_limit
        if observer is not None:
            observer(sim.time_s, data, sim)
        if video_every and k % video_every == 0:
            video_times.append(sim.time_s)
            video_qpos.append(data.qpos.copy())
        if k % every == 0 and row < len(buffer):
            lz, rz = data.site_xpos[sole_ids[0]], data.site_xpos[sole_ids[1]]
            com = data.subtree_com[1]
            tilt = math.acos(max(-1.0, min(1.0, float(data.xmat[torso, 8]))))
            buffer[row] = (
                t, com[0], com[1], com[2], measured[2], measured[3], *predicted, *target, *forces.zmp_in_world,
                *sim.zmp_desired, *sim.zmp, *left_foot, *right_foot, lz[0], lz[1], lz[2], rz[0], rz[1], rz[2],
                data.sensordata[touch[0]] > contact_n, data.sensordata[touch[1]] > contact_n,
                support[0], support[1], forces.normal_force_n, data.qpos[2], tilt, fx, fy, ik.com_residual_m)
            row += 1
        if fall is None:
            reason = fall_reason(float(data.qpos[2]), float(data.xmat[torso, 8]), min_height_m=fall_height,
                                 max_tilt_rad=settings.fall_tilt_rad)
            if reason is not None:
                fall = (sim.time_s, reason)
        if fall is not None:
            break
        if progress is not None and k % report_every == 0:
            progress(k / n_steps)
    wall, cpu = _time.perf_counter() - wall0, _time.process_time() - cpu0
    if progress is not None:
        progress(1.0)
    result = PhysicsResult.from_table(parameters, PhysicsSettings(max_speed_m_s=None), buffer[:row])
    result.robot = robot.name
    result.robot_settings = settings
    result.gyro_adr = gyro_adr
    result.pushes = pushes
    result.wall_time_s, result.cpu_time_s = wall, cpu
    result.simulated_s = sim.time_s
    result.ik_mean_solve_time_s = ik.mean_solve_time_s
    if video_qpos:
        result.video_time_s, result.video_qpos = np.array(video_times), np.array(video_qpos)
    result.peak_joint_torque_n_m = dict(zip((m.actuator(i).name for i in range(m.nu)), peak_torque.tolist(),
                                            strict=True))
    result.torque_limit_n_m = {m.actuator(i).name: float(torque_limit[i]) for i in range(m.nu)}
    result.saturated_time_s = {m.actuator(i).name: float(saturated[i] * dt) for i in range(m.nu)}
    record_outcome(result, sim, fall)
    return result

"""Short physics runs of each built-in robot with its servos as published (a few seconds simulated)."""

from __future__ import annotations

import importlib.util
import itertools
import math

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.robots.file import ASSET_PACKAGE

pytest.importorskip("mujoco", reason="physics needs the [mujoco] extra")
pytest.importorskip("mink", reason="the whole-body IK needs mink (extra [robots])")
needs_assets = pytest.mark.skipif(importlib.util.find_spec(ASSET_PACKAGE) is None,
                                  reason=f"the Menagerie models need {ASSET_PACKAGE} (extra [robots])")

from morphwalk.robots import load_robot  # noqa: E402
from morphwalk.robots.ik import WholeBodyIK  # noqa: E402
from morphwalk.robots.physics import RobotPhysicsSettings, run_robot_physics  # noqa: E402


@pytest.fixture(scope="module")
def op3():
    if importlib.util.find_spec(ASSET_PACKAGE) is None:
        pytest.skip(f"the Menagerie models need {ASSET_PACKAGE} (extra [robots])")
    return load_robot("op3")


def _check_walk(result, *, min_steps: int) -> None:
    assert not result.fell, result.fall_reason
    assert result.steps >= min_steps
    assert result.simulated_s == pytest.approx(result.n * result.parameters.simulation.dt_s, abs=1e-9)
    assert math.isfinite(result.zmp_rms_difference_m)
    assert result.zmp_rms_excluding_impacts_m <= result.zmp_rms_difference_m + 1e-12
    # the planned touch-downs are a part of the impacts left out; a sole's contact onsets add the rest
    impacts, planned_impacts = result.impact_mask(), result.impact_mask(planned_only=True)
    assert planned_impacts.any() and not (planned_impacts & ~impacts).any()
    assert result.impact_share == pytest.approx(impacts.mean()) and 0.0 < result.impact_share < 0.5
    assert math.isfinite(result.zmp_rms_excluding_planned_touch_downs_m)
    # the soles the controller plans and the measured ones agree where the plan has the foot on the ground
    planned = result.left_foot_pose_in_world[:, :2][result.left_contact_planned]
    measured = result.left_sole_measured_in_world[:, :2][result.left_contact_planned]
    assert float(np.sqrt(np.mean(np.sum((planned - measured) ** 2, axis=1)))) < 0.01


@needs_assets
def test_op3_steps_in_place_with_its_servos(op3) -> None:
    seen: list[float] = []
    result = run_robot_physics(op3, None, mw.Command(step=True), duration_s=3.0,
                               settings=RobotPhysicsSettings(video_fps=0.0),
                               observer=lambda t, data, sim: seen.append(t))
    _check_walk(result, min_steps=5)
    # the observer sees every control period, in order, ending at the simulated time
    assert len(seen) == result.n
    assert seen[-1] == pytest.approx(result.simulated_s, abs=1e-9)
    assert all(b > a for a, b in itertools.pairwise(seen))
    # time at the torque limit: within the run, and none for a servo that never came near its limit
    for name, at_limit in result.saturated_time_s.items():
        assert 0.0 <= at_limit <= result.simulated_s + 1e-9
        if result.peak_joint_torque_n_m[name] < 0.99 * result.torque_limit_n_m[name]:
            assert at_limit == 0.0
    assert result.robot == "op3"
    assert result.com_rms_difference_m < 0.006
    # the servos are the published ones: no torque beyond ±5 N m ever
    assert max(result.peak_joint_torque_n_m.values()) <= 5.0 + 1e-9
    assert result.parameters.controller.com_height_m == pytest.approx(op3.com_height_m, abs=1e-4)


@needs_assets
def test_op3_walks_straight_and_the_leg_odometry_follows(op3) -> None:
    import morphwalk.robots.estimation as estimation

    truth_gap = []
    original = estimation.KinematicEstimator.update

    def update(self, quaternion, joints, forces):
        com = original(self, quaternion, joints, forces)
        truth_gap.append(com.copy())
        return com

    estimation.KinematicEstimator.update = update
    try:
        result = run_robot_physics(op3, None, mw.Command(speed=0.15), duration_s=3.0,
                                   settings=RobotPhysicsSettings(video_fps=0.0))
    finally:
        estimation.KinematicEstimator.update = original
    _check_walk(result, min_steps=5)
    forward = result.com_measured_in_world[-1, 0] - result.com_measured_in_world[0, 0]
    assert forward > 0.15          # accelerating from rest at 0.5 m/s² to 0.15 m/s, then 0.15 m/s
    # the estimate (leg odometry: IMU, encoders, foot forces) against MuJoCo's COM: first estimate is at
    # the settled state, the i-th logged sample is the state after step i (estimate i + 1)
    estimates = np.array(truth_gap[1:result.n + 1])
    gap = np.linalg.norm(estimates[:, :2] - result.com_measured_in_world[:, :2], axis=1)
    assert float(np.max(gap)) < 0.01


@needs_assets
def test_t1_steps_in_place_with_its_servos() -> None:
    robot = load_robot("t1")
    result = run_robot_physics(robot, None, mw.Command(step=True), duration_s=2.5,
                               settings=RobotPhysicsSettings(video_fps=0.0))
    _check_walk(result, min_steps=3)
    limits = result.torque_limit_n_m
    assert all(result.peak_joint_torque_n_m[k] <= limits[k] + 1e-9 for k in limits)


def test_own_humanoid_steps_in_place_with_its_default_servos() -> None:
    robot = load_robot("humanoid")
    result = run_robot_physics(robot, None, mw.Command(step=True), duration_s=2.5,
                               settings=RobotPhysicsSettings(video_fps=0.0))
    _check_walk(result, min_steps=3)


def test_settings_override_the_derived_parameters_and_the_robot_gains() -> None:
    from morphwalk.body.stabilizer import Stabilizer
    from morphwalk.errors import ParameterError

    robot = load_robot("humanoid")
    assert robot.stabilizer == Stabilizer(lead_s=0.0, dcm_gain=0.25)      # its file's [stabilizer]
    settings = RobotPhysicsSettings(video_fps=0.0, parameter_overrides=(("robot.max_lift_height_m", 0.015),))
    result = run_robot_physics(robot, None, mw.Command(step=True), duration_s=0.1, settings=settings)
    assert result.parameters.robot.max_lift_height_m == 0.015
    assert result.parameters.controller.com_height_m == pytest.approx(robot.com_height_m, abs=1e-4)
    with pytest.raises(ParameterError, match="max_lift_height_m"):
        run_robot_physics(robot, None, mw.Command(step=True), duration_s=0.1, settings=RobotPhysicsSettings(
            video_fps=0.0, parameter_overrides=(("robot.max_lift_height_m", -1.0),)))


@needs_assets
def test_ik_tracks_a_moving_com_and_swing_foot(op3) -> None:
    from morphwalk.robots.derive import SOLE_SITES

    ik = WholeBodyIK(op3.mj_model, op3.file.torso, SOLE_SITES, op3.stance_qpos)
    worst_com = worst_sole = 0.0
    for k in range(200):                              # 0.2 s at 1 kHz: COM sways 1 cm, left foot lifts 2 cm
        s = math.sin(2 * math.pi * k / 200)
        ik.set_targets((0.0, 0.01 * s, op3.com_height_m), ((0.0, 0.0475, 0.02 * max(s, 0.0), 0.0),
                                                          (0.0, -0.0475, 0.0, 0.0)), 0.0)
        ik.step(0.001)
        worst_com, worst_sole = max(worst_com, ik.com_residual_m), max(worst_sole, ik.sole_residual_m)
    assert worst_com < 5e-4 and worst_sole < 5e-4     # one differential step per millisecond
    assert ik.solves == 200 and ik.mean_solve_time_s > 0.0


@pytest.mark.parametrize("name", ["humanoid", pytest.param("op3", marks=needs_assets)])
def test_foot_force_sensor_matches_mujoco_and_carries_the_weight(name: str) -> None:
    import mujoco

    from morphwalk.robots.sensing import FootForceSensor

    robot = load_robot(name)
    m = robot.mj_model
    d = mujoco.MjData(m)
    d.qpos[:] = robot.stance_qpos
    d.ctrl[:] = robot.stance_qpos[[m.jnt_qposadr[m.actuator_trnid[a, 0]] for a in range(m.nu)]]
    for _ in range(300):
        mujoco.mj_step(m, d)
    forces = FootForceSensor(m, (m.body(robot.file.left_foot.body).id, m.body(robot.file.right_foot.body).id)).read(d)
    f, total, moment = np.zeros(6), 0.0, np.zeros(2)
    for i in range(d.ncon):                          # MuJoCo's own contact forces (both feet, flat floor)
        mujoco.mj_contactForce(m, d, i, f)
        total += f[0]
        moment += f[0] * d.contact[i].pos[:2]
    assert forces.normal_force_n == pytest.approx(total, rel=1e-9)
    assert forces.zmp_in_world == pytest.approx(tuple(moment / total), abs=1e-9)
    # standing still: the floor carries the weight (within the servos' settling)
    assert forces.normal_force_n == pytest.approx(robot.mass_kg * 9.80665, rel=0.02)
    assert forces.left_force_n > 0.3 * total and forces.right_force_n > 0.3 * total


@pytest.mark.parametrize("name", ["humanoid", pytest.param("op3", marks=needs_assets)])
def test_feedforward_removes_the_servo_sag_standing(name: str) -> None:
    import mujoco

    from morphwalk.robots.derive import SOLE_SITES
    from morphwalk.robots.feedforward import ServoFeedforward

    robot = load_robot(name)
    m = robot.mj_model
    legs = [m.jnt_qposadr[m.joint(j.name).id] for j in robot.legs]
    ctrl_q = [m.jnt_qposadr[m.actuator_trnid[a, 0]] for a in range(m.nu)]
    feedforward = ServoFeedforward(m, SOLE_SITES)
    errors = []
    for use in (False, True):
        d = mujoco.MjData(m)
        d.qpos[:] = robot.stance_qpos
        mujoco.mj_kinematics(m, d)
        cops = [tuple(d.site_xpos[m.site(s).id][:2]) for s in SOLE_SITES]
        offset = feedforward.deflection(robot.stance_qpos, 0.001, robot.mass_kg, (0.0, 0.0, 9.80665), (0.5, 0.5),
                                        cops) if use else 0.0
        d.ctrl[:] = robot.stance_qpos[ctrl_q] + offset
        for _ in range(500):
            mujoco.mj_step(m, d)
        errors.append(float(np.max(np.abs(d.qpos[legs] - robot.stance_qpos[legs]))))
    without, with_feedforward = errors
    assert without > 0.01                       # the published servos sag by more than half a degree
    assert with_feedforward < 0.3 * without

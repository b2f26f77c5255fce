"""Whole-body IK (morphwalk.robots.ik): the program it solves against mink's, bounds, residuals, bad input."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

from morphwalk.errors import ParameterError
from morphwalk.robots.file import ASSET_PACKAGE

mujoco = pytest.importorskip("mujoco", reason="the IK needs the [mujoco] extra")

from morphwalk.robots import load_robot  # noqa: E402
from morphwalk.robots.derive import SOLE_SITES  # noqa: E402
from morphwalk.robots.ik import PostureTask, WholeBodyIK, joint_step_bounds  # noqa: E402

needs_assets = pytest.mark.skipif(importlib.util.find_spec(ASSET_PACKAGE) is None,
                                  reason=f"the Menagerie models need {ASSET_PACKAGE} (extra [robots])")


@pytest.fixture(scope="module")
def humanoid():
    return load_robot("humanoid")


def _yaw_matrix(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _mink_step(robot, qpos: np.ndarray, com, feet, torso_yaw: float) -> np.ndarray:
    """One step Δq of mink's differential IK with the same tasks and weights as WholeBodyIK's defaults."""
    mink = pytest.importorskip("mink", reason="the reference IK is mink (extra [robots])")
    m = robot.mj_model
    configuration = mink.Configuration(m, np.array(qpos))
    com_task = mink.ComTask(cost=10.0)
    com_task.set_target(np.array(com))
    tasks = [com_task]
    for site, (x, y, z, yaw) in zip(SOLE_SITES, feet, strict=True):
        task = mink.FrameTask(site, "site", position_cost=10.0, orientation_cost=5.0)
        task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(_yaw_matrix(yaw)),
                                                               np.array([x, y, z])))
        tasks.append(task)
    torso = mink.FrameTask(robot.file.torso, "body", position_cost=0.0, orientation_cost=2.0)
    torso.set_target(mink.SE3.from_rotation(mink.SO3.from_matrix(_yaw_matrix(torso_yaw))))
    posture = mink.PostureTask(m, cost=1e-2)
    posture.set_target(robot.stance_qpos)
    tasks += [torso, posture]
    return mink.solve_ik(configuration, tasks, 1.0, "daqp", damping=1e-4, limits=[mink.ConfigurationLimit(m)])


def _step_of(robot, ik: WholeBodyIK) -> tuple[np.ndarray, np.ndarray]:
    """(start configuration, Δq) of one IK step."""
    start = ik.qpos
    ik.step(0.004)
    dq = np.zeros(robot.mj_model.nv)
    mujoco.mj_differentiatePos(robot.mj_model, dq, 1.0, start, ik.qpos)
    return start, dq


@pytest.mark.parametrize("name", ["humanoid", pytest.param("op3", marks=needs_assets)])
def test_one_step_is_minks_to_second_order_in_the_error(name: str) -> None:
    """The world-frame errors weigh like mink's SE(3) log errors; they differ at second order only:
    the relative difference of the steps falls tenfold when the errors do."""
    robot = load_robot(name)
    half, height = 0.5 * robot.foot_distance_m, robot.com_height_m
    differences = []
    for scale in (1.0, 0.1):            # errors of 1 cm, 2 cm lift, 0.1 rad foot yaw; then a tenth of that
        com = (0.01 * scale, 0.01 * scale, height)
        feet = ((0.01 * scale, half, 0.02 * scale, 0.1 * scale), (0.0, -half, 0.0, 0.0))
        ik = WholeBodyIK(robot.mj_model, robot.file.torso, SOLE_SITES, robot.stance_qpos)
        ik.set_targets(com, feet, 0.05 * scale)
        start, dq = _step_of(robot, ik)
        reference = _mink_step(robot, start, com, feet, 0.05 * scale)
        differences.append(float(np.linalg.norm(dq - reference) / np.linalg.norm(reference)))
    assert differences[0] < 0.02
    assert differences[1] < 0.15 * differences[0]            # linear in the error: second order in the step


def test_joint_bounds_hold_and_the_bounded_step_is_minks(humanoid) -> None:
    """A COM target 5 cm above the stance (out of reach) drives the legs into their ranges: the steps
    stay inside them, the bounded program is solved (daqp) and its step is mink's."""
    m = humanoid.mj_model
    half, height = 0.5 * humanoid.foot_distance_m, humanoid.com_height_m
    com, feet = (0.0, 0.0, height + 0.05), ((0.0, half, 0.0, 0.0), (0.0, -half, 0.0, 0.0))
    ik = WholeBodyIK(m, humanoid.file.torso, SOLE_SITES, humanoid.stance_qpos)
    ik.set_targets(com, feet, 0.0)
    limited = [j for j in range(m.njnt) if m.jnt_limited[j]]
    assert limited
    address, lower, upper = m.jnt_qposadr[limited], m.jnt_range[limited, 0], m.jnt_range[limited, 1]
    compared = 0
    for _ in range(60):
        before = ik.constrained_solves
        start, dq = _step_of(humanoid, ik)
        q = ik.qpos[address]
        assert np.all(q >= lower - 1e-12) and np.all(q <= upper + 1e-12)
        if ik.constrained_solves > before and compared < 3:
            reference = _mink_step(humanoid, start, com, feet, 0.0)
            assert np.linalg.norm(dq - reference) <= 1e-4 * np.linalg.norm(reference)
            compared += 1
    assert ik.constrained_solves > 0 and compared > 0


def test_joint_step_bounds_are_the_gain_times_the_distance_to_the_range_ends() -> None:
    qpos = np.array([9.0, 0.5, -0.2])
    lowest, highest = joint_step_bounds(qpos, np.array([1, 2]), np.array([0.0, -1.0]), np.array([1.0, 0.0]), 0.95)
    assert lowest == pytest.approx([-0.475, -0.76])
    assert highest == pytest.approx([0.475, 0.19])


def test_converges_to_the_targets_and_reports_residuals(humanoid) -> None:
    # the posture task pulls away from the targets: at the fixed point the residual scales with its cost
    # squared (5 µm at the default 1e-2), so a small one here
    ik = WholeBodyIK(humanoid.mj_model, humanoid.file.torso, SOLE_SITES, humanoid.stance_qpos, posture_cost=1e-4)
    assert math.isnan(ik.com_residual_m) and math.isnan(ik.sole_residual_m) and math.isnan(ik.mean_solve_time_s)
    half = 0.5 * humanoid.foot_distance_m
    ik.set_targets((0.01, -0.01, humanoid.com_height_m), ((0.02, half, 0.01, 0.1), (0.0, -half, 0.0, 0.0)), 0.05)
    q = ik.converge(dt=0.05, max_iterations=200, tolerance_m=1e-8)
    assert ik.com_residual_m < 1e-8 and ik.sole_residual_m < 1e-8
    d = mujoco.MjData(humanoid.mj_model)              # the residuals are those of the returned configuration
    d.qpos[:] = q
    mujoco.mj_kinematics(humanoid.mj_model, d)
    mujoco.mj_comPos(humanoid.mj_model, d)
    assert d.subtree_com[1] == pytest.approx((0.01, -0.01, humanoid.com_height_m), abs=1e-8)
    left = d.site_xpos[humanoid.mj_model.site(SOLE_SITES[0]).id]
    assert left == pytest.approx((0.02, half, 0.01), abs=1e-8)
    yaw = math.atan2(d.site_xmat[humanoid.mj_model.site(SOLE_SITES[0]).id][3],
                     d.site_xmat[humanoid.mj_model.site(SOLE_SITES[0]).id][0])
    assert yaw == pytest.approx(0.1, abs=1e-6)
    q[0] += 1.0                                       # a copy: the IK's configuration is its own
    assert ik.qpos[0] == pytest.approx(q[0] - 1.0)
    assert ik.solves > 0 and ik.mean_solve_time_s > 0.0


def test_bad_input_names_the_parameter(humanoid) -> None:
    m = humanoid.mj_model
    with pytest.raises(ParameterError, match="com_cost"):
        WholeBodyIK(m, humanoid.file.torso, SOLE_SITES, humanoid.stance_qpos, com_cost=-1.0)
    with pytest.raises(ParameterError, match="damping"):
        WholeBodyIK(m, humanoid.file.torso, SOLE_SITES, humanoid.stance_qpos, damping=0.0)
    with pytest.raises(ParameterError, match="limit_gain"):
        WholeBodyIK(m, humanoid.file.torso, SOLE_SITES, humanoid.stance_qpos, limit_gain=1.5)
    with pytest.raises(ParameterError, match="posture_qpos"):
        WholeBodyIK(m, humanoid.file.torso, SOLE_SITES, humanoid.stance_qpos[:-1])
    with pytest.raises(ParameterError, match="posture target"):
        PostureTask(humanoid.stance_qpos, np.ones(m.nv)).set_target(np.zeros(3))

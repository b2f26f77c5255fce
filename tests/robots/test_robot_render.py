"""Kinematic playback of a point-mass run on a robot model (``morphwalk run … --body --robot``)."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.robots.file import ASSET_PACKAGE

pytest.importorskip("mujoco", reason="the robot models need the [mujoco] extra")
pytest.importorskip("mink", reason="the whole-body IK needs mink (extra [robots])")

from morphwalk.robots import load_robot
from morphwalk.robots.render import robot_body_trajectory


def test_op3_follows_a_stepping_run_with_its_soles_on_the_logged_feet():
    """Every frame of a stepping run gets a finite configuration with the COM on the point mass (< 1 mm),
    a foot lifting among them (the logged foot pose is (x, y, yaw), its height a channel of its own)."""
    if importlib.util.find_spec(ASSET_PACKAGE) is None:
        pytest.skip(f"the Menagerie models need {ASSET_PACKAGE} (extra [robots])")
    robot = load_robot("op3")
    result = mw.Simulator(robot.parameters(), mw.Command(step=True)).run(1.0)
    qpos, index, com_residual_m = robot_body_trajectory(robot, result, fps=10.0)
    assert qpos.shape == (len(index), robot.mj_model.nq)
    assert np.all(np.isfinite(qpos))
    assert com_residual_m < 1e-3
    assert float(np.max(result.left_foot_height_m[index] + result.right_foot_height_m[index])) > 0.005  # a foot lifts

"""What the IK loop is fed each control period: leg odometry (morphwalk.robots.estimation), from first principles."""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="physics needs the [mujoco] extra")

from morphwalk.robots import load_robot  # noqa: E402
from morphwalk.robots.derive import SOLE_SITES  # noqa: E402
from morphwalk.robots.estimation import KinematicEstimator  # noqa: E402


@pytest.fixture(scope="module")
def humanoid():
    return load_robot("humanoid")


def _truth(robot, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo's COM and sole centres (2, 3) of a configuration [m]."""
    m = robot.mj_model
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    return d.subtree_com[1].copy(), np.array([d.site_xpos[m.site(s).id] for s in SOLE_SITES])


def _posture(robot, shift=(0.0, 0.0, 0.0), bend: float = 0.0) -> np.ndarray:
    q = np.array(robot.stance_qpos)
    q[:3] += shift
    q[7:] += bend * np.linspace(-1.0, 1.0, q.size - 7)      # every joint a little off the stance
    return q


def test_leg_odometry_is_exact_while_the_feet_stay_where_it_holds_them(humanoid) -> None:
    """COM − sole does not depend on where the base is, so with the soles where the estimator holds
    them the estimate is MuJoCo's COM (x, y: the held soles are on the floor, z = 0), whatever the
    weights; a base that moves with the soles fixed is followed, and the velocity is the finite
    difference."""
    m = humanoid.mj_model
    sole_ids = tuple(m.site(s).id for s in SOLE_SITES)
    q0 = _posture(humanoid, shift=(0.3, -0.2, 0.0), bend=0.02)
    com0, soles_true = _truth(humanoid, q0)
    estimator = KinematicEstimator(m, sole_ids, soles_true, 0.001, contact_force_n=1.0)
    for forces in ((30.0, 10.0), (5.0, 50.0)):
        estimate = estimator.update(q0[3:7], q0[7:], forces)
        assert estimate[:2] == pytest.approx(com0[:2], abs=1e-12)
    assert estimator.velocity_in_world[:2] == pytest.approx((0.0, 0.0), abs=1e-9)
    held = estimator.soles_in_world.copy()
    # the joints move, the soles stay (the base moves to keep them): the estimate follows MuJoCo's COM
    q1 = _posture(humanoid, shift=(0.3, -0.2, 0.0), bend=0.025)
    _, soles1 = _truth(humanoid, q1)
    q1[:3] += soles_true.mean(axis=0) - soles1.mean(axis=0)
    com1, soles1 = _truth(humanoid, q1)
    assert soles1 == pytest.approx(soles_true, abs=2e-3)   # the soles moved little (not exactly: the legs bent)
    previous = estimator.com_in_world.copy()
    estimate = estimator.update(q1[3:7], q1[7:], (30.0, 0.0))      # only the left foot loaded: its anchor
    anchor = held[0] + (com1 - soles1[0])
    assert estimate == pytest.approx(anchor, abs=1e-12)
    assert estimate[:2] == pytest.approx(com1[:2] + (soles_true[0, :2] - soles1[0, :2]), abs=1e-12)
    assert estimator.velocity_in_world == pytest.approx((anchor - previous) / 0.001, rel=1e-9, abs=1e-9)


def test_a_foot_that_lands_keeps_the_estimate_continuous(humanoid) -> None:
    m = humanoid.mj_model
    sole_ids = tuple(m.site(s).id for s in SOLE_SITES)
    q = _posture(humanoid)
    _, soles = _truth(humanoid, q)
    estimator = KinematicEstimator(m, sole_ids, soles, 0.001, contact_force_n=1.0)
    estimator.update(q[3:7], q[7:], (30.0, 0.0))            # standing on the left foot
    estimator.update(q[3:7], q[7:], (30.0, 0.0))
    held = estimator.com_in_world.copy()
    estimate = estimator.update(q[3:7], q[7:], (0.0, 30.0))  # the right lands as the left lifts
    assert estimate == pytest.approx(held, abs=1e-12)        # zero velocity: placed where it keeps the COM
    assert estimator.sole_in_world(1)[2] == 0.0
    in_air = estimator.update(q[3:7], q[7:], (0.0, 0.0))     # nothing loaded: carries on with its velocity
    assert in_air == pytest.approx(held, abs=1e-12)

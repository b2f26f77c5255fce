"""Whole-body inverse kinematics for any MuJoCo model, with mink (differential IK).

Tasks, each a weighted least-squares term of one quadratic program per solve (mink builds it from
MuJoCo's Jacobians; the ``daqp`` solver solves it):

- **COM**: the whole-body centre of mass at the controller's point mass (x, y) and the stance height;
- **soles**: each sole frame (a site at the sole centre, added by :mod:`morphwalk.robots.derive`) at
  the controller's foot pose: position and a flat orientation with the foot's yaw;
- **torso**: upright, with the heading between the feet (orientation only);
- **posture**: a pull to the stance posture: small on the leg joints, ``upper_body_cost`` on every
  other joint (arms, head, waist), so that the COM is placed by the legs and the base, not by waving
  the arms (on the T1 the arms and waist moved and it fell on its second step);
- **limits**: the model's joint ranges (``mink.ConfigurationLimit``).

The IK keeps its own configuration (the planned posture, floating base included) and takes one
differential step per call (``iterations`` more for a cold start); the joint angles it returns are
the servo targets. The residuals (COM and soles) of the last solve are kept on the object.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Sequence
from typing import Any

import numpy as np

from morphwalk.errors import require_extra


def _yaw_rotation(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class WholeBodyIK:
    """mink whole-body IK on a MuJoCo model (see the module docstring).

    Args:
        mj_model: The compiled ``mujoco.MjModel`` (with the sole sites).
        torso_body: Name of the body kept upright.
        sole_sites: Names of the left and right sole sites.
        posture_qpos: The posture the posture task pulls to (``nq`` values), also the start.
        com_cost: Weight of the COM task [1/m].
        sole_cost: Weights of the sole tasks (position [1/m], orientation [1/rad]).
        torso_cost: Weight of the torso orientation task [1/rad].
        posture_cost: Weight of the posture task on the leg joints [1/rad].
        leg_joints: Names of the leg joints; None: every joint gets ``posture_cost``.
        upper_body_cost: Weight of the posture task on the joints that are not leg joints [1/rad].
        damping: Levenberg–Marquardt damping of the QP.
        solver: QP solver of ``qpsolvers`` (``daqp``).
    """

    def __init__(self, mj_model: Any, torso_body: str, sole_sites: tuple[str, str], posture_qpos: np.ndarray, *,
                 com_cost: float = 10.0, sole_cost: tuple[float, float] = (10.0, 5.0), torso_cost: float = 2.0,
                 posture_cost: float = 1e-2, damping: float = 1e-4, solver: str = "daqp",
                 leg_joints: Sequence[str] | None = None, upper_body_cost: float = 10.0) -> None:
        mink = require_extra("mink", "robots")
        self._mink = mink
        self.model = mj_model
        self.configuration = mink.Configuration(mj_model, np.array(posture_qpos, dtype=float))
        self.com_task = mink.ComTask(cost=com_cost)
        self.sole_tasks = tuple(mink.FrameTask(name, "site", position_cost=sole_cost[0], orientation_cost=sole_cost[1])
                                for name in sole_sites)
        self.torso_task = mink.FrameTask(torso_body, "body", position_cost=0.0, orientation_cost=torso_cost)
        cost = np.full(mj_model.nv, posture_cost)
        if leg_joints is not None:
            import mujoco

            legs = {mj_model.joint(name).id for name in leg_joints}
            for j in range(mj_model.njnt):
                if mj_model.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE and j not in legs:
                    cost[mj_model.jnt_dofadr[j]] = upper_body_cost
        self.posture_task = mink.PostureTask(mj_model, cost=cost)
        self.posture_task.set_target(np.array(posture_qpos, dtype=float))
        self.tasks = [self.com_task, *self.sole_tasks, self.torso_task, self.posture_task]
        self.limits = [mink.ConfigurationLimit(mj_model)]
        self.damping = damping
        self.solver = solver
        self._sole_site_ids = tuple(mj_model.site(name).id for name in sole_sites)
        self.com_residual_m = math.nan
        self.sole_residual_m = math.nan
        self.solve_time_s = 0.0
        self.solves = 0

    @property
    def qpos(self) -> np.ndarray:
        """The IK's configuration (``nq`` values)."""
        return self.configuration.q

    def reset(self, qpos: np.ndarray) -> None:
        """Restart from ``qpos``."""
        self.configuration.update(np.array(qpos, dtype=float))

    def set_targets(self, com_in_world: Sequence[float], feet: Sequence[Sequence[float]], torso_yaw: float) -> None:
        """COM (x, y, z) [m], sole poses ``(x, y, z, yaw)`` [m, rad] (left, right) and torso yaw [rad]."""
        SE3, SO3 = self._mink.SE3, self._mink.SO3
        self.com_task.set_target(np.asarray(com_in_world, dtype=float))
        self._com_target = np.asarray(com_in_world, dtype=float)
        self._sole_targets = []
        for task, (x, y, z, yaw) in zip(self.sole_tasks, feet, strict=True):
            rotation = SO3.from_matrix(_yaw_rotation(yaw))
            task.set_target(SE3.from_rotation_and_translation(rotation, np.array([x, y, z], dtype=float)))
            self._sole_targets.append(np.array([x, y, z]))
        self.torso_task.set_target(SE3.from_rotation(SO3.from_matrix(_yaw_rotation(torso_yaw))))

    def step(self, dt: float, iterations: int = 1) -> np.ndarray:
        """Take ``iterations`` differential IK steps of ``dt`` [s]; returns the configuration."""
        t0 = _time.perf_counter()
        for _ in range(iterations):
            velocity = self._mink.solve_ik(self.configuration, self.tasks, dt, self.solver, damping=self.damping,
                                           limits=self.limits)
            self.configuration.integrate_inplace(velocity, dt)
        self.solve_time_s += _time.perf_counter() - t0
        self.solves += iterations
        data = self.configuration.data
        com = data.subtree_com[1]   # the robot (mink.ComTask uses body 1)
        self.com_residual_m = float(np.linalg.norm(com - self._com_target))
        self.sole_residual_m = max(float(np.linalg.norm(data.site_xpos[i] - target))
                                   for i, target in zip(self._sole_site_ids, self._sole_targets, strict=True))
        return self.configuration.q

    def converge(self, dt: float = 0.02, max_iterations: int = 400, tolerance_m: float = 1e-6) -> np.ndarray:
        """Step until the COM and sole residuals are below ``tolerance_m`` [m] (or ``max_iterations``)."""
        for _ in range(max_iterations):
            self.step(dt)
            if self.com_residual_m < tolerance_m and self.sole_residual_m < tolerance_m:
                break
        return self.configuration.q

    @property
    def mean_solve_time_s(self) -> float:
        """Mean wall time of one differential step in [s]."""
        return self.solve_time_s / self.solves if self.solves else math.nan

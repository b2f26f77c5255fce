"""COM estimation from what a real robot measures: leg odometry with the IMU, encoders and foot forces.

The robot does not know where its base is. It knows its joint angles (encoders), the orientation of
its base (IMU) and which feet carry weight (foot force sensors). With the base at the origin and
oriented as the IMU says, forward kinematics gives the COM and the sole centres in a frame parallel
to the world's; a loaded foot is assumed not to slip, so its position in the world is held, and

    COM_world = Σ_feet w_f (sole_f,world + COM_kin − sole_f,kin),   w_f = F_f / Σ F   (normal forces)

A foot that lands gets the world position that keeps the COM estimate continuous:
``sole_new,world = COM_predicted − (COM_kin − sole_new,kin)``, with ``COM_predicted`` the last
estimate moved on by its velocity (the same as placing it from the foot that carried the weight
until then, and also right when the other foot lifts in the same control period). The COM velocity is the
finite difference of the estimate (the stabiliser low-passes it). Slip, and the drift of a real
IMU's yaw, are not modelled: in MuJoCo the feet hardly slip and the orientation sensor is exact.

:class:`GroundTruthEstimator` reads MuJoCo's own subtree COM instead; it is not what a real robot
has and is not the default (``RobotPhysicsSettings.estimator = "ground-truth"``).
"""

from __future__ import annotations

from typing import Any

import numpy as np


class KinematicEstimator:
    """Leg-odometry COM estimate (see the module docstring).

    One update per control period: forward kinematics (``mj_kinematics``, ``mj_comPos``) on the
    estimator's own ``MjData``, then the few three-vector sums above on plain floats.

    Args:
        mj_model: The compiled robot model.
        sole_sites: Site ids of the left and right sole centres.
        sole_positions_in_world: Initial (x, y, z) of the sole centres in [m], shape (2, 3).
        dt: Control period in [s] (for the velocity).
        contact_force_n: A foot with more normal force than this is loaded, in [N].
    """

    def __init__(self, mj_model: Any, sole_sites: tuple[int, int], sole_positions_in_world: np.ndarray, dt: float,
                 contact_force_n: float) -> None:
        import mujoco

        self._mujoco = mujoco
        self.model = mj_model
        self.data = mujoco.MjData(mj_model)
        self.sole_sites = sole_sites
        self.soles_in_world = np.array(sole_positions_in_world, dtype=float)
        self.soles_in_world[:, 2] = 0.0
        self.dt = dt
        self.contact_force_n = contact_force_n
        self.loaded = [True, True]
        self.com_in_world: np.ndarray | None = None
        self.velocity_in_world = np.zeros(3)

    def update(self, imu_quaternion: np.ndarray, joint_qpos: np.ndarray, forces: tuple[float, float]) -> np.ndarray:
        """The COM in the world (x, y, z) in [m] from the IMU quaternion (w, x, y, z), the joint angles
        (``qpos[7:]``) and the normal forces [N] of the left and right foot."""
        mujoco, data = self._mujoco, self.data
        data.qpos[:3] = 0.0
        data.qpos[3:7] = imu_quaternion
        data.qpos[7:] = joint_qpos
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_comPos(self.model, data)
        cx, cy, cz = data.subtree_com[1].tolist()
        xpos = data.site_xpos
        kin = [xpos[self.sole_sites[0]].tolist(), xpos[self.sole_sites[1]].tolist()]
        # COM − sole in the kinematic frame (parallel to the world's): a loaded foot's anchor
        rel = [(cx - p[0], cy - p[1], cz - p[2]) for p in kin]
        soles = self.soles_in_world
        loaded = [forces[0] > self.contact_force_n, forces[1] > self.contact_force_n]
        previous = self.com_in_world
        dt = self.dt
        if previous is not None:
            vx, vy, vz = self.velocity_in_world.tolist()
            px, py, pz = previous.tolist()
            predicted = (px + vx * dt, py + vy * dt, pz + vz * dt)
            for k in (0, 1):                    # a foot that lands: placed so that the COM estimate is continuous
                if loaded[k] and not self.loaded[k]:
                    soles[k] = (predicted[0] - rel[k][0], predicted[1] - rel[k][1], 0.0)
        weights = [forces[0] if loaded[0] else 0.0, forces[1] if loaded[1] else 0.0]
        total = weights[0] + weights[1]
        if total > 0.0:
            (lx, ly, lz), (rx, ry, rz) = soles.tolist()
            wl, wr = weights[0] / total, weights[1] / total
            com = (wl * (lx + rel[0][0]) + wr * (rx + rel[1][0]), wl * (ly + rel[0][1]) + wr * (ry + rel[1][1]),
                   wl * (lz + rel[0][2]) + wr * (rz + rel[1][2]))
        elif previous is not None:              # in the air: carry on with the last velocity
            com = predicted
        else:
            (lx, ly, lz), (rx, ry, rz) = soles.tolist()
            com = (0.5 * (lx + rx) + cx - 0.5 * (kin[0][0] + kin[1][0]),
                   0.5 * (ly + ry) + cy - 0.5 * (kin[0][1] + kin[1][1]),
                   0.5 * (lz + rz) + cz - 0.5 * (kin[0][2] + kin[1][2]))
        if previous is not None:
            self.velocity_in_world = np.array(((com[0] - px) / dt, (com[1] - py) / dt, (com[2] - pz) / dt))
        self.com_in_world = np.array(com)
        self.loaded = loaded
        return self.com_in_world

    def sole_in_world(self, side: int) -> np.ndarray:
        """The estimated world position of a sole centre (0 left, 1 right) in [m]."""
        return self.soles_in_world[side]


class GroundTruthEstimator:
    """MuJoCo's own subtree COM and velocity (not measurable on a real robot; for comparison only)."""

    def __init__(self, mj_model: Any, mj_data: Any) -> None:
        import mujoco

        self._mujoco = mujoco
        self.model = mj_model
        self.data = mj_data
        self.velocity_in_world = np.zeros(3)
        self.com_in_world: np.ndarray | None = None

    def update(self) -> np.ndarray:
        """The COM (x, y, z) in [m]; its velocity in :attr:`velocity_in_world`."""
        self._mujoco.mj_subtreeVel(self.model, self.data)
        self.com_in_world = np.array(self.data.subtree_com[1])
        self.velocity_in_world = np.array(self.data.subtree_linvel[1])
        return self.com_in_world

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
        com_kin = data.subtree_com[1]
        soles_kin = np.array([data.site_xpos[s] for s in self.sole_sites])
        loaded = [f > self.contact_force_n for f in forces]
        previous = self.com_in_world
        for k in (0, 1):                        # a foot that lands: placed so that the COM estimate is continuous
            if loaded[k] and not self.loaded[k] and previous is not None:
                self.soles_in_world[k] = previous + self.velocity_in_world * self.dt - (com_kin - soles_kin[k])
                self.soles_in_world[k, 2] = 0.0
        weights = np.array([f if ld else 0.0 for f, ld in zip(forces, loaded, strict=True)])
        if weights.sum() > 0.0:
            anchors = self.soles_in_world + (com_kin - soles_kin)
            com = weights @ anchors / weights.sum()
        elif previous is not None:              # in the air: carry on with the last velocity
            com = previous + self.velocity_in_world * self.dt
        else:
            com = self.soles_in_world.mean(axis=0) + com_kin - soles_kin.mean(axis=0)
        if previous is not None:
            self.velocity_in_world = (com - previous) / self.dt
        self.com_in_world = com
        self.loaded = loaded
        return com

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

"""What a real robot measures, read from MuJoCo: IMU, joint encoders, foot forces and the ZMP.

- **IMU** on the floating base: orientation (``framequat``) and angular velocity (``gyro``), the
  sensors :func:`~morphwalk.robots.derive.load_robot` adds at the base origin.
- **Encoders**: the joint angles (``qpos`` of the hinge joints, not the free joint).
- **Foot force sensors**: for each foot, the total normal force of the floor on its geoms and the
  centre of pressure under it (what a 6-axis force/torque sensor in the ankle or pressure sensors
  in the sole give), from MuJoCo's contact constraint forces.
- **ZMP**: on a flat floor the centre of pressure of all the normal forces,
  ``p = Σ f_i p_i / Σ f_i`` (the friction forces lie in the floor plane and add no moment about it).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np


class FootForces(NamedTuple):
    """Normal forces and centres of pressure under the feet.

    Attributes:
        left_force_n: Normal force on the left foot in [N].
        right_force_n: Normal force on the right foot in [N].
        left_cop_in_world: Centre of pressure under the left foot (x, y) in [m] (NaN when unloaded).
        right_cop_in_world: Centre of pressure under the right foot (x, y) in [m] (NaN when unloaded).
        zmp_in_world: ZMP of both feet (x, y) in [m] (NaN when nothing touches).
    """

    left_force_n: float
    right_force_n: float
    left_cop_in_world: tuple[float, float]
    right_cop_in_world: tuple[float, float]
    zmp_in_world: tuple[float, float]

    @property
    def normal_force_n(self) -> float:
        """Total normal force in [N]."""
        return self.left_force_n + self.right_force_n


def centre_of_pressure(forces: np.ndarray, points: np.ndarray, min_force_n: float = 1e-6) -> tuple[float, float]:
    """Centre of pressure ``Σ f_i p_i / Σ f_i`` of normal forces [N] at floor points (x, y) [m]; NaN if unloaded."""
    total = float(np.sum(forces))
    if total <= min_force_n:
        return (math.nan, math.nan)
    p = forces @ points / total
    return (float(p[0]), float(p[1]))


class FootForceSensor:
    """Per-foot normal forces and centres of pressure from the floor contacts of a MuJoCo model.

    Args:
        mj_model: The compiled model.
        foot_bodies: Body ids of the left and right foot (their geoms and the geoms of their children).
    """

    def __init__(self, mj_model: Any, foot_bodies: tuple[int, int]) -> None:
        import mujoco

        self.model = mj_model
        side = np.full(mj_model.ngeom, -1, dtype=int)
        for k, body in enumerate(foot_bodies):
            for g in range(mj_model.ngeom):
                b = int(mj_model.geom_bodyid[g])
                while b not in (0, body):
                    b = int(mj_model.body_parentid[b])
                if b == body:
                    side[g] = k
        self._side = side
        self._world_geom = mj_model.geom_bodyid == 0
        self._pyramidal = int(mj_model.opt.cone) == int(mujoco.mjtCone.mjCONE_PYRAMIDAL)

    def read(self, data: Any) -> FootForces:
        """The forces after ``mj_step`` / ``mj_forward``.

        The normal force of a contact is its first constraint force (elliptic cones and frictionless
        contacts) or the sum of its pyramid's edge forces (pyramidal cones), as ``mj_contactForce``
        computes it; contacts are on a horizontal floor, so it is vertical.
        """
        n = data.ncon
        nan = (math.nan, math.nan)
        if n == 0:
            return FootForces(0.0, 0.0, nan, nan, nan)
        contact = data.contact
        g1, g2 = contact.geom1[:n], contact.geom2[:n]
        side = np.where(self._world_geom[g1], self._side[g2], np.where(self._world_geom[g2], self._side[g1], -1))
        keep = np.flatnonzero((side >= 0) & (contact.efc_address[:n] >= 0))
        if keep.size == 0:
            return FootForces(0.0, 0.0, nan, nan, nan)
        address = contact.efc_address[:n][keep]
        dim = contact.dim[:n][keep]
        efc = data.efc_force
        if self._pyramidal:
            normal = np.array([efc[a:a + 2 * (d - 1)].sum() if d > 1 else efc[a] for a, d in zip(address, dim,
                                                                                                  strict=True)])
        else:
            normal = efc[address]
        normal = np.maximum(normal, 0.0)
        points = contact.pos[:n][keep, :2]
        sides = side[keep]
        left_mask, right_mask = sides == 0, sides == 1
        left = centre_of_pressure(normal[left_mask], points[left_mask])
        right = centre_of_pressure(normal[right_mask], points[right_mask])
        return FootForces(float(normal[left_mask].sum()), float(normal[right_mask].sum()), left, right,
                          centre_of_pressure(normal, points))

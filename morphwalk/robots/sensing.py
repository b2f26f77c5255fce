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
    moment_x, moment_y = (float(v) for v in np.asarray(forces, dtype=float) @ np.asarray(points, dtype=float))
    return _cop(float(np.sum(forces)), moment_x, moment_y, min_force_n)


class FootForceSensor:
    """Per-foot normal forces and centres of pressure from the floor contacts of a MuJoCo model.

    Called once per control period, so :meth:`read` is a plain loop over the few active contacts
    (a handful of small NumPy calls per contact cost more than the contact arithmetic itself).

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
        # per geom: the foot (0, 1) of a foot geom touching a world geom, as plain lists for read()
        self._side_list: list[int] = side.tolist()
        self._world_list: list[bool] = self._world_geom.tolist()
        self._pyramidal = int(mj_model.opt.cone) == int(mujoco.mjtCone.mjCONE_PYRAMIDAL)

    def read(self, data: Any) -> FootForces:
        """The forces after ``mj_step`` / ``mj_forward``.

        The normal force of a contact is its first constraint force (elliptic cones and frictionless
        contacts) or the sum of its pyramid's edge forces (pyramidal cones), as ``mj_contactForce``
        computes it, clipped at zero; contacts are on a horizontal floor, so it is vertical.
        """
        n = data.ncon
        nan = (math.nan, math.nan)
        if n == 0:
            return FootForces(0.0, 0.0, nan, nan, nan)
        contact = data.contact
        geoms = contact.geom[:n].tolist()
        addresses = contact.efc_address[:n].tolist()
        dims = contact.dim[:n].tolist()
        points = contact.pos[:n].tolist()
        efc = data.efc_force.tolist()
        side_of, world = self._side_list, self._world_list
        pyramidal = self._pyramidal
        # per foot: Σ f, Σ f x, Σ f y
        force = [0.0, 0.0]
        moment_x = [0.0, 0.0]
        moment_y = [0.0, 0.0]
        seen = [False, False]
        for (g1, g2), address, dim, point in zip(geoms, addresses, dims, points, strict=True):
            if address < 0:
                continue
            side = side_of[g2] if world[g1] else (side_of[g1] if world[g2] else -1)
            if side < 0:
                continue
            if pyramidal and dim > 1:
                normal = sum(efc[address:address + 2 * (dim - 1)])
            else:
                normal = efc[address]
            normal = max(normal, 0.0)
            seen[side] = True
            force[side] += normal
            moment_x[side] += normal * point[0]
            moment_y[side] += normal * point[1]
        if not (seen[0] or seen[1]):
            return FootForces(0.0, 0.0, nan, nan, nan)
        total = force[0] + force[1]
        return FootForces(force[0], force[1], _cop(force[0], moment_x[0], moment_y[0]),
                          _cop(force[1], moment_x[1], moment_y[1]),
                          _cop(total, moment_x[0] + moment_x[1], moment_y[0] + moment_y[1]))


def _cop(force_n: float, moment_x: float, moment_y: float, min_force_n: float = 1e-6) -> tuple[float, float]:
    """``(Σ f x, Σ f y) / Σ f`` [m] from a total normal force [N] and its moments [N m]; NaN if unloaded
    (:func:`centre_of_pressure` of the contacts, and :meth:`FootForceSensor.read` per foot)."""
    if force_n <= min_force_n:
        return (math.nan, math.nan)
    return (moment_x / force_n, moment_y / force_n)

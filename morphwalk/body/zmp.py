"""The measured ZMP from MuJoCo's contact forces on a flat floor.

On a horizontal floor at height 0 the ZMP is the centre of pressure of the vertical contact forces:
every contact point ``p_i`` lies on the floor and carries a normal force ``f_i`` (the floor's normal
is vertical), so the moment of all contact forces about the floor point ``p`` has no horizontal
component exactly when ``p = Σ f_i p_i / Σ f_i``; the horizontal (friction) forces act in the floor
plane and add no moment about horizontal axes through it.

With the elliptic friction cone of :func:`~morphwalk.body.mjcf.humanoid_mjcf`, the first constraint
row of each contact is its normal force, so ``efc_force[efc_address]`` is ``f_i`` (the same number as
``mujoco.mj_contactForce``'s first component).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple


class ContactZMP(NamedTuple):
    """ZMP and normal forces measured from the floor contacts.

    Attributes:
        zmp_in_world: Centre of pressure (x, y) on the floor in [m]; NaN when nothing touches.
        normal_force_n: Total normal force of the floor on the robot in [N].
        left_normal_force_n: Normal force on the left sole in [N].
        right_normal_force_n: Normal force on the right sole in [N] (every floor contact that is
            not the left sole's).
    """

    zmp_in_world: tuple[float, float]
    normal_force_n: float
    left_normal_force_n: float
    right_normal_force_n: float


def contact_zmp(mj_model: Any, mj_data: Any, floor_geom: int, left_sole_geom: int, right_sole_geom: int,
                min_force_n: float = 1e-6) -> ContactZMP:
    """ZMP from the contacts between the floor and the soles after a MuJoCo step.

    Only the soles collide with the floor (:func:`~morphwalk.body.mjcf.humanoid_mjcf`); a contact
    between the two soles is not a floor contact and is left out.

    Args:
        mj_model: The ``mujoco.MjModel`` (unused; kept for a uniform signature).
        mj_data: The ``mujoco.MjData`` after ``mj_step`` or ``mj_forward``.
        floor_geom: Geom id of the floor plane.
        left_sole_geom: Geom id of the left sole box.
        right_sole_geom: Geom id of the right sole box.
        min_force_n: Below this total normal force [N] the ZMP is undefined (NaN).

    Returns:
        The :class:`ContactZMP`.
    """
    n = mj_data.ncon
    if n == 0:
        return ContactZMP((math.nan, math.nan), 0.0, 0.0, 0.0)
    contacts = mj_data.contact
    geom = contacts.geom
    address = contacts.efc_address
    # MuJoCo orders a plane before a box, so a floor contact has the floor as its first geom.
    on_floor = (geom[:, 0] == floor_geom) & (address >= 0)
    force = mj_data.efc_force[address[on_floor]]  # normal force of each floor contact [N]
    total = float(force.sum())
    if total <= min_force_n:
        return ContactZMP((math.nan, math.nan), max(total, 0.0), 0.0, 0.0)
    sole = geom[on_floor, 1]
    left = float(force[sole == left_sole_geom].sum())
    zmp = force @ contacts.pos[on_floor, :2] / total  # [m]
    return ContactZMP((float(zmp[0]), float(zmp[1])), total, left, total - left)

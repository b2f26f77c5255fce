"""Servo feedforward: the deflection a position servo will have under the expected joint torques.

A position servo of stiffness ``kp`` that carries a torque ``τ`` settles ``τ / kp`` short of its
target (about 3° at the OP3's knee in single support, where ``kp = 21.1 N m/rad``). The controller
knows the posture it asks for and the contact forces it plans, so it can predict ``τ`` and add
``τ / kp`` to the target (the usual gravity compensation of position-controlled humanoids; the
servo, its gain and its torque limit are unchanged). Quasi-statically, for the planned posture
``q`` and planned contact forces ``F_f`` at the feet's desired centres of pressure ``p_f``,

    τ = M(q) q̈ + c(q, q̇) + g(q) + D q̇ − Σ_f J_f(q)ᵀ F_f          (joint rows)

the inverse dynamics of the planned motion (``mj_inverse`` with the model's contacts and
constraints switched off for the call; the joint damping ``D`` of the model is included, which is what makes the
OP3's servos lag by ``D / kp ≈ 51 ms`` when nothing compensates it), minus the planned contact forces
``F_f = share_f · m (a_x, a_y, g)`` at the feet's desired centres of pressure (the LIPM's horizontal
acceleration ``ζ² (c − p)``, split like the weight). ``q̇`` and ``q̈`` are the finite differences of
the IK's configurations, the acceleration low-passed. A servo with its own damping ``kv`` (the T1's
``kv = 5``) pushes back ``kv q̇`` while the joint moves: that is added too,
``target = q + (τ + kv q̇) / kp``, with ``τ + kv q̇`` clipped to the servo's torque limit (it cannot
give more; unclipped, a jump of the plan made the T1's targets run tens of radians off).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np


def _torque_limit(mj_model: Any, actuator: int) -> float:
    """Torque limit of an actuator in [N m]: its force range, else its joint's actuator force range, else inf."""
    if mj_model.actuator_forcelimited[actuator]:
        return float(np.max(np.abs(mj_model.actuator_forcerange[actuator])))
    joint = int(mj_model.actuator_trnid[actuator, 0])
    if mj_model.jnt_actfrclimited[joint]:
        return float(np.max(np.abs(mj_model.jnt_actfrcrange[joint])))
    return np.inf


class ServoFeedforward:
    """Expected servo deflections ``τ / kp`` of a model's position actuators.

    Args:
        mj_model: The compiled robot model (position actuators on hinge joints).
        sole_sites: Names of the left and right sole sites (where the contact forces act).
    """

    def __init__(self, mj_model: Any, sole_sites: Sequence[str], acceleration_filter_s: float = 0.02) -> None:
        import mujoco

        self._mujoco = mujoco
        self.model = mj_model
        self._no_constraints = int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        self.data = mujoco.MjData(mj_model)
        self._previous_qpos: np.ndarray | None = None
        self._qvel = np.zeros(mj_model.nv)
        self._qacc = np.zeros(mj_model.nv)
        self._filter_s = acceleration_filter_s
        self._sole_bodies = [int(mj_model.site_bodyid[mj_model.site(s).id]) for s in sole_sites]
        joints = mj_model.actuator_trnid[:, 0]
        self._dof = np.array([mj_model.jnt_dofadr[j] for j in joints], dtype=int)
        self._kp = np.array(mj_model.actuator_gainprm[:, 0], dtype=float)
        self._kv = -np.array(mj_model.actuator_biasprm[:, 2], dtype=float)   # the servo's own damping
        self._limit = np.array([_torque_limit(mj_model, a) for a in range(mj_model.nu)])
        self._jac = np.zeros((3, mj_model.nv))
        self._qvel_new = np.zeros(mj_model.nv)
        self._point = np.zeros(3)
        self._opt = mj_model.opt
        self.torque_n_m = np.zeros(mj_model.nu)

    def deflection(self, qpos: np.ndarray, dt: float, mass_kg: float, acceleration: tuple[float, float, float],
                   shares: tuple[float, float], cops: Sequence[tuple[float, float]]) -> np.ndarray:
        """Servo deflections [rad] (one per actuator) for the posture ``qpos``.

        Args:
            qpos: Planned configuration (``nq``).
            dt: Time since the previous call in [s].
            mass_kg: Robot mass in [kg].
            acceleration: (a_x, a_y, g) of the COM in [m/s²]; the feet push with ``m`` times it.
            shares: Fraction of the force on the left and on the right foot.
            cops: Points (x, y) on the floor where each foot's force acts in [m].
        """
        mujoco, m, d = self._mujoco, self.model, self.data
        if self._previous_qpos is not None:
            qvel = self._qvel_new
            mujoco.mj_differentiatePos(m, qvel, dt, self._previous_qpos, qpos)
            alpha = min(1.0, dt / self._filter_s) if self._filter_s > 0.0 else 1.0
            self._qacc += alpha * ((qvel - self._qvel) / dt - self._qacc)
            self._qvel_new, self._qvel = self._qvel, qvel           # swap the buffers: no new arrays
            self._previous_qpos[:] = qpos
        else:
            self._previous_qpos = np.array(qpos, dtype=float)
        d.qpos[:] = qpos
        d.qvel[:] = self._qvel
        d.qacc[:] = self._qacc
        opt = self._opt
        flags = opt.disableflags
        opt.disableflags = flags | self._no_constraints   # no contacts, no friction loss: rigid-body dynamics
        try:
            mujoco.mj_inverse(m, d)
        finally:
            opt.disableflags = flags
        tau = d.qfrc_inverse.copy()
        fx, fy, fz = mass_kg * acceleration[0], mass_kg * acceleration[1], mass_kg * acceleration[2]
        point, jac = self._point, self._jac
        for body, share, cop in zip(self._sole_bodies, shares, cops, strict=True):
            if share <= 0.0 or not math.isfinite(cop[0]):
                continue
            point[0], point[1] = cop[0], cop[1]
            mujoco.mj_jac(m, d, jac, None, point, body)
            tau -= jac.T @ np.array((share * fx, share * fy, share * fz))
        np.clip(tau[self._dof] + self._kv * self._qvel[self._dof], -self._limit, self._limit, out=self.torque_n_m)
        return self.torque_n_m / self._kp

"""Whole-body inverse kinematics for any MuJoCo model: one quadratic program per differential step.

The tasks are those of a differential-IK library such as mink, each a weighted least-squares term
``½ ‖w (J Δq + e)‖²`` of the displacement ``Δq`` (the model's tangent space, ``nv`` values):

- **COM**: the whole-body centre of mass (``subtree_com`` of body 1, Jacobian ``mj_jacSubtreeCom``)
  at the controller's point mass (x, y) and the stance height; ``e = c − c*``;
- **soles**: each sole frame (a site at the sole centre, added by :mod:`morphwalk.robots.derive`) at
  the controller's foot pose: the position (``e = p − p*``, Jacobian ``mj_jacSite``) and a flat
  orientation with the foot's yaw (``e = log(R R*ᵀ)``, the rotation vector from the target to the
  frame in the world, with the rotational Jacobian of ``mj_jacSite``);
- **torso**: upright, with the heading between the feet (orientation only, ``mj_jacBody``);
- **posture**: a pull to the stance posture, ``e = q ⊖ q*`` (``mj_differentiatePos``), Jacobian the
  identity, none on the floating base: small on the leg joints, ``upper_body_cost`` on every other
  joint (arms, head, waist), so that the COM is placed by the legs and the base, not by waving the
  arms;
- **damping**: ``½ λ ‖Δq‖²`` (Levenberg–Marquardt);
- **limits**: the model's joint ranges, as bounds on ``Δq``: a joint may cover ``limit_gain`` (0.95)
  of its distance to either end of its range in one step (mink's ``ConfigurationLimit``).

The position and orientation costs are isotropic, so the world-frame errors above weigh the same as
mink's body-frame twist (``log`` of the SE(3) error); the two differ only at second order in the
error (mink also multiplies its Jacobian by the inverse of the log map's Jacobian), which one step
per control period keeps at micrometres. Summed, the program is

    min ½ Δqᵀ H Δq + fᵀ Δq,   H = Σ JᵀW²J + P² + λ I,   f = Σ JᵀW²e + P² e_posture,
    lower ≤ Δq ≤ upper                                          (limited joints only)

with the task weights ``W`` and the posture weights ``P``. ``H`` is positive definite (``λ > 0``), so
the unconstrained minimiser ``Δq = −H⁻¹ f`` (MuJoCo's Cholesky factorisation, ``mju_cholFactor``)
is the solution whenever it is within the bounds; otherwise the ``daqp`` active-set solver solves
the bounded program. The Jacobians come straight from MuJoCo after one ``mj_kinematics`` +
``mj_comPos`` per step (the same call serves the residuals and the next step), into arrays
allocated once. This is the program mink builds for the same tasks (``tests/robots/test_robot_ik.py``
compares the steps), without its per-task objects and conversions: about a third of its time per step.

The IK keeps its own configuration (the planned posture, floating base included) and takes one
differential step per call (``iterations`` more for a cold start); the joint angles it returns are
the servo targets. The residuals (COM and soles) of the last step are computed when asked for.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Sequence
from typing import Any

import numpy as np

from morphwalk.errors import ParameterError, require_extra

#: Rows of the stacked task Jacobian: COM, left sole (position, orientation), right sole, torso orientation.
_COM, _LEFT, _RIGHT, _TORSO = slice(0, 3), slice(3, 9), slice(9, 15), slice(15, 18)
_TASK_ROWS = 18


def joint_step_bounds(qpos: np.ndarray, qpos_address: np.ndarray, lower_rad: np.ndarray, upper_rad: np.ndarray,
                      gain: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on one step ``Δq`` of hinge or slide joints: ``gain`` times the distance to each end of the range.

    Args:
        qpos: The configuration (``nq``).
        qpos_address: ``qpos`` index of each limited joint.
        lower_rad: Lower ends of the ranges [rad] (or [m] for slide joints).
        upper_rad: Upper ends of the ranges [rad] (or [m]).
        gain: Fraction of the distance a step may cover, in (0, 1].

    Returns:
        ``(lowest, highest)`` step of each joint in [rad] (or [m]); ``lowest ≤ 0 ≤ highest`` inside the range.
    """
    q = qpos[qpos_address]
    return gain * (lower_rad - q), gain * (upper_rad - q)


class PostureTask:
    """The posture the IK pulls to, and how hard, per degree of freedom.

    Args:
        qpos: Target configuration (``nq`` values).
        cost: Weight per degree of freedom (``nv`` values) [1/rad] (the free joint's in [1/m], [1/rad]).
    """

    def __init__(self, qpos: np.ndarray, cost: np.ndarray) -> None:
        self.cost = np.array(cost, dtype=float)
        self.weight2 = self.cost * self.cost
        self.target_qpos = np.array(qpos, dtype=float)

    def set_target(self, qpos: np.ndarray) -> None:
        """Pull to ``qpos`` (``nq`` values) from now on."""
        qpos = np.asarray(qpos, dtype=float)
        if qpos.shape != self.target_qpos.shape:
            raise ParameterError(f"posture target has shape {qpos.shape}; the model needs {self.target_qpos.shape}")
        self.target_qpos[:] = qpos


class WholeBodyIK:
    """Whole-body differential IK on a MuJoCo model (see the module docstring).

    Args:
        mj_model: The compiled ``mujoco.MjModel`` (with the sole sites).
        torso_body: Name of the body kept upright.
        sole_sites: Names of the left and right sole sites.
        posture_qpos: The posture the posture task pulls to (``nq`` values), also the start.
        com_cost: Weight of the COM task [1/m].
        sole_cost: Weights of the sole tasks (position [1/m], orientation [1/rad]).
        torso_cost: Weight of the torso orientation task [1/rad].
        posture_cost: Weight of the posture task on the leg joints [1/rad].
        damping: Levenberg–Marquardt damping ``λ`` of the program.
        leg_joints: Names of the leg joints; None: every joint gets ``posture_cost``.
        upper_body_cost: Weight of the posture task on the joints that are not leg joints [1/rad].
        limit_gain: Fraction of the distance to a joint's range end one step may cover, in (0, 1].
    """

    def __init__(self, mj_model: Any, torso_body: str, sole_sites: tuple[str, str], posture_qpos: np.ndarray, *,
                 com_cost: float = 10.0, sole_cost: tuple[float, float] = (10.0, 5.0), torso_cost: float = 2.0,
                 posture_cost: float = 1e-2, damping: float = 1e-4, leg_joints: Sequence[str] | None = None,
                 upper_body_cost: float = 10.0, limit_gain: float = 0.95) -> None:
        mujoco = require_extra("mujoco", "mujoco")
        self._mujoco = mujoco
        m = mj_model
        self.model = m
        for name, value in (("com_cost", com_cost), ("sole_cost[0]", sole_cost[0]), ("sole_cost[1]", sole_cost[1]),
                            ("torso_cost", torso_cost), ("posture_cost", posture_cost),
                            ("upper_body_cost", upper_body_cost)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"{name} = {value!r} is out of range: must be a finite number >= 0")
        if not (isinstance(damping, (int, float)) and math.isfinite(damping) and damping > 0.0):
            raise ParameterError(f"damping = {damping!r} is out of range: must be a finite number > 0")
        if not (isinstance(limit_gain, (int, float)) and 0.0 < limit_gain <= 1.0):
            raise ParameterError(f"limit_gain = {limit_gain!r} is out of range: must be in (0, 1]")
        posture_qpos = np.array(posture_qpos, dtype=float)
        if posture_qpos.shape != (m.nq,):
            raise ParameterError(f"posture_qpos has shape {posture_qpos.shape}; the model needs ({m.nq},)")
        self.data = mujoco.MjData(m)
        self.data.qpos[:] = posture_qpos
        nv = m.nv
        free = int(mujoco.mjtJoint.mjJNT_FREE)
        cost = np.full(nv, float(posture_cost))
        legs = None if leg_joints is None else {m.joint(name).id for name in leg_joints}
        for j in range(m.njnt):
            if m.jnt_type[j] == free:                   # the floating base is placed by the other tasks
                cost[m.jnt_dofadr[j]:m.jnt_dofadr[j] + 6] = 0.0
            elif legs is not None and j not in legs:
                width = 3 if m.jnt_type[j] == int(mujoco.mjtJoint.mjJNT_BALL) else 1
                cost[m.jnt_dofadr[j]:m.jnt_dofadr[j] + width] = upper_body_cost
        self.posture_task = PostureTask(posture_qpos, cost)
        # per row of the stacked Jacobian: its weight
        weights = np.empty(_TASK_ROWS)
        weights[_COM] = com_cost
        for rows in (_LEFT, _RIGHT):
            weights[rows.start:rows.start + 3] = sole_cost[0]
            weights[rows.start + 3:rows.stop] = sole_cost[1]
        weights[_TORSO] = torso_cost
        self._weights = weights
        self._row_weights = np.repeat(weights[:, None], nv, axis=1)
        self._damping = float(damping)
        # limits: hinge and slide joints with a range (free joints have none; a ball joint's is not enforced)
        limited = [j for j in range(m.njnt) if m.jnt_limited[j]
                   and m.jnt_type[j] in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))]
        self._limit_qpos = np.array([m.jnt_qposadr[j] for j in limited], dtype=int)
        self._limit_dof = np.array([m.jnt_dofadr[j] for j in limited], dtype=int)
        self._limit_lower = np.array([m.jnt_range[j, 0] for j in limited], dtype=float)
        self._limit_upper = np.array([m.jnt_range[j, 1] for j in limited], dtype=float)
        self.limit_gain = float(limit_gain)
        self._daqp: Any = None
        # ids and buffers (allocated once)
        self._sole_site_ids = tuple(int(m.site(name).id) for name in sole_sites)
        self._torso_id = int(m.body(torso_body).id)
        self._jacobian = np.zeros((_TASK_ROWS, nv))
        self._error = np.zeros(_TASK_ROWS)
        self._posture_error = np.zeros(nv)
        self._hessian = np.zeros((nv, nv))
        self._factor = np.zeros((nv, nv))
        self._gradient = np.zeros(nv)
        self._step = np.zeros(nv)
        self._frame_quaternion = np.zeros(4)
        self._target_inverse = np.zeros((3, 4))          # conjugate target quaternions: left, right, torso
        self._difference = np.zeros(4)
        self._lower = np.full(nv, -1e30)
        self._upper = np.full(nv, 1e30)
        self._com_target = np.zeros(3)
        self._sole_targets = np.zeros((2, 3))
        self._residuals: tuple[float, float] | None = None
        self.solve_time_s = 0.0
        self.solves = 0
        self.constrained_solves = 0      # steps on which a joint bound was active (daqp)
        self._forward()

    @property
    def qpos(self) -> np.ndarray:
        """The IK's configuration (``nq`` values, a copy)."""
        return self.data.qpos.copy()

    def reset(self, qpos: np.ndarray) -> None:
        """Restart from ``qpos``."""
        self.data.qpos[:] = qpos
        self._forward()

    def set_targets(self, com_in_world: Sequence[float], feet: Sequence[Sequence[float]], torso_yaw: float) -> None:
        """COM (x, y, z) [m], sole poses ``(x, y, z, yaw)`` [m, rad] (left, right) and torso yaw [rad]."""
        self._com_target[:] = com_in_world
        self._residuals = None
        inverse = self._target_inverse
        for k, (x, y, z, yaw) in enumerate(feet):
            self._sole_targets[k] = (x, y, z)
            inverse[k] = (math.cos(0.5 * yaw), 0.0, 0.0, -math.sin(0.5 * yaw))
        inverse[2] = (math.cos(0.5 * torso_yaw), 0.0, 0.0, -math.sin(0.5 * torso_yaw))

    def step(self, dt: float, iterations: int = 1) -> np.ndarray:
        """Take ``iterations`` differential IK steps; returns the configuration (a copy).

        Args:
            dt: Time of a step in [s]. The program is solved for the displacement, so the result does
                not depend on it (it is kept for the caller's bookkeeping and mink's signature).
            iterations: Steps to take.
        """
        del dt
        t0 = _time.perf_counter()
        for _ in range(iterations):
            self._solve()
            self._mujoco.mj_integratePos(self.model, self.data.qpos, self._step, 1.0)
            self._forward()
        self.solve_time_s += _time.perf_counter() - t0
        self.solves += iterations
        return self.data.qpos.copy()

    def converge(self, dt: float = 0.02, max_iterations: int = 400, tolerance_m: float = 1e-6) -> np.ndarray:
        """Step until the COM and sole residuals are below ``tolerance_m`` [m] (or ``max_iterations``)."""
        for _ in range(max_iterations):
            self.step(dt)
            if self.com_residual_m < tolerance_m and self.sole_residual_m < tolerance_m:
                break
        return self.data.qpos.copy()

    @property
    def mean_solve_time_s(self) -> float:
        """Mean wall time of one differential step (build, solve, integrate, kinematics) in [s]."""
        return self.solve_time_s / self.solves if self.solves else math.nan

    # -- internals ---------------------------------------------------------------------------------

    def _forward(self) -> None:
        """Kinematics of the current configuration: frames, subtree COMs and motion dofs (for the Jacobians)."""
        self._mujoco.mj_kinematics(self.model, self.data)
        self._mujoco.mj_comPos(self.model, self.data)
        self._residuals = None

    def _residuals_m(self) -> tuple[float, float]:
        """(COM, worst sole) distance to the targets in [m], computed once per configuration."""
        if self._residuals is None:
            d = self.data
            xpos = d.site_xpos
            left, right = xpos[self._sole_site_ids[0]].tolist(), xpos[self._sole_site_ids[1]].tolist()
            targets = self._sole_targets.tolist()
            self._residuals = (math.dist(d.subtree_com[1].tolist(), self._com_target.tolist()),
                               max(math.dist(left, targets[0]), math.dist(right, targets[1])))
        return self._residuals

    @property
    def com_residual_m(self) -> float:
        """Distance of the configuration's COM from the COM target in [m] (NaN before any step)."""
        return self._residuals_m()[0] if self.solves else math.nan

    @property
    def sole_residual_m(self) -> float:
        """Largest distance of a sole centre from its target in [m] (NaN before any step)."""
        return self._residuals_m()[1] if self.solves else math.nan

    def _rotation_error(self, xmat: np.ndarray, target: int, out: np.ndarray) -> None:
        """``log(R R*ᵀ)`` [rad] of a frame's rotation matrix against target ``target`` into ``out``."""
        mujoco = self._mujoco
        mujoco.mju_mat2Quat(self._frame_quaternion, xmat)
        mujoco.mju_mulQuat(self._difference, self._frame_quaternion, self._target_inverse[target])
        mujoco.mju_quat2Vel(out, self._difference, 1.0)

    def _solve(self) -> None:
        """The step ``Δq`` of the program at the current configuration into ``self._step``."""
        mujoco, m, d = self._mujoco, self.model, self.data
        jac, err = self._jacobian, self._error
        mujoco.mj_jacSubtreeCom(m, d, jac[_COM], 1)
        err[_COM] = d.subtree_com[1]
        err[_COM] -= self._com_target
        for k, (rows, site) in enumerate(((_LEFT, self._sole_site_ids[0]), (_RIGHT, self._sole_site_ids[1]))):
            p, r = rows.start, rows.start + 3
            mujoco.mj_jacSite(m, d, jac[p:r], jac[r:rows.stop], site)
            err[p:r] = d.site_xpos[site]
            err[p:r] -= self._sole_targets[k]
            self._rotation_error(d.site_xmat[site], k, err[r:rows.stop])
        mujoco.mj_jacBody(m, d, None, jac[_TORSO], self._torso_id)
        self._rotation_error(d.xmat[self._torso_id], 2, err[_TORSO])
        np.multiply(jac, self._row_weights, out=jac)
        np.multiply(err, self._weights, out=err)
        posture = self.posture_task
        mujoco.mj_differentiatePos(m, self._posture_error, 1.0, posture.target_qpos, d.qpos)
        h, f = self._hessian, self._gradient
        np.dot(jac.T, jac, out=h)
        np.dot(jac.T, err, out=f)
        weight2 = posture.weight2
        f += weight2 * self._posture_error
        h.flat[::m.nv + 1] += weight2 + self._damping
        step = self._step
        factor = self._factor
        factor[:] = h
        mujoco.mju_cholFactor(factor, 0.0)
        mujoco.mju_cholSolve(step, factor, f)
        np.negative(step, out=step)
        if self._limit_dof.size:
            lowest, highest = joint_step_bounds(d.qpos, self._limit_qpos, self._limit_lower, self._limit_upper,
                                                self.limit_gain)
            moved = step[self._limit_dof]
            if np.any(moved < lowest) or np.any(moved > highest):
                step[:] = self._bounded(h, f, lowest, highest)

    def _bounded(self, hessian: np.ndarray, gradient: np.ndarray, lowest: np.ndarray, highest: np.ndarray
                 ) -> np.ndarray:
        """The step with the joint bounds active (``daqp``)."""
        if self._daqp is None:
            self._daqp = require_extra("daqp", "robots")
        self._lower[self._limit_dof] = lowest
        self._upper[self._limit_dof] = highest
        self.constrained_solves += 1
        no_rows = np.zeros((0, self.model.nv))
        x, _, exitflag, _ = self._daqp.solve(hessian, gradient, no_rows, self._upper, self._lower)
        if exitflag < 1:             # infeasible bounds cannot happen (0 is inside them); keep the clipped step
            return np.clip(self._step, self._lower, self._upper)
        return np.asarray(x)

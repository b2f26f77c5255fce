"""A fast whole-body solve for the 1 kHz physics loop: flat feet, upright pelvis, fixed pelvis height.

:func:`~morphwalk.body.whole_body.solve_whole_body` handles any sole orientation and checks every
input; at about 1 ms per call it is too slow to run every control period next to a MuJoCo step.
In walking the soles stay flat (only their yaw changes) and the pelvis stays upright with a fixed
height, and then the closed-form leg IK collapses to a few scalar formulas: with the pelvis heading
``ψ_p`` and the sole heading ``ψ_f``,

    hip yaw = ψ_f − ψ_p,   hip roll = −ankle roll,   hip pitch = −(ankle pitch + knee),

the knee and the two ankle angles coming from the hip seen from the ankle in the foot frame, as in
:mod:`morphwalk.body.kinematics`. The whole-body COM is read from MuJoCo's own kinematics of the
same model (``mj_kinematics`` + ``mj_comPos`` on a scratch ``MjData``: about 2 µs), and the pelvis
position is found by Newton steps on the COM error with the walking posture's COM Jacobian turned to
the heading. Warm-started from the previous control period it needs one or two steps.

:class:`WholeBodyTracker` gives the same joint angles as ``solve_whole_body`` (to 1e-9 rad, tested)
at about 30 µs per control period.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from morphwalk.errors import require_extra

from .kinematics import knee_and_ankle_angles
from .mjcf import load_mujoco_model
from .model import HumanoidModel, default_humanoid
from .whole_body import _walking_reference


class WholeBodyTracker:
    """Joint angles that put the whole-body COM at a horizontal target, feet flat, pelvis upright.

    Args:
        model: The humanoid; None for the default one.
        pelvis_height: Pelvis height above the floor in [m]; None for the walking posture's.
        tolerance: COM error accepted in [m] (horizontal).
        max_iterations: Largest number of Newton steps per call.

    Attributes:
        pelvis_position_in_world: Pelvis origin of the last solve in [m], shape (3,).
        com_residual_m: Horizontal COM error of the last solve in [m].
        iterations: Newton steps of the last solve.
        clamped: Whether a leg was out of reach or at a joint limit in the last solve.
    """

    def __init__(self, model: HumanoidModel | None = None, pelvis_height: float | None = None, *,
                 tolerance: float = 1e-5, max_iterations: int = 6) -> None:
        self._mujoco = require_extra("mujoco", "mujoco")
        self.model = default_humanoid() if model is None else model
        self.pelvis_height = self.model.walking_pelvis_height if pelvis_height is None else float(pelvis_height)
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self._mj_model = load_mujoco_model(self.model)
        self._mj_data = self._mujoco.MjData(self._mj_model)
        self._pelvis_body = self._mj_model.body("pelvis").id
        m = self.model
        self._thigh, self._shank = m.thigh_length, m.shank_length
        self._reach = (m.min_leg_reach, m.max_leg_reach)
        self._legs = []
        for side in ("left", "right"):
            geometry = m.leg_geometry(side)
            self._legs.append((tuple(float(v) for v in geometry.hip_in_pelvis),
                               tuple(float(v) for v in geometry.sole_in_ankle),
                               [float(v) for v in geometry.lower_limits], [float(v) for v in geometry.upper_limits]))
        offset, jacobian = _walking_reference(m)
        self._com_offset_xy = (float(offset[0]), float(offset[1]))  # COM minus pelvis at the walking posture [m]
        self._jacobian_xy = np.array(jacobian[:2, :2])  # d COM_xy / d pelvis_xy at heading 0
        self._inverse_jacobian_xy = np.linalg.inv(self._jacobian_xy).tolist()
        self.pelvis_position_in_world = np.array([0.0, 0.0, self.pelvis_height])
        self.com_residual_m = math.nan
        self.iterations = 0
        self.clamped = False
        self._warm = False

    def reset(self) -> None:
        """Forget the warm start (the next solve starts from the walking posture's COM offset)."""
        self._warm = False

    def _leg(self, index: int, pelvis_x: float, pelvis_y: float, cos_p: float, sin_p: float, pelvis_yaw: float,
             foot: tuple[float, float, float, float]) -> tuple[list[float], bool]:
        """Closed-form IK of one leg, flat sole ``foot = (x, y, z, yaw)``: (six angles [rad], clamped)."""
        (hx, hy, hz), (sx, sy, sz), lower, upper = self._legs[index]
        fx, fy, fz, fyaw = foot
        cf, sf = math.cos(fyaw), math.sin(fyaw)
        hip_x = pelvis_x + cos_p * hx - sin_p * hy  # [m] in world
        hip_y = pelvis_y + sin_p * hx + cos_p * hy
        hip_z = self.pelvis_height + hz
        ankle_x = fx - (cf * sx - sf * sy)
        ankle_y = fy - (sf * sx + cf * sy)
        ankle_z = fz - sz
        dx, dy, dz = hip_x - ankle_x, hip_y - ankle_y, hip_z - ankle_z
        r_x, r_y, r_z = cf * dx + sf * dy, -sf * dx + cf * dy, dz  # hip from ankle in the foot frame [m]
        distance = math.sqrt(r_x * r_x + r_y * r_y + r_z * r_z)
        clamped = False
        low, high = self._reach
        if not low <= distance <= high:
            clamped = True
            scale = min(max(distance, low), high) / distance
            r_x, r_y, r_z = r_x * scale, r_y * scale, r_z * scale
        knee, ankle_pitch, ankle_roll = knee_and_ankle_angles(r_x, r_y, r_z, self._thigh, self._shank)
        hip_yaw = math.remainder(fyaw - pelvis_yaw, 2.0 * math.pi)
        angles = [hip_yaw, -ankle_roll, -(ankle_pitch + knee), knee, ankle_pitch, ankle_roll]
        for i in range(6):
            if angles[i] < lower[i]:
                angles[i], clamped = lower[i], clamped or angles[i] < lower[i] - 1e-9
            elif angles[i] > upper[i]:
                angles[i], clamped = upper[i], clamped or angles[i] > upper[i] + 1e-9
        return angles, clamped

    def _evaluate(self, pelvis_x: float, pelvis_y: float, pelvis_yaw: float, left: Any, right: Any
                  ) -> tuple[float, float, list[float], bool]:
        cos_p, sin_p = math.cos(pelvis_yaw), math.sin(pelvis_yaw)
        left_angles, left_clamped = self._leg(0, pelvis_x, pelvis_y, cos_p, sin_p, pelvis_yaw, left)
        right_angles, right_clamped = self._leg(1, pelvis_x, pelvis_y, cos_p, sin_p, pelvis_yaw, right)
        qpos = self._mj_data.qpos
        qpos[0], qpos[1], qpos[2] = pelvis_x, pelvis_y, self.pelvis_height
        half = 0.5 * pelvis_yaw
        qpos[3], qpos[4], qpos[5], qpos[6] = math.cos(half), 0.0, 0.0, math.sin(half)
        angles = left_angles + right_angles
        qpos[7:19] = angles
        self._mujoco.mj_kinematics(self._mj_model, self._mj_data)
        self._mujoco.mj_comPos(self._mj_model, self._mj_data)
        com = self._mj_data.subtree_com[self._pelvis_body]
        return float(com[0]), float(com[1]), angles, left_clamped or right_clamped

    def solve(self, com_xy: tuple[float, float], left_foot: tuple[float, float, float, float],
              right_foot: tuple[float, float, float, float], pelvis_yaw: float) -> list[float]:
        """The twelve leg joint angles (left leg first) in [rad] for a COM target.

        Args:
            com_xy: Desired whole-body COM (x, y) in the world in [m].
            left_foot: Left sole (x, y, z, yaw) in the world in [m, m, m, rad], sole flat.
            right_foot: Right sole, same form.
            pelvis_yaw: Pelvis heading in [rad].

        Returns:
            Joint angles, ``model.leg_joint_names`` order, left leg first.
        """
        target_x, target_y = com_xy
        c, s = math.cos(pelvis_yaw), math.sin(pelvis_yaw)
        # (R J R^T)^-1 = R J^-1 R^T with R the heading rotation, in floats
        (a, b), (d, e) = self._inverse_jacobian_xy
        ra, rb, rd, re = c * a - s * d, c * b - s * e, s * a + c * d, s * b + c * e  # R J^-1
        i00, i01 = ra * c - rb * s, ra * s + rb * c
        i10, i11 = rd * c - re * s, rd * s + re * c
        if self._warm:
            pelvis_x, pelvis_y = float(self.pelvis_position_in_world[0]), float(self.pelvis_position_in_world[1])
        else:
            ox, oy = self._com_offset_xy
            pelvis_x, pelvis_y = target_x - (c * ox - s * oy), target_y - (s * ox + c * oy)
        com_x, com_y, angles, clamped = self._evaluate(pelvis_x, pelvis_y, pelvis_yaw, left_foot, right_foot)
        error_x, error_y = com_x - target_x, com_y - target_y
        iterations = 0
        while math.hypot(error_x, error_y) > self.tolerance and iterations < self.max_iterations:
            pelvis_x -= i00 * error_x + i01 * error_y
            pelvis_y -= i10 * error_x + i11 * error_y
            com_x, com_y, angles, clamped = self._evaluate(pelvis_x, pelvis_y, pelvis_yaw, left_foot, right_foot)
            error_x, error_y = com_x - target_x, com_y - target_y
            iterations += 1
        self.pelvis_position_in_world = np.array([pelvis_x, pelvis_y, self.pelvis_height])
        self.com_residual_m = math.hypot(error_x, error_y)
        self.iterations = iterations
        self.clamped = clamped
        self._warm = True
        return angles

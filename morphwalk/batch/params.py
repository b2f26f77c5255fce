"""Per-robot parameter values as arrays (or plain floats when every robot shares the value).

A value shared by all robots stays a Python float, so the equation functions see exactly what the
single-robot simulator gives them; a value that differs between robots becomes an array over robots.
Derived constants (ζ, the LIPM step coefficients, per-step rate limits) are computed per robot with
the same Python ``math`` calls as the single simulator, then gathered.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from morphwalk.dynamics import lipm_step_coefficients
from morphwalk.errors import ParameterError
from morphwalk.feet.sidestep import lead_fraction
from morphwalk.parameters import Parameters

Value = Any  # float (shared by every robot) or ndarray over robots


def _derived(p: Parameters) -> dict[str, float]:
    """Every number the simulator's step reads, for one robot (same float operations as the core)."""
    ctrl, robot, lim, sim = p.controller, p.robot, p.limits, p.simulation
    dt = sim.dt_s
    zeta = ctrl.zeta
    lipm = lipm_step_coefficients(zeta, dt)
    return {
        # controller
        "zeta": zeta, "q_u": ctrl.q_u, "q_w": ctrl.q_w, "k": ctrl.k, "dbar": ctrl.dbar_m,
        "lateral_period_s": ctrl.lateral_period_s,
        "sidestep_lead": lead_fraction(foot_distance=robot.foot_distance_m, sole_width=robot.sole_width_m,
                                       dbar=ctrl.dbar_m),
        "lipm_cosh": lipm.cosh, "lipm_sinh_over_zeta": lipm.sinh_over_zeta, "lipm_zeta_sinh": lipm.zeta_sinh,
        "lipm_zeta2": lipm.zeta2,
        # robot
        "mass_kg": robot.mass_kg, "sole_length_m": robot.sole_length_m, "sole_width_m": robot.sole_width_m,
        "foot_distance_m": robot.foot_distance_m, "half_foot_distance_m": 0.5 * robot.foot_distance_m,
        "max_lift_height_m": robot.max_lift_height_m, "contact_tolerance_m": robot.contact_tolerance_m,
        "max_step_forward_m": robot.max_step_forward_m, "max_step_backward_m": robot.max_step_backward_m,
        "min_step_width_m": robot.min_step_width_m, "max_step_width_m": robot.max_step_width_m,
        "max_step_yaw_rad": robot.max_step_yaw_rad,
        "max_foot_speed_m_s": robot.max_foot_speed_m_s,
        "max_foot_step_m": robot.max_foot_speed_m_s * dt, "max_foot_turn_rad": robot.max_foot_yaw_rate_rad_s * dt,
        "hover_m": 2.0 * robot.contact_tolerance_m + 1e-4, "max_swing_s": robot.max_swing_s,
        # command limits (CommandFilter)
        "max_speed_m_s": lim.max_speed_m_s, "max_acceleration_m_s2": lim.max_acceleration_m_s2,
        "dv": lim.max_acceleration_m_s2 * dt, "dk": lim.max_curvature_rate_1_m_s * dt,
        "dyaw": lim.max_yaw_acceleration_rad_s2 * dt, "dlat": lim.max_lateral_acceleration_m_s2 * dt,
        "max_turn_rate_rad_s": lim.max_turn_rate_rad_s, "one_minus_margin": 1.0 - lim.curvature_margin,
        "max_yaw_rate_rad_s": lim.max_yaw_rate_rad_s, "max_lateral_speed_m_s": lim.max_lateral_speed_m_s,
        # simulation
        "start_zmp_shift_m": sim.start_zmp_shift_m, "start_zmp_shift_duration_s": sim.start_zmp_shift_duration_s,
        "stop_speed_threshold_m_s": sim.stop_speed_threshold_m_s,
        "fall_capture_margin_m": sim.fall_capture_margin_m, "fall_time_s": sim.fall_time_s,
        "fall_com_distance_m": sim.fall_com_distance_m,
        "reflex_margin_m": sim.reflex_margin_m, "reflex_swing_s": sim.reflex_swing_s,
    }


class ParameterTable:
    """Per-robot parameter values by name: ``table["zeta"]`` is a float or an array over robots.

    Args:
        parameters: One :class:`Parameters` per robot (all with the same ``simulation.dt_s``).
    """

    def __init__(self, parameters: Sequence[Parameters]) -> None:
        if not parameters:
            raise ParameterError("a batch needs at least one robot")
        dts = {p.simulation.dt_s for p in parameters}
        if len(dts) != 1:
            raise ParameterError(f"robots of one batch must share simulation.dt_s; got {sorted(dts)} s "
                                 f"(run robots with different control periods in separate batches)")
        self.dt_s: float = dts.pop()
        cache: dict[int, dict[str, float]] = {}
        rows = []
        for p in parameters:
            key = id(p)
            if key not in cache:
                cache[key] = _derived(p)
            rows.append(cache[key])
        self.values: dict[str, Value] = {}
        for name in rows[0]:
            column = np.array([r[name] for r in rows], dtype=float)
            self.values[name] = float(column[0]) if np.all(column == column[0]) else column
        constrain = np.array([p.simulation.constrain_zmp for p in parameters], dtype=bool)
        self.constrain_zmp: np.ndarray = constrain
        self.stepping_reflex: np.ndarray = np.array([p.simulation.stepping_reflex for p in parameters], dtype=bool)
        self.max_curvature_1_m = [p.max_curvature_1_m for p in parameters]

    def __getitem__(self, name: str) -> Value:
        return self.values[name]

    def __repr__(self) -> str:
        varying = sorted(k for k, v in self.values.items() if isinstance(v, np.ndarray))
        return f"ParameterTable(dt_s={self.dt_s:g}, varying={varying})"

    def take(self, index: np.ndarray) -> None:
        """Keep only the robots at ``index`` (in that order)."""
        for name, v in self.values.items():
            if isinstance(v, np.ndarray):
                self.values[name] = v[index]
        self.constrain_zmp = self.constrain_zmp[index]
        self.stepping_reflex = self.stepping_reflex[index]

    def robot(self) -> dict[str, Value]:
        """The robot fields read by :func:`morphwalk.batch.kernels.limit_to_reach`."""
        return {k: self.values[k] for k in ("max_step_backward_m", "max_step_forward_m", "min_step_width_m",
                                            "max_step_width_m", "max_step_yaw_rad", "sole_length_m",
                                            "sole_width_m")}


def sub(value: Value, index: np.ndarray) -> Value:
    """``value`` restricted to the robots at ``index`` (a shared float stays as it is)."""
    return value[index] if isinstance(value, np.ndarray) else value


def uniform(value: Value) -> bool:
    """Whether every robot shares the value."""
    return not isinstance(value, np.ndarray)


def math_sqrt(value: Value) -> Value:
    """``math.sqrt`` for a float, ``np.sqrt`` (equally exact) for an array."""
    return math.sqrt(value) if uniform(value) else np.sqrt(value)

"""The flat per-robot state, parameters, events and log samples of the kernel, as named fields.

Every robot is one record of :data:`STATE` (what changes) and one of :data:`PARAMS` (what does not);
the kernel reads and writes them by field name (``s.com_x``, ``p.zeta``), never by column number.
Two-element fields are per foot, indexed by :data:`LEFT` / :data:`RIGHT`. Events and log samples are
written into preallocated buffers of :data:`EVENT` and :data:`LOG` records that Python drains between
kernel calls; falls and geometry errors are codes with their numbers (:data:`FALL_CODES`), turned
back into the messages outside the kernel.
"""

from __future__ import annotations

import math

import numpy as np

from morphwalk.dynamics import lipm_step_coefficients
from morphwalk.feet.sidestep import lead_fraction
from morphwalk.parameters import Parameters
from morphwalk.results import CHANNELS, DOUBLE_SUPPORT, LEFT_SUPPORT, RIGHT_SUPPORT

LEFT, RIGHT = 0, 1
SIDES = ("left", "right")

#: Support phases (``s.phase``), as logged: double, left, right.
PHASES = (DOUBLE_SUPPORT, LEFT_SUPPORT, RIGHT_SUPPORT)
DOUBLE_SUPPORT_PHASE = DOUBLE_SUPPORT

#: Modes of the robot (``s.mode``).
STANDING, WALKING, STOPPING = 0, 1, 2
MODE_NAMES = ("standing", "walking", "stopping")

#: Event kinds (``EVENT.kind``).
EV_WALK, EV_STOP, EV_STAND, EV_LIFT_OFF, EV_TOUCH_DOWN, EV_PUSH, EV_RECOVER = 1, 2, 3, 4, 5, 6, 7
EVENT_NAMES = {EV_WALK: "walk", EV_STOP: "stop", EV_STAND: "stand", EV_LIFT_OFF: "lift-off",
               EV_TOUCH_DOWN: "touch-down", EV_PUSH: "push", EV_RECOVER: "recover"}

#: Fall codes (``s.fall_code``) and the numbers each carries in ``s.fall_a``, ``s.fall_b``.
FALL_NONE, FALL_FRAME_SINGULAR, FALL_RADIUS_RATIO, FALL_COM_OUT, FALL_CAPTURE_POINT = 0, 1, 2, 3, 4
FALL_CODES = {FALL_FRAME_SINGULAR: ("1 + κΔw", "κ"), FALL_RADIUS_RATIO: ("κ", "Δw"),
              FALL_COM_OUT: ("distance of the COM", ""), FALL_CAPTURE_POINT: ("", "")}

#: Most vertices of a support polygon (two soles of four corners).
MAX_VERTICES = 8

_F, _I, _B = np.float64, np.int64, np.bool_
_FOOT = (2,)

STATE = np.dtype([
    # time and fall
    ("step_index", _I), ("fell", _B), ("fall_code", _I), ("fall_a", _F), ("fall_b", _F), ("fall_time_s", _F),
    ("fall_timer_s", _F),
    # COM in ΣW
    ("com_x", _F), ("com_y", _F), ("com_vx", _F), ("com_vy", _F),
    # commands: raw (schedule entry or written by Python), the filter's state, what was applied
    ("sched_ptr", _I), ("raw_speed", _F), ("raw_curvature", _F), ("raw_yaw_rate", _F), ("raw_lateral", _F),
    ("raw_wants", _B),
    ("filter_speed", _F), ("filter_curvature", _F), ("filter_yaw_rate", _F), ("filter_lateral", _F),
    # the filter's last step left the command as it was (a fixed point, |Δw| within l): with which
    # targets, and the command it left (kernel.limit_command takes the same numbers again)
    ("filter_fixed", _B), ("fixed_target_speed", _F), ("fixed_target_curvature", _F), ("fixed_target_yaw_rate", _F),
    ("fixed_target_lateral", _F), ("fixed_speed", _F), ("fixed_curvature", _F), ("fixed_yaw_rate", _F),
    ("fixed_lateral", _F),
    ("applied_speed", _F), ("applied_curvature", _F), ("applied_yaw_rate", _F), ("applied_lateral", _F),
    # mode
    ("mode", _I), ("rho", _F), ("lifted_since_start", _B), ("kick_left_s", _F), ("recovering", _B),
    ("stand_x", _F), ("stand_y", _F), ("stand_heading", _F),
    # the referential point (commanded path, or arc length on the given path)
    ("ref_x", _F), ("ref_y", _F), ("ref_heading", _F), ("ref_kappa", _F), ("path_s", _F),
    # cos, sin of the heading the frame took last (one-element arrays: feet.controller.kept_axes)
    ("ref_trig_heading", _F, (1,)), ("ref_cos", _F, (1,)), ("ref_sin", _F, (1,)),
    # the state in ΣM and the controller's outputs
    ("delta_u", _F), ("delta_w", _F), ("v_u", _F), ("v_w", _F), ("frame_heading", _F), ("kappa", _F),
    ("frame_cos", _F), ("frame_sin", _F),     # cos, sin of frame_heading (computed with it)
    ("zmp_desired_x", _F), ("zmp_desired_y", _F), ("zmp_x", _F), ("zmp_y", _F),
    ("push_fx", _F), ("push_fy", _F),
    # feet
    ("phase", _I), ("zmp_phase", _F),
    ("foot_x", _F, _FOOT), ("foot_y", _F, _FOOT), ("foot_yaw", _F, _FOOT), ("foot_z", _F, _FOOT),
    ("lift_x", _F, _FOOT), ("lift_y", _F, _FOOT), ("lift_yaw", _F, _FOOT),
    ("target_x", _F, _FOOT), ("target_y", _F, _FOOT), ("target_yaw", _F, _FOOT),
    ("foot_cos", _F, _FOOT), ("foot_sin", _F, _FOOT), ("foot_trig_yaw", _F, _FOOT),   # cos, sin of that yaw
    ("target_cos", _F, _FOOT), ("target_sin", _F, _FOOT), ("target_trig_yaw", _F, _FOOT),   # of the target's
    ("progress", _F, _FOOT), ("lift_time", _F, _FOOT), ("reflex", np.int8, _FOOT), ("reflex_lift", np.int8, _FOOT),
    # the support polygon and what it was built from (contacts and sole poses)
    ("poly_x", _F, (MAX_VERTICES,)), ("poly_y", _F, (MAX_VERTICES,)), ("poly_n", _I),
    ("poly_edge_length", _F, (MAX_VERTICES,)), ("poly_key", _F, (8,)),
    # online monitors
    ("mon_checks", _I), ("mon_zmp_out", _F), ("mon_overlap", _I), ("mon_airborne", _I),
    # buffers
    ("n_events", _I), ("n_logged", _I), ("log_origin", _I),
    # the lateral return bounded after a catch step (spec-notes §12): time left [s]
    ("return_hold_left_s", _F),
    # when a swing turned into a reflex swing after its progress had reached 1 [s] (spec-notes §12)
    ("reflex_late_since", _F, _FOOT),
    # the capture point at the last control step the stepping reflex saw, and its time [m, m, s] (spec-notes §12)
    ("reflex_xi_x", _F), ("reflex_xi_y", _F), ("reflex_xi_time_s", _F),
    # whether the swing of each foot was lifted by a push toward it in double support (spec-notes §12)
    ("push_lift", np.int8, _FOOT),
    # since when the push acting now has acted, as the stepping reflex sees it (0: none) [s] (spec-notes §12)
    ("push_since_s", _F),
], align=True)

PARAMS = np.dtype([(name, _F) for name in (
    "dt", "zeta", "q_u", "q_w", "k", "dbar", "lateral_period_s", "sidestep_lead",
    "lipm_cosh", "lipm_sinh_over_zeta", "lipm_zeta_sinh", "lipm_zeta2",
    "mass_kg", "sole_length_m", "sole_width_m", "foot_distance_m", "max_lift_height_m", "contact_tolerance_m",
    "max_step_forward_m", "max_step_backward_m", "min_step_width_m", "max_step_width_m", "max_step_yaw_rad",
    "cos_max_step_yaw", "sin_max_step_yaw",
    "max_foot_speed_m_s", "max_foot_step_m", "max_foot_step_m2", "max_foot_turn_rad", "hover_m", "max_swing_s",
    "max_speed_m_s", "max_acceleration_m_s2", "dv", "dk", "dyaw", "dlat", "max_turn_rate_rad_s",
    "curvature_margin", "max_yaw_rate_rad_s", "max_lateral_speed_m_s",
    "start_zmp_shift_m", "start_zmp_shift_duration_s", "stop_speed_threshold_m_s",
    "fall_capture_margin_m", "fall_time_s", "fall_com_distance_m", "reflex_margin_m", "reflex_swing_s",
    "reflex_swing_growth",
    "stand_alignment_m",
    "path_segment_m", "path_length_m")] + [
    ("constrain_zmp", _B), ("stepping_reflex", _B), ("standing_steps", _B), ("path_id", _I), ("path_segments", _I),
    ("schedule_id", _I), ("push_id", _I),
    ("xi_step_growth", _F)], align=True)                  # e^{ζ dt}: ξ's growth over a control step (spec-notes §12)

EVENT = np.dtype([("time_s", _F), ("x", _F), ("y", _F), ("yaw", _F), ("index", np.int32), ("kind", np.int8),
                  ("foot", np.int8), ("reflex", _B)])

_LOG_DTYPES = {"left_contact": _B, "right_contact": _B, "support_phase": np.int8}
#: One logged sample: the channels of :data:`morphwalk.results.CHANNELS`, by name.
LOG = np.dtype([(name, _LOG_DTYPES.get(name, _F)) if n == 1 else (name, _LOG_DTYPES.get(name, _F), (n,))
                for name, n in CHANNELS.items()])


def parameter_record(parameters: Parameters, out: np.void | None = None) -> np.ndarray:
    """Every number the step reads, for one robot, as a :data:`PARAMS` record (array of one)."""
    ctrl, robot, lim, sim = parameters.controller, parameters.robot, parameters.limits, parameters.simulation
    dt = sim.dt_s
    zeta = ctrl.zeta
    lipm = lipm_step_coefficients(zeta, dt)
    rec = np.zeros(1, PARAMS)
    values = {
        "dt": dt, "zeta": zeta, "q_u": ctrl.q_u, "q_w": ctrl.q_w, "k": ctrl.k, "dbar": ctrl.dbar_m,
        "lateral_period_s": ctrl.lateral_period_s,
        "sidestep_lead": lead_fraction(foot_distance=robot.foot_distance_m, sole_width=robot.sole_width_m,
                                       dbar=ctrl.dbar_m),
        "lipm_cosh": lipm.cosh, "lipm_sinh_over_zeta": lipm.sinh_over_zeta, "lipm_zeta_sinh": lipm.zeta_sinh,
        "lipm_zeta2": lipm.zeta2,
        "mass_kg": robot.mass_kg, "sole_length_m": robot.sole_length_m, "sole_width_m": robot.sole_width_m,
        "foot_distance_m": robot.foot_distance_m, "max_lift_height_m": robot.max_lift_height_m,
        "contact_tolerance_m": robot.contact_tolerance_m, "max_step_forward_m": robot.max_step_forward_m,
        "max_step_backward_m": robot.max_step_backward_m, "min_step_width_m": robot.min_step_width_m,
        "max_step_width_m": robot.max_step_width_m, "max_step_yaw_rad": robot.max_step_yaw_rad,
        "cos_max_step_yaw": math.cos(robot.max_step_yaw_rad), "sin_max_step_yaw": math.sin(robot.max_step_yaw_rad),
        "max_foot_speed_m_s": robot.max_foot_speed_m_s, "max_foot_step_m": robot.max_foot_speed_m_s * dt,
        # its square a hair (1e-9) below: a squared distance at most this is surely within the bound
        "max_foot_step_m2": (robot.max_foot_speed_m_s * dt) ** 2 * (1.0 - 1e-9),
        "max_foot_turn_rad": robot.max_foot_yaw_rate_rad_s * dt,
        "hover_m": 2.0 * robot.contact_tolerance_m + 1e-4,   # a lagging foot is off the ground
        "max_swing_s": robot.max_swing_s,
        "max_speed_m_s": lim.max_speed_m_s, "max_acceleration_m_s2": lim.max_acceleration_m_s2,
        "dv": lim.max_acceleration_m_s2 * dt, "dk": lim.max_curvature_rate_1_m_s * dt,
        "dyaw": lim.max_yaw_acceleration_rad_s2 * dt, "dlat": lim.max_lateral_acceleration_m_s2 * dt,
        "max_turn_rate_rad_s": lim.max_turn_rate_rad_s, "curvature_margin": lim.curvature_margin,
        "max_yaw_rate_rad_s": lim.max_yaw_rate_rad_s, "max_lateral_speed_m_s": lim.max_lateral_speed_m_s,
        "start_zmp_shift_m": sim.start_zmp_shift_m, "start_zmp_shift_duration_s": sim.start_zmp_shift_duration_s,
        "stop_speed_threshold_m_s": sim.stop_speed_threshold_m_s,
        "fall_capture_margin_m": sim.fall_capture_margin_m, "fall_time_s": sim.fall_time_s,
        "fall_com_distance_m": sim.fall_com_distance_m, "reflex_margin_m": sim.reflex_margin_m,
        "reflex_swing_growth": math.exp(zeta * sim.reflex_swing_s), "xi_step_growth": math.exp(zeta * dt),
        "reflex_swing_s": sim.reflex_swing_s, "stand_alignment_m": sim.stand_alignment_m,
        "constrain_zmp": sim.constrain_zmp, "stepping_reflex": sim.stepping_reflex,
        "standing_steps": sim.standing_steps,
        "path_id": -1, "schedule_id": 0, "push_id": 0, "path_segment_m": 1.0, "path_length_m": 0.0,
        "path_segments": 1,
    }
    for name, value in values.items():
        rec[name] = value
    return rec


def initial_states(x0: np.ndarray, y0: np.ndarray, h0: np.ndarray, foot_distance_m: np.ndarray) -> np.ndarray:
    """:data:`STATE` records of robots at rest at poses ``(x0, y0, h0)`` [m, m, rad], standing, both
    feet down ``foot_distance_m`` apart (arrays over robots)."""
    half = 0.5 * np.asarray(foot_distance_m, dtype=float)
    s, c = np.sin(h0), np.cos(h0)
    rec = np.zeros(len(x0), STATE)
    rec["com_x"], rec["com_y"] = x0, y0
    rec["mode"] = STANDING
    rec["stand_x"], rec["stand_y"], rec["stand_heading"] = x0, y0, h0
    rec["ref_x"], rec["ref_y"], rec["ref_heading"] = x0, y0, h0
    rec["frame_heading"] = h0
    rec["frame_cos"], rec["frame_sin"] = c, s
    rec["zmp_desired_x"], rec["zmp_x"] = x0, x0
    rec["zmp_desired_y"], rec["zmp_y"] = y0, y0
    rec["zmp_phase"] = math.nan
    rec["foot_x"] = np.stack([x0 - s * half, x0 + s * half], axis=1)
    rec["foot_y"] = np.stack([y0 + c * half, y0 - c * half], axis=1)
    rec["foot_yaw"] = np.stack([h0, h0], axis=1)
    rec["foot_trig_yaw"] = math.nan           # the feet's cos, sin not computed yet
    rec["target_trig_yaw"] = math.nan         # nor the targets'
    rec["poly_key"] = math.nan                # not built yet
    rec["ref_trig_heading"] = math.nan        # the reference heading's cos, sin not computed yet
    return rec

"""Fixtures of the plotting tests: a duck-typed result built from a simple analytic gait.

The synthetic gait is not a simulation: the COM moves along a reference path (straight, then an
arc) with a lateral sway, the feet alternate with fixed single- and double-support durations and
land beside the path. It has every attribute of ``morphwalk.results.SimulationResult`` that the
plots read, so the plotting code can be tested without the core.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

SOLE_LENGTH_M = 0.10
SOLE_WIDTH_M = 0.072
FOOT_DISTANCE_M = 0.10
MASS_KG = 3.0
LIFT_HEIGHT_M = 0.02
HALF_PERIOD_S = 0.4175  # one step [s]
SINGLE_SUPPORT_S = 0.33  # single support part of a step [s]
SWAY_M = 0.02  # lateral COM sway amplitude [m]


def _rate_limited(raw: np.ndarray, dt_s: float, max_rate: float) -> np.ndarray:
    applied = np.empty_like(raw)
    value = raw[0]
    for i, target in enumerate(raw):
        value += float(np.clip(target - value, -max_rate * dt_s, max_rate * dt_s))
        applied[i] = value
    return applied


def _smoothstep(s: np.ndarray | float) -> np.ndarray | float:
    s = np.clip(s, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def make_synthetic_result(
    duration_s: float = 6.0,
    dt_s: float = 0.005,
    *,
    speed_m_s: float = 0.15,
    curvature_start_s: float = 3.0,
    curvature_1_m: float = 1.0,
    push: tuple[float, float, float, float] | None = None,
    fell: bool = False,
) -> SimpleNamespace:
    """Build a fake SimulationResult of an analytic gait.

    Args:
        duration_s: Length of the log [s].
        dt_s: Sample period [s].
        speed_m_s: Commanded speed [m/s] from t = 0.5 s until 1 s before the end.
        curvature_start_s: Time [s] from which the curvature command is ``curvature_1_m``.
        curvature_1_m: Curvature command of the arc [1/m].
        push: ``(start_s, force_n, direction_rad, duration_s)`` of one push, or None.
        fell: Mark the run as fallen at its last sample.
    """
    time_s = np.arange(0.0, duration_s + 0.5 * dt_s, dt_s)
    n = time_s.size
    raw_speed = np.where((time_s >= 0.5) & (time_s < duration_s - 1.0), speed_m_s, 0.0)
    raw_curvature = np.where(time_s >= curvature_start_s, curvature_1_m, 0.0)
    speed = _rate_limited(raw_speed, dt_s, 0.5)
    curvature = _rate_limited(raw_curvature, dt_s, 2.0)

    # Reference pose integrated from the applied command.
    heading = np.concatenate(([0.0], np.cumsum(curvature[:-1] * speed[:-1] * dt_s)))
    ref_x = np.concatenate(([0.0], np.cumsum(speed[:-1] * np.cos(heading[:-1]) * dt_s)))
    ref_y = np.concatenate(([0.0], np.cumsum(speed[:-1] * np.sin(heading[:-1]) * dt_s)))
    normal = np.stack((-np.sin(heading), np.cos(heading)), axis=1)

    # Extra displacement caused by the push (decays into a steady shift).
    push_force = np.zeros((n, 2))
    shift = np.zeros((n, 2))
    events = []
    if push is not None:
        push_start_s, force_n, direction_rad, push_duration_s = push
        direction = np.array([math.cos(direction_rad), math.sin(direction_rad)])
        active = (time_s >= push_start_s) & (time_s < push_start_s + push_duration_s)
        push_force[active] = force_n * direction
        delta_v = force_n * push_duration_s / MASS_KG
        after = np.clip(time_s - push_start_s, 0.0, None)
        shift = (0.4 * delta_v * (1.0 - np.exp(-after / 0.4)))[:, None] * direction
        events.append(
            SimpleNamespace(
                time_s=float(push_start_s),
                kind="push",
                foot=None,
                data={"force_n": force_n, "direction_rad": direction_rad, "duration_s": push_duration_s},
            )
        )

    def ref_at(t: float) -> tuple[np.ndarray, float]:
        i = min(round(t / dt_s), n - 1)
        return np.array([ref_x[i], ref_y[i]]) + shift[i], float(heading[i])

    # Step schedule: step k starts at k * HALF_PERIOD_S; even steps: left supports.
    sway = SWAY_M * np.cos(2.0 * math.pi * (time_s - 0.5 * SINGLE_SUPPORT_S) / (2.0 * HALF_PERIOD_S))
    com = np.stack((ref_x, ref_y), axis=1) + sway[:, None] * normal + shift
    feet = {}
    footprints = []
    for side, sign in (("left", 1.0), ("right", -1.0)):
        position = np.array([ref_x[0], ref_y[0]]) + sign * 0.5 * FOOT_DISTANCE_M * normal[0]
        feet[side] = {"pose": np.tile([*position, 0.0], (n, 1)), "height": np.zeros(n)}
        footprints.append(SimpleNamespace(time_s=0.0, side=side, x=position[0], y=position[1], yaw=0.0))
    support_phase = np.zeros(n, dtype=np.int8)
    zmp_phase = np.full(n, np.nan)
    zmp = np.zeros((n, 2))
    last_pose = {side: feet[side]["pose"][0].copy() for side in feet}
    step = 0
    while step * HALF_PERIOD_S < time_s[-1]:
        start_s = step * HALF_PERIOD_S
        land_s = start_s + SINGLE_SUPPORT_S
        end_s = start_s + HALF_PERIOD_S
        support, swing = ("left", "right") if step % 2 == 0 else ("right", "left")
        sign = 1.0 if swing == "left" else -1.0
        centre, yaw = ref_at(land_s + 0.2)
        target = np.array([*(centre + sign * 0.5 * FOOT_DISTANCE_M * np.array([-math.sin(yaw), math.cos(yaw)])), yaw])
        single = (time_s >= start_s) & (time_s < land_s)
        double = (time_s >= land_s) & (time_s < end_s)
        phase = (time_s[single] - start_s) / SINGLE_SUPPORT_S
        support_phase[single] = 1 if support == "left" else 2
        zmp_phase[single] = phase
        feet[swing]["pose"][single] = last_pose[swing] + _smoothstep(phase)[:, None] * (target - last_pose[swing])
        feet[swing]["height"][single] = 0.5 * LIFT_HEIGHT_M * (1.0 - np.cos(2.0 * math.pi * phase))
        after = time_s >= land_s
        feet[swing]["pose"][after] = target
        zmp[single] = last_pose[support][:2]
        blend = ((time_s[double] - land_s) / (end_s - land_s))[:, None]
        zmp[double] = (1.0 - blend) * last_pose[support][:2] + blend * target[:2]
        if land_s <= time_s[-1]:
            events.append(SimpleNamespace(time_s=start_s, kind="lift-off", foot=swing, data={}))
            events.append(SimpleNamespace(time_s=land_s, kind="touch-down", foot=swing, data={}))
            footprints.append(SimpleNamespace(time_s=land_s, side=swing, x=target[0], y=target[1], yaw=target[2]))
        last_pose[swing] = target
        step += 1

    com_velocity = np.gradient(com, time_s, axis=0)
    lateral_offset = sway + np.einsum("ij,ij->i", shift, normal)
    command_raw = np.zeros((n, 4))
    command_raw[:, 0], command_raw[:, 1] = raw_speed, raw_curvature
    command_applied = np.zeros((n, 4))
    command_applied[:, 0], command_applied[:, 1] = speed, curvature
    state = np.zeros((n, 4))
    state[:, 1] = -lateral_offset
    state[:, 2] = speed
    state[:, 3] = np.gradient(lateral_offset, time_s)
    events.append(SimpleNamespace(time_s=duration_s - 1.0, kind="stop", foot=None, data={}))
    events.sort(key=lambda event: event.time_s)
    fall_time_s = float(time_s[-1]) if fell else None
    if fell:
        events.append(SimpleNamespace(time_s=fall_time_s, kind="fall", foot=None, data={"reason": "synthetic"}))
    parameters = SimpleNamespace(
        robot=SimpleNamespace(
            mass_kg=MASS_KG,
            sole_length_m=SOLE_LENGTH_M,
            sole_width_m=SOLE_WIDTH_M,
            foot_distance_m=FOOT_DISTANCE_M,
            max_lift_height_m=LIFT_HEIGHT_M,
            contact_tolerance_m=0.001,
        ),
        controller=SimpleNamespace(com_height_m=0.26, gravity_m_s2=9.80665, q_u=0.5, q_w=1.5, k=1.0, dbar_m=0.05),
        simulation=SimpleNamespace(dt_s=dt_s, log_every=1),
    )
    return SimpleNamespace(
        time_s=time_s,
        com_position_in_world=com,
        com_velocity_in_world=com_velocity,
        zmp_desired_in_world=zmp.copy(),
        zmp_in_world=zmp,
        left_foot_pose_in_world=feet["left"]["pose"],
        right_foot_pose_in_world=feet["right"]["pose"],
        left_foot_height_m=feet["left"]["height"],
        right_foot_height_m=feet["right"]["height"],
        left_contact=feet["left"]["height"] <= 0.001,
        right_contact=feet["right"]["height"] <= 0.001,
        support_phase=support_phase,
        zmp_phase=zmp_phase,
        reference_pose_in_world=np.stack((ref_x, ref_y, heading), axis=1),
        reference_curvature_1_m=curvature,
        command_raw=command_raw,
        command_applied=command_applied,
        state_in_moving_frame=state,
        rho=np.ones(n),
        push_force_in_world=push_force,
        events=events,
        footprints=footprints,
        parameters=parameters,
        fell=fell,
        fall_time_s=fall_time_s,
        fall_reason="synthetic" if fell else None,
        duration_s=float(time_s[-1]),
    )


@pytest.fixture(scope="session")
def synthetic_result() -> SimpleNamespace:
    """A 6 s synthetic walk: straight, then an arc of curvature 1/m, then a stop; no push."""
    return make_synthetic_result()


@pytest.fixture(scope="session")
def pushed_pair() -> tuple[SimpleNamespace, SimpleNamespace]:
    """The synthetic walk with a lateral push of 6 N for 0.1 s at 2.1 s (Δv 0.2 m/s), and the same walk unpushed."""
    pushed = make_synthetic_result(push=(2.1, 6.0, math.pi / 2, 0.1))
    return pushed, make_synthetic_result()


@pytest.fixture(scope="session")
def fallen_result() -> SimpleNamespace:
    """A short synthetic walk that is marked as fallen at its last sample."""
    return make_synthetic_result(duration_s=3.0, fell=True)


@pytest.fixture(scope="session")
def make_result():
    """The factory :func:`make_synthetic_result`, for tests that need a walk of their own."""
    return make_synthetic_result

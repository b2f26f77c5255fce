"""The comparison's figures of merit, computed the same way from either controller's log.

All take a :class:`~morphwalk.results.SimulationResult` (morphwalk's, or the placo walker's, which
logs the same channels) and the raw :class:`~morphwalk.commands.CommandSchedule`:

- ``mean_speed_error``, ``lateral_error_rms_m``: as :meth:`SimulationResult.metrics` (speed along the
  reference heading minus the applied command while walking; RMS of the cycle-averaged lateral offset
  from the reference path, after 2 s).
- ``response_time_s``: for each change of the commanded speed (by at least 0.02 m/s) or curvature (by at
  least 0.2 1/m, both speeds at least 0.05 m/s), the time from the change until the achieved,
  cycle-averaged value has covered 90 % of its own change (from its mean over the lateral period
  before the change to its mean over the last lateral period before the next change); the mean over
  the changes (``command_response_time_s``: the same measure of the rate-limited command itself, the
  score of an ideal follower). The cycle average is centred (the mean over one lateral period, two steps, around
  each time). The achieved curvature is the turn rate of the cycle-averaged COM velocity over its
  magnitude.
- ``stop_time_s``: from the first stop command after walking to the time from which the COM speed
  stays below 1 mm/s; ``stop_distance_m``: how far the COM moved meanwhile.
- ``max_zmp_outside_support_m``: the largest distance of the controller's desired ZMP (before the
  clamp onto the support region) outside the soles in contact.
- ``compute_us_per_step``: wall time of the whole simulated control loop per control step [µs]
  (controller, feet, dynamics and logging; measured, so it depends on the machine).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from morphwalk.commands import CommandSchedule
from morphwalk.results import SimulationResult
from morphwalk.support import convex_hull, nearest_point, sole_corners

#: Smallest command changes that count for the response time.
SPEED_CHANGE_M_S = 0.02
CURVATURE_CHANGE_1_M = 0.2
CURVATURE_MIN_SPEED_M_S = 0.05
#: The COM is at rest below this speed [m/s].
REST_SPEED_M_S = 1e-3


def centred_average(signal: np.ndarray, window: int) -> np.ndarray:
    """Centred moving average over ``window`` samples, same length (edges: the partial window)."""
    signal = np.asarray(signal, dtype=float)
    window = max(1, int(window))
    if len(signal) == 0:
        return signal.copy()
    csum = np.concatenate([[0.0], np.cumsum(signal)])
    n = len(signal)
    idx = np.arange(n)
    lo = np.clip(idx - window // 2, 0, n)
    hi = np.clip(idx - window // 2 + window, 0, n)
    return (csum[hi] - csum[lo]) / np.maximum(hi - lo, 1)


def achieved_speed_and_curvature(result: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    """Cycle-averaged speed along the path [m/s] and curvature of the mean COM velocity [1/m]."""
    dt = float(result.time_s[1] - result.time_s[0])
    window = round(result.parameters.controller.lateral_period_s / dt)
    speed = centred_average(result.speed_along_path(), window)
    vx = centred_average(result.com_velocity_in_world[:, 0], window)
    vy = centred_average(result.com_velocity_in_world[:, 1], window)
    heading = np.unwrap(np.arctan2(vy, vx))
    rate = np.gradient(heading, dt)
    magnitude = np.hypot(vx, vy)
    with np.errstate(divide="ignore", invalid="ignore"):
        curvature = np.where(magnitude > CURVATURE_MIN_SPEED_M_S / 2, rate / magnitude, np.nan)
    return speed, curvature


def command_changes(schedule: CommandSchedule, duration_s: float) -> list[tuple[str, float, float]]:
    """``(kind, t_change, t_next)`` for every counted change of commanded speed or curvature."""
    times, cmds = schedule.times_s, schedule.commands
    out = []
    for i in range(1, len(cmds)):
        t, prev, cur = times[i], cmds[i - 1], cmds[i]
        t_next = min(times[i + 1], duration_s) if i + 1 < len(times) else duration_s
        if not (prev.wants_to_walk and cur.wants_to_walk) or t_next <= t:
            continue
        if abs(cur.speed - prev.speed) >= SPEED_CHANGE_M_S:
            out.append(("speed", t, t_next))
        if abs(cur.curvature - prev.curvature) >= CURVATURE_CHANGE_1_M and \
                min(abs(cur.speed), abs(prev.speed)) >= CURVATURE_MIN_SPEED_M_S:
            out.append(("curvature", t, t_next))
    return out


def response_times(result: SimulationResult, schedule: CommandSchedule, *,
                   of_command: bool = False) -> list[tuple[str, float, float | None]]:
    """``(kind, t_change, response_s or None)`` per counted change (None: 90 % not reached in time).

    With ``of_command`` the same measure is applied to the rate-limited command itself (its speed and
    curvature, cycle-averaged the same way): the score of an ideal follower, the floor of the measure.
    """
    if result.n < 2:
        return []
    t = result.time_s
    dt = float(t[1] - t[0])
    half = 0.5 * result.parameters.controller.lateral_period_s
    if of_command:
        window = round(result.parameters.controller.lateral_period_s / dt)
        speed = centred_average(result.command_applied[:, 0], window)
        curvature = centred_average(result.reference_curvature_1_m, window)
    else:
        speed, curvature = achieved_speed_and_curvature(result)
    out: list[tuple[str, float, float | None]] = []
    for kind, tc, tn in command_changes(schedule, float(t[-1])):
        sig = speed if kind == "speed" else curvature
        i0 = round((tc - half - t[0]) / dt)
        i1 = round((tn - half - t[0]) / dt)
        ic = round((tc - t[0]) / dt)
        if i0 < 0 or i1 >= len(t) or i1 <= ic:
            continue
        a0, a1 = sig[i0], sig[i1]
        if not (math.isfinite(a0) and math.isfinite(a1)) or abs(a1 - a0) < 1e-9:
            continue
        progress = (sig[ic:i1 + 1] - a0) / (a1 - a0)
        hit = np.nonzero(progress >= 0.9)[0]
        out.append((kind, tc, float(hit[0] * dt) if len(hit) else None))
    return out


def stop_metrics(result: SimulationResult, schedule: CommandSchedule) -> tuple[float | None, float | None]:
    """``(stop_time_s, stop_distance_m)`` for the first stop command after walking (None: none, or no rest)."""
    t_stop = None
    walked = False
    for tc, cmd in zip(schedule.times_s, schedule.commands, strict=True):
        if cmd.wants_to_walk:
            walked = True
        elif walked:
            t_stop = tc
            break
    if t_stop is None or result.n < 2 or result.fell:
        return None, None
    t = result.time_s
    later = [tc for tc, cmd in zip(schedule.times_s, schedule.commands, strict=True)
             if tc > t_stop and cmd.wants_to_walk]
    t_end = later[0] if later else math.inf
    window = (t >= t_stop) & (t < t_end)
    if not np.any(window):
        return None, None
    idx = np.nonzero(window)[0]
    moving = np.hypot(*result.com_velocity_in_world[idx].T) >= REST_SPEED_M_S
    if moving[-1]:
        return None, None
    last_moving = np.nonzero(moving)[0]
    rest = idx[last_moving[-1] + 1] if len(last_moving) else idx[0]
    distance = float(np.hypot(*(result.com_position_in_world[rest] - result.com_position_in_world[idx[0]])))
    return float(t[rest] - t_stop), distance


def zmp_outside_support_m(result: SimulationResult, zmp: np.ndarray | None = None) -> np.ndarray:
    """Per sample, the distance [m] of the desired ZMP (or ``zmp``) outside the soles in contact."""
    r = result.parameters.robot
    zmp = result.zmp_desired_in_world if zmp is None else zmp
    out = np.zeros(result.n)
    key: Any = None
    poly: list[tuple[float, float]] = []
    for i in range(result.n):
        lc, rc = bool(result.left_contact[i]), bool(result.right_contact[i])
        lp, rp = tuple(result.left_foot_pose_in_world[i]), tuple(result.right_foot_pose_in_world[i])
        k = (lc and lp, rc and rp)
        if k != key:
            pts: list[tuple[float, float]] = []
            if lc:
                pts += sole_corners(*lp, r.sole_length_m, r.sole_width_m)
            if rc:
                pts += sole_corners(*rp, r.sole_length_m, r.sole_width_m)
            poly = convex_hull(pts)
            key = k
        if poly:
            out[i] = nearest_point(poly, float(zmp[i, 0]), float(zmp[i, 1]))[2]
    return out


def comparison_metrics(result: SimulationResult, schedule: CommandSchedule) -> dict[str, Any]:
    """The figures of merit of one controller's run (see the module docstring)."""
    base = result.metrics()
    responses = [r for _, _, r in response_times(result, schedule)]
    reached = [r for r in responses if r is not None]
    floor = [r for _, _, r in response_times(result, schedule, of_command=True) if r is not None]
    stop_time, stop_distance = stop_metrics(result, schedule)
    steps = round((result.simulated_s or result.duration_s) / result.parameters.simulation.dt_s)
    outside = zmp_outside_support_m(result)
    return {
        "fell": bool(result.fell),
        "fall_time_s": result.fall_time_s,
        "mean_speed_error": base["mean_speed_error"],
        "lateral_error_rms_m": base["lateral_error_rms_m"],
        "response_time_s": float(np.mean(reached)) if reached else None,
        "response_changes": len(responses),
        "response_not_reached": len(responses) - len(reached),
        "command_response_time_s": float(np.mean(floor)) if floor else None,
        "stop_time_s": stop_time,
        "stop_distance_m": stop_distance,
        "max_zmp_outside_support_m": float(outside.max()) if len(outside) else None,
        "compute_us_per_step": 1e6 * result.wall_time_s / steps if steps else None,
        "steps": base["steps"],
        "step_period_s": base["step_period_s"],
    }

"""A long walk around a closed course: the cycle-averaged lateral tracking error must not grow.

The course is a stadium (two straights joined by two half circles with curvature ramps), which is
closed exactly by symmetry; its curvature profile is repeated lap after lap into one long
:class:`~morphwalk.CurvatureProfilePath`. The robot walks it at 0.2 m/s. The short form (120 s) runs
by default; the 1 h form needs ``MORPHWALK_LONG=1``.
"""

from __future__ import annotations

import functools
import math
import os

import numpy as np
import pytest

from morphwalk import Command, CurvatureProfilePath, Parameters, SimulationResult, Simulator

LONG = os.environ.get("MORPHWALK_LONG") == "1"

SPEED_M_S = 0.2
STRAIGHT_M = 2.0
RADIUS_M = 0.5
RAMP_M = 0.1
LOG_EVERY = 10


def stadium_lap() -> tuple[list[float], list[float]]:
    """Curvature profile of one lap: straight, left half circle, straight, left half circle.

    Returns:
        ``(arc_length_m, curvature_1_m)`` of one lap, starting and ending on a straight at κ = 0.
        Each turn, ramps included, turns the heading by exactly π, so the lap is closed.
    """
    k = 1.0 / RADIUS_M
    half_turn = math.pi * RADIUS_M            # arc length of a π turn at constant κ (ramps keep ∫κ = π)
    s: list[float] = [0.0]
    kap: list[float] = [0.0]
    pos = 0.0
    for _ in range(2):
        pos += STRAIGHT_M / 2
        s += [pos, pos + 2 * RAMP_M, pos + half_turn, pos + half_turn + 2 * RAMP_M]
        kap += [0.0, k, k, 0.0]
        pos += half_turn + 2 * RAMP_M + STRAIGHT_M / 2
        s.append(pos)
        kap.append(0.0)
    return s, kap


def lap_length_m() -> float:
    """Length of one lap [m]."""
    return stadium_lap()[0][-1]


def closed_course(laps: int) -> CurvatureProfilePath:
    """``laps`` stadium laps as one curvature-profile path."""
    lap_s, lap_k = stadium_lap()
    length = lap_s[-1]
    s: list[float] = [0.0]
    kap: list[float] = [0.0]
    for i in range(laps):
        s += [i * length + x for x in lap_s[1:]]
        kap += lap_k[1:]
    return CurvatureProfilePath(s, kap, resolution_m=0.02)


def walk(duration_s: float) -> SimulationResult:
    """Walk the course at 0.2 m/s for ``duration_s`` seconds (one log sample every 10 steps)."""
    laps = math.ceil((SPEED_M_S * duration_s + 2.0) / lap_length_m())
    params = Parameters().with_overrides({"simulation.log_every": LOG_EVERY})
    return Simulator(params, Command(speed=SPEED_M_S), path=closed_course(laps)).run(duration_s, log=True)


def lateral_drift(result: SimulationResult, settle_s: float = 5.0) -> dict[str, float]:
    """Growth figures of the cycle-averaged lateral error −Δw after ``settle_s`` seconds.

    Returns:
        ``rms_first_m`` / ``rms_last_m``: RMS over the first and the last 10 % of the averaged signal [m];
        ``trend_m_per_h``: slope of a linear fit [m/h]; ``rms_m``: RMS over everything [m];
        ``max_abs_m``: largest absolute value [m].
    """
    keep = result.time_s >= settle_s
    avg = result.cycle_average(result.lateral_offset_m()[keep])
    t = result.time_s[keep][: len(avg)]
    tenth = max(1, len(avg) // 10)
    slope = float(np.polyfit(t, avg, 1)[0])
    return {"rms_first_m": float(np.sqrt(np.mean(avg[:tenth] ** 2))),
            "rms_last_m": float(np.sqrt(np.mean(avg[-tenth:] ** 2))),
            "trend_m_per_h": slope * 3600.0,
            "rms_m": float(np.sqrt(np.mean(avg ** 2))),
            "max_abs_m": float(np.max(np.abs(avg)))}


def check_no_growth(result: SimulationResult, duration_s: float) -> dict[str, float]:
    """Assert the walk finished on the course and its lateral error did not grow; return the figures."""
    assert not result.fell, result.fall_reason
    assert result.simulated_s == pytest.approx(duration_s)
    m = result.metrics(settle_s=5.0)
    assert m["mean_speed_m_s"] == pytest.approx(SPEED_M_S, abs=0.01)
    assert m["distance_m"] == pytest.approx(SPEED_M_S * duration_s, rel=0.05)
    d = lateral_drift(result)
    assert d["max_abs_m"] < 0.02
    # no growth: the last 10 % not worse than the first 10 % (with a floor for tiny values)
    assert d["rms_last_m"] <= 1.5 * d["rms_first_m"] + 1e-3
    # linear trend ≈ 0: less than 2 mm over the whole run
    assert abs(d["trend_m_per_h"]) * duration_s / 3600.0 < 2e-3
    return d


@functools.cache
def short_walk() -> SimulationResult:
    """The default-run form: 120 s (about 3 laps)."""
    return walk(120.0)


def test_course_is_closed() -> None:
    """One lap ends where it started, heading the same way (so the laps join into a loop)."""
    path = closed_course(1)
    x0, y0, h0 = path.start_pose
    x1, y1, h1, _ = path.pose_at(lap_length_m())
    assert math.hypot(x1 - x0, y1 - y0) < 1e-3
    assert math.remainder(h1 - h0, 2 * math.pi) == pytest.approx(0.0, abs=1e-6)


def test_short_walk_lateral_error_does_not_grow() -> None:
    """120 s at 0.2 m/s around the course: RMS of the last 10 % ≈ the first 10 %, trend ≈ 0."""
    check_no_growth(short_walk(), 120.0)


def test_short_walk_keeps_memory_small() -> None:
    """``log_every = 10`` keeps one sample per 10 ms."""
    r = short_walk()
    assert r.n == pytest.approx(120.0 / (LOG_EVERY * r.parameters.simulation.dt_s), abs=2)


@pytest.mark.long
@pytest.mark.skipif(not LONG, reason="1 h walk on a closed course: set MORPHWALK_LONG=1")
def test_one_hour_walk_lateral_error_does_not_grow() -> None:
    """3600 s (720 m, about 100 laps): the lateral tracking error stays bounded and does not drift."""
    d = check_no_growth(walk(3600.0), 3600.0)
    print(d)

"""The lateral limit cycle (8) with the ZMP unconstrained (ρ = 1, no support limits)."""

import math

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.control import desired_zmp
from morphwalk.dynamics import lipm_advance, lipm_step_coefficients

CTRL = mw.ControllerParameters()
AMPLITUDE = CTRL.dbar_m / (CTRL.q_w + 1)                  # d̄/(q_w+1) = 0.02 m
PERIOD = 2 * math.pi / (CTRL.zeta * math.sqrt(CTRL.q_w))  # 0.835 s


def _amplitude_and_period(t, y):
    up = np.where((y[:-1] < 0) & (y[1:] >= 0))[0]
    crossings = t[up] - y[up] * (t[up + 1] - t[up]) / (y[up + 1] - y[up])
    return float(np.max(np.abs(y))), float(np.mean(np.diff(crossings)))


def _closed_loop(delta_w0, v_w0, kappa=0.0, seconds=12.0, dt=0.001):
    """Integrate the lateral loop with the pure functions: LIPM along w with the ZMP of (29)."""
    step = lipm_step_coefficients(CTRL.zeta, dt)
    y, vy = -delta_w0, v_w0                  # COM lateral position relative to a straight path at 0
    ts, ys = [], []
    for i in range(int(seconds / dt)):
        _, w_z = desired_zmp(0.0, -y, 0.0, vy, v_ref=0.0, kappa=kappa, zeta=CTRL.zeta, q_u=CTRL.q_u,
                             q_w=CTRL.q_w, k=CTRL.k, dbar=CTRL.dbar_m, rho=1.0)
        y, vy = lipm_advance(y, vy, y + w_z, 0.0, step)
        ts.append(i * dt)
        ys.append(y)
    return np.array(ts), np.array(ys)


@pytest.mark.parametrize("initial", [(0.001, 0.0), (0.0, 0.3), (0.05, -0.1), (-0.03, 0.0), (0.02, 0.0)])
def test_cycle_amplitude_and_period_from_several_initial_states(initial):
    """Amplitude within 1 % of d̄/(q_w+1), period within 1 % of 2π/(ζ√q_w), inside and outside starts."""
    t, y = _closed_loop(*initial)
    tail = t > 6.0
    amp, period = _amplitude_and_period(t[tail], y[tail])
    assert amp == pytest.approx(AMPLITUDE, rel=0.01)
    assert period == pytest.approx(PERIOD, rel=0.01)


def test_energy_radius_converges_to_the_cycle():
    """d of (26) tends to d̄/(q_w+1) (the circle (8) in the phase plane)."""
    t, y = _closed_loop(0.0, 0.3)
    v = np.gradient(y, t)
    d = np.sqrt(y ** 2 + v ** 2 / (CTRL.zeta ** 2 * CTRL.q_w))
    assert np.allclose(d[t > 8.0], AMPLITUDE, rtol=0.01)


def test_simulator_with_unconstrained_zmp_shows_the_cycle():
    """The full simulator, ZMP unclamped, stepping in place: Δw swings at d̄/(q_w+1), period 2π/(ζ√q_w)."""
    params = mw.Parameters(simulation=mw.SimulationParameters(constrain_zmp=False))
    r = mw.simulate(12.0, mw.Command(step=True), parameters=params)
    tail = r.time_s > 6.0
    amp, period = _amplitude_and_period(r.time_s[tail], r.state_in_moving_frame[tail, 1])
    assert amp == pytest.approx(AMPLITUDE, rel=0.01)
    assert period == pytest.approx(PERIOD, rel=0.01)


def test_cycle_radius_for_partial_rho():
    """For e^-k < ρ < 1 the radius is d̄/(q_w+1)·sqrt(1 + ln ρ / k) (docs/spec-notes.md §3)."""
    rho = 0.6
    dt = 0.001
    step = lipm_step_coefficients(CTRL.zeta, dt)
    y, vy = 0.001, 0.0
    ys = []
    for _ in range(15000):
        _, w_z = desired_zmp(0.0, -y, 0.0, vy, v_ref=0.0, kappa=0.0, zeta=CTRL.zeta, q_u=CTRL.q_u, q_w=CTRL.q_w,
                             k=CTRL.k, dbar=CTRL.dbar_m, rho=rho)
        y, vy = lipm_advance(y, vy, y + w_z, 0.0, step)
        ys.append(y)
    expected = AMPLITUDE * math.sqrt(1 + math.log(rho) / CTRL.k)
    assert max(abs(v) for v in ys[-3000:]) == pytest.approx(expected, rel=0.01)

"""The COM controller equations (26)(28)(29)(22) and the regulator ZMP (37)(38)."""

import math

import numpy as np
import pytest

from morphwalk.control import desired_zmp, lateral_energy, morphing_gain, regulator_zmp
from morphwalk.errors import GeometryError

GAINS = {"zeta": 6.14, "q_u": 0.5, "q_w": 1.5, "k": 1.0, "dbar": 0.05}


def test_regulator_worked_check_of_spec():
    """spec-notes §3 worked check: ζ = 1, κ = 1, q = 1, state (0.2, -0.2, 0.2, -0.2) gives SP = (0.14, -0.25)."""
    u_sp, w_sp = regulator_zmp(0.2, -0.2, 0.2, -0.2, kappa=1.0, zeta=1.0, q_u=1.0, q_w=1.0)
    assert u_sp == pytest.approx(0.14, abs=1e-12)
    assert w_sp == pytest.approx(-0.25, abs=1e-12)


def test_desired_zmp_by_hand_on_a_curve():
    """Eqs. (28)(29) evaluated term by term for one state (ρ = 0.5, κ = 2)."""
    du, dw, vu, vw = 0.03, -0.01, 0.2, 0.05
    zeta, q_u, q_w, k, dbar, rho, kappa, vref = 6.0, 0.5, 1.5, 1.0, 0.05, 0.5, 2.0, 0.25
    ratio = 1 + kappa * dw                                         # 0.98
    d = math.sqrt(dw ** 2 + vw ** 2 / (zeta ** 2 * q_w))
    gamma = 1 - rho * math.exp(k * (1 - (q_w + 1) ** 2 * d ** 2 / dbar ** 2))
    u_expected = -q_u * ratio * du + (q_u + 1) / zeta * (vu - ratio * vref) + 2 * kappa * vu * vw / (zeta ** 2 * ratio)
    w_expected = -q_w * dw + (q_w + 1) / zeta * gamma * vw - kappa * vu ** 2 / (zeta ** 2 * ratio)
    u_z, w_z = desired_zmp(du, dw, vu, vw, v_ref=vref, kappa=kappa, zeta=zeta, q_u=q_u, q_w=q_w, k=k, dbar=dbar,
                           rho=rho)
    assert u_z == pytest.approx(u_expected, abs=1e-15)
    assert w_z == pytest.approx(w_expected, abs=1e-15)


def test_straight_limit_is_the_inertial_controller():
    """κ = 0 gives eqs. (30)(31) = (4)(5)."""
    du, dw, vu, vw, vref = 0.02, 0.01, 0.1, -0.05, 0.15
    u_z, w_z = desired_zmp(du, dw, vu, vw, v_ref=vref, kappa=0.0, rho=1.0, **GAINS)
    d = lateral_energy(dw, vw, zeta=GAINS["zeta"], q_w=GAINS["q_w"])
    gamma = morphing_gain(d, q_w=1.5, k=1.0, dbar=0.05, rho=1.0)
    assert u_z == pytest.approx(-0.5 * du + 1.5 / 6.14 * (vu - vref), abs=1e-15)
    assert w_z == pytest.approx(-1.5 * dw + 2.5 / 6.14 * gamma * vw, abs=1e-15)


@pytest.mark.parametrize("state", [(0.01, 0.02, 0.2, 0.1), (-0.03, -0.01, -0.1, 0.05), (0.0, 0.0, 0.3, 0.0)])
def test_kappa_to_zero_is_continuous(state):
    """κ = 1e-9 agrees with κ = 0 to 1e-9 (no 1/κ anywhere)."""
    a = desired_zmp(*state, v_ref=0.2, kappa=0.0, rho=1.0, **GAINS)
    b = desired_zmp(*state, v_ref=0.2, kappa=1e-9, rho=1.0, **GAINS)
    assert np.allclose(a, b, atol=1e-9, rtol=0)
    c = regulator_zmp(*state, kappa=0.0, zeta=6.14, q_u=0.5, q_w=1.5)
    e = regulator_zmp(*state, kappa=1e-9, zeta=6.14, q_u=0.5, q_w=1.5)
    assert np.allclose(c, e, atol=1e-9, rtol=0)


@pytest.mark.parametrize("kappa", [0.0, 0.7, 3.0])
def test_mirror_symmetry(kappa):
    """κ → −κ, w → −w (Δw, v_w) mirrors the desired and regulator ZMPs: u_Z same, w_Z negated."""
    du, dw, vu, vw = 0.01, 0.015, 0.2, -0.07
    u1, w1 = desired_zmp(du, dw, vu, vw, v_ref=0.2, kappa=kappa, rho=1.0, **GAINS)
    u2, w2 = desired_zmp(du, -dw, vu, -vw, v_ref=0.2, kappa=-kappa, rho=1.0, **GAINS)
    assert u2 == pytest.approx(u1, abs=1e-15)
    assert w2 == pytest.approx(-w1, abs=1e-15)
    s1 = regulator_zmp(du, dw, vu, vw, kappa=kappa, zeta=6.14, q_u=0.5, q_w=1.5)
    s2 = regulator_zmp(du, -dw, vu, -vw, kappa=-kappa, zeta=6.14, q_u=0.5, q_w=1.5)
    assert s2[0] == pytest.approx(s1[0], abs=1e-15)
    assert s2[1] == pytest.approx(-s1[1], abs=1e-15)


def test_regulator_is_desired_zmp_at_rest_command():
    """(37)(38) equal (28)(29) with ρ = 0 and v_u^d = 0."""
    rng = np.random.default_rng(3)
    for _ in range(50):
        du, dw, vu, vw = rng.uniform(-0.05, 0.05, 4)
        kappa = rng.uniform(-3, 3)
        a = desired_zmp(du, dw, vu, vw, v_ref=0.0, kappa=kappa, rho=0.0, **GAINS)
        b = regulator_zmp(du, dw, vu, vw, kappa=kappa, zeta=6.14, q_u=0.5, q_w=1.5)
        assert np.allclose(a, b, atol=1e-15)


def test_gamma_sign_inside_and_outside_the_cycle():
    """γ = 0 on the cycle d = d̄/(q_w+1) at ρ = 1, negative inside, positive outside."""
    on = 0.05 / 2.5
    assert morphing_gain(on, q_w=1.5, k=1.0, dbar=0.05, rho=1.0) == pytest.approx(0.0, abs=1e-15)
    assert morphing_gain(0.5 * on, q_w=1.5, k=1.0, dbar=0.05, rho=1.0) < 0
    assert morphing_gain(2.0 * on, q_w=1.5, k=1.0, dbar=0.05, rho=1.0) > 0
    assert morphing_gain(on, q_w=1.5, k=1.0, dbar=0.05, rho=0.0) == 1.0


def test_arrays_are_elementwise():
    """Arrays in, arrays out, equal to the scalar results element by element."""
    rng = np.random.default_rng(0)
    states = rng.uniform(-0.05, 0.05, (4, 20))
    kappas = rng.uniform(-2, 2, 20)
    uz, wz = desired_zmp(*states, v_ref=0.1, kappa=kappas, rho=1.0, **GAINS)
    us, ws = regulator_zmp(*states, kappa=kappas, zeta=6.14, q_u=0.5, q_w=1.5)
    for j in range(20):
        s = [float(x) for x in states[:, j]]
        assert (uz[j], wz[j]) == pytest.approx(desired_zmp(*s, v_ref=0.1, kappa=float(kappas[j]), rho=1.0, **GAINS))
        assert (us[j], ws[j]) == pytest.approx(regulator_zmp(*s, kappa=float(kappas[j]), zeta=6.14, q_u=0.5,
                                                              q_w=1.5))


def test_centre_of_the_arc_is_refused():
    """1 + κΔw <= 0 (the COM at or past the arc centre) raises a clear GeometryError."""
    with pytest.raises(GeometryError, match=r"1 \+ κΔw must be > 0"):
        desired_zmp(0.0, -0.5, 0.1, 0.0, v_ref=0.1, kappa=2.0, rho=1.0, **GAINS)
    with pytest.raises(GeometryError):
        regulator_zmp(0.0, np.array([0.0, -1.0]), 0.1, 0.0, kappa=1.0, zeta=6.0, q_u=0.5, q_w=1.5)

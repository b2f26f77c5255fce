"""Foot equations: ZMP phase point (32), phase (33)–(35), lift height (36), landing (39)–(42)."""

import math

import numpy as np
import pytest

from morphwalk.feet import landing_target, lift_height, swing_fraction, zmp_phase, zmp_phase_point
from morphwalk.feet.phase import inner_edge_offset

ZETA, Q_W, DBAR = 6.14, 1.5, 0.05


def test_landing_worked_check_of_spec():
    """docs/spec-notes.md §4.2: κ = 1, l = 1, Δw = 2√3, SP = (2, 1): left lands at (0.25, 1 + 1.75√3), right on SP."""
    left = landing_target("left", 2.0, 1.0, 2 * math.sqrt(3), kappa=1.0, foot_distance=1.0)
    right = landing_target("right", 2.0, 1.0, 2 * math.sqrt(3), kappa=1.0, foot_distance=1.0)
    assert left == pytest.approx((0.25, 1 + 1.75 * math.sqrt(3)), abs=1e-14)
    assert right == pytest.approx((2.0, 1.0), abs=1e-15)


def test_landing_on_a_straight_path_goes_to_the_tracks():
    """κ = 0: SP inside the band → the foot lands on its track ±l/2 at SP's u; SP beyond → on SP."""
    assert landing_target("left", 0.05, 0.01, 0.0, kappa=0.0, foot_distance=0.1) == pytest.approx((0.05, 0.05))
    assert landing_target("right", 0.05, 0.01, 0.0, kappa=0.0, foot_distance=0.1) == pytest.approx((0.05, -0.05))
    assert landing_target("left", 0.05, 0.08, 0.0, kappa=0.0, foot_distance=0.1) == pytest.approx((0.05, 0.08))
    assert landing_target("right", 0.05, -0.2, 0.0, kappa=0.0, foot_distance=0.1) == pytest.approx((0.05, -0.2))


def test_landing_mirror_and_kappa_limit():
    rng = np.random.default_rng(5)
    for _ in range(100):
        u, w, dw = rng.uniform(-0.1, 0.1, 3)
        kappa = rng.uniform(-3, 3)
        lu, lw = landing_target("left", u, w, dw, kappa=kappa, foot_distance=0.1)
        ru, rw = landing_target("right", u, -w, -dw, kappa=-kappa, foot_distance=0.1)
        assert (ru, rw) == pytest.approx((lu, -lw), abs=1e-15)
        a = landing_target("left", u, w, dw, kappa=0.0, foot_distance=0.1)
        b = landing_target("left", u, w, dw, kappa=1e-9, foot_distance=0.1)
        assert np.allclose(a, b, atol=1e-9, rtol=0)


def test_landing_arrays_and_bad_side():
    u = np.array([0.0, 0.05])
    out = landing_target("left", u, np.zeros(2), np.zeros(2), kappa=np.array([0.0, 1.0]), foot_distance=0.1)
    assert out[0].shape == (2,)
    with pytest.raises(ValueError, match="side must be 'left' or 'right'"):
        landing_target("middle", 0.0, 0.0, 0.0, kappa=0.0, foot_distance=0.1)


def test_phase_point_on_the_limit_cycle_is_a_circle_of_radius_dbar():
    """On the straight cycle (Δw = A cos ωt, ZMP = −q_w Δw), |c_Z| = d̄ and c_Z turns counter-clockwise."""
    omega = ZETA * math.sqrt(Q_W)
    amp = DBAR / (Q_W + 1)
    angles = []
    for t in np.linspace(0, 2 * math.pi / omega, 50):
        dw = amp * math.cos(omega * t)
        vw = amp * omega * math.sin(omega * t)                # v_w = −d(Δw)/dt
        c = zmp_phase_point(-Q_W * dw, dw, vw, zeta=ZETA, q_w=Q_W)
        assert abs(c) == pytest.approx(DBAR, rel=1e-12)
        angles.append(math.atan2(c.imag, c.real))
    steps = np.diff(np.unwrap(angles))
    assert np.all(steps > 0)


def test_phase_runs_from_entry_to_exit():
    """Left sole with inner edge a: φ = 0 at c̄_0, ½ at the outermost point, 1 at c̄_1; right mirrored."""
    a, r = 0.014, DBAR
    h = math.sqrt(r * r - a * a)
    assert zmp_phase(complex(a, -h), a, "left") == pytest.approx(0.0, abs=1e-12)
    assert zmp_phase(complex(r, 0.0), a, "left") == pytest.approx(0.5, abs=1e-12)
    assert zmp_phase(complex(a, h), a, "left") == pytest.approx(1.0, abs=1e-12)
    assert zmp_phase(complex(-a, h), -a, "right") == pytest.approx(0.0, abs=1e-12)
    assert zmp_phase(complex(-r, 0.0), -a, "right") == pytest.approx(0.5, abs=1e-12)
    assert zmp_phase(complex(-a, -h), -a, "right") == pytest.approx(1.0, abs=1e-12)
    # monotone along the arc
    thetas = np.linspace(-math.atan2(h, a), math.atan2(h, a), 30)
    phis = [zmp_phase(r * complex(math.cos(t), math.sin(t)), a, "left") for t in thetas]
    assert np.all(np.diff(phis) > 0)
    # outside the sole: before entry 0, after exit 1; too small a circle: undefined
    assert zmp_phase(complex(0.0, -0.03), a, "left") == 0.0
    assert zmp_phase(complex(0.0, 0.03), a, "left") == 1.0
    assert math.isnan(zmp_phase(complex(0.005, 0.005), a, "left"))


def test_phase_arrays_match_scalars():
    rng = np.random.default_rng(2)
    c = rng.uniform(-0.06, 0.06, 200) + 1j * rng.uniform(-0.06, 0.06, 200)
    for side, a in (("left", 0.014), ("right", -0.014)):
        arr = zmp_phase(c, np.full(200, a), side)
        ref = np.array([zmp_phase(complex(x), a, side) for x in c])
        assert np.allclose(arr, ref, equal_nan=True, atol=1e-12)


def test_lift_height_profile():
    """Eq. (36): zero at φ = 0 and 1, h_max at φ = ½ on the cycle, capped after a push."""
    assert lift_height(0.0, DBAR, max_height=0.02, dbar=DBAR) == pytest.approx(0.0)
    assert lift_height(0.5, DBAR, max_height=0.02, dbar=DBAR) == pytest.approx(0.02)
    assert lift_height(1.0, DBAR, max_height=0.02, dbar=DBAR) == pytest.approx(0.0, abs=1e-15)
    assert lift_height(0.25, 0.5 * DBAR, max_height=0.02, dbar=DBAR) == pytest.approx(0.005)
    assert lift_height(0.5, 3 * DBAR, max_height=0.02, dbar=DBAR) == 0.02
    assert swing_fraction(0.0) == 0.0 and swing_fraction(1.0) == pytest.approx(1.0)


def test_inner_edge_of_a_rotated_sole():
    """Inner edge of a left sole at w = 0.05 turned by 0.2 rad, read at u = 0.02."""
    w_in_expected = 0.05 - 0.036 / math.cos(0.2) + 0.02 * math.tan(0.2)
    a = inner_edge_offset("left", 0.0, 0.05, 0.2, 0.072, 0.02, 0.0)
    assert a == pytest.approx(w_in_expected, abs=1e-12)
    assert inner_edge_offset("right", 0.0, -0.05, 0.0, 0.072, 0.0, 0.01) == pytest.approx(-0.014 - 0.01)

"""Moving frame ΣM and the appendix arc formulas (46)–(51)."""

import math

import numpy as np
import pytest

from morphwalk.geometry import (
    arc_angle_and_offset,
    arc_length_at_angle,
    moving_frame_state,
    moving_to_world,
    project_onto_path,
    world_to_moving,
)


def test_worked_check_angle_and_offset():
    """docs/spec-notes.md §4.2: κ = 1, Δw = 2√3, SP = (2, 1): φ_SP = π/6, Δw_SP = 3."""
    phi, dw = arc_angle_and_offset(2.0, 1.0, 2 * math.sqrt(3), 1.0)
    assert phi == pytest.approx(math.pi / 6, abs=1e-15)
    assert dw == pytest.approx(3.0, abs=1e-14)


def test_offset_is_radial_distance_difference():
    """Δw_P = ρ_P − r_d: the distance of P from the centre minus the path radius (κ > 0 and κ < 0)."""
    rng = np.random.default_rng(1)
    for _ in range(200):
        kappa = rng.choice([-1, 1]) * rng.uniform(0.2, 5)
        dw = rng.uniform(-0.1, 0.1)
        u, w = rng.uniform(-0.15, 0.15, 2)
        centre_w = (1 + kappa * dw) / kappa            # centre of the arc in ΣM (on the w axis)
        rho_p = math.hypot(u, w - centre_w)
        _phi, dw_p = arc_angle_and_offset(u, w, dw, kappa)
        assert dw_p == pytest.approx(math.copysign(1, kappa) * (rho_p - abs(1 / kappa)), abs=1e-12)
        ud, wd, _ = project_onto_path(u, w, dw, kappa)
        assert math.hypot(ud, wd - centre_w) == pytest.approx(abs(1 / kappa), abs=1e-12)


def test_straight_path_is_exact():
    """κ = 0: φ_P = 0, Δw_P = Δw − W, and the projection keeps u."""
    phi, dw = arc_angle_and_offset(0.3, 0.1, 0.05, 0.0)
    assert phi == 0.0 and dw == pytest.approx(-0.05)
    assert project_onto_path(0.3, 0.1, 0.05, 0.0)[:2] == pytest.approx((0.3, 0.05))
    assert arc_length_at_angle(0.0, 0.3, 0.0) == 0.3


def test_state_on_an_arc():
    """COM 0.1 m outside a left arc of radius 1 (so the path is on its left), 30° before the reference."""
    kappa = 1.0
    # path: circle of radius 1 about (0, 1); referential point at angle 0 (origin, heading 0)
    theta = -math.pi / 6
    r = 1.1
    com = (r * math.sin(theta), 1 - r * math.cos(theta))
    vel = (0.2 * math.cos(theta), 0.2 * math.sin(theta))            # tangent speed 0.2
    st = moving_frame_state(*com, *vel, 0.0, 0.0, 0.0, kappa)
    assert st.delta_w == pytest.approx(0.1, abs=1e-14)              # Δw = r − r_d: path 0.1 m to the left
    assert st.radius_ratio == pytest.approx(1.1, abs=1e-14)
    assert st.delta_u == pytest.approx(math.pi / 6, abs=1e-14)      # arc length on the path (radius 1)
    assert st.v_u == pytest.approx(0.2, abs=1e-14) and st.v_w == pytest.approx(0.0, abs=1e-14)
    assert st.frame_heading == pytest.approx(theta, abs=1e-14)


def test_state_kappa_to_zero():
    """κ = 1e-9 agrees with κ = 0 to 1e-9."""
    a = moving_frame_state(0.3, -0.02, 0.2, 0.01, 0.5, 0.01, 0.1, 0.0)
    b = moving_frame_state(0.3, -0.02, 0.2, 0.01, 0.5, 0.01, 0.1, 1e-9)
    assert np.allclose(a, b, atol=1e-9, rtol=0)


def test_frame_round_trip():
    x, y = moving_to_world(0.1, -0.2, 1.0, 2.0, 0.7)
    assert world_to_moving(x, y, 1.0, 2.0, 0.7) == pytest.approx((0.1, -0.2), abs=1e-15)

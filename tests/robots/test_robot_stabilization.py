"""The pure pieces of the robot loop: centre of pressure, ZMP distribution, ankle admittance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from morphwalk.errors import ParameterError
from morphwalk.robots.sensing import centre_of_pressure
from morphwalk.robots.stabilization import AnkleAdmittance, AnkleAdmittanceGains, cop_error_in_foot, distribute_zmp


def test_centre_of_pressure_is_the_force_weighted_mean() -> None:
    forces = np.array([1.0, 3.0])
    points = np.array([[0.0, 0.0], [0.1, 0.2]])
    assert centre_of_pressure(forces, points) == pytest.approx((0.075, 0.15))
    assert all(math.isnan(v) for v in centre_of_pressure(np.zeros(2), points))


def test_zmp_in_single_support_is_the_foot_cop() -> None:
    alpha, left, right = distribute_zmp((0.01, 0.05), (0.0, 0.05), (0.0, -0.05), True, False)
    assert alpha == 1.0 and left == (0.01, 0.05)
    alpha, _, right = distribute_zmp((0.01, -0.04), (0.0, 0.05), (0.0, -0.05), False, True)
    assert alpha == 0.0 and right == (0.01, -0.04)


def test_zmp_in_double_support_splits_along_the_feet() -> None:
    # a quarter of the way from the right sole centre to the left one, 1 cm ahead: α = 1/4
    alpha, left, right = distribute_zmp((0.01, -0.025), (0.0, 0.05), (0.0, -0.05), True, True)
    assert alpha == pytest.approx(0.25)
    assert left == pytest.approx((0.01, 0.05)) and right == pytest.approx((0.01, -0.05))
    # weighted mean of the two centres of pressure is the ZMP
    zmp = alpha * np.array(left) + (1 - alpha) * np.array(right)
    assert zmp == pytest.approx((0.01, -0.025))
    # beyond a foot: all the weight on it
    assert distribute_zmp((0.0, 0.09), (0.0, 0.05), (0.0, -0.05), True, True)[0] == 1.0


def test_cop_error_is_in_the_foot_frame() -> None:
    ex, ey = cop_error_in_foot((0.0, 0.01), (0.0, 0.0), math.pi / 2)   # 1 cm to +y with the foot facing +y
    assert ex == pytest.approx(0.01) and ey == pytest.approx(0.0, abs=1e-12)


def test_admittance_pitches_the_toes_down_to_move_the_cop_forward() -> None:
    gains = AnkleAdmittanceGains(response_s=0.05, leak_s=1.0, max_offset_rad=0.1)
    adm = AnkleAdmittance(gains, ankle_kp=20.0, dt=0.001)
    # desired CoP 1 cm ahead and 1 cm to the left of the measured one, 30 N on the foot
    pitch, roll = adm.update(0, 30.0, (0.01, 0.01))
    rate = 1.0 / (20.0 * 0.05)                       # 1 / D, D = kp · response_s
    assert pitch == pytest.approx(0.001 * rate * 30.0 * 0.01 * (1 - 0.001), rel=1e-9)
    assert roll == pytest.approx(-pitch)             # lower the +y edge (negative roll) to move the CoP left
    for _ in range(5000):
        pitch, roll = adm.update(0, 30.0, (0.01, 0.01))
    assert pitch == pytest.approx(0.1) and roll == pytest.approx(-0.1)   # clipped
    for _ in range(5000):                            # unloaded: the offsets leak away (1 s time constant)
        pitch, roll = adm.update(0, 0.0, None)
    assert abs(pitch) < 0.1 * math.exp(-4.0) and abs(roll) < 0.1 * math.exp(-4.0)
    assert adm.pitch_rad[1] == 0.0 and adm.roll_rad[1] == 0.0


def test_admittance_gains_are_validated() -> None:
    with pytest.raises(ParameterError, match=r"ankle\.leak_s"):
        AnkleAdmittanceGains(leak_s=0.0)
    assert AnkleAdmittance(AnkleAdmittanceGains(), 20.0, 0.001).update(0, 30.0, (0.01, 0.0)) == (0.0, 0.0)  # off


def test_push_force_averages_over_the_period() -> None:
    from morphwalk.body.physics import push_force

    windows = [(1.0, 1.1, 10.0, -5.0)]
    assert push_force(windows, 0.5, 0.001) == (0.0, 0.0)
    assert push_force(windows, 1.05, 0.001) == pytest.approx((10.0, -5.0))
    assert push_force(windows, 0.9995, 0.001) == pytest.approx((5.0, -2.5))      # half the period overlaps


def test_fall_reasons() -> None:
    from morphwalk.body.physics import fall_reason

    kw = {"min_height_m": 0.15, "max_tilt_rad": math.radians(30.0)}
    assert fall_reason(0.2, 1.0, **kw) is None
    assert "dropped to 0.100 m" in fall_reason(0.1, 1.0, **kw)
    assert "tilted 31.0 deg" in fall_reason(0.2, math.cos(math.radians(31.0)), **kw)
    assert fall_reason(math.nan, 1.0, **kw) == "the physics diverged"

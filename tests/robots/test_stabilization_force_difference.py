"""The ZMP split by the soles and the foot force difference control (Kajita et al. 2010)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from robot_files import HUMANOID_FILE

from morphwalk.errors import ParameterError
from morphwalk.robots.stabilization import (
    ForceDifferenceControl,
    ForceDifferenceGains,
    distribute_zmp,
    distribute_zmp_over_soles,
    leg_vertical_stiffness,
    nearest_point_on_sole,
)

# two parallel soles 0.12 m x 0.08 m, centres 0.1 m apart along y: the gap between them is 0.02 m wide
LEFT, RIGHT = (0.0, 0.05, 0.0), (0.0, -0.05, 0.0)
LENGTH, WIDTH = 0.12, 0.08


def test_nearest_point_on_a_sole() -> None:
    assert nearest_point_on_sole((0.01, 0.02), (0.0, 0.0), 0.3, LENGTH, WIDTH) == (0.01, 0.02)   # inside
    assert nearest_point_on_sole((0.1, 0.0), (0.0, 0.0), 0.0, LENGTH, WIDTH) == pytest.approx((0.06, 0.0))
    # a sole facing +y: its length lies along y, the point 0.1 m to +x is 0.04 m beyond its side
    assert nearest_point_on_sole((0.1, 0.0), (0.0, 0.0), math.pi / 2, LENGTH, WIDTH) == pytest.approx((0.04, 0.0))
    assert nearest_point_on_sole((0.1, 0.1), (0.0, 0.0), 0.0, LENGTH, WIDTH) == pytest.approx((0.06, 0.04))


def test_a_zmp_inside_a_sole_is_carried_by_that_sole_alone() -> None:
    zmp = (0.01, 0.02)                                  # inside the left sole (it spans y in [0.01, 0.09])
    alpha, left, right = distribute_zmp_over_soles(zmp, LEFT, RIGHT, LENGTH, WIDTH, True, True)
    assert alpha == 1.0 and left == pytest.approx(zmp)
    # the split along the centres would still give the right foot 30 % of the weight
    assert distribute_zmp(zmp, LEFT[:2], RIGHT[:2], True, True)[0] == pytest.approx(0.7)
    alpha, _, right = distribute_zmp_over_soles((0.0, -0.011), LEFT, RIGHT, LENGTH, WIDTH, True, True)
    assert alpha == 0.0 and right == pytest.approx((0.0, -0.011))


@pytest.mark.parametrize("y", [-0.009, -0.005, 0.0, 0.004, 0.0099])
def test_between_the_soles_the_load_moves_across_the_gap(y: float) -> None:
    zmp = (0.02, y)
    alpha, left, right = distribute_zmp_over_soles(zmp, LEFT, RIGHT, LENGTH, WIDTH, True, True)
    assert alpha == pytest.approx((y + 0.01) / 0.02)    # linear across the 2 cm gap, from the right sole's edge
    assert left == pytest.approx((0.02, 0.01)) and right == pytest.approx((0.02, -0.01))   # the inner edges
    assert alpha * np.array(left) + (1 - alpha) * np.array(right) == pytest.approx(zmp)


def test_the_split_by_the_soles_keeps_the_zmp_off_the_corners() -> None:
    zmp = (0.08, 0.0)                                   # ahead of both soles, between them
    alpha, left, right = distribute_zmp_over_soles(zmp, LEFT, RIGHT, LENGTH, WIDTH, True, True)
    assert alpha == pytest.approx(0.5)
    assert alpha * np.array(left) + (1 - alpha) * np.array(right) == pytest.approx(zmp)
    # single support: the supporting foot's centre of pressure is the ZMP
    assert distribute_zmp_over_soles(zmp, LEFT, RIGHT, LENGTH, WIDTH, False, True) == (0.0, zmp, zmp)
    assert distribute_zmp_over_soles(zmp, LEFT, RIGHT, LENGTH, WIDTH, True, False) == (1.0, zmp, zmp)


def test_leg_vertical_stiffness_adds_the_servos_compliances() -> None:
    assert leg_vertical_stiffness([0.1, 0.2], [20.0, 10.0]) == pytest.approx(1.0 / (0.01 / 20 + 0.04 / 10))
    assert leg_vertical_stiffness([0.0, 0.0], [20.0, 10.0]) == math.inf


def test_force_difference_control_lowers_the_foot_that_carries_too_little() -> None:
    k, dt = 8000.0, 0.001
    gains = ForceDifferenceGains(response_s=0.02, leak_s=0.2, max_offset_m=0.01)
    control = ForceDifferenceControl(gains, k, dt)
    # a plant: lowering the left foot (Δz < 0) moves weight onto it, ΔF = ΔF_0 − k Δz
    total, delta0 = 30.0, -10.0                         # 10 N - 20 N measured, 15 N each wanted (α = 1/2)
    dz = 0.0
    for _ in range(round(0.5 / dt)):
        left = 0.5 * (total + delta0 - k * dz)
        dz = control.update(0.5, left, total - left, True)
    assert dz < 0.0
    # it settles where Δż = 0: the error left is e0 T / (T + T_leak), the offset −e0/k · T_leak / (T + T_leak)
    e0 = 0.0 - delta0
    assert dz == pytest.approx(-e0 / k * 0.2 / 0.22, rel=1e-3)
    error = 0.0 - (delta0 - k * dz)
    assert error == pytest.approx(e0 * 0.02 / 0.22, rel=1e-2)
    # outside double support the offset leaks away (T_leak = 0.2 s: e^-5 after 1 s)
    settled = dz
    for _ in range(round(1.0 / dt)):
        dz = control.update(0.5, 0.0, total, False)
    assert 0.0 < dz / settled < math.exp(-4.9)


def test_force_difference_offset_is_clipped_and_off_by_default() -> None:
    control = ForceDifferenceControl(ForceDifferenceGains(response_s=0.01, leak_s=1.0, max_offset_m=0.002),
                                     8000.0, 0.001)
    for _ in range(1000):
        dz = control.update(1.0, 0.0, 30.0, True)       # all wanted on the left, none there
    assert dz == pytest.approx(-0.002)
    off = ForceDifferenceControl(ForceDifferenceGains(), 8000.0, 0.001)
    assert not ForceDifferenceGains().active and off.update(1.0, 0.0, 30.0, True) == 0.0


def test_force_difference_gains_are_validated() -> None:
    with pytest.raises(ParameterError, match=r"force_difference\.response_s = -0\.1 .*\[0, 10\]"):
        ForceDifferenceGains(response_s=-0.1)
    with pytest.raises(ParameterError, match=r"force_difference\.max_offset_m"):
        ForceDifferenceGains(max_offset_m=1.0)
    with pytest.raises(ParameterError, match="stiffness"):
        ForceDifferenceControl(ForceDifferenceGains(), 0.0, 0.001)


def test_sole_tilt_of_a_rotated_foot() -> None:
    def rotation_y(angle: float) -> list[float]:
        c, s = math.cos(angle), math.sin(angle)
        return [c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c]

    def rotation_x(angle: float) -> list[float]:
        c, s = math.cos(angle), math.sin(angle)
        return [1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c]

    from morphwalk.robots.stabilization import sole_tilt

    # a rotation about +y turns the toes (+x) down: positive pitch; about +x lifts the +y edge: positive roll
    assert sole_tilt(rotation_y(0.05)) == pytest.approx((0.05, 0.0))
    assert sole_tilt(rotation_x(-0.03)) == pytest.approx((0.0, -0.03))
    yawed = np.array(rotation_y(0.04)).reshape(3, 3) @ np.array(
        [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])      # a foot facing +y, then pitched in the world
    pitch, roll = sole_tilt(yawed.ravel())
    assert pitch == pytest.approx(0.0, abs=1e-12) and roll == pytest.approx(0.04)  # about its own +x: a roll


def test_swing_leveling_turns_the_ankle_against_the_tilt_and_leaks_on_the_floor() -> None:
    from morphwalk.robots.stabilization import SwingLeveling, SwingLevelingGains

    leveling = SwingLeveling(SwingLevelingGains(pitch_gain=1.0, roll_gain=0.5, leak_s=0.1, max_offset_rad=0.1),
                             0.001)
    assert leveling.update(0, (0.04, -0.02)) == pytest.approx((-0.04, 0.01))   # toes down: ankle toes up
    assert leveling.update(0, (0.3, 0.0)) == pytest.approx((-0.1, 0.0))         # clipped
    assert leveling.update(1, None) == (0.0, 0.0)                               # the other foot untouched
    for _ in range(500):                                                        # on the floor: e^-5 left
        pitch, _ = leveling.update(0, None)
    assert -0.1 * math.exp(-4.9) < pitch < 0.0
    assert not SwingLevelingGains().active
    with pytest.raises(ParameterError, match=r"swing_leveling\.pitch_gain = -1 is out of range"):
        SwingLevelingGains(pitch_gain=-1)


ROBOT = 'name = "mine"\n' + HUMANOID_FILE


def test_robot_files_set_the_foot_control_gains() -> None:
    from morphwalk.robots import loads_robot_file

    robot = loads_robot_file(ROBOT + "[force_difference]\nresponse_s = 0.01\n[swing_leveling]\npitch_gain = 1.0\n",
                             file="good.toml")
    assert robot.force_difference == (("response_s", 0.01),)
    assert ForceDifferenceGains(**dict(robot.force_difference)).active
    assert robot.swing_leveling == (("pitch_gain", 1.0),)
    plain = loads_robot_file(ROBOT, file="plain.toml")
    assert plain.force_difference == () and plain.swing_leveling == ()


@pytest.mark.parametrize(("table", "key", "reason"), [
    ("[force_difference]\nresponse_s = -0.01\n", "force_difference.response_s", "out of range: must be in [0, 10]"),
    ("[force_difference]\nresponse = 0.01\n", "force_difference.response", "did you mean 'response_s'?"),
    ("[swing_leveling]\npitch_gain = true\n", "swing_leveling.pitch_gain", "must be a number"),
    ("[swing_leveling]\nmax_offset_rad = 2.0\n", "swing_leveling.max_offset_rad", "out of range: must be in [0, 1]"),
])
def test_foot_control_mistakes_name_file_key_and_reason(table: str, key: str, reason: str) -> None:
    from morphwalk.robots import RobotFileError, loads_robot_file

    with pytest.raises(RobotFileError) as info:
        loads_robot_file(ROBOT + table, file="bad.toml")
    assert info.value.file == "bad.toml" and info.value.key == key and reason in info.value.reason
    assert str(info.value).startswith(f"bad.toml: {key}: ")

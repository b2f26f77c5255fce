"""The robot file's ``[controller]`` table: controller parameters chosen for a robot, checked like the rest."""

from __future__ import annotations

import math

import pytest
from robot_files import HUMANOID_FILE

from morphwalk.parameters import ControllerParameters
from morphwalk.robots import RobotFileError, builtin_robot_names, load_robot_file, loads_robot_file
from morphwalk.robots.file import CONTROLLER_FIXED, controller_keys


def _error(text: str) -> RobotFileError:
    with pytest.raises(RobotFileError) as info:
        loads_robot_file(text, file="bad.toml")
    return info.value


def test_keys_are_the_fields_of_three_parameter_sections_by_their_unique_names() -> None:
    keys = controller_keys()
    assert keys["q_w"] == "controller.q_w"
    assert keys["max_lift_height_m"] == "robot.max_lift_height_m"
    assert keys["max_acceleration_m_s2"] == "limits.max_acceleration_m_s2"
    # what the model or another table gives is not a key
    for dotted in CONTROLLER_FIXED:
        assert dotted.split(".", 1)[1] not in keys
    assert "com_height_m" not in keys and "mass_kg" not in keys and "max_speed_m_s" not in keys
    # nothing of the simulation section
    assert "dt_s" not in keys


def test_a_controller_table_parses_to_dotted_keys_in_file_order() -> None:
    text = HUMANOID_FILE + "[controller]\nmax_acceleration_m_s2 = 0.2\nq_w = 2\nmax_lift_height_m = 0.03\n"
    robot = loads_robot_file(text, file="good.toml")
    assert robot.controller == (("limits.max_acceleration_m_s2", 0.2), ("controller.q_w", 2.0),
                                ("robot.max_lift_height_m", 0.03))
    assert isinstance(robot.controller[1][1], float)
    assert loads_robot_file(HUMANOID_FILE, file="good.toml").controller == ()


@pytest.mark.parametrize(("table", "key", "reason"), [
    ("q_ww = 2.0", "controller.q_ww", "unknown parameter 'q_ww'; did you mean 'q_w'?"),
    ("q_w = -1.0", "controller.q_w", "-1 is out of range: must be in (0, 100]"),
    ("q_w = 0.0", "controller.q_w", "out of range"),
    ("max_acceleration_m_s2 = 0.0", "controller.max_acceleration_m_s2", "out of range: must be in (0, 100] m/s^2"),
    ("max_lift_height_m = 0.9", "controller.max_lift_height_m", "0.9 m is out of range: must be in [0, 0.5] m"),
    ("q_w = \"fast\"", "controller.q_w", "must be a number"),
    ("q_w = true", "controller.q_w", "must be a number"),
    ("com_height_m = 0.3", "controller.com_height_m", "set [stance] com_height_m or knee_bend_rad"),
    ("mass_kg = 3.0", "controller.mass_kg", "derived from the model"),
    ("sole_length_m = 0.1", "controller.sole_length_m", "set the sole in [feet.left] and [feet.right]"),
    ("foot_distance_m = 0.1", "controller.foot_distance_m", "set [stance] foot_distance_m"),
    ("max_speed_m_s = 0.2", "controller.max_speed_m_s", "set [limits] max_speed_m_s"),
    ("max_lateral_speed_m_s = 0.05", "controller.max_lateral_speed_m_s", "set [limits] max_lateral_speed_m_s"),
    ("dt_s = 0.002", "controller.dt_s", "unknown parameter 'dt_s'"),
])
def test_mistakes_in_the_controller_table_name_file_key_and_reason(table: str, key: str, reason: str) -> None:
    error = _error(HUMANOID_FILE + "[controller]\n" + table + "\n")
    assert error.file == "bad.toml"
    assert error.key == key
    assert reason in error.reason
    assert str(error).startswith(f"bad.toml: {key}: ")


def test_the_controller_table_must_be_a_table() -> None:
    error = _error("controller = 3\n" + HUMANOID_FILE)
    assert error.key == "controller" and "must be a table" in error.reason


def test_the_built_in_files_other_than_the_t1_set_no_controller_parameters() -> None:
    assert "t1" in builtin_robot_names()
    for name in builtin_robot_names():
        if name != "t1":
            assert load_robot_file(name).controller == ()


mujoco = pytest.importorskip("mujoco", reason="loading a model needs the [mujoco] extra")


def test_the_table_is_applied_over_the_derived_values_and_checked_with_them() -> None:
    pytest.importorskip("mink", reason="the whole-body IK needs mink (extra [robots])")
    from morphwalk.robots import load_robot

    plain = load_robot(loads_robot_file(HUMANOID_FILE, file="plain.toml"))
    text = HUMANOID_FILE + "[controller]\nmax_acceleration_m_s2 = 0.2\nq_w = 3.0\nmax_lift_height_m = 0.015\n"
    chosen = load_robot(loads_robot_file(text, file="chosen.toml"))
    derived, overrides = plain.controller_overrides(), chosen.controller_overrides()
    assert derived["robot.max_lift_height_m"] == pytest.approx(0.025)          # 10 % of the 0.25 m leg
    assert overrides["robot.max_lift_height_m"] == 0.015                       # the file's over the derived value
    assert overrides["limits.max_acceleration_m_s2"] == 0.2
    assert overrides["controller.q_w"] == 3.0
    parameters = chosen.parameters()
    assert parameters.controller.q_w == 3.0 and parameters.limits.max_acceleration_m_s2 == 0.2
    assert parameters.robot.max_lift_height_m == 0.015
    # everything else as derived
    for key, value in derived.items():
        if key not in ("robot.max_lift_height_m", "limits.max_lateral_speed_m_s"):
            assert overrides[key] == value, key
    # the side-step bound is the one of the file's q_w (its lateral period 2 pi / (zeta sqrt(q_w)))
    assert overrides["limits.max_lateral_speed_m_s"] == chosen.max_lateral_speed_m_s(ControllerParameters(q_w=3.0))
    assert derived["limits.max_lateral_speed_m_s"] == plain.max_lateral_speed_m_s(ControllerParameters())
    zeta = math.sqrt(parameters.controller.gravity_m_s2 / parameters.controller.com_height_m)
    assert parameters.controller.lateral_period_s == pytest.approx(2 * math.pi / (zeta * math.sqrt(3.0)))
    assert chosen.describe()["controller_file"] == {"limits.max_acceleration_m_s2": 0.2, "controller.q_w": 3.0,
                                                     "robot.max_lift_height_m": 0.015}
    assert plain.describe()["controller_file"] == {}


def test_a_value_that_contradicts_the_derived_ones_names_the_table() -> None:
    pytest.importorskip("mink", reason="the whole-body IK needs mink (extra [robots])")
    from morphwalk.robots import load_robot

    # the humanoid's soles are 72 mm wide: steps narrower than that would overlap them
    text = HUMANOID_FILE + "[controller]\nmin_step_width_m = 0.05\n"
    robot_file = loads_robot_file(text, file="narrow.toml")        # its own range is fine ...
    with pytest.raises(RobotFileError) as info:
        load_robot(robot_file)                                     # ... not with the model's soles
    assert info.value.file == "narrow.toml" and info.value.key == "controller"
    assert "robot.min_step_width_m = 0.05 m is out of range" in info.value.reason
    assert "robot.sole_width_m = 0.072 m" in info.value.reason

"""Robot files: every mistake names the file, the key and the reason."""

from __future__ import annotations

from pathlib import Path

import pytest

from morphwalk.errors import MorphwalkError
from morphwalk.robots import RobotFileError, builtin_robot_names, load_robot_file, loads_robot_file

GOOD = """
name = "mine"
[model]
mjcf = "morphwalk:humanoid"
base = "pelvis"
torso = "torso"
[feet.left]
body = "left_foot"
[feet.right]
body = "right_foot"
sole = { center = [0.0, 0.0, -0.03], size = [0.1, 0.072] }
[legs]
left = ["left_hip_yaw", "left_hip_roll", "left_hip_pitch", "left_knee", "left_ankle_pitch", "left_ankle_roll"]
right = ["right_hip_yaw", "right_hip_roll", "right_hip_pitch", "right_knee", "right_ankle_pitch", "right_ankle_roll"]
[stance]
com_height_m = 0.26
"""


def _error(text: str) -> RobotFileError:
    with pytest.raises(RobotFileError) as info:
        loads_robot_file(text, file="bad.toml")
    return info.value


def test_the_builtins_parse() -> None:
    assert builtin_robot_names() == ["humanoid", "op3", "t1"]
    for name in builtin_robot_names():
        robot = load_robot_file(name)
        assert robot.name == name
        assert len(robot.left_leg) == len(robot.right_leg) == 6


def test_a_good_file() -> None:
    robot = loads_robot_file(GOOD, file="good.toml")
    assert robot.name == "mine" and robot.is_own_humanoid
    assert robot.left_foot.sole.from_geoms
    assert not robot.right_foot.sole.from_geoms
    assert robot.right_foot.sole.length_m == 0.1 and robot.right_foot.sole.center_in_foot == (0.0, 0.0, -0.03)
    assert robot.com_height_m == 0.26 and robot.knee_bend_rad is None and robot.foot_distance_m is None
    assert robot.stabilizer == ()


def test_stabilizer_gains_of_a_robot() -> None:
    from morphwalk.body.stabilizer import Stabilizer

    robot = loads_robot_file(GOOD + "[stabilizer]\nlead_s = 0.0\ndcm_gain = 0.25\n", file="good.toml")
    assert robot.stabilizer == (("lead_s", 0.0), ("dcm_gain", 0.25))
    gains = Stabilizer(**dict(robot.stabilizer))
    assert gains.lead_s == 0.0 and gains.dcm_gain == 0.25
    assert gains.blend == Stabilizer().blend          # the keys not given keep the defaults
    # the built-in robots set their own (docs/robots.md)
    for name in ("op3", "humanoid", "t1"):
        assert dict(load_robot_file(name).stabilizer) == {"lead_s": 0.0, "dcm_gain": 0.25}


@pytest.mark.parametrize(("change", "key", "reason"), [
    (("[model]\n", "[modle]\n"), "modle", "unknown key 'modle'; did you mean 'model'?"),
    (('mjcf = "morphwalk:humanoid"\n', ""), "model.mjcf", "missing"),
    (('base = "pelvis"', "base = 3"), "model.base", "must be a string"),
    (('[feet.right]\nbody = "right_foot"\n', ""), "feet.right", "missing"),
    (('sole = { center = [0.0, 0.0, -0.03], size = [0.1, 0.072] }', 'sole = "flat"'), "feet.right.sole",
     'must be "geoms" or a table'),
    (("size = [0.1, 0.072]", "size = [0.1, -0.072]"), "feet.right.sole.size[1]", "out of range"),
    (("center = [0.0, 0.0, -0.03]", "center = [0.0, 0.0]"), "feet.right.sole.center", "exactly 3 numbers"),
    (('"left_knee", ', '"left_knee", "left_knee", '), "legs.left[4]", "listed twice"),
    (('right = ["right_hip_yaw"', 'right = ["left_hip_yaw"'), "legs.right", "also in legs.left"),
    (("com_height_m = 0.26", "com_height_m = 0.26\nknee_bend_rad = 0.5"), "stance", "not both"),
    (("com_height_m = 0.26", "com_height_m = -0.26"), "stance.com_height_m", "out of range"),
    (("com_height_m = 0.26", "knee_bend_rad = 2.0"), "stance.knee_bend_rad", "must be < pi/2"),
    (("com_height_m = 0.26", "foot_distance_m = 0.1"), "stance", "missing com_height_m or knee_bend_rad"),
    (("[stance]", "[limits]\nmax_speed_m_s = 9.0\n[stance]"), "limits.max_speed_m_s", "out of range"),
    (("[stance]", "[limits]\nmax_lateral_speed_m_s = 0.0\n[stance]"), "limits.max_lateral_speed_m_s",
     "out of range"),
    (("[stance]", "[limits]\nmax_lateral_speed_m_s = 2.0\n[stance]"), "limits.max_lateral_speed_m_s",
     "must be <= 1 m/s"),
    (("[stance]", "[limits]\nmax_side_speed = 0.05\n[stance]"), "limits.max_side_speed", "unknown key"),
    (("[stance]", "[stabilizer]\nlead = 0.0\n[stance]"), "stabilizer.lead", "did you mean 'lead_s'?"),
    (("[stance]", "[stabilizer]\ndcm_gain = -0.5\n[stance]"), "stabilizer.dcm_gain",
     "out of range: must be in [0, 20]"),
    (("[stance]", "[stabilizer]\nlead_s = true\n[stance]"), "stabilizer.lead_s", "must be a number"),
])
def test_mistakes_name_file_key_and_reason(change: tuple[str, str], key: str, reason: str) -> None:
    old, new = change
    assert old in GOOD
    error = _error(GOOD.replace(old, new, 1))
    assert error.file == "bad.toml"
    assert error.key == key
    assert reason in error.reason
    assert str(error).startswith(f"bad.toml: {key}: ")


def test_toml_syntax_errors_name_the_line() -> None:
    error = _error('name = "x"\n[model\n')
    assert error.key == "line 2, column 7" and "invalid TOML" in error.reason


def test_unknown_names_and_files(tmp_path: Path) -> None:
    with pytest.raises(RobotFileError, match="did you mean 'op3'"):
        load_robot_file("op4")
    with pytest.raises(RobotFileError, match="no such robot file"):
        load_robot_file(tmp_path / "missing.toml")
    path = tmp_path / "r.toml"
    path.write_text(GOOD.replace("morphwalk:humanoid", "models/none.xml"), encoding="utf-8")
    robot = load_robot_file(path)
    with pytest.raises(RobotFileError, match="no such MJCF file") as info:
        robot.resolve_mjcf()
    assert info.value.key == "model.mjcf" and str(tmp_path / "models" / "none.xml") in str(info.value)


def test_menagerie_without_the_package_names_the_extra(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import importlib.util

    from morphwalk.robots import file as robot_file

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == robot_file.ASSET_PACKAGE else real(name, *a))
    monkeypatch.delenv(robot_file.MENAGERIE_ENV, raising=False)
    with pytest.raises(MorphwalkError, match=r"morphwalk\[robots\]"):
        load_robot_file("op3").resolve_mjcf()
    # a local Menagerie checkout is used first
    (tmp_path / "robotis_op3").mkdir()
    (tmp_path / "robotis_op3" / "op3.xml").write_text("<mujoco/>", encoding="utf-8")
    monkeypatch.setenv(robot_file.MENAGERIE_ENV, str(tmp_path))
    assert load_robot_file("op3").resolve_mjcf() == tmp_path / "robotis_op3" / "op3.xml"

"""The OP3 with the foot force difference control and the swing-foot leveling of its robot file."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.robots.file import ASSET_PACKAGE

pytest.importorskip("mujoco", reason="physics needs the [mujoco] extra")
pytest.importorskip("mink", reason="the whole-body IK needs mink (extra [robots])")
needs_assets = pytest.mark.skipif(importlib.util.find_spec(ASSET_PACKAGE) is None,
                                  reason=f"the Menagerie models need {ASSET_PACKAGE} (extra [robots])")

from morphwalk.robots import load_robot  # noqa: E402
from morphwalk.robots.physics import RobotPhysicsSettings, legs_vertical_stiffness, run_robot_physics  # noqa: E402
from morphwalk.robots.sensing import FootForceSensor  # noqa: E402
from morphwalk.robots.stabilization import (  # noqa: E402
    ForceDifferenceGains,
    SwingLevelingGains,
    distribute_zmp,
    sole_tilt,
)


@pytest.fixture(scope="module")
def op3():
    if importlib.util.find_spec(ASSET_PACKAGE) is None:
        pytest.skip(f"the Menagerie models need {ASSET_PACKAGE} (extra [robots])")
    return load_robot("op3")


def _step_in_place(robot, settings: RobotPhysicsSettings) -> tuple[float, float, object]:
    """3 s stepping in place: RMS of the measured − planned force difference of the feet in double
    support [N], the RMS swing-foot pitch in the last 0.1 s before each touch-down [rad], the result."""
    m = robot.mj_model
    feet = (m.body(robot.file.left_foot.body).id, m.body(robot.file.right_foot.body).id)
    sensor = FootForceSensor(m, feet)
    errors: list[float] = []
    pitch: list[tuple[float, int, float]] = []

    def observe(_t: float, data, sim) -> None:
        f = sensor.read(data)
        left, right = sim.feet.left, sim.feet.right
        both = sim.feet.in_contact(left) and sim.feet.in_contact(right)
        if both and min(f.left_force_n, f.right_force_n) > 0.6:
            alpha = distribute_zmp(sim.zmp, (left.x, left.y), (right.x, right.y), True, True)[0]
            total = f.left_force_n + f.right_force_n
            errors.append((f.left_force_n - f.right_force_n) - (2 * alpha - 1) * total)
        for side, foot in enumerate((left, right)):
            if not sim.feet.in_contact(foot):
                pitch.append((sim.time_s, side, sole_tilt(data.xmat[feet[side]])[0]))

    result = run_robot_physics(robot, None, mw.Command(step=True), duration_s=3.0, settings=settings,
                               observer=observe)
    landings = [(e.time_s, 0 if e.foot == "left" else 1) for e in result.events if e.kind == "touch-down"]
    late = [p for t, side, p in pitch if any(side == s and 0.0 < t0 - t <= 0.1 for t0, s in landings)]
    return float(np.sqrt(np.mean(np.square(errors)))), float(np.sqrt(np.mean(np.square(late)))), result


@needs_assets
def test_op3_file_turns_the_foot_control_on(op3) -> None:
    assert ForceDifferenceGains(**dict(op3.file.force_difference)).active
    assert SwingLevelingGains(**dict(op3.file.swing_leveling)).active
    # the OP3's legs at the stance: kp 21.1 N m/rad per joint and a few cm of lever per radian
    assert 5e3 < legs_vertical_stiffness(op3, op3.mj_model, op3.stance_qpos) < 1.2e4


@needs_assets
def test_op3_force_difference_follows_the_planned_split_and_the_swing_foot_lands_flatter(op3) -> None:
    with_control = RobotPhysicsSettings(video_fps=0.0)
    without = RobotPhysicsSettings(video_fps=0.0, force_difference=ForceDifferenceGains(),
                                   swing_leveling=SwingLevelingGains())
    error_on, pitch_on, result_on = _step_in_place(op3, with_control)
    error_off, pitch_off, result_off = _step_in_place(op3, without)
    assert not result_on.fell and not result_off.fell
    assert result_on.steps >= 5
    assert math.isfinite(error_on) and error_on < 0.8 * error_off
    assert pitch_on < 0.7 * pitch_off

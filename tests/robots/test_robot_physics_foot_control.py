"""The OP3 with the foot force difference control and the swing-foot leveling (both off in its robot file)."""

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
def test_op3_leg_stiffness_and_the_file_defaults(op3) -> None:
    # off unless a robot file asks (docs/robots.md: on the OP3 neither improved the table)
    assert not ForceDifferenceGains(**dict(op3.file.force_difference)).active
    assert not SwingLevelingGains(**dict(op3.file.swing_leveling)).active
    # the OP3's legs at the stance: kp 21.1 N m/rad per joint, a few cm of vertical lever per radian
    # (hip pitch and ankle pitch about 0, the knee about 0.1 m): 1 / (0.1² / 21.1) ≈ 2e3 N/m at least
    assert 2e3 < legs_vertical_stiffness(op3, op3.mj_model, op3.stance_qpos) < 2e4


@needs_assets
def test_op3_swing_foot_lands_flatter_with_the_leveling(op3) -> None:
    off = RobotPhysicsSettings(video_fps=0.0)
    on = RobotPhysicsSettings(video_fps=0.0, swing_leveling=SwingLevelingGains(pitch_gain=1.0))
    with_difference = RobotPhysicsSettings(video_fps=0.0, force_difference=ForceDifferenceGains(response_s=0.1),
                                           swing_leveling=SwingLevelingGains(pitch_gain=0.5))
    _, pitch_off, result_off = _step_in_place(op3, off)
    _, pitch_on, result_on = _step_in_place(op3, on)
    _, _, result_both = _step_in_place(op3, with_difference)
    for result in (result_off, result_on, result_both):
        assert not result.fell and result.steps >= 5
        assert math.isfinite(result.zmp_rms_excluding_impacts_m)
    # in the last 0.1 s before each touch-down the swing foot's pitch is smaller
    assert pitch_on < 0.8 * pitch_off

"""morphwalk.compare: the command adapter, the URDF, the metrics and a short two-controller run.

Tests that need placo are skipped with a reason when it is not installed (``pip install
"morphwalk[compare]"``); the adapter, URDF-structure and metrics tests run without it.
"""

from __future__ import annotations

import itertools
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from morphwalk.body.model import default_humanoid
from morphwalk.commands import Command, CommandSchedule
from morphwalk.compare.adapter import matched_timing, pursuit_curvature, step_command
from morphwalk.compare.metrics import centred_average, command_changes
from morphwalk.compare.urdf import PLACO_FRAMES, humanoid_urdf
from morphwalk.errors import ParameterError
from morphwalk.parameters import Parameters

# -- adapter: commands -> placo steps ------------------------------------------------------------


def test_straight_command_advances_v_times_t_per_step():
    step = step_command(0.2, 0.0, 0.418)
    assert step.dx == pytest.approx(0.2 * 0.418)
    assert step.dy == 0.0
    assert step.dtheta == 0.0


def test_arc_command_turns_kappa_v_t_per_step_so_the_plan_has_curvature_kappa():
    kappa, v, period = 1.5, 0.2, 0.415
    step = step_command(v, kappa, period)
    assert step.dtheta == pytest.approx(kappa * v * period)
    assert step.dtheta / step.dx == pytest.approx(kappa)        # curvature of the planned walk


def test_yaw_rate_and_lateral_speed_are_per_step_too():
    step = step_command(0.0, 0.0, 0.4, yaw_rate_rad_s=0.5, lateral_speed_m_s=-0.05)
    assert step.dtheta == pytest.approx(0.2)
    assert step.dy == pytest.approx(-0.02)
    assert step_command(-0.1, 2.0, 0.4).dtheta == pytest.approx(-0.08)   # walking backward on a left arc


def test_step_command_refuses_a_bad_period():
    with pytest.raises(ParameterError, match="step_period_s"):
        step_command(0.2, 0.0, 0.0)


def test_pursuit_curvature_is_that_of_the_circle_through_the_target():
    radius = 0.8
    for bearing in (0.3, 1.0, -0.7):                # target on the circle tangent to the heading at the origin
        tx, ty = radius * math.sin(bearing), math.copysign(radius * (1 - math.cos(bearing)), bearing)
        assert pursuit_curvature(0.0, 0.0, 0.0, tx, ty) == pytest.approx(math.copysign(1 / radius, bearing))
    assert pursuit_curvature(1.0, 2.0, 0.3, 1.0 + math.cos(0.3), 2.0 + math.sin(0.3)) == pytest.approx(0.0, abs=1e-12)
    assert pursuit_curvature(1.0, 1.0, 0.0, 1.0, 1.0) == 0.0


def test_matched_timing_splits_morphwalks_step_period():
    params = Parameters()
    timing = matched_timing(params)
    assert timing.step_period_s == pytest.approx(0.5 * params.controller.lateral_period_s)   # π/(ζ√q_w)
    assert 0.25 < timing.single_support_s < 0.40                  # the swing dominates the step
    assert 0.03 < timing.double_support_s < 0.15


# -- the URDF ------------------------------------------------------------------------------------


def _urdf_tree():
    return ET.fromstring(humanoid_urdf().split("\n", 1)[1])


def test_urdf_masses_and_inertias_equal_the_model():
    model = default_humanoid()
    root = _urdf_tree()
    masses = {link.get("name"): float(link.find("inertial/mass").get("value"))
              for link in root.iter("link") if link.find("inertial") is not None}
    assert sum(masses.values()) == pytest.approx(model.total_mass)
    assert masses["trunk"] == pytest.approx(model.upper_bodies[0].link.mass)
    for i, spec in enumerate(model.leg_links):
        name = "foot_link" if spec.name == "foot" else spec.name
        for side in ("left", "right"):
            assert masses[f"{side}_{name}"] == pytest.approx(spec.mass)
            inertia = root.find(f"link[@name='{side}_{name}']/inertial/inertia")
            ixx, iyy, izz = (float(inertia.get(k)) for k in ("ixx", "iyy", "izz"))
            np.testing.assert_allclose([ixx, iyy, izz], spec.inertia_diagonal)
        assert i < 6


def test_urdf_lengths_and_frames_equal_the_model():
    model = default_humanoid()
    root = _urdf_tree()
    names = {link.get("name") for link in root.iter("link")}
    assert set(PLACO_FRAMES) <= names
    joints = {j.get("name"): j for j in root.iter("joint")}
    knee = np.array(joints["left_knee"].find("origin").get("xyz").split(), dtype=float)
    ankle = np.array(joints["left_ankle_pitch"].find("origin").get("xyz").split(), dtype=float)
    hip = np.array(joints["right_hip_yaw"].find("origin").get("xyz").split(), dtype=float)
    sole = np.array(joints["left_foot_link_to_left_foot"].find("origin").get("xyz").split(), dtype=float)
    np.testing.assert_allclose(knee, [0, 0, -model.thigh_length])
    np.testing.assert_allclose(ankle, [0, 0, -model.shank_length])
    np.testing.assert_allclose(hip, [0, -model.hip_offset_in_pelvis[1], 0])
    np.testing.assert_allclose(sole, [0, 0, -model.ankle_height])
    limits = joints["right_hip_roll"].find("limit")
    assert (float(limits.get("lower")), float(limits.get("upper"))) == (-0.8, 0.5)   # mirrored


def test_urdf_parses_in_placo_with_the_models_mass_and_feet():
    placo = pytest.importorskip("placo", reason="placo is not installed (extra [compare])")
    model = default_humanoid()
    robot = placo.HumanoidRobot("", 0, humanoid_urdf())
    assert robot.total_mass() == pytest.approx(model.total_mass)
    robot.update_kinematics()
    left, right, trunk = (robot.get_T_world_frame(f) for f in PLACO_FRAMES[1:] + PLACO_FRAMES[:1])
    assert left[1, 3] - right[1, 3] == pytest.approx(2 * model.hip_offset_in_pelvis[1])   # feet spacing 0.10 m
    legs = model.thigh_length + model.shank_length + model.ankle_height
    assert trunk[2, 3] - left[2, 3] == pytest.approx(legs)


# -- metrics on synthetic data -------------------------------------------------------------------


def test_centred_average_keeps_a_constant_and_removes_a_full_period():
    t = np.arange(1000) * 0.001
    np.testing.assert_allclose(centred_average(np.full(1000, 3.0), 100), 3.0)
    sway = 2.0 + np.sin(2 * np.pi * t / 0.1)
    np.testing.assert_allclose(centred_average(sway, 100)[100:-100], 2.0, atol=1e-9)


def test_command_changes_count_speed_and_curvature_steps_while_walking():
    schedule = CommandSchedule([(0.0, Command(speed=0.1)), (3.0, Command(speed=0.25)),
                                (6.0, Command(speed=0.25, curvature=1.0)), (9.0, Command(speed=0.25, curvature=1.05)),
                                (12.0, Command.stop())])
    assert command_changes(schedule, 15.0) == [("speed", 3.0, 6.0), ("curvature", 6.0, 9.0)]


# -- a short comparison run ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def straight_pair():
    pytest.importorskip("placo", reason="placo is not installed (extra [compare])")
    from morphwalk.compare.runner import compare_scenario
    from morphwalk.scenarios.loader import loads_scenario

    scenario = loads_scenario("""
name = "short-step"
duration_s = 6.5
[commands]
entries = [{ time_s = 0.0, speed = 0.1 }, { time_s = 3.5, speed = 0.25 }]
""")
    return compare_scenario(scenario)


def test_placo_walks_the_commanded_speed_at_the_matched_rhythm(straight_pair):
    placo = straight_pair.results["placo"]
    t = placo.time_s
    window = (t > 1.5) & (t < 3.5)
    assert np.mean(placo.speed_along_path()[window]) == pytest.approx(0.1, abs=0.005)
    touch = np.array([e.time_s for e in placo.events if e.kind == "touch-down"])
    assert np.median(np.diff(touch)) == pytest.approx(matched_timing().step_period_s, abs=0.01)
    prints = [f for f in placo.footprints if 1.5 < f.time_s < 3.6]
    advance = [b.x - a.x for a, b in itertools.pairwise(prints)]
    assert np.median(advance) == pytest.approx(0.1 * np.median(np.diff(touch)), abs=0.002)   # dx = v T
    assert not placo.fell


def test_both_controllers_on_the_same_point_mass_and_soles(straight_pair):
    placo, ours = straight_pair.results["placo"], straight_pair.results["morphwalk"]
    for res in (placo, ours):
        dt = res.parameters.simulation.dt_s
        assert np.allclose(np.diff(res.time_s), dt)
        # the ZMP the dynamics got is inside the soles in contact (the clamp), for both
        from morphwalk.compare.metrics import zmp_outside_support_m

        assert zmp_outside_support_m(res, res.zmp_in_world).max() < 1e-9


def test_comparison_json_has_every_figure_of_merit(straight_pair):
    report = straight_pair.to_json()
    assert report["scenario"] == "short-step"
    keys = {"fell", "fall_time_s", "mean_speed_error", "lateral_error_rms_m", "response_time_s", "stop_time_s",
            "stop_distance_m", "max_zmp_outside_support_m", "compute_us_per_step"}
    for name in ("morphwalk", "placo"):
        assert keys <= set(report["controllers"][name])
        m = report["controllers"][name]
        assert m["response_changes"] == 1 and m["response_time_s"] is not None
        assert 0.0 < m["response_time_s"] < 3.0
    # placo acts on a speed change at the next replanned step, morphwalk at once
    assert report["controllers"]["morphwalk"]["response_time_s"] < report["controllers"]["placo"]["response_time_s"]


def test_dcm_feedback_absorbs_a_small_push_and_a_stop_comes_to_rest():
    pytest.importorskip("placo", reason="placo is not installed (extra [compare])")
    from morphwalk.compare.metrics import stop_metrics
    from morphwalk.compare.placo_walker import PlacoWalker
    from morphwalk.pushes import Push

    params = Parameters()
    schedule = CommandSchedule([(0.0, Command(speed=0.15)), (5.0, Command.stop())])
    push = Push.from_velocity_change(3.0, 0.15, math.pi / 2, params.robot.mass_kg)
    res = PlacoWalker(params, schedule, pushes=[push]).run(8.0)
    assert not res.fell
    stop_time, distance = stop_metrics(res, schedule)
    assert stop_time is not None and 0.0 < stop_time < 3.0
    assert 0.0 < distance < 0.3
    assert np.hypot(*res.com_velocity_in_world[-1]) < 1e-3


def test_step_adjustment_catches_a_forward_push_the_plain_plan_does_not():
    pytest.importorskip("placo", reason="placo is not installed (extra [compare])")
    from morphwalk.compare.placo_walker import PlacoSettings, PlacoWalker
    from morphwalk.pushes import Push

    params = Parameters()
    push = Push.from_velocity_change(2.6, 0.5, 0.0, params.robot.mass_kg)
    plain = PlacoWalker(params, Command(speed=0.15), pushes=[push]).run(5.0, log=False)
    adjusting = PlacoWalker(params, Command(speed=0.15), pushes=[push], settings=PlacoSettings(step_adjustment=True))
    adjusted = adjusting.run(5.0, log=False)
    assert plain.fell and not adjusted.fell
    assert adjusting.adjustments > 0
    assert adjusting.step_period_s == pytest.approx(matched_timing(params).step_period_s, abs=0.01)   # all single
    touch = [e.time_s for e in adjusted.events if e.kind == "touch-down" and e.time_s < 2.6]
    lifts = [e.time_s for e in adjusted.events if e.kind == "lift-off" and e.time_s < 2.6]
    assert len(touch) >= 4 and len(lifts) >= 4                    # steps are logged without double support too
    assert np.median(np.diff(touch)) == pytest.approx(adjusting.step_period_s, abs=0.01)


def test_placo_settings_are_validated():
    from morphwalk.compare.placo_walker import PlacoSettings

    with pytest.raises(ParameterError, match="dcm_gain"):
        PlacoSettings(dcm_gain=-1.0)
    with pytest.raises(ParameterError, match="step_adjustment"):
        PlacoSettings(step_adjustment=1)


def test_cli_compare_prints_both_controllers_as_json(tmp_path, capsys):
    pytest.importorskip("placo", reason="placo is not installed (extra [compare])")
    import json

    from morphwalk.cli import main

    code = main(["compare", "stop-from-speed", "--duration", "4", "--no-figures", "--json", "--out", str(tmp_path)])
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert report["scenario"] == "stop-from-speed" and report["duration_s"] == 4.0
    assert set(report["controllers"]) == {"morphwalk", "placo"}
    assert (tmp_path / "comparison.md").read_text().count("| stop-from-speed |") == 2
    assert json.loads((tmp_path / "comparison.json").read_text()) == report


def test_cli_compare_refuses_an_unknown_scenario(capsys):
    pytest.importorskip("placo", reason="placo is not installed (extra [compare])")
    from morphwalk.cli import main

    assert main(["compare", "no-such-scenario", "--no-figures"]) == 2
    assert "no-such-scenario" in capsys.readouterr().err


def test_placo_walker_refuses_bad_commands():
    pytest.importorskip("placo", reason="placo is not installed (extra [compare])")
    from morphwalk.compare.placo_walker import PlacoWalker
    from morphwalk.errors import CommandError

    with pytest.raises(CommandError, match="CommandSchedule"):
        PlacoWalker(commands=lambda t, sim: Command())
    with pytest.raises(CommandError, match="curvature"):
        PlacoWalker(commands=Command(speed=0.1, curvature=50.0))


def test_placo_walks_again_after_a_stop():
    pytest.importorskip("placo", reason="placo is not installed (extra [compare])")
    from morphwalk.compare.placo_walker import PlacoWalker

    schedule = CommandSchedule([(0.0, Command(speed=0.15)), (2.0, Command.stop()), (3.5, Command(speed=0.15)),
                                (6.5, Command.stop())])
    res = PlacoWalker(commands=schedule).run(8.5)
    kinds = [e.kind for e in res.events if e.kind in ("walk", "stop", "stand")]
    assert kinds == ["walk", "stop", "stand", "walk", "stop", "stand"]   # stood between the two walks
    t = res.time_s
    assert np.mean(res.speed_along_path()[(t > 5.0) & (t < 6.5)]) == pytest.approx(0.15, abs=0.01)

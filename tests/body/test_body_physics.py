"""Physics mode: the MuJoCo humanoid walking with the point-mass controller (skipped without MuJoCo)."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.body import default_humanoid, solve_whole_body
from morphwalk.body.stabilizer import Stabilizer, StabilizerState
from morphwalk.errors import ParameterError

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is an optional extra: pip install 'morphwalk[mujoco]'")

from morphwalk.body.physics import (  # noqa: E402  (after the skip: these need MuJoCo at run time)
    PHYSICS_CHANNELS,
    PhysicsResult,
    PhysicsSettings,
    physics_humanoid,
    plot_physics,
    run_physics,
)
from morphwalk.body.tracking import WholeBodyTracker  # noqa: E402
from morphwalk.body.zmp import contact_zmp  # noqa: E402

LONG = os.environ.get("MORPHWALK_LONG") == "1"
MASS_KG = 6.0


# ---------------------------------------------------------------------- the fast whole-body solve
def test_tracker_gives_the_joint_angles_of_solve_whole_body() -> None:
    """Flat feet, upright pelvis, fixed height: the fast solve matches the general one to 1e-7 rad."""
    model = default_humanoid()
    tracker = WholeBodyTracker(model, tolerance=1e-11, max_iterations=20)
    rng = np.random.default_rng(5)
    for _ in range(40):
        yaw = rng.uniform(-math.pi, math.pi)
        c, s = math.cos(yaw), math.sin(yaw)
        forward, lift = rng.uniform(-0.04, 0.04), rng.uniform(0.0, 0.02)
        left = (-s * 0.05 + c * forward, c * 0.05 + s * forward, lift, yaw + rng.uniform(-0.2, 0.2))
        right = (s * 0.05 - c * forward, -c * 0.05 - s * forward, 0.0, yaw + rng.uniform(-0.2, 0.2))
        com = (rng.uniform(-0.02, 0.02), rng.uniform(-0.03, 0.03))
        angles = tracker.solve(com, left, right, yaw)
        reference = solve_whole_body(model, (*com, 0.26), left, right, yaw, pelvis_height=model.walking_pelvis_height)
        np.testing.assert_allclose(angles, reference.joint_angles, atol=1e-7)
        np.testing.assert_allclose(tracker.pelvis_position_in_world, reference.pelvis_position_in_world, atol=1e-8)
        assert tracker.com_residual_m < 1e-10 and not tracker.clamped


# ---------------------------------------------------------------------- measured ZMP
def test_contact_zmp_is_the_centre_of_pressure_of_mujoco_contact_forces() -> None:
    """Standing: the ZMP equals Σ f_i p_i / Σ f_i from mj_contactForce, lies under the COM, carries m g."""
    mj_model = physics_humanoid_model()
    data = mujoco.MjData(mj_model)
    mujoco.mj_resetDataKeyframe(mj_model, data, 0)
    for _ in range(1500):
        mujoco.mj_step(mj_model, data)
    floor, left, right = (mj_model.geom(n).id for n in ("floor", "left_sole", "right_sole"))
    measured = contact_zmp(mj_model, data, floor, left, right)
    force6 = np.zeros(6)
    total, moment = 0.0, np.zeros(2)
    for i in range(data.ncon):
        mujoco.mj_contactForce(mj_model, data, i, force6)
        world = data.contact[i].frame.reshape(3, 3).T @ force6[:3]  # [N] on geom2 (the sole) in world
        total += abs(world[2])
        moment += abs(world[2]) * data.contact[i].pos[:2]
    np.testing.assert_allclose(measured.zmp_in_world, moment / total, atol=1e-9)
    assert measured.normal_force_n == pytest.approx(MASS_KG * 9.80665, rel=0.01)
    assert measured.left_normal_force_n == pytest.approx(measured.right_normal_force_n, rel=0.02)
    com = data.subtree_com[mj_model.body("pelvis").id]
    np.testing.assert_allclose(measured.zmp_in_world, com[:2], atol=1.5e-3)  # at rest the ZMP is under the COM


def physics_humanoid_model():
    from morphwalk.body import load_mujoco_model

    return load_mujoco_model(physics_humanoid())


def test_contact_zmp_is_undefined_in_the_air() -> None:
    """No contact: NaN ZMP and zero force."""
    mj_model = physics_humanoid_model()
    data = mujoco.MjData(mj_model)
    mujoco.mj_resetDataKeyframe(mj_model, data, 0)
    data.qpos[2] += 0.2
    mujoco.mj_forward(mj_model, data)
    measured = contact_zmp(mj_model, data, 0, 1, 2)
    assert math.isnan(measured.zmp_in_world[0]) and measured.normal_force_n == 0.0


# ---------------------------------------------------------------------- stabiliser
def test_stabilizer_blends_and_leads() -> None:
    """The estimate moves `blend` of the way to the measurement; the command leads by lead_s·v."""
    gains = Stabilizer(blend=0.25, lead_s=0.02, dcm_gain=0.0, measurement_filter_s=0.0, bias_time_s=0.0)
    state = StabilizerState(gains, 3.0, 0.001)
    estimate = state.estimate((0.0, 0.0, 0.1, 0.0), (0.04, -0.04, 0.2, 0.0))
    np.testing.assert_allclose(estimate, (0.01, -0.01, 0.125, 0.0))
    assert state.command((0.1, 0.2, 0.5, -0.5), (0.1, 0.2, 0.5, -0.5)) == pytest.approx((0.11, 0.19))


def test_bias_estimate_removes_a_steady_offset_from_the_blend() -> None:
    """A constant 2 mm offset (point mass ahead of the body) stops pulling the estimate after a few time constants."""
    state = StabilizerState(Stabilizer(blend=0.01, bias_time_s=0.1, measurement_filter_s=0.0), 3.0, 0.001)
    for _ in range(1000):
        estimate = state.estimate((0.002, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0))
    assert state.bias_x == pytest.approx(0.002, rel=1e-3)
    assert estimate[0] == pytest.approx(0.002, abs=1e-7)  # no pull toward the measurement left
    no_bias = StabilizerState(Stabilizer(blend=0.01, bias_time_s=0.0, measurement_filter_s=0.0), 3.0, 0.001)
    assert no_bias.estimate((0.002, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0))[0] == pytest.approx(0.00198)


def test_stabilizer_dcm_feedback_is_clipped() -> None:
    """k_dcm·(ξ_plan − ξ_measured) is added to the COM command, never more than max_correction_m."""
    state = StabilizerState(Stabilizer(dcm_gain=2.0, lead_s=0.0, max_correction_m=0.01, measurement_filter_s=0.0),
                            3.0, 0.001)
    command = state.command((0.0, 0.0, 0.0, 0.0), (-0.001, 0.0, -0.003, 0.0))
    assert command == pytest.approx((2.0 * (0.001 + 0.003 / 3.0), 0.0))
    command = state.command((0.0, 0.0, 0.0, 0.0), (-0.1, 0.0, 0.0, 0.0))
    assert command == pytest.approx((0.01, 0.0))


def test_bad_stabilizer_and_settings_name_the_value() -> None:
    """Out-of-range gains and settings raise ParameterError with the name, value and range."""
    with pytest.raises(ParameterError, match=r"stabilizer.blend = 1.5 is out of range: must be in \[0, 1\]"):
        Stabilizer(blend=1.5)
    with pytest.raises(ParameterError, match=r"timestep_s = 0\.5"):
        PhysicsSettings(timestep_s=0.5)
    with pytest.raises(ParameterError, match="whole multiple of timestep_s"):
        run_physics(mw.Parameters(), mw.Command(step=True), duration_s=0.1,
                    settings=PhysicsSettings(timestep_s=0.0007))


# ---------------------------------------------------------------------- walking in MuJoCo
@pytest.fixture(scope="module")
def stepping() -> PhysicsResult:
    return run_physics(mw.Parameters(), mw.Command(step=True), duration_s=5.0)


def test_stepping_in_place_does_not_fall(stepping: PhysicsResult) -> None:
    """5 s of stepping in place: no fall, a step every 0.42 s, feet lifted, torso within 3°."""
    assert not stepping.fell, stepping.fall_reason
    assert stepping.simulated_s == pytest.approx(5.0)
    assert 10 <= stepping.steps <= 13
    assert np.max(stepping.torso_tilt_rad) < math.radians(3.0)
    assert np.max(stepping.left_sole_measured_in_world[:, 2]) > 0.012  # [m] the swing foot rises
    assert np.mean(stepping.left_contact_measured) < 0.9 and np.mean(stepping.right_contact_measured) < 0.9
    assert np.all(stepping.left_contact_measured | stepping.right_contact_measured)  # never both feet up


def test_stepping_tracks_the_point_mass(stepping: PhysicsResult) -> None:
    """Measured COM within a few mm of the point mass; measured ZMP follows the desired one."""
    assert stepping.com_rms_difference_m < 0.005
    assert stepping.zmp_rms_difference_m < 0.03
    sway = stepping.com_measured_in_world[1000:, 1]
    assert 0.012 < 0.5 * (sway.max() - sway.min()) < 0.025  # [m] spec-notes §10: ±20 mm for the point mass
    assert stepping.max_ik_com_residual_m < 1e-4


def test_physics_runs_faster_than_real_time(stepping: PhysicsResult) -> None:
    """The loop (controller + IK + MuJoCo at 1 kHz) runs faster than real time per CPU second."""
    assert stepping.real_time_factor_cpu > 2.0  # 5-8x measured; a loose bound for a busy CI machine


def test_walking_straight_goes_at_the_commanded_speed() -> None:
    """6 s at 0.2 m/s: no fall and the COM covers the distance of the point mass within 10 %."""
    result = run_physics(mw.Parameters(), mw.Command(speed=0.2), duration_s=6.0)
    assert not result.fell, result.fall_reason
    reference = mw.simulate(6.0, mw.Command(speed=0.2))
    travelled = result.com_measured_in_world[-1, 0] - result.com_measured_in_world[0, 0]
    expected = reference.com_position_in_world[-1, 0] - reference.com_position_in_world[0, 0]
    assert travelled == pytest.approx(expected, rel=0.1)
    assert abs(result.com_measured_in_world[-1, 1]) < 0.03


def test_a_push_is_survived_and_a_huge_one_is_a_fall() -> None:
    """Walking at 0.15 m/s: Δv = 0.3 m/s sideways is survived; Δv = 2 m/s is a fall, reported with a reason."""
    push = mw.Push.from_velocity_change(2.0, 0.3, math.pi / 2, MASS_KG, 0.1)
    result = run_physics(mw.Parameters(), mw.Command(speed=0.15), pushes=[push], duration_s=5.0)
    assert not result.fell, result.fall_reason
    assert np.max(result.push_force_in_world[:, 1]) == pytest.approx(push.force_n)
    huge = mw.Push.from_velocity_change(2.0, 2.0, math.pi / 2, MASS_KG, 0.1)
    fallen = run_physics(mw.Parameters(), mw.Command(speed=0.15), pushes=[huge], duration_s=5.0)
    assert fallen.fell and 2.0 < fallen.fall_time_s < 4.0
    assert "tilted" in fallen.fall_reason or "pelvis" in fallen.fall_reason or "point-mass" in fallen.fall_reason
    assert fallen.n == pytest.approx(fallen.simulated_s * 1000, abs=2)  # logs kept up to the fall
    assert any(e.kind == "fall" for e in fallen.events)


def test_save_writes_the_channels_and_plot_shows_rms(stepping: PhysicsResult, tmp_path: Path) -> None:
    """save() writes one CSV column per channel component and a summary; the figure writes a PNG."""
    folder = stepping.save(tmp_path / "run")
    header = (folder / "physics.csv").read_text(encoding="utf-8").splitlines()[0].split(",")
    assert len(header) == sum(max(1, len(c)) for c in PHYSICS_CHANNELS.values())
    assert "zmp_measured_in_world.x" in header and "com_point_mass_in_world.y" in header
    table = np.loadtxt(folder / "physics.csv", delimiter=",", skiprows=1)
    assert table.shape[0] == stepping.n
    assert (folder / "physics_summary.json").exists() and (folder / "physics_events.csv").exists()
    figure = plot_physics(stepping, tmp_path / "physics.png")
    labels = [t.get_text() for ax in figure.axes for t in (ax.get_legend().get_texts() if ax.get_legend() else [])]
    assert any("RMS diff" in label and "mm" in label for label in labels)
    assert (tmp_path / "physics.png").stat().st_size > 10_000


# ---------------------------------------------------------------------- long runs (MORPHWALK_LONG=1)
@pytest.mark.long
@pytest.mark.skipif(not LONG, reason="long physics run: set MORPHWALK_LONG=1")
@pytest.mark.parametrize("name", ["step-in-place", "figure-eight", "sim-a"])
def test_long_physics_runs_do_not_fall(name: str) -> None:
    """30 s stepping in place, the figure-eight at 0.2 m/s, Simulation A: no fall in MuJoCo."""
    if name == "step-in-place":
        result = run_physics(mw.Parameters(), mw.Command(step=True), duration_s=30.0)
    elif name == "figure-eight":
        result = run_physics(mw.Parameters(), mw.Command(speed=0.2), path=mw.figure_eight(), duration_s=40.0)
    else:
        schedule = mw.CommandSchedule.random(0, duration_s=40.0, stop_at_s=36.0)
        result = run_physics(mw.Parameters(), schedule, duration_s=40.0)
    assert not result.fell, result.fall_reason
    assert result.com_rms_difference_m < 0.01
    assert result.zmp_rms_difference_m < 0.04

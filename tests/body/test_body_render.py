"""Kinematic playback of point-mass runs through the whole-body IK, and the MP4 rendering."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.body import default_humanoid, leg_forward_kinematics, posture_com
from morphwalk.body.kinematics import Pose, rotation_z
from morphwalk.body.render import RenderingError, body_trajectory, gl_backend
from morphwalk.body.whole_body import Posture

MODEL = default_humanoid()


@pytest.fixture(scope="module")
def walking_runs() -> dict[str, mw.SimulationResult]:
    return {
        "straight": mw.simulate(6.0, mw.Command(speed=0.2)),
        "arc": mw.simulate(6.0, mw.Command(speed=0.2, curvature=1.0)),
        "in-place": mw.simulate(4.0, mw.Command(step=True)),
    }


@pytest.mark.parametrize("name", ["straight", "arc", "in-place"])
def test_ik_com_residual_is_below_a_millimetre_along_a_walking_run(walking_runs, name) -> None:
    """Every video sample's whole-body COM is within 1 mm of the point mass (in fact 1e-9 m)."""
    trajectory = body_trajectory(walking_runs[name], fps=30.0)
    assert trajectory.time_s.size >= 30 * 4 - 1
    assert trajectory.max_com_residual_m < 1e-3
    assert trajectory.max_com_residual_m < 1e-8  # [m] the solver's tolerance is 1e-9 m


def test_playback_puts_the_soles_where_the_controller_has_them(walking_runs) -> None:
    """Forward kinematics of the played postures: COM at (x, y, 0.26) and soles at the logged poses."""
    result = walking_runs["arc"]
    trajectory = body_trajectory(result, fps=10.0)
    for qpos, i in zip(trajectory.qpos[::5], trajectory.sample_index[::5], strict=True):
        w, z = qpos[3], qpos[6]
        pelvis = Pose(qpos[:3], rotation_z(2.0 * math.atan2(z, w)))
        posture = Posture(pelvis, qpos[7:13], qpos[13:19])
        np.testing.assert_allclose(posture_com(MODEL, posture),
                                   [*result.com_position_in_world[i], result.parameters.controller.com_height_m],
                                   atol=1e-8)
        for side, angles in (("left", qpos[7:13]), ("right", qpos[13:19])):
            sole = leg_forward_kinematics(MODEL, side, pelvis, angles).sole_pose.position
            x, y, _ = getattr(result, f"{side}_foot_pose_in_world")[i]
            height = getattr(result, f"{side}_foot_height_m")[i]
            np.testing.assert_allclose(sole, [x, y, height], atol=1e-7)


def test_subsampling_follows_fps_and_speedup(walking_runs) -> None:
    """At 30 fps and 3x speed-up a 6 s run gives 60 samples, 0.1 s of simulated time apart."""
    trajectory = body_trajectory(walking_runs["straight"], fps=30.0, speedup=3.0)
    assert abs(trajectory.time_s.size - 60) <= 1
    np.testing.assert_allclose(np.diff(trajectory.time_s), 0.1, atol=1.5e-3)


def _backend_or_skip() -> str:
    pytest.importorskip("mujoco", reason="MuJoCo is an optional extra: pip install 'morphwalk[mujoco]'")
    pytest.importorskip("imageio_ffmpeg", reason="writing MP4 needs imageio-ffmpeg: pip install imageio-ffmpeg")
    try:
        return gl_backend()
    except RenderingError as exc:
        pytest.skip(f"no offscreen OpenGL backend: {exc}")


def test_render_body_video_writes_an_mp4_of_the_walk(tmp_path: Path) -> None:
    """A 2 s walk at 2x speed-up and 15 fps is 15 frames of 160x120 that change from frame to frame."""
    _backend_or_skip()
    import imageio_ffmpeg

    from morphwalk.body.render import render_body_video

    result = mw.simulate(2.0, mw.Command(speed=0.2))
    path = render_body_video(result, tmp_path / "walk.mp4", speedup=2.0, fps=15, width=160, height=120)
    assert path.exists() and path.stat().st_size > 1000
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    assert tuple(meta["size"]) == (160, 120)
    frames = [np.frombuffer(f, dtype=np.uint8).reshape(120, 160, 3) for f in reader]
    assert abs(len(frames) - 15) <= 1
    assert frames[0].std() > 10.0  # [grey levels] not a blank image
    assert np.abs(frames[-1].astype(int) - frames[0].astype(int)).mean() > 0.5  # the robot moved


def test_frames_show_the_robot_in_the_middle(tmp_path: Path) -> None:
    """The camera follows the COM: the robot (darker than the floor and sky mix) is near the image centre."""
    _backend_or_skip()
    from morphwalk.body.render import iter_body_frames

    result = mw.simulate(3.0, mw.Command(speed=0.2))
    frames = list(iter_body_frames(result, speedup=3.0, fps=2, width=160, height=120))
    assert len(frames) >= 2
    for frame in (frames[0], frames[-1]):
        centre = frame[30:100, 60:100].astype(float)
        # The robot's blue-grey links differ from the checker floor: the centre has more colour spread.
        assert np.std(centre) > 5.0

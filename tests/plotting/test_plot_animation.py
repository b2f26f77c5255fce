"""Tests of the top-view animation: frame sampling, camera, artists, MP4 and GIF output."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from PIL import Image

from morphwalk.plotting import animation, render_animation
from morphwalk.plotting.animation import _TopViewScene, frame_times_s

imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")


@pytest.fixture(scope="module")
def short_walk(make_result):
    """A 3 s synthetic walk with a push at 1.5 s."""
    return make_result(duration_s=3.0, push=(1.5, 6.0, math.pi / 2, 0.1))


def _polygon_area(points):
    x, y = np.asarray(points)[:, 0], np.asarray(points)[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1)))


def test_frame_times_subsample_the_log():
    """One frame every speedup/fps seconds; capped at max_frames, spread over the run."""
    time_s = np.arange(0.0, 6.0005, 0.001)  # 6001 samples
    times = frame_times_s(time_s, speedup=1.0, fps=25, max_frames=1500)
    assert len(times) == 151
    np.testing.assert_allclose(np.diff(times), 0.04)
    assert len(frame_times_s(time_s, speedup=2.0, fps=25, max_frames=1500)) == 76
    capped = frame_times_s(time_s, speedup=1.0, fps=25, max_frames=40)
    assert len(capped) == 40 and capped[0] == 0.0 and capped[-1] == pytest.approx(6.0)


def test_mp4_has_the_expected_frames_and_size(tmp_path, short_walk):
    """The MP4 exists, holds one frame per 1/fps of video, at the requested size, written atomically."""
    path = render_animation(short_walk, tmp_path / "walk.mp4", speedup=2.0, fps=10, size_px=(320, 240))
    assert path == tmp_path / "walk.mp4"
    assert path.stat().st_size > 1000
    assert os.listdir(tmp_path) == ["walk.mp4"]
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert frames == 16  # 3 s of walk at 2x speed, 10 fps: frames at 0, 0.2, ..., 3.0 s
    assert seconds == pytest.approx(1.6, abs=0.05)
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    assert tuple(meta["size"]) == (320, 240)
    reader.close()


def test_odd_sizes_are_rounded_up_to_even(tmp_path, short_walk):
    """H.264 needs even sizes: 321 x 241 becomes 322 x 242."""
    path = render_animation(short_walk, tmp_path / "odd.mp4", speedup=3.0, fps=5, size_px=(321, 241))
    reader = imageio_ffmpeg.read_frames(str(path))
    assert tuple(next(reader)["size"]) == (322, 242)
    reader.close()


def test_gif_when_asked_for(tmp_path, short_walk):
    """A .gif path gives a GIF (Pillow) with one frame per sampled time."""
    path = render_animation(short_walk, tmp_path / "walk.gif", speedup=3.0, fps=5, size_px=(200, 160))
    with Image.open(path) as image:
        assert image.format == "GIF"
        assert image.size == (200, 160)
        assert image.n_frames == 6
    assert os.listdir(tmp_path) == ["walk.gif"]


def test_gif_fallback_without_imageio_ffmpeg(tmp_path, short_walk, monkeypatch):
    """Without imageio-ffmpeg an MP4 request writes a GIF beside it, with a warning naming the extra."""
    monkeypatch.setattr(animation, "_ffmpeg_executable", lambda: None)
    with pytest.warns(UserWarning, match=r'pip install "morphwalk\[video\]"'):
        path = render_animation(short_walk, tmp_path / "walk.mp4", speedup=3.0, fps=5, size_px=(200, 160))
    assert path == tmp_path / "walk.gif"
    with Image.open(path) as image:
        assert image.n_frames == 6
    assert os.listdir(tmp_path) == ["walk.gif"]


def test_bad_arguments_are_refused(tmp_path, short_walk):
    """Non-positive speedup / fps / max_frames are refused with the name and the value."""
    with pytest.raises(ValueError, match="speedup must be > 0, got 0"):
        render_animation(short_walk, tmp_path / "x.mp4", speedup=0)
    with pytest.raises(ValueError, match="fps must be > 0, got -1"):
        render_animation(short_walk, tmp_path / "x.mp4", fps=-1)
    assert os.listdir(tmp_path) == []


def test_failed_encoding_leaves_no_file(tmp_path, short_walk, monkeypatch):
    """If ffmpeg fails, the error says so and no partial or temporary file is left."""
    monkeypatch.setattr(animation, "_ffmpeg_executable", lambda: "false")  # exits 1 at once
    with pytest.raises(RuntimeError, match="ffmpeg failed with exit code 1"):
        render_animation(short_walk, tmp_path / "walk.mp4", speedup=3.0, fps=5, size_px=(200, 160))
    assert os.listdir(tmp_path) == []


def test_scene_camera_feet_and_support_polygon(make_result):
    """The camera follows the COM; feet are to scale; the support polygon is the hull of the soles down."""
    walk = make_result(duration_s=6.0, push=(2.1, 6.0, math.pi / 2, 0.1))
    scene = _TopViewScene(walk, (300, 300), window_m=0.5, speedup=1.0)
    assert scene.follow
    length_m, width_m = walk.parameters.robot.sole_length_m, walk.parameters.robot.sole_width_m
    for time_s in (1.0, 4.0):
        scene.update(time_s)
        i = int(np.searchsorted(walk.time_s, time_s + 1e-9, side="right")) - 1
        centre = (np.mean(scene.ax.get_xlim()), np.mean(scene.ax.get_ylim()))
        assert np.hypot(*(np.subtract(centre, walk.com_position_in_world[i]))) < 0.05  # smoothed COM
        assert np.ptp(scene.ax.get_ylim()) == pytest.approx(0.5)
        np.testing.assert_allclose(scene.com_marker.get_xydata()[0], walk.com_position_in_world[i])
        np.testing.assert_allclose(scene.zmp_marker.get_xydata()[0], walk.zmp_in_world[i])
        assert _polygon_area(scene.feet["left"].get_xy()[:4]) == pytest.approx(length_m * width_m)
    # Single support (left foot down, right lifted): the support polygon is the left sole.
    single = int(np.flatnonzero((walk.support_phase == 1) & ~walk.right_contact)[50])
    scene.update(walk.time_s[single])
    assert _polygon_area(scene.support.get_xy()) == pytest.approx(length_m * width_m)
    assert scene.height_text["right"].get_text().endswith(" mm")
    assert scene.feet["right"].get_alpha() < scene.feet["left"].get_alpha()
    # Double support: the hull of both soles is larger than both soles together.
    double = int(np.flatnonzero(walk.left_contact & walk.right_contact)[200])
    scene.update(walk.time_s[double])
    assert _polygon_area(scene.support.get_xy()) > 2 * length_m * width_m
    assert scene.height_text["left"].get_text() == scene.height_text["right"].get_text() == ""
    # During the push its arrow is shown, head at the COM.
    push = int(np.flatnonzero(np.hypot(*walk.push_force_in_world.T) > 0)[3])
    scene.update(walk.time_s[push])
    assert scene.push_arrow.get_visible()
    np.testing.assert_allclose(scene.push_arrow.xy, walk.com_position_in_world[push])
    # Footprints placed later than the frame are invisible; older ones fade.
    alphas = scene.footprints.get_facecolor()[:, 3]
    future = scene.footprint_time_s > walk.time_s[push]
    assert np.all(alphas[future] == 0.0) and np.all(alphas[~future] > 0.0)
    assert alphas[~future][0] < alphas[~future][-1]


@pytest.mark.parametrize("size_px", [(300, 300), (640, 360), (360, 640)])
def test_equal_scale_on_both_axes(make_result, size_px):
    """Metres per pixel are the same along x and y, whatever the video's shape."""
    walk = make_result(duration_s=3.0)
    scene = _TopViewScene(walk, size_px, window_m=0.8, speedup=1.0)
    for time_s in (0.0, 2.0):
        scene.update(time_s)
        scene.render_rgba()
        box = scene.ax.get_window_extent()
        x_m_per_px = np.ptp(scene.ax.get_xlim()) / box.width
        y_m_per_px = np.ptp(scene.ax.get_ylim()) / box.height
        assert x_m_per_px == pytest.approx(y_m_per_px, rel=1e-9)
        assert np.ptp(scene.ax.get_ylim()) == pytest.approx(0.8)


def test_whole_walk_in_view_when_small(make_result):
    """A walk that fits in the window is shown whole, with a fixed camera."""
    walk = make_result(duration_s=3.0, speed_m_s=0.05)
    scene = _TopViewScene(walk, (300, 300), window_m=1.2, speedup=1.0)
    assert not scene.follow
    limits = (scene.ax.get_xlim(), scene.ax.get_ylim())
    scene.update(2.5)
    assert (scene.ax.get_xlim(), scene.ax.get_ylim()) == limits
    assert limits[0][0] < walk.com_position_in_world[:, 0].min()
    assert limits[0][1] > walk.com_position_in_world[:, 0].max()


def test_frames_update_artists_in_place(make_result):
    """Frames reuse the scene's artists (what keeps a frame cheap): 60 frames add no artist to the axes.

    The frame rate itself is a machine figure, measured by benchmarks/bench_single.py, not asserted here.
    """
    walk = make_result(duration_s=20.0, dt_s=0.001, curvature_1_m=0.3)
    scene = _TopViewScene(walk, (720, 720), window_m=1.2, speedup=1.0)
    scene.update(0.0)
    scene.render_rgba()
    counts = (len(scene.ax.get_children()), len(scene.figure.get_children()))
    for frame_time_s in np.linspace(0.0, 20.0, 60):
        scene.update(frame_time_s)
        buffer = scene.render_rgba()
    assert np.asarray(buffer).shape == (720, 720, 4)
    assert (len(scene.ax.get_children()), len(scene.figure.get_children())) == counts


def test_long_gifs_are_shrunk_to_bound_memory():
    """GIF frames stay in memory: 1500 frames of 720 x 720 are halved, short GIFs are kept whole."""
    assert animation.gif_reduction(1500, (720, 720)) == 2
    assert animation.gif_reduction(6, (200, 160)) == 1
    factor = animation.gif_reduction(5000, (1280, 720))
    assert 5000 * 1280 * 720 / factor**2 <= animation._GIF_MEMORY_BYTES


def test_a_run_without_footprints_still_renders(tmp_path, make_result):
    """A result whose footprint list is empty (e.g. a bare log) animates without error."""
    walk = make_result(duration_s=1.0)
    walk.footprints = []
    path = render_animation(walk, tmp_path / "bare.mp4", fps=5, size_px=(160, 160))
    assert imageio_ffmpeg.count_frames_and_secs(str(path))[0] == 6

"""The plots on real simulator runs (a 3 s straight walk, and the same walk pushed sideways)."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from matplotlib.patches import Rectangle

pytest.importorskip("morphwalk.simulator")
import morphwalk
from morphwalk.plotting import (
    plot_push_comparison,
    plot_time_series,
    plot_top_view,
    render_animation,
    save_figures,
)


@pytest.fixture(scope="module")
def straight_walk():
    """3 s of straight walking at 0.15 m/s with the default parameters."""
    return morphwalk.simulate(3.0, morphwalk.Command(speed=0.15))


@pytest.fixture(scope="module")
def pushed_walk():
    """The same walk pushed to the left (Δv = 0.15 m/s) at 1.5 s."""
    mass_kg = morphwalk.Parameters().robot.mass_kg
    push = morphwalk.Push.from_velocity_change(1.5, 0.15, math.pi / 2, mass_kg)
    return morphwalk.simulate(3.0, morphwalk.Command(speed=0.15), pushes=[push])


def test_top_view_of_a_real_run(straight_walk):
    """Every footprint of the run is drawn to the robot's sole size; the walk steps forward."""
    assert not straight_walk.fell and len(straight_walk.footprints) >= 6
    ax = plot_top_view(straight_walk).axes[0]
    rectangles = [p for p in ax.patches if isinstance(p, Rectangle) and (p.get_gid() or "").startswith("footprint-")]
    assert len(rectangles) == len(straight_walk.footprints)
    robot = straight_walk.parameters.robot
    assert {(r.get_width(), r.get_height()) for r in rectangles} == {(robot.sole_length_m, robot.sole_width_m)}
    com = next(line for line in ax.get_lines() if line.get_label() == "COM")
    assert com.get_xdata()[-1] > 0.2  # 0.15 m/s for about 2.5 s


def test_time_series_of_a_real_run(straight_walk):
    """The time series of a real run: both single-support phases occur and the feet lift to h_max."""
    figure = plot_time_series(straight_walk)
    assert len(figure.axes) == 5
    gids = {c.get_gid() for c in figure.axes[0].collections}
    assert {"support-left", "support-right", "support-double"} <= gids
    heights = next(line for line in figure.axes[3].get_lines() if line.get_label() == "left foot")
    assert np.max(heights.get_ydata()) == pytest.approx(1000.0 * straight_walk.parameters.robot.max_lift_height_m,
                                                        rel=0.05)


def test_push_comparison_and_files_of_a_real_run(tmp_path, pushed_walk, straight_walk):
    """A real push is found in the events and compared with the unpushed run; the PNGs are written."""
    figure = plot_push_comparison(pushed_walk, straight_walk, window_s=(-0.5, 1.4))
    arrows = [t for t in figure.axes[0].texts if t.get_gid() == "push-arrow"]
    assert len(arrows) == 1 and arrows[0].get_text() == "Δv 0.15 m/s"
    paths = save_figures(pushed_walk, tmp_path, unpushed=straight_walk)
    assert sorted(os.listdir(tmp_path)) == sorted(p.name for p in paths) == [
        "push_comparison.png", "time_series.png", "top_view.png",
    ]


def test_animation_of_a_real_run(tmp_path, pushed_walk):
    """A real run animates to the expected number of frames."""
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    path = render_animation(pushed_walk, tmp_path / "walk.mp4", speedup=2.0, fps=10, size_px=(320, 320))
    expected = math.floor(pushed_walk.duration_s / 0.2 + 1e-9) + 1
    assert imageio_ffmpeg.count_frames_and_secs(str(path))[0] == expected


def test_the_figure_of_a_long_run_draws_fewer_points_with_the_same_extremes():
    """A 10 s walk (10,001 samples): the drawn achieved speed and foot height have the log's extremes
    with at most about 4,000 points each."""
    from morphwalk.plotting.timeseries import speed_along_path_m_s

    walk = morphwalk.simulate(10.0, morphwalk.Command(speed=0.2))
    figure = plot_time_series(walk)
    speed = speed_along_path_m_s(walk)
    line = next(line for line in figure.axes[0].get_lines() if line.get_label() == "achieved along path")
    assert len(line.get_ydata()) <= 4002 < len(speed)
    assert (np.max(line.get_ydata()), np.min(line.get_ydata())) == (np.max(speed), np.min(speed))
    heights = next(line for line in figure.axes[3].get_lines() if line.get_label() == "left foot")
    assert np.max(heights.get_ydata()) == 1000.0 * np.max(walk.left_foot_height_m)

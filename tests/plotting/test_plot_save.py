"""Tests of save_figures and of the atomic file writes."""

from __future__ import annotations

import os

import pytest
from PIL import Image

from morphwalk.plotting import save_figures
from morphwalk.plotting._style import write_atomically


def test_writes_the_two_figures_without_unpushed(tmp_path, synthetic_result):
    """Top view and time series as PNGs at 150 dpi; nothing else is left in the folder."""
    out_dir = tmp_path / "figures"  # created on demand
    paths = save_figures(synthetic_result, out_dir)
    assert [p.name for p in paths] == ["top_view.png", "time_series.png"]
    assert sorted(os.listdir(out_dir)) == ["time_series.png", "top_view.png"]
    with Image.open(out_dir / "time_series.png") as image:
        assert image.format == "PNG"
        assert image.size == (11 * 150, 11 * 150)  # 11 x 11 inch at 150 dpi
    with Image.open(out_dir / "top_view.png") as image:
        assert image.size[0] == 9 * 150


def test_writes_the_push_comparison_with_unpushed(tmp_path, pushed_pair):
    """With the unpushed run and a push, the comparison is written too."""
    pushed, unpushed = pushed_pair
    paths = save_figures(pushed, tmp_path, unpushed=unpushed)
    assert [p.name for p in paths] == ["top_view.png", "time_series.png", "push_comparison.png"]
    assert sorted(os.listdir(tmp_path)) == ["push_comparison.png", "time_series.png", "top_view.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)


def test_no_comparison_when_the_run_has_no_push(tmp_path, synthetic_result):
    """An unpushed reference alone does not make a comparison."""
    paths = save_figures(synthetic_result, tmp_path, unpushed=synthetic_result)
    assert [p.name for p in paths] == ["top_view.png", "time_series.png"]


def test_atomic_write_replaces_and_cleans_up(tmp_path):
    """The file appears complete, with the usual permissions; a failed write leaves the old file and no temp."""
    target = tmp_path / "a.txt"
    old_umask = os.umask(0o022)
    try:
        write_atomically(target, lambda temporary: temporary.write_text("first"))
    finally:
        os.umask(old_umask)
    assert target.read_text() == "first"
    assert target.stat().st_mode & 0o777 == 0o644

    def failing(temporary):
        temporary.write_text("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        write_atomically(target, failing)
    assert target.read_text() == "first"
    assert os.listdir(tmp_path) == ["a.txt"]

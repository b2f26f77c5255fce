"""The run directory: named after the scenario and the time, built aside and renamed into place."""

from __future__ import annotations

import datetime as dt
from pathlib import Path

import pytest

from morphwalk.rundir import RunDirectory, RunDirectoryError, default_run_dir, safe_name

NOON = dt.datetime(2025, 1, 2, 12, 30, 5)


def test_default_name_has_the_time_and_avoids_collisions(tmp_path: Path) -> None:
    """runs/<name>-<YYYYmmdd-HHMMSS>, then -2, -3 when two runs start in the same second."""
    first = default_run_dir("sim-a", tmp_path, NOON)
    assert first == tmp_path / "sim-a-20250102-123005"
    first.mkdir()
    assert default_run_dir("sim-a", tmp_path, NOON) == tmp_path / "sim-a-20250102-123005-2"
    assert safe_name("my run/ü 1") == "my-run-1"
    assert safe_name("///") == "run"


def test_commit_renames_and_an_exception_discards(tmp_path: Path) -> None:
    """Files appear under the final name only at commit; leaving the block on an error leaves nothing."""
    final = tmp_path / "runs" / "a"
    run_dir = RunDirectory(final)
    with run_dir as staging:
        (staging / "x.txt").write_text("x")
        assert not final.exists() and staging.parent == final.parent and staging.name.startswith(".a.")
        assert run_dir.commit() == final
    assert (final / "x.txt").read_text() == "x"
    assert final.stat().st_mode & 0o777 != 0o700            # the modes of an ordinary folder
    other = tmp_path / "runs" / "b"
    with pytest.raises(ValueError, match="boom"), RunDirectory(other) as staging:
        (staging / "half.txt").write_text("half")
        raise ValueError("boom")
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["a"]


def test_existing_targets(tmp_path: Path) -> None:
    """A file or a non-empty folder is refused; an empty folder is fine."""
    (tmp_path / "file").write_text("")
    with pytest.raises(RunDirectoryError, match="not a directory"):
        RunDirectory(tmp_path / "file")
    (tmp_path / "empty").mkdir()
    run_dir = RunDirectory(tmp_path / "empty")
    with run_dir as staging:
        (staging / "y.txt").write_text("y")
        run_dir.commit()
    assert (tmp_path / "empty" / "y.txt").is_file()
    with pytest.raises(RunDirectoryError, match="already exists"):
        RunDirectory(tmp_path / "empty")
    with pytest.raises(RunDirectoryError, match="not a morphwalk run directory"):
        RunDirectory(tmp_path / "empty", overwrite=True)

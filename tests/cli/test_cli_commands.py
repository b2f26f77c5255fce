"""``morphwalk list``, ``show``, ``plot``, ``validate`` and ``--version``."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from morphwalk import __version__, cli
from morphwalk.scenarios import builtin_names, load_scenario


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A short figure-eight run (a given path) to show and re-plot."""
    out = tmp_path_factory.mktemp("runs") / "fig8"
    assert cli.main(["run", "figure-eight", "--duration", "2", "--no-video", "--quiet", "--out", str(out)]) == 0
    return out


def test_version() -> None:
    """--version prints the package version."""
    proc = subprocess.run([sys.executable, "-m", "morphwalk", "--version"], capture_output=True, text=True,
                          check=False)
    assert proc.returncode == 0
    assert proc.stdout.strip() == f"morphwalk {__version__}"


def test_list(capsys: pytest.CaptureFixture[str]) -> None:
    """list shows every built-in with its description; --json gives the same as data."""
    assert cli.main(["list"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [line.split()[0] for line in lines] == builtin_names()
    assert any(line.startswith("sim-a") and "Simulation A" in line for line in lines)
    assert cli.main(["list", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in rows] == builtin_names()
    assert all(r["description"] for r in rows)


def test_show(run_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """show prints the summary as aligned lines, or exactly summary.json with --json."""
    assert cli.main(["show", str(run_dir)]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].split() == ["scenario", "figure-eight"]
    assert any(line.split()[:2] == ["fell", "no"] for line in out.splitlines())
    assert cli.main(["show", str(run_dir), "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert shown == json.loads((run_dir / "summary.json").read_text())
    assert cli.main(["show", str(run_dir / "summary.json")]) == 0


def test_plot_redraws_the_figures_from_saved_data(run_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """plot re-draws top_view.png and time_series.png from the saved files."""
    for name in ("top_view.png", "time_series.png"):
        (run_dir / name).unlink()
    assert cli.main(["plot", str(run_dir)]) == 0
    printed = capsys.readouterr().out.split()
    for name in ("top_view.png", "time_series.png"):
        assert (run_dir / name).stat().st_size > 1000
        assert str(run_dir / name) in printed
    other = run_dir.parent / "figures"
    assert cli.main(["plot", str(run_dir), "--out", str(other), "--quiet"]) == 0
    assert (other / "top_view.png").is_file()


def test_validate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """validate checks files and built-ins without running: ok lines, errors, exit 2 if any is bad."""
    good = tmp_path / "good.toml"
    good.write_text('name = "g"\nduration_s = 3\n[commands]\nentries = [{time_s = 0, speed = 0.1}]\n')
    bad = tmp_path / "bad.toml"
    bad.write_text("[outputs]\nfsp = 3\n")
    assert cli.main(["validate", str(good), "sim-b"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"ok: {good}: g, 3 s, 1 command entries, path none, 0 pushes"
    assert out[1].startswith("ok: sim-b (built-in): sim-b, 40 s") and "7 pushes" in out[1]
    assert cli.main(["validate", str(good), str(bad)]) == 2
    captured = capsys.readouterr()
    assert captured.out.startswith("ok: ")
    assert captured.err.strip() == (f"error: {bad}: outputs.fsp: unknown key 'fsp'; did you mean 'fps'? (known: "
                                    "video, figures, speedup, fps, max_frames, compare_unpushed, log_rate_hz, stream)")
    assert not list(tmp_path.glob("runs"))


def test_validate_resolved_prints_the_resolved_scenario(capsys: pytest.CaptureFixture[str]) -> None:
    """validate --resolved prints the TOML a run would write (random entries expanded)."""
    assert cli.main(["validate", "sim-a", "--resolved"]) == 0
    data = tomllib.loads(capsys.readouterr().out)
    assert data == load_scenario("sim-a").to_dict()
    assert data["commands"]["type"] == "schedule"

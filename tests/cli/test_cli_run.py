"""``morphwalk run`` driven as a user would: a subprocess for the key paths, ``main()`` for the rest."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

from morphwalk import cli
from morphwalk.scenarios import builtin_names

SUMMARY_KEYS = {"fell", "fall_time_s", "fall_reason", "distance_m", "mean_speed_error", "lateral_error_rms_m", "steps",
                "step_period_s", "step_length_m", "simulated_s", "wall_time_s", "scenario", "morphwalk_version",
                "seed", "interrupted", "files"}
DATA_FILES = {"summary.json", "trajectory.csv", "events.json", "footprints.csv", "scenario.toml"}
FIGURES = {"top_view.png", "time_series.png"}


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.pop(cli.PROGRESS_ENV, None)
    env["MPLBACKEND"] = "Agg"
    return env


def morphwalk(*args: str, cwd: Path, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    """Run ``python -m morphwalk ARGS`` in ``cwd``."""
    return subprocess.run([sys.executable, "-m", "morphwalk", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env=_env(), check=False)


def _summary(run_dir: Path) -> dict:
    return json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))


def _no_partial_dirs(folder: Path) -> bool:
    return not [p for p in folder.rglob("*.partial")]


@pytest.mark.parametrize("name", builtin_names())
def test_every_builtin_runs_and_writes_everything(name: str, tmp_path: Path) -> None:
    """A short run of each built-in exits 0 and writes the data, the resolved scenario and the figures."""
    proc = morphwalk("run", name, "--duration", "1.5", "--no-video", "--out", "out", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "out"
    files = {p.name for p in out.iterdir()}
    assert files >= DATA_FILES | FIGURES
    assert "animation.mp4" not in files and "animation.gif" not in files
    summary = _summary(out)
    assert set(summary) >= SUMMARY_KEYS
    assert summary["fell"] is False and summary["interrupted"] is False
    assert summary["scenario"] == name
    assert summary["simulated_s"] == pytest.approx(1.5, abs=0.01)
    assert set(summary["files"]) == {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert name in proc.stdout and "no fall" in proc.stdout
    assert "\r" not in proc.stderr                      # no progress bar: stderr is not a terminal
    assert _no_partial_dirs(tmp_path)


def test_resolved_scenario_reproduces_the_trajectory_byte_for_byte(tmp_path: Path) -> None:
    """Re-running RUN_DIR/scenario.toml gives the same trajectory.csv, with random commands and --set overrides."""
    first = morphwalk("run", "sim-a", "--duration", "4", "--no-video", "--set", "controller.q_w=1.4",
                      "--set", "limits.max_acceleration_m_s2=0.4", "--seed", "5", "--out", "a", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    resolved = tomllib.loads((tmp_path / "a" / "scenario.toml").read_text(encoding="utf-8"))
    assert resolved["parameters"]["controller"]["q_w"] == 1.4
    assert resolved["parameters"]["limits"]["max_acceleration_m_s2"] == 0.4
    assert resolved["seed"] == 5 and resolved["duration_s"] == 4.0
    assert resolved["commands"]["type"] == "schedule" and len(resolved["commands"]["entries"]) >= 10
    second = morphwalk("run", "a/scenario.toml", "--out", "b", cwd=tmp_path)
    assert second.returncode == 0, second.stderr
    a, b = tmp_path / "a", tmp_path / "b"
    assert (a / "trajectory.csv").read_bytes() == (b / "trajectory.csv").read_bytes()
    assert (a / "footprints.csv").read_bytes() == (b / "footprints.csv").read_bytes()
    assert _summary(b)["scenario"] == "sim-a"
    body = [(d / "scenario.toml").read_text().split("\n\n", 1)[1] for d in (a, b)]    # without the header
    assert body[0] == body[1]


def test_random_pushes_are_expanded_and_reproduced(tmp_path: Path) -> None:
    """sim-b: the random pushes land in scenario.toml as [[pushes]]; the unpushed comparison run is saved."""
    first = morphwalk("run", "sim-b", "--duration", "6.5", "--no-video", "--out", "a", "--json", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    summary = json.loads(first.stdout)
    assert summary == _summary(tmp_path / "a")
    assert summary["pushes"] == 1 and summary["unpushed"]["fell"] is False
    a = tmp_path / "a"
    assert (a / "push_comparison.png").is_file() and (a / "unpushed" / "trajectory.csv").is_file()
    resolved = tomllib.loads((a / "scenario.toml").read_text(encoding="utf-8"))
    assert "pushes_random" not in resolved
    assert [p["start_s"] for p in resolved["pushes"]] == [5.0]
    second = morphwalk("run", str(a), "--out", "b", "--no-video", "--quiet", cwd=tmp_path)
    assert second.returncode == 0, second.stderr
    assert second.stdout == ""
    assert (a / "trajectory.csv").read_bytes() == (tmp_path / "b" / "trajectory.csv").read_bytes()
    (a / "push_comparison.png").unlink()                  # plot re-draws it from unpushed/
    assert cli.main(["plot", str(a), "--quiet"]) == 0
    assert (a / "push_comparison.png").stat().st_size > 1000


def test_default_run_directory_is_named_after_scenario_and_time(tmp_path: Path) -> None:
    """Without --out the run goes to runs/<scenario>-<YYYYmmdd-HHMMSS>/ and nothing else is left."""
    proc = morphwalk("run", "stand", "--duration", "0.5", "--no-video", "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    runs = list((tmp_path / "runs").iterdir())
    assert len(runs) == 1
    name = runs[0].name
    assert name.startswith("stand-") and len(name) == len("stand-20250101-120000")
    assert (runs[0] / "summary.json").is_file()


def test_a_fall_exits_1_and_still_writes_everything(tmp_path: Path) -> None:
    """A push too strong to recover from: exit 1, all files written, the summary says when and why."""
    (tmp_path / "fall.toml").write_text("""
        name = "fall"
        duration_s = 5
        [commands]
        entries = [{time_s = 0, speed = 0.15}]
        [[pushes]]
        start_s = 2.0
        delta_v_m_s = 1.5
        direction_deg = 90
    """)
    proc = morphwalk("run", "fall.toml", "--out", "out", "--no-video", cwd=tmp_path)
    assert proc.returncode == 1, proc.stderr
    summary = _summary(tmp_path / "out")
    assert summary["fell"] is True and summary["exit_code"] == 1
    assert 2.0 < summary["fall_time_s"] < 5.0 and summary["fall_reason"]
    assert {p.name for p in (tmp_path / "out").iterdir()} >= DATA_FILES | FIGURES
    assert "fell" in proc.stderr and "Traceback" not in proc.stderr


def test_video_is_rendered_unless_disabled(tmp_path: Path) -> None:
    """With video on (the default) the run also writes animation.mp4 (or .gif without ffmpeg)."""
    proc = morphwalk("run", "step-in-place", "--duration", "1", "--speedup", "2", "--out", "out", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    files = {p.name for p in (tmp_path / "out").iterdir()}
    assert files & {"animation.mp4", "animation.gif"}
    assert tomllib.loads((tmp_path / "out" / "scenario.toml").read_text())["outputs"]["speedup"] == 2.0


def test_sigint_keeps_the_completed_part(tmp_path: Path) -> None:
    """Ctrl-C (SIGINT) during a long run: exit 130, a complete run directory of the part done, reproducible."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "morphwalk", "run", "straight", "--duration", "900", "--no-video", "--out", "out"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env(),
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 60
        while proc.poll() is None and not list(tmp_path.glob(".out.*.partial/scenario.toml")):
            assert time.monotonic() < deadline, "the run never started"
            time.sleep(0.05)
        time.sleep(1.0)                                  # well into the simulation (about 20 s simulated)
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    out = tmp_path / "out"
    summary = _summary(out)
    assert summary["interrupted"] is True and summary["exit_code"] == 130
    assert 1.0 < summary["simulated_s"] < 900.0
    assert {p.name for p in out.iterdir()} >= DATA_FILES | FIGURES
    assert _no_partial_dirs(tmp_path)
    again = morphwalk("run", "out/scenario.toml", "--out", "again", "--no-video", "--quiet", cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert (out / "trajectory.csv").read_bytes() == (tmp_path / "again" / "trajectory.csv").read_bytes()


def test_interrupt_in_process_writes_the_completed_part(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    """A KeyboardInterrupt raised from the progress callback halfway: exit 130, the first half is kept."""
    original = cli.ProgressBar.__call__

    def interrupt_halfway(self: cli.ProgressBar, fraction: float) -> None:
        if fraction >= 0.5:
            raise KeyboardInterrupt
        original(self, fraction)

    monkeypatch.setattr(cli.ProgressBar, "__call__", interrupt_halfway)
    out = tmp_path / "out"
    code = cli.main(["run", "straight", "--duration", "4", "--out", str(out)])
    assert code == 130
    summary = _summary(out)
    assert summary["interrupted"] is True
    assert summary["simulated_s"] == pytest.approx(2.0, abs=0.1)
    assert summary["skipped"] == {"animation": "interrupted"}
    assert "the completed part of the requested 4 s" in (out / "scenario.toml").read_text()
    assert "interrupted at t = " in capsys.readouterr().err


def test_a_crash_leaves_no_run_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """An unexpected error while writing: the exception propagates, and no run (nor staging) folder is left."""
    from morphwalk import results

    def broken_save(self: results.SimulationResult, directory: Path) -> list[Path]:
        (Path(directory) / "trajectory.csv").write_text("half")
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(results.SimulationResult, "save", broken_save)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(RuntimeError, match="disk on fire"):
        cli.main(["run", "stand", "--duration", "0.2", "--no-video"])
    assert list((tmp_path / "runs").iterdir()) == []


def test_overwrite_replaces_an_existing_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    """--out onto a non-empty folder is refused (exit 2, untouched); --overwrite replaces a run, nothing else."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert cli.main(["run", "stand", "--duration", "0.2", "--no-video", "--out", str(out)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert [p.name for p in out.iterdir()] == ["keep.txt"]
    assert cli.main(["run", "stand", "--duration", "0.2", "--no-video", "--out", str(out), "--overwrite"]) == 2
    assert "not a morphwalk run directory" in capsys.readouterr().err     # --overwrite only replaces runs
    assert [p.name for p in out.iterdir()] == ["keep.txt"]
    (out / "keep.txt").unlink()
    assert cli.main(["run", "stand", "--duration", "0.2", "--no-video", "--quiet", "--out", str(out)]) == 0
    first = (out / "summary.json").read_text()
    assert cli.main(["run", "stand", "--duration", "0.3", "--no-video", "--quiet", "--out", str(out),
                     "--overwrite"]) == 0
    assert (out / "summary.json").read_text() != first
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    monkeypatch.chdir(out)
    assert cli.main(["run", "stand", "--duration", "0.2", "--no-video", "--out", ".", "--overwrite"]) == 2
    assert "the current folder" in capsys.readouterr().err


def test_progress_bar_draws_in_place_after_its_delay() -> None:
    """The bar (tqdm) is drawn with \\r after its delay with the simulated time and an ETA, ends with a
    newline, and stays silent before its delay or when disabled."""
    import io

    stream = io.StringIO()
    bar = cli.ProgressBar("demo", 10.0, stream, enabled=True, delay_s=0.0)
    for fraction in (0.0, 0.5, 1.0):
        bar(fraction)
    bar.close()
    text = stream.getvalue()
    assert text.count("\r") >= 2 and text.endswith("\n")
    assert "demo" in text and "100%" in text and "10.0/10.0 s sim" in text
    assert "<" in text.rsplit("\r", 1)[-1]                    # [elapsed<remaining]: the ETA
    quiet = io.StringIO()
    late = cli.ProgressBar("demo", 10.0, quiet, enabled=True, delay_s=60.0)
    late(0.5)
    late.close()
    off = cli.ProgressBar("demo", 10.0, quiet, enabled=False, delay_s=0.0)
    off(0.5)
    off.close()
    assert quiet.getvalue() == ""
    assert off.fraction == 0.5


def test_progress_can_be_forced_and_quiet_silences_everything(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    """--progress draws the bar even off a terminal; --quiet prints nothing at all."""
    monkeypatch.setitem(cli.ProgressBar.__init__.__kwdefaults__, "delay_s", 0.0)   # draw at once
    assert cli.main(["run", "stand", "--duration", "1", "--no-video", "--progress", "--out",
                     str(tmp_path / "a")]) == 0
    captured = capsys.readouterr()
    assert "\r" in captured.err and "100%" in captured.err
    assert cli.main(["run", "stand", "--duration", "1", "--no-video", "--progress", "--quiet", "--out",
                     str(tmp_path / "b")]) == 0
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""


def test_parquet_is_written_when_pyarrow_is_there(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """With pyarrow importable the trajectory is also written as trajectory.parquet, the same numbers as the
    CSV (NaN as null), without importing pandas; without pyarrow it is left out."""
    pq = pytest.importorskip("pyarrow.parquet")
    out = tmp_path / "out"
    assert cli.main(["run", "stand", "--duration", "0.2", "--no-video", "--quiet", "--out", str(out)]) == 0
    assert "trajectory.parquet" in _summary(out)["files"]
    table = pq.read_table(out / "trajectory.parquet")
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    csv = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert table.num_rows == len(csv) == 200 and table.column_names == header      # 0.2 s at 1 kHz
    for j, name in enumerate(header):
        assert np.array_equal(table.column(name).to_numpy(zero_copy_only=False).astype(float), csv[:, j],
                              equal_nan=True), name
    assert table.column("zmp_phase").null_count == int(np.isnan(csv[:, header.index("zmp_phase")]).sum())
    real_find_spec = cli.importlib.util.find_spec
    monkeypatch.setattr(cli.importlib.util, "find_spec",
                        lambda name: None if name == "pyarrow" else real_find_spec(name))
    bare = tmp_path / "bare"
    assert cli.main(["run", "stand", "--duration", "0.2", "--no-video", "--quiet", "--out", str(bare)]) == 0
    assert "trajectory.parquet" not in _summary(bare)["files"] and not (bare / "trajectory.parquet").exists()

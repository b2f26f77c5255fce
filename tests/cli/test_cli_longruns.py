"""Long and large jobs from the CLI: the size printed first, the memory check, progress, Ctrl-C and resume."""

from __future__ import annotations

from pathlib import Path

import pytest

from morphwalk import budget, cli

SWEEP = """
name = "tiny"
duration_s = 0.4
monitor_every = 0
[grid]
"command.speed" = [0.1, 0.2, 0.3]
"""


def test_a_big_run_prints_its_size_first(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    """With the throughput constant made tiny, a 0.3 s run counts as big: one size line on stderr
    (robots, simulated seconds, steps, wall time, memory, log rate) before it runs; --quiet hides it."""
    monkeypatch.setattr(budget, "SINGLE_STEPS_PER_S", 10.0)
    assert cli.main(["run", "stand", "--duration", "0.3", "--no-video", "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert "run 'stand': 1 robot × 0.3 s simulated (300 control steps); about 30.0 s wall time (rough)" in err
    assert "log 1000 Hz" in err
    assert cli.main(["run", "stand", "--duration", "0.3", "--no-video", "--quiet", "--out", str(tmp_path / "b")]) == 0
    assert capsys.readouterr().err == ""


def test_a_run_that_does_not_fit_exits_2_before_writing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv(budget.MEMORY_ENV, "100000")                   # 100 kB available
    out = tmp_path / "out"
    assert cli.main(["run", "straight", "--duration", "2", "--no-video", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: run 'straight' needs about 3.0 MB of memory") and "Traceback" not in err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_the_log_rate_reaches_the_run_directory(tmp_path: Path) -> None:
    """--set outputs.log_rate_hz=50: trajectory.csv has one row per 20 ms, the resolved scenario the rate."""
    out = tmp_path / "out"
    assert cli.main(["run", "straight", "--duration", "1", "--no-video", "--quiet", "--out", str(out),
                     "--set", "outputs.log_rate_hz=50"]) == 0
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert len(rows) == 1 + 50
    assert rows[2].startswith("0.02")
    assert "log_rate_hz = 50.0" in (out / "scenario.toml").read_text()


def test_sweep_progress_quiet_and_interrupt(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    """sweep --progress draws a bar over the runs; Ctrl-C exits 130 and says the finished rows are kept."""
    from morphwalk import progress

    monkeypatch.setitem(progress.Progress.__init__.__kwdefaults__, "delay_s", 0.0)
    src = tmp_path / "tiny.toml"
    src.write_text(SWEEP, encoding="utf-8")
    table = tmp_path / "tiny.csv"
    assert cli.main(["sweep", str(src), "--out", str(table), "--workers", "1", "--progress"]) == 0
    captured = capsys.readouterr()
    assert "3/3 runs" in captured.err and "SweepResult('tiny': 3/3 rows" in captured.out
    assert cli.main(["sweep", str(src), "--out", str(table), "--workers", "1", "--quiet"]) == 0
    assert capsys.readouterr() == ("", "")

    from morphwalk.batch import sweep

    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep, "run_sweep", interrupted)
    assert cli.main(["sweep", str(src), "--out", str(table)]) == 130
    assert "the finished rows are kept in" in capsys.readouterr().err


def test_pushmap_interrupted_keeps_its_chunks_and_resumes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    """morphwalk pushmap --data DIR, Ctrl-C after the first chunk: exit 130, the chunk kept; the same
    command again resumes it and writes the map."""
    from morphwalk.batch import pushmap

    real = pushmap.push_map

    def interrupt_after_chunk_0(**kwargs: object) -> object:
        def stop(k: int, n: int) -> None:
            raise KeyboardInterrupt

        return real(**kwargs, on_chunk=stop, settle_s=0.5, after_s=0.5)

    data = tmp_path / "map"
    options = ["pushmap", "--gaits", "standing", "--directions", "2", "--phases", "1", "--dv-step", "0.5",
               "--chunk-size", "2", "--workers", "1", "--data", str(data)]
    monkeypatch.setattr(pushmap, "push_map", interrupt_after_chunk_0)
    assert cli.main(options) == 130
    assert "the finished chunks are kept in" in capsys.readouterr().err
    assert sorted(p.name for p in (data / "chunks").iterdir()) == ["chunk-000000.npz", "grid.json"]
    monkeypatch.setattr(pushmap, "push_map", lambda **kw: real(**kw, settle_s=0.5, after_s=0.5))
    assert cli.main(options) == 0
    out = capsys.readouterr().out
    assert "# 4 robots" in out and "1 of 2 chunks resumed" in out
    assert sorted(p.name for p in data.iterdir()) == ["chunks", "pushmap.json", "pushmap.npz", "pushmap.png"]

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


# -- streamed runs ---------------------------------------------------------------------------------

#: Relative tolerance of a streamed run's metrics against the same run held in memory: the sums are
#: added block by block (rounding only; both see every logged sample).
STREAMED_METRIC_RTOL = 1e-12


def _summary_json(run_dir: Path) -> dict:
    import json

    return json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))


def test_a_streamed_run_writes_the_files_of_a_normal_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """--stream on 4 s of 'straight' (written in blocks of 700 rows): trajectory.csv byte for byte the
    normal run's, the same events, footprints, Parquet values and metrics; the summary says what was
    streamed and that there is no animation."""
    import json
    import math

    import numpy as np

    from morphwalk import streaming

    monkeypatch.setattr(streaming, "WRITE_ROWS", 700)
    normal, streamed = tmp_path / "normal", tmp_path / "streamed"
    base = ["run", "straight", "--duration", "4", "--no-video", "--quiet"]
    assert cli.main([*base, "--out", str(normal)]) == 0
    assert cli.main([*base, "--stream", "--out", str(streamed)]) == 0
    assert (streamed / "trajectory.csv").read_bytes() == (normal / "trajectory.csv").read_bytes()
    assert (streamed / "footprints.csv").read_bytes() == (normal / "footprints.csv").read_bytes()
    events = [json.loads((d / "events.json").read_text())["events"] for d in (normal, streamed)]
    assert events[0] == events[1] and len(events[0]) > 10
    a, b = _summary_json(normal), _summary_json(streamed)
    assert sorted(a["files"]) == sorted(b["files"])
    assert {"top_view.png", "time_series.png", "trajectory.csv"} <= set(b["files"])
    for key in ("distance_m", "mean_speed_m_s", "mean_commanded_speed_m_s", "mean_speed_error",
                "lateral_error_rms_m", "lateral_sway_rms_m", "step_period_s", "step_length_m"):
        assert math.isclose(b[key], a[key], rel_tol=STREAMED_METRIC_RTOL), key
    for key in ("steps", "fell", "interrupted", "simulated_s", "exit_code"):
        assert b[key] == a[key], key
    assert b["streamed"]["trajectory_rows"] == 4000 and b["streamed"]["figures_every"] == 1
    assert "streamed" not in a
    if "trajectory.parquet" in a["files"]:
        pq = pytest.importorskip("pyarrow.parquet")
        ta, tb = pq.read_table(normal / "trajectory.parquet"), pq.read_table(streamed / "trajectory.parquet")
        assert tb.num_rows == 4000 and tb.num_rows == ta.num_rows
        for name in ta.column_names:
            if name in tb.column_names:
                assert ta.column(name).null_count == tb.column(name).null_count, name      # NaN as null
                assert np.array_equal(ta.column(name).to_numpy(), tb.column(name).to_numpy(), equal_nan=True), name


def test_a_streamed_run_has_no_animation(tmp_path: Path) -> None:
    """With the video asked for, a streamed run skips it and says why."""
    out = tmp_path / "out"
    assert cli.main(["run", "stand", "--duration", "0.5", "--stream", "--quiet", "--out", str(out)]) == 0
    summary = _summary_json(out)
    assert "animation.mp4" not in summary["files"]
    assert summary["skipped"]["animation"].startswith("streamed run")


def test_the_scenario_can_ask_for_a_streamed_run(tmp_path: Path) -> None:
    """``outputs.stream = true`` streams a short run as ``--stream`` does; the resolved scenario keeps the
    key; ``false`` and a non-boolean are told apart; automatic (no key) stays out of the resolved file."""
    scenario = tmp_path / "s.toml"
    scenario.write_text('name = "s"\nduration_s = 0.5\n[commands]\nentries = [{ time_s = 0.0, speed = 0.1 }]\n'
                        '[outputs]\nvideo = false\nstream = true\n')
    out = tmp_path / "out"
    assert cli.main(["run", str(scenario), "--quiet", "--out", str(out)]) == 0
    summary = _summary_json(out)
    assert "streamed" in summary and "stream = true" in (out / "scenario.toml").read_text()
    assert budget.should_stream(86_400.0, choice=False) is False
    assert budget.should_stream(1.0, forced=True, choice=False) is True
    assert budget.should_stream(1.0, choice=True) and budget.should_stream(86_400.0, choice=None)
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "b"\n[outputs]\nstream = "yes"\n')
    assert cli.main(["validate", str(bad)]) == 2
    plain = tmp_path / "plain"
    assert cli.main(["run", "stand", "--duration", "0.3", "--no-video", "--quiet", "--out", str(plain)]) == 0
    assert "stream" not in (plain / "scenario.toml").read_text()
    assert "streamed" not in _summary_json(plain)


def test_an_interrupted_streamed_run_keeps_its_completed_rows(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    """Ctrl-C (a KeyboardInterrupt from the sink) on the engine's 6th chunk: exit 130, the directory
    appears with the rows of the first five chunks (the first lines of the uninterrupted trajectory),
    the events so far and a summary that says it was interrupted; scenario.toml the completed part."""
    from morphwalk import streaming

    whole = tmp_path / "whole"
    assert cli.main(["run", "straight", "--duration", "3", "--no-video", "--quiet", "--out", str(whole)]) == 0
    real = streaming.StreamingLog.__call__
    rows: list[int] = []

    def interrupt_on_chunk_6(self: streaming.StreamingLog, data: object) -> None:
        n = streaming.chunk_rows(streaming.as_chunk(data))
        if len(rows) == 5:
            raise KeyboardInterrupt
        rows.append(n)
        real(self, data)

    monkeypatch.setattr(streaming.StreamingLog, "__call__", interrupt_on_chunk_6)
    out = tmp_path / "out"
    code = cli.main(["run", "straight", "--duration", "3", "--no-video", "--quiet", "--stream", "--progress",
                     "--out", str(out)])
    assert code == 130
    assert "interrupted at t = " in capsys.readouterr().err
    done = sum(rows)
    lines = (out / "trajectory.csv").read_text().splitlines()
    full = (whole / "trajectory.csv").read_text().splitlines()
    assert 0 < done < 3000 and len(lines) == 1 + done
    assert lines == full[: 1 + done]
    summary = _summary_json(out)
    assert summary["interrupted"] is True and summary["exit_code"] == 130
    assert summary["streamed"]["trajectory_rows"] == done
    assert summary["simulated_s"] < 3.0 and (out / "events.json").is_file()
    assert f"duration_s = {done / 1000:g}" in (out / "scenario.toml").read_text() or \
        "interrupted" in (out / "scenario.toml").read_text()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_a_day_long_run_streams_and_passes_the_memory_check(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    """--duration 86400 with 1.25 GB available (1 GB usable): streamed, its estimate fits (held in memory
    it would need 13 GB); the run itself is cut short by a Ctrl-C at the first progress report."""
    from morphwalk import simulator

    monkeypatch.setenv(budget.MEMORY_ENV, str(int(1.25e9)))
    real_run = simulator.Simulator.run

    def run_briefly(self: simulator.Simulator, duration_s: float, progress: object = None, log: bool = True,
                    sink: object = None) -> object:
        assert log is False and sink is not None
        return real_run(self, 1.0, progress=_interrupt, log=log, sink=sink)

    monkeypatch.setattr(simulator.Simulator, "run", run_briefly)
    out = tmp_path / "day"
    assert cli.main(["run", "straight", "--duration", "86400", "--no-video", "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert "run 'straight': 1 robot × 86400 s simulated" in err and "streamed to disk" in err
    summary = _summary_json(out)
    assert summary["interrupted"] is True and summary["streamed"]["log_rate_hz"] == 100.0
    assert summary["streamed"]["figures_every"] == 433


def _interrupt(fraction: float) -> None:
    if fraction > 0:
        raise KeyboardInterrupt

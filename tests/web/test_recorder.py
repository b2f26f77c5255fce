"""Recording a live session: the run directory replays to the same trajectory; Ctrl-C keeps it."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from morphwalk.results import SimulationResult
from morphwalk.scenarios import load_scenario
from morphwalk.web.protocol import parse_message
from morphwalk.web.server import LiveSession

RUN_FILES = {"scenario.toml", "trajectory.csv", "events.json", "footprints.csv", "summary.json"}


def replay_difference(run_dir: Path) -> tuple[SimulationResult, SimulationResult, float]:
    """Re-simulate ``run_dir/scenario.toml``, compare with ``run_dir/trajectory.csv``: (recorded, replayed, max |Δ|)."""
    scenario = load_scenario(run_dir / "scenario.toml")
    replayed = scenario.simulator().run(scenario.duration_s)
    recorded = SimulationResult.load(run_dir)
    assert recorded.n == replayed.n
    a, b = recorded.table(), replayed.table()
    assert np.array_equal(np.isnan(a), np.isnan(b))
    diff = float(np.nanmax(np.abs(a - b))) if a.size else 0.0
    return recorded, replayed, diff


def drive(session: LiveSession, script: list[tuple[int, str]]) -> None:
    """Send ``(steps_before, message)`` pairs from client 1, advancing in uneven chunks in between."""
    session.connect(1)
    for steps, text in script:
        done = 0
        chunk = 7
        while done < steps:
            n = min(chunk, steps - done)
            session.advance(n)
            done += n
            chunk = 23 if chunk == 7 else 7
        session.handle(1, parse_message(text, session.limits))


def test_recording_replays_to_the_same_trajectory(tmp_path: Path) -> None:
    """Commands, a clamp, live and scheduled pushes at uneven times replay exactly (1e-9 asked; bit for bit here)."""
    out = tmp_path / "rec"
    session = LiveSession("sim-b", record_dir=out, figures=False)
    drive(session, [
        (0, '{"type": "command", "speed": 0.2, "curvature": 1.0}'),
        (1500, '{"type": "push", "direction": "left", "delta_v_m_s": 0.15}'),
        (1311, '{"type": "command", "speed": 0.12, "curvature": -1e9}'),       # clamped
        (2003, '{"type": "push", "direction_rad": 2.5, "frame": "world", "delta_v_m_s": 0.1}'),
        (997, '{"type": "command", "speed": 0.2, "curvature": 0.0, "step": true}'),
        (1700, '{"type": "stop"}'),
        (1200, '{"type": "ping"}'),
    ])
    assert not session.simulator.fell
    written = session.close()
    assert written == [out]
    assert {p.name for p in out.iterdir()} >= RUN_FILES
    recorded, replayed, diff = replay_difference(out)
    assert diff <= 1e-9
    assert diff == 0.0
    assert recorded.n == 1500 + 1311 + 2003 + 997 + 1700 + 1200
    # the schedule holds the exact times the commands were first used, the pushes theirs
    data = tomllib.loads((out / "scenario.toml").read_text())
    entries = data["commands"]["entries"]
    assert [e["time_s"] for e in entries] == pytest.approx([0.0, 2.811, 5.811, 7.511], abs=1e-12)
    assert entries[1]["curvature"] == pytest.approx(-session.parameters.max_curvature_1_m)
    assert entries[3] == {"time_s": entries[3]["time_s"], "speed": 0.0, "curvature": 0.0, "step": False}
    starts = [p["start_s"] for p in data["pushes"]]
    assert starts == sorted(starts)
    assert len(starts) == 3                                 # two live pushes and sim-b's push at 5 s
    assert {round(s, 3) for s in starts} == {1.5, 4.814, 5.0}
    assert len(recorded.events_of("push")) == 3 == len(replayed.events_of("push"))
    events = json.loads((out / "events.json").read_text())
    assert [e["kind"] for e in events["events"]] == [e.kind for e in replayed.events]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "live-sim-b"
    assert summary["simulated_s"] == pytest.approx(recorded.duration_s)
    assert summary["steps"] == replayed.metrics()["steps"]
    assert summary["live"]["ended_by"] == "shutdown"
    assert summary["live"]["live_pushes"] == 2
    assert "trajectory.csv" in summary["files"] and "summary.json" in summary["files"]
    # the footprints too
    assert (out / "footprints.csv").read_text().count("\n") == len(replayed.footprints) + 1


def test_reset_writes_a_segment_and_starts_another(tmp_path: Path) -> None:
    """A reset writes the segment so far to DIR at once; the next segment goes to DIR/reset-1; both replay."""
    out = tmp_path / "rec"
    session = LiveSession(None, record_dir=out, figures=False)
    drive(session, [
        (0, '{"type": "command", "speed": 0.15, "curvature": -1.0}'),
        (2400, '{"type": "reset"}'),
    ])
    assert (out / "trajectory.csv").is_file()              # written at the reset, before the session ends
    drive(session, [
        (10, '{"type": "command", "speed": 0.1}'),
        (1800, '{"type": "ping"}'),
    ])
    written = session.close()
    assert written == [out, out / "reset-1"]
    first, _, diff_first = replay_difference(out)
    second, _, diff_second = replay_difference(out / "reset-1")
    assert diff_first == 0.0 and diff_second == 0.0
    assert first.n == 2400 and second.n == 1810
    assert json.loads((out / "summary.json").read_text())["live"]["ended_by"] == "reset"
    assert second.com_position_in_world[0].tolist() == [0.0, 0.0]


def test_segments_written_in_the_background_are_all_kept(tmp_path: Path) -> None:
    """With background writes, two resets and the end give three run directories, in order, all replaying."""
    out = tmp_path / "rec"
    session = LiveSession(None, record_dir=out, figures=False, write_in_background=True)
    drive(session, [(0, '{"type": "command", "speed": 0.1}'), (700, '{"type": "reset"}'),
                    (0, '{"type": "reset"}'),                  # an empty segment writes nothing
                    (0, '{"type": "command", "step": true}'), (900, '{"type": "reset"}'),
                    (300, '{"type": "ping"}')])
    assert session.close() == [out, out / "reset-1", out / "reset-2"]
    assert [replay_difference(d)[2] for d in session.written] == [0.0, 0.0, 0.0]
    assert SimulationResult.load(out / "reset-1").n == 900


def test_a_fall_ends_the_recording_at_the_fall(tmp_path: Path) -> None:
    """After a fall nothing more is simulated; the recording ends there and still replays."""
    out = tmp_path / "rec"
    session = LiveSession(None, record_dir=out, figures=False)
    drive(session, [
        (0, '{"type": "command", "speed": 0.2}'),
        (2000, '{"type": "push", "direction": "right", "delta_v_m_s": 0.5, "duration_s": 0.05}'),
        (20, '{"type": "push", "direction": "right", "delta_v_m_s": 0.5, "duration_s": 0.05}'),
        (3000, '{"type": "ping"}'),
    ])
    assert session.simulator.fell
    assert session.advance(100) == 0
    session.close()
    recorded, replayed, diff = replay_difference(out)
    assert diff == 0.0
    assert recorded.fell and replayed.fell
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fell"] is True and summary["exit_code"] == 1


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_ctrl_c_shuts_down_cleanly_and_keeps_the_recording(tmp_path: Path, sig: int) -> None:
    """serve() in its own process: Ctrl-C (or SIGTERM) stops it with exit 0 and the recording is complete."""
    pytest.importorskip("aiohttp")
    out = tmp_path / "rec"
    code = ("import sys; from morphwalk.web.server import serve; "
            f"sys.exit(0 if serve(None, port=0, record_dir={str(out)!r}, figures=False, time_scale=2.0) else 3)")
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env)
    try:
        assert proc.stdout is not None
        banner = proc.stdout.readline()
        assert "morphwalk live: open http://127.0.0.1:" in banner, banner + (proc.stderr.read() if proc.stderr else "")
        time.sleep(1.5)
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, stderr
    assert "Traceback" not in stderr
    assert f"wrote {out}/" in stdout
    assert {p.name for p in out.iterdir()} >= RUN_FILES
    recorded, _, diff = replay_difference(out)
    assert diff == 0.0
    assert recorded.duration_s > 1.0
    summary: dict[str, Any] = json.loads((out / "summary.json").read_text())
    assert summary["live"]["ended_by"] == "shutdown"
    assert not list(tmp_path.glob(".*partial"))             # no staging folder left behind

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

import pytest
from live_helpers import replay_difference

from morphwalk.results import SimulationResult
from morphwalk.web.protocol import parse_message
from morphwalk.web.server import LiveSession

RUN_FILES = {"scenario.toml", "trajectory.csv", "events.json", "footprints.csv", "summary.json"}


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


#: ``morphwalk live`` in a subprocess; its segment writer can be held at a gate (``$GATE``) or made to fail.
LIVE_CLI = """
import os, pathlib, sys, time
import morphwalk.web.server as server
real_write = server.write_segment
def gated_write(*args, **kwargs):
    if os.environ.get("FAIL_WRITE"):
        raise OSError(28, "No space left on device")
    gate = os.environ.get("GATE")
    if gate:
        pathlib.Path(gate, "writing").touch()
        while not pathlib.Path(gate, "go").exists():
            time.sleep(0.01)
    return real_write(*args, **kwargs)
server.write_segment = gated_write
from morphwalk.cli import main
sys.exit(main(["live", "--port", "0", "--record", sys.argv[1], "--no-figures", "--time-scale", "2"]))
"""


def wait_until(predicate: Any, what: str, timeout_s: float = 60.0) -> Any:
    """Poll ``predicate`` until it returns something true (a bound on hangs, not a speed requirement)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {what}")


class LiveProcess:
    """``morphwalk live --record DIR`` in its own process, output to files; killed on leaving ``with``."""

    def __init__(self, tmp_path: Path, *, ignore_sigint: bool = False, **env: str) -> None:
        self.out = tmp_path / "rec"
        self.stdout_path, self.stderr_path = tmp_path / "stdout.txt", tmp_path / "stderr.txt"
        preexec = (lambda: signal.signal(signal.SIGINT, signal.SIG_IGN)) if ignore_sigint else None
        with self.stdout_path.open("w") as out, self.stderr_path.open("w") as err:
            self.proc = subprocess.Popen([sys.executable, "-c", LIVE_CLI, str(self.out)], stdout=out, stderr=err,
                                         env={**os.environ, "PYTHONUNBUFFERED": "1", **env}, preexec_fn=preexec)

    def __enter__(self) -> LiveProcess:
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.proc.poll() is None:              # a failed assertion must not leave it running
            self.proc.kill()
            self.proc.wait()

    @property
    def stdout(self) -> str:
        return self.stdout_path.read_text()

    @property
    def stderr(self) -> str:
        return self.stderr_path.read_text()

    def url(self) -> str:
        def banner() -> str | None:
            for line in self.stdout.splitlines():
                if "open http://127.0.0.1:" in line:
                    return line.split("open ", 1)[1].split()[0]
            assert self.proc.poll() is None, self.stderr
            return None
        return wait_until(banner, "the start-up banner")

    def wait_for_simulated(self, time_s: float) -> None:
        import urllib.request

        url = self.url()

        def reached() -> bool:
            with urllib.request.urlopen(f"{url}api/state", timeout=30) as resp:
                return json.loads(resp.read())["time_s"] >= time_s
        wait_until(reached, f"{time_s} s simulated")

    def finish(self, timeout_s: float = 60.0) -> int:
        try:
            return self.proc.wait(timeout_s)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()


@pytest.mark.parametrize(("sig", "ignore_sigint"), [(signal.SIGINT, False), (signal.SIGTERM, False),
                                                    (signal.SIGINT, True)],
                         ids=["ctrl-c", "sigterm", "sigint-ignored-at-start"])
def test_a_signal_shuts_down_cleanly_and_keeps_the_recording(tmp_path: Path, sig: int, ignore_sigint: bool) -> None:
    """Ctrl-C or SIGTERM stops ``morphwalk live`` with exit 0 and a complete recording, even when the process
    was started with SIGINT ignored (a background job of a non-interactive shell)."""
    pytest.importorskip("aiohttp")
    with LiveProcess(tmp_path, ignore_sigint=ignore_sigint) as live:
        live.wait_for_simulated(1.0)
        live.proc.send_signal(sig)
        code = live.finish()
    stdout, stderr = live.stdout, live.stderr
    assert code == 0, stderr
    assert "Traceback" not in stderr
    assert f"writing recording to {live.out}/" in stdout
    assert f"wrote {live.out}/" in stdout
    assert {p.name for p in live.out.iterdir()} >= RUN_FILES
    recorded, _, diff = replay_difference(live.out)
    assert diff == 0.0
    assert recorded.n >= 1000                                # at least the 1 s simulated before the signal
    summary: dict[str, Any] = json.loads((live.out / "summary.json").read_text())
    assert summary["live"]["ended_by"] == "shutdown"
    assert not list(tmp_path.glob(".*partial"))             # no staging folder left behind


def test_a_second_signal_while_writing_does_not_lose_the_recording(tmp_path: Path) -> None:
    """Ctrl-C, then Ctrl-C and SIGTERM while the recording is being written: warned, ignored, the write completes."""
    pytest.importorskip("aiohttp")
    gate = tmp_path / "gate"
    gate.mkdir()
    with LiveProcess(tmp_path, GATE=str(gate)) as live:
        live.wait_for_simulated(1.0)
        live.proc.send_signal(signal.SIGINT)
        wait_until(lambda: (gate / "writing").exists(), "the write to start")
        assert f"writing recording to {live.out}/" in live.stdout
        live.proc.send_signal(signal.SIGINT)
        wait_until(lambda: live.stderr.count("still writing the recording") == 1, "the first warning")
        live.proc.send_signal(signal.SIGTERM)
        wait_until(lambda: live.stderr.count("still writing the recording") == 2, "the second warning")
        assert live.proc.poll() is None                      # still writing, not killed
        (gate / "go").touch()
        code = live.finish()
    assert code == 0, live.stderr
    assert "Traceback" not in live.stderr
    assert f"wrote {live.out}/" in live.stdout
    assert replay_difference(live.out)[2] == 0.0


def test_a_recording_that_cannot_be_written_exits_non_zero(tmp_path: Path) -> None:
    """If a segment cannot be written, ``morphwalk live`` says so and exits with status 2, not 0."""
    pytest.importorskip("aiohttp")
    with LiveProcess(tmp_path, FAIL_WRITE="1") as live:
        live.wait_for_simulated(0.5)
        live.proc.send_signal(signal.SIGINT)
        code = live.finish()
    assert code == 2, live.stdout + live.stderr
    assert "No space left on device" in live.stderr
    assert "recording lost" in live.stderr
    assert "Traceback" not in live.stderr
    assert not live.out.exists() or not any(live.out.iterdir())

"""One client cannot slow the live session down or make it lose data: pushes, resets, the recording queue,
the rate limiter; and the achieved speed keeps its sign. Driven by simulated time and manual clocks."""

from __future__ import annotations

import json
import threading
from pathlib import Path
from typing import Any

import pytest
from live_helpers import ManualClock, replay_difference

from morphwalk.web import protocol
from morphwalk.web import server as server_module
from morphwalk.web.protocol import ProtocolError, parse_message
from morphwalk.web.server import MAX_ACTIVE_PUSHES, MAX_PENDING_SEGMENTS, LiveSession


def send(session: LiveSession, text: str, client: int = 1) -> list[dict[str, Any]]:
    return session.handle(client, parse_message(text, session.limits))


def test_pushes_do_not_pile_up() -> None:
    """85 tiny long pushes a second: Δv is raised to the minimum, finished pushes leave, at most a few are active."""
    session = LiveSession(None, clock=ManualClock())
    session.connect(1)
    send(session, '{"type": "command", "speed": 0.15}')
    session.advance(2000)
    message = parse_message('{"type": "push", "delta_v_m_s": 1e-9, "duration_s": 0.5}', session.limits)
    assert message.push is not None and message.push.delta_v_m_s == session.limits.min_push_delta_v_m_s
    assert message.warning() is not None and "delta_v_m_s = 1e-09 clamped" in message.warning()["message"]
    accepted = refused = 0
    most = 0
    for _ in range(425):                                   # 5 s at 85 pushes/s (one every 12 ms)
        try:
            send(session, '{"type": "push", "delta_v_m_s": 1e-9, "duration_s": 0.5}')
            accepted += 1
        except ProtocolError as exc:
            assert exc.code == "too-many-pushes"
            assert f"at most {MAX_ACTIVE_PUSHES}" in str(exc)
            refused += 1
        most = max(most, len(session.simulator.pushes))
        session.advance(12)
    assert most <= MAX_ACTIVE_PUSHES
    # a slot frees when a push ends (every 0.5 s): about 5 s / 0.5 s × MAX_ACTIVE_PUSHES accepted
    assert 5 * 2 * MAX_ACTIVE_PUSHES - MAX_ACTIVE_PUSHES <= accepted <= 5 * 2 * MAX_ACTIVE_PUSHES + MAX_ACTIVE_PUSHES
    assert accepted + refused == 425
    assert not session.simulator.fell
    session.advance(600)
    send(session, '{"type": "push", "delta_v_m_s": 0.1}')
    assert len(session.simulator.pushes) == 1              # the finished ones are gone


def test_dropping_finished_pushes_keeps_the_recording_exact(tmp_path: Path) -> None:
    """Pushes removed after they end change nothing: the recording still replays bit for bit."""
    out = tmp_path / "rec"
    session = LiveSession("sim-b", record_dir=out, figures=False, clock=ManualClock())
    session.connect(1)
    send(session, '{"type": "command", "speed": 0.2}')
    for i in range(12):
        session.advance(400)
        send(session, json.dumps({"type": "push", "direction_rad": 0.5 * i, "delta_v_m_s": 0.05,
                                  "duration_s": 0.02 + 0.01 * i}))
    session.advance(700)                                    # past sim-b's own push at 5 s
    assert session.close() == [out]
    recorded, _, diff = replay_difference(out)
    assert diff == 0.0
    assert len(recorded.events_of("push")) == 13            # twelve live, one of sim-b at 5 s


def test_resets_are_rate_limited() -> None:
    """30 resets in 1.5 s: a burst of RESET_BURST, then about RESETS_PER_S a second; the rest get an error."""
    clock = ManualClock()
    session = LiveSession(None, clock=clock)
    session.connect(1)
    accepted = 0
    codes = set()
    for _ in range(30):
        session.advance(50)
        clock.advance(0.05)
        try:
            send(session, '{"type": "reset"}')
            accepted += 1
        except ProtocolError as exc:
            codes.add(exc.code)
    burst, rate = server_module.RESET_BURST, server_module.RESETS_PER_S
    assert burst + int(1.4 * rate) <= accepted <= burst + int(1.5 * rate)
    assert codes == {"rate-limited"}
    assert session.segment == accepted


def test_the_recording_queue_is_bounded(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """While segments are being written, at most MAX_PENDING_SEGMENTS wait; a further reset is refused (busy)."""
    gate = threading.Event()
    real_write = server_module.write_segment

    def gated_write(*args: Any, **kwargs: Any) -> Any:
        assert gate.wait(60), "the test never opened the gate"
        return real_write(*args, **kwargs)

    monkeypatch.setattr(server_module, "write_segment", gated_write)
    clock = ManualClock()
    out = tmp_path / "rec"
    session = LiveSession(None, record_dir=out, figures=False, write_in_background=True, clock=clock)
    session.connect(1)
    send(session, '{"type": "command", "speed": 0.1}')
    busy = 0
    for _ in range(6):
        session.advance(100)
        clock.advance(10.0)                                 # the reset rate limit is not what stops these
        try:
            send(session, '{"type": "reset"}')
        except ProtocolError as exc:
            assert exc.code == "busy" and "still writing" in str(exc)
            busy += 1
        assert session.pending_segments <= MAX_PENDING_SEGMENTS
    assert busy == 6 - MAX_PENDING_SEGMENTS
    gate.set()
    written = session.close()
    assert written == [out, *(out / f"reset-{i}" for i in range(1, MAX_PENDING_SEGMENTS + 1))]
    assert not session.lost


def walk(session: LiveSession, command: str, seconds: float, chunk_steps: int = 17) -> dict[str, Any]:
    """Send ``command`` and advance ``seconds`` in chunks of ``chunk_steps`` (17: as a 60 Hz wall clock would)."""
    send(session, command)
    steps = round(seconds / session.dt_s)
    while steps > 0:
        session.advance(min(chunk_steps, steps))
        steps -= chunk_steps
    return session.frame()


@pytest.mark.parametrize("curvature", [0.0, 1.0])
def test_the_achieved_speed_keeps_its_sign(curvature: float) -> None:
    """Walking backward at −0.15 m/s the state frame says about −0.15 m/s (not +0.15), and κ keeps its sign."""
    session = LiveSession(None, clock=ManualClock())
    session.connect(1)
    frame = walk(session, json.dumps({"type": "command", "speed": -0.15, "curvature": curvature}), 8.0)
    assert not frame["fell"]
    assert frame["applied"]["speed"] == pytest.approx(-0.15)
    assert frame["achieved"]["speed_avg"] == pytest.approx(-0.15, abs=0.02)
    assert frame["achieved"]["speed"] < 0.0
    assert frame["achieved"]["curvature"] == pytest.approx(curvature, abs=0.25)
    forward = walk(session, json.dumps({"type": "command", "speed": 0.15, "curvature": curvature}), 8.0)
    assert forward["achieved"]["speed_avg"] == pytest.approx(0.15, abs=0.02)
    assert forward["achieved"]["curvature"] == pytest.approx(curvature, abs=0.25)


def test_limits_are_announced() -> None:
    """hello carries the push limits, so the page (and any client) can show them."""
    session = LiveSession(None, clock=ManualClock())
    limits = session.hello(1)["limits"]
    assert limits["min_push_delta_v_m_s"] == protocol.Limits.min_push_delta_v_m_s
    assert limits["max_active_pushes"] == MAX_ACTIVE_PUSHES


def test_the_achieved_motion_does_not_depend_on_how_the_clock_chunks_the_simulation() -> None:
    """The same simulated time in 60 Hz ticks, in uneven ticks or in one go gives the same achieved speed and κ."""
    frames = []
    for chunk in (17, 250, 8000):
        session = LiveSession(None, clock=ManualClock())
        session.connect(1)
        frames.append(walk(session, '{"type": "command", "speed": 0.2, "curvature": 1.0}', 8.0, chunk))
    achieved = [(f["achieved"]["speed_avg"], f["achieved"]["curvature"]) for f in frames]
    assert achieved[0] == achieved[1] == achieved[2]
    assert achieved[0][0] == pytest.approx(0.2, abs=0.02) and achieved[0][1] == pytest.approx(1.0, abs=0.2)

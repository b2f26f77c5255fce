"""The live server on 127.0.0.1 with real WebSocket clients: walking, bad input, control, limits.

The sessions here run on a wall clock that stands still (:class:`ManualClock`), so the simulation
moves only when a test calls :func:`simulate`: every assertion is about simulated time, none about
how fast this machine is (frame rate and real-time ratio are measured by benchmarks/bench_live.py).
A ``ping`` after a message, answered in order, tells when the server has handled that message.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import json
import math
import sys
import time
from collections.abc import AsyncIterator, Callable
from typing import Any

import pytest

aiohttp = pytest.importorskip("aiohttp", reason="the live view needs aiohttp: pip install 'morphwalk[web]'")

import numpy as np  # noqa: E402
from live_helpers import ManualClock  # noqa: E402

from morphwalk.errors import MissingExtraError  # noqa: E402
from morphwalk.results import SimulationResult  # noqa: E402
from morphwalk.scenarios import load_scenario  # noqa: E402
from morphwalk.web import protocol  # noqa: E402
from morphwalk.web.server import MESSAGES_PER_S, LiveError, LiveServer, LiveSession, run_live  # noqa: E402

#: Bound on waiting for one message [s]: only a guard against hangs, generous for a loaded machine.
WAIT_S = 60.0

_ping_ids = itertools.count(1_000_000)


def still_session(scenario: Any = None, **kwargs: Any) -> LiveSession:
    """A session whose wall clock stands still: it advances only through :func:`simulate`."""
    return LiveSession(scenario, clock=ManualClock(), **kwargs)


async def simulate(session: LiveSession, seconds: float, chunk_steps: int = 97) -> None:
    """Advance the session by ``seconds`` of simulated time, letting the server run in between."""
    steps = round(seconds / session.dt_s)
    while steps > 0 and not session.simulator.fell:
        n = min(chunk_steps, steps)
        session.advance(n)
        steps -= n
        await asyncio.sleep(0)


async def handled(ws: Any) -> None:
    """Return once the server has handled every message sent so far on ``ws`` (a ping answered in order)."""
    ping = next(_ping_ids)
    await ws.send_str(json.dumps({"type": "ping", "id": ping}))
    await receive(ws, lambda m: m["type"] == "pong" and m["id"] == ping)


async def send(ws: Any, message: dict[str, Any] | str) -> None:
    """Send a message and wait until the server has handled it."""
    await ws.send_str(message if isinstance(message, str) else json.dumps(message))
    await handled(ws)


@contextlib.asynccontextmanager
async def live(session: LiveSession, **kwargs: Any) -> AsyncIterator[LiveServer]:
    """A running server for ``session`` on 127.0.0.1 and a free port; stopped (and closed) on exit."""
    stop = asyncio.Event()
    ready: asyncio.Future[LiveServer] = asyncio.get_running_loop().create_future()
    task = asyncio.create_task(run_live(session, host="127.0.0.1", port=0, stop=stop,
                                        on_ready=lambda srv: ready.set_result(srv), **kwargs))
    server = await asyncio.wait_for(ready, WAIT_S)
    try:
        yield server
    finally:
        stop.set()
        await asyncio.wait_for(task, WAIT_S)


async def receive(ws: Any, predicate: Callable[[dict[str, Any]], bool], timeout_s: float = WAIT_S) -> dict[str, Any]:
    """The first message satisfying ``predicate`` (bounded by ``timeout_s``)."""
    deadline = time.monotonic() + timeout_s
    while True:
        left = deadline - time.monotonic()
        if left <= 0:
            raise AssertionError("no matching message in time")
        msg = await ws.receive(timeout=left)
        if msg.type != aiohttp.WSMsgType.TEXT:
            raise AssertionError(f"connection ended: {msg.type} {msg.data!r} {msg.extra!r}")
        data = json.loads(msg.data)
        if predicate(data):
            return data


def of_type(kind: str) -> Callable[[dict[str, Any]], bool]:
    return lambda m: m["type"] == kind


async def state_after(ws: Any, time_s: float, timeout_s: float = WAIT_S) -> dict[str, Any]:
    """The first state frame at simulated time >= ``time_s``."""
    return await receive(ws, lambda m: m["type"] == "state" and m["time_s"] >= time_s, timeout_s)


def ws_url(server: LiveServer) -> str:
    return f"{server.url}ws"


def test_commands_make_the_robot_walk_and_turn() -> None:
    """A controller's command makes the robot walk forward and turn left; the state frames show it."""
    async def scenario() -> None:
        session = still_session()
        async with live(session) as server, aiohttp.ClientSession() as http, http.ws_connect(ws_url(server)) as ws:
            hello = await receive(ws, of_type("hello"))
            assert hello["you_control"] is True
            assert hello["protocol"] == protocol.PROTOCOL_VERSION
            assert hello["limits"]["max_speed_m_s"] == session.parameters.limits.max_speed_m_s
            assert hello["robot"]["sole_length_m"] == 0.1
            await send(ws, {"type": "command", "speed": 0.2, "curvature": 1.0})
            await simulate(session, 6.0)
            state = await state_after(ws, 6.0)
            assert state["time_s"] == pytest.approx(6.0)
            assert state["mode"] == "walking"
            assert not state["fell"]
            assert state["com"][0] > 0.4                  # walked forward (+x)
            assert state["heading_rad"] > 0.5            # and turned left
            assert state["steps"] >= 10
            assert state["commanded"] == {"speed": 0.2, "curvature": 1.0, "yaw_rate": 0.0, "lateral_speed": 0.0,
                                          "step": None}
            assert state["applied"]["speed"] == pytest.approx(0.2)
            assert state["achieved"]["speed_avg"] == pytest.approx(0.2, abs=0.03)
            assert state["achieved"]["curvature"] == pytest.approx(1.0, abs=0.2)
            assert state["you_control"] is True
            assert len(state["support_polygon"]) >= 3
            assert state["stats"]["sim_s"] == pytest.approx(6.0)
            assert server.frames > 0
            # /api/state gives the same view over plain HTTP
            async with http.get(f"{server.url}api/state") as resp:
                assert resp.status == 200
                api = await resp.json()
            assert api["type"] == "state" and api["time_s"] == state["time_s"]
    asyncio.run(scenario())


def test_the_page_and_its_modules_are_served() -> None:
    """/ serves the page; its ES modules and stylesheet are served from /static/ with the right types."""
    async def scenario() -> None:
        async with live(still_session()) as server, aiohttp.ClientSession() as http:
            async with http.get(server.url) as resp:
                assert resp.status == 200
                assert resp.content_type == "text/html"
                page = await resp.text()
            assert '<script type="module" src="/static/app.js">' in page
            for name, kind in (("app.js", "javascript"), ("view.js", "javascript"), ("style.css", "text/css")):
                async with http.get(f"{server.url}static/{name}") as resp:
                    assert resp.status == 200, name
                    assert kind in resp.content_type
            async with http.get(f"{server.url}static/../server.py") as resp:
                assert resp.status in (403, 404)
            async with http.get(f"{server.url}favicon.ico") as resp:
                assert resp.status == 204
    asyncio.run(scenario())


BAD_MESSAGES = [
    ("not json at all", "bad-json"),
    ("[1, 2, 3]", "not-an-object"),
    ('{"type": "teleport", "x": 100}', "unknown-type"),
    ('{"type": "command", "speed": "fast"}', "bad-type"),
    ('{"type": "command", "speed": 0.1, "warp": 9}', "unknown-field"),
    ('{"type": "command", "speed": NaN}', "not-finite"),
    ('{"type": "command", "curvature": Infinity}', "not-finite"),
    ('{"type": "command", "step": 1}', "bad-type"),
    ('{"type": "push", "direction": "up"}', "bad-value"),
    ("[" * 2000 + "]" * 2000, "bad-json"),
    (json.dumps({"type": "ping", "id": "x" * 20000}), "too-large"),
]


def test_malformed_messages_get_errors_and_the_server_stays_up() -> None:
    """Every malformed or hostile message gets an error back; the simulation keeps running, unharmed."""
    async def scenario() -> None:
        session = still_session()
        async with live(session) as server, aiohttp.ClientSession() as http:
            async with http.ws_connect(ws_url(server), max_msg_size=0) as ws:
                await receive(ws, of_type("hello"))
                await ws.send_str(json.dumps({"type": "command", "speed": 0.15}))
                for text, code in BAD_MESSAGES:
                    await ws.send_str(text)
                    err = await receive(ws, lambda m: m["type"] in ("error", "warning"))
                    assert err == {"type": "error", "code": code, "message": err["message"]}, text[:40]
                await ws.send_bytes(b"\x00\x01binary")
                err = await receive(ws, of_type("error"))
                assert err["code"] == "binary"
                # huge values are clamped to the limits, with a warning saying so
                await ws.send_str('{"type": "command", "speed": 1e308, "curvature": -1e400}')
                warn = await receive(ws, of_type("warning"))
                assert warn["code"] == "clamped"
                vmax = session.parameters.limits.max_speed_m_s
                assert warn["fields"] == {"speed": vmax, "curvature": -session.parameters.max_curvature_1_m}
                assert session.target.speed == vmax
                # then a sane command again; the robot walks on
                await send(ws, '{"type": "command", "speed": 0.15}')
                await simulate(session, 3.0)
                state = await state_after(ws, session.simulator.time_s)
                assert state["mode"] == "walking" and not state["fell"]
                assert state["applied"]["speed"] <= vmax
                assert server.tick_errors == 0
            # a frame beyond the hard cap closes that connection only (1009); the server stays up
            async with http.ws_connect(ws_url(server), max_msg_size=0) as ws:
                await receive(ws, of_type("hello"))
                await ws.send_str(json.dumps({"type": "ping", "id": "x" * 200_000}))
                msg = await ws.receive(timeout=WAIT_S)
                while msg.type == aiohttp.WSMsgType.TEXT:
                    msg = await ws.receive(timeout=WAIT_S)
                assert msg.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED, aiohttp.WSMsgType.CLOSING)
                assert ws.close_code == 1009
            async with http.ws_connect(ws_url(server)) as ws:
                hello = await receive(ws, of_type("hello"))
                await ws.send_str('{"type": "ping", "id": 42}')
                pong = await receive(ws, of_type("pong"))
                assert pong["id"] == 42
                assert hello["type"] == "hello"
            assert not session.simulator.fell
    asyncio.run(scenario())


def test_a_message_flood_is_rate_limited() -> None:
    """A client sending far more than the allowed rate gets a rate-limited error; the others are served."""
    async def scenario() -> None:
        session = still_session()
        async with live(session) as server, aiohttp.ClientSession() as http, \
                http.ws_connect(ws_url(server)) as ws, http.ws_connect(ws_url(server)) as other:
            await receive(ws, of_type("hello"))
            await receive(other, of_type("hello"))
            for i in range(600):                    # the clock stands still: the burst (200) is all it gets
                await ws.send_str(json.dumps({"type": "ping", "id": i}))
            pongs = []
            while len(pongs) < 2 * MESSAGES_PER_S:
                pongs.append((await receive(ws, of_type("pong")))["id"])
            assert pongs == list(range(int(2 * MESSAGES_PER_S)))
            err = await receive(ws, lambda m: m["type"] in ("error", "pong"))
            assert err["type"] == "error" and err["code"] == "rate-limited"
            await send(other, {"type": "ping", "id": 1})             # another client is served
            assert server.tick_errors == 0
    asyncio.run(scenario())


def test_a_command_held_back_by_the_rate_limit_is_applied_when_it_allows() -> None:
    """Commands beyond the rate limit are dropped, but the latest one is kept and applied once the limit allows."""
    async def scenario() -> None:
        clock = ManualClock()
        session = LiveSession(None, clock=clock)
        async with live(session) as server, aiohttp.ClientSession() as http, http.ws_connect(ws_url(server)) as ws:
            await receive(ws, of_type("hello"))
            burst = int(2 * MESSAGES_PER_S)
            for i in range(burst + 50):              # the clock stands still: only the burst passes
                await ws.send_str(json.dumps({"type": "command", "speed": 0.25 if i % 2 else 0.2}))
            await ws.send_str('{"type": "command", "speed": 0.1}')
            err = await receive(ws, of_type("error"))
            assert err["code"] == "rate-limited" and "latest command" in err["message"]
            (client,) = server.clients.values()
            deadline = time.monotonic() + WAIT_S
            while client.received < burst + 51:
                assert time.monotonic() < deadline, "the server did not receive every message"
                await asyncio.sleep(0.01)
            assert session.target.speed == 0.25     # the last one inside the burst
            assert client.held is not None and client.held.command is not None
            assert client.held.command.speed == 0.1
            clock.advance(0.05)                      # the limit allows a few messages again
            while session.target.speed != 0.1:
                assert time.monotonic() < deadline, "the held command was never applied"
                await asyncio.sleep(0.01)
            assert client.held is None
    asyncio.run(scenario())


def test_only_one_client_controls() -> None:
    """The first client controls; a viewer is refused until it takes control; a leaving controller stops the robot."""
    async def scenario() -> None:
        session = still_session()
        async with live(session) as server, aiohttp.ClientSession() as http:
            a = await http.ws_connect(ws_url(server))
            hello_a = await receive(a, of_type("hello"))
            b = await http.ws_connect(ws_url(server))
            hello_b = await receive(b, of_type("hello"))
            assert hello_a["you_control"] is True and hello_b["you_control"] is False
            assert session.controller == hello_a["client_id"]

            await b.send_str('{"type": "command", "speed": 0.3}')
            err = await receive(b, of_type("error"))
            assert err["code"] == "not-controller"
            assert "take_control" in err["message"]
            assert session.target.speed == 0.0
            for kind in ("push", "reset", "stop"):
                await b.send_str(json.dumps({"type": kind}))
                assert (await receive(b, of_type("error")))["code"] == "not-controller"

            await send(a, '{"type": "command", "speed": 0.2}')
            await simulate(session, 1.0)
            state = await state_after(b, 1.0)               # the viewer watches the robot the controller steers
            assert state["commanded"]["speed"] == 0.2 and state["you_control"] is False

            await b.send_str('{"type": "take_control"}')
            ctl_b = await receive(b, lambda m: m["type"] == "control" and m["controller"] == hello_b["client_id"])
            ctl_a = await receive(a, lambda m: m["type"] == "control" and m["controller"] == hello_b["client_id"])
            assert ctl_b["you_control"] is True and ctl_a["you_control"] is False
            await a.send_str('{"type": "command", "speed": 0.1}')
            assert (await receive(a, of_type("error")))["code"] == "not-controller"
            await send(b, '{"type": "command", "speed": 0.1, "curvature": -0.5}')
            await simulate(session, 0.1)                     # the state shows the command the simulator read
            state = await receive(b, lambda m: m["type"] == "state" and m["commanded"]["speed"] == 0.1)
            assert state["you_control"] is True

            await b.close()                                  # the controller leaves: stop, control is free
            ctl = await receive(a, lambda m: m["type"] == "control" and m["controller"] is None)
            assert ctl["you_control"] is False
            assert session.target.step is False
            await a.send_str('{"type": "take_control"}')
            ctl = await receive(a, lambda m: m["type"] == "control" and m["controller"] == hello_a["client_id"])
            assert ctl["you_control"] is True
            await a.close()
    asyncio.run(scenario())


def test_websockets_from_other_sites_are_refused() -> None:
    """A page of another origin cannot open the WebSocket (a browser always sends Origin)."""
    async def scenario() -> None:
        async with live(still_session()) as server, aiohttp.ClientSession() as http:
            with pytest.raises(aiohttp.WSServerHandshakeError) as info:
                await http.ws_connect(ws_url(server), origin="http://evil.example")
            assert info.value.status == 403
            origin = server.url.rstrip("/")
            async with http.ws_connect(ws_url(server), origin=origin) as ws:
                assert (await receive(ws, of_type("hello")))["type"] == "hello"
    asyncio.run(scenario())


def test_push_reset_and_fall_notices() -> None:
    """A push is applied in the robot frame and announced; a hard push makes it fall; reset starts over."""
    async def scenario() -> None:
        session = still_session()
        async with live(session) as server, aiohttp.ClientSession() as http, http.ws_connect(ws_url(server)) as ws:
            await receive(ws, of_type("hello"))
            await send(ws, '{"type": "command", "speed": 0.15}')
            await simulate(session, 3.0)
            await send(ws, '{"type": "push", "direction": "left", "delta_v_m_s": 0.15}')
            await simulate(session, 0.01)
            notice = await receive(ws, lambda m: m["type"] == "notice" and m["kind"] == "push")
            heading = session.simulator.pushes[-1].direction_rad - math.pi / 2
            assert abs(math.remainder(heading - protocol.robot_heading(session.simulator), 2 * math.pi)) < 0.3
            assert notice["delta_v_m_s"] == pytest.approx(0.15)
            assert notice["time_s"] == pytest.approx(3.0)
            await simulate(session, 3.0)
            state = await state_after(ws, notice["time_s"] + 3.0)
            assert not state["fell"] and state["mode"] == "walking"     # recovered
            await ws.send_str('{"type": "push", "direction": "right", "delta_v_m_s": 0.5, "duration_s": 0.05}')
            await send(ws, '{"type": "push", "direction": "right", "delta_v_m_s": 0.5, "duration_s": 0.05}')
            await simulate(session, 5.0)
            assert session.simulator.fell
            fall = await receive(ws, lambda m: m["type"] == "notice" and m["kind"] == "fall")
            assert "press R" in fall["message"]
            state = await receive(ws, lambda m: m["type"] == "state" and m["fell"])
            assert state["mode"] == "fallen"
            await ws.send_str('{"type": "push", "direction": "left"}')
            assert (await receive(ws, of_type("error")))["code"] == "fallen"
            await ws.send_str('{"type": "reset"}')
            await receive(ws, lambda m: m["type"] == "notice" and m["kind"] == "reset")
            state = await receive(ws, lambda m: m["type"] == "state" and not m["fell"])
            assert state["mode"] == "standing" and state["segment"] == 1
            assert state["com"] == [0.0, 0.0]
    asyncio.run(scenario())


def test_a_given_path_keeps_its_own_curvature() -> None:
    """With a scenario path the client sets only the speed; a curvature is ignored with a warning."""
    async def scenario() -> None:
        session = still_session("figure-eight")
        async with live(session) as server, aiohttp.ClientSession() as http, http.ws_connect(ws_url(server)) as ws:
            hello = await receive(ws, of_type("hello"))
            assert len(hello["given_path"]) > 50
            await ws.send_str('{"type": "command", "speed": 0.15, "curvature": 2.0}')
            warn = await receive(ws, of_type("warning"))
            assert warn["code"] == "given-path"
            assert session.target.curvature == 0.0 and session.target.speed == 0.15
            await simulate(session, 3.0)
            state = await state_after(ws, 3.0)
            assert state["mode"] == "walking" and len(state["path_ahead"]) > 2
    asyncio.run(scenario())


def test_the_joint_limits_are_advertised_and_reported_over_the_websocket() -> None:
    """hello carries the joint limits; yaw 0.6 + lateral 0.1 at rest gets one jointly-limited warning whose
    lateral speed the state frames then show applied."""
    async def scenario() -> None:
        session = still_session()
        async with live(session) as server, aiohttp.ClientSession() as http, http.ws_connect(ws_url(server)) as ws:
            hello = await receive(ws, of_type("hello"))
            assert hello["limits"]["joint_limits"] == session.parameters.limits.joint_limits()
            await ws.send_str('{"type": "command", "yaw_rate": 0.6, "lateral_speed": 0.1}')
            warn = await receive(ws, of_type("warning"))
            assert warn["code"] == "jointly-limited" and warn["requested"] == {"lateral_speed": 0.1}
            lateral = warn["fields"]["lateral_speed"]
            assert lateral == pytest.approx(0.1 * math.sqrt(1.0 - (0.6 / 0.8) ** 2), rel=1e-12)
            await ws.send_str('{"type": "command", "yaw_rate": 0.6, "lateral_speed": 0.1}')   # the same again
            await ws.send_str('{"type": "ping", "id": "after-repeat"}')
            seen: list[dict[str, Any]] = []
            await receive(ws, lambda m: seen.append(m) or (m["type"] == "pong" and m["id"] == "after-repeat"))
            assert not [m for m in seen if m["type"] == "warning"]           # answered in order: no second warning
            await simulate(session, 2.0)
            state = await state_after(ws, 2.0)
            assert not state["fell"]
            assert state["applied"]["lateral_speed"] == pytest.approx(lateral, abs=1e-5)   # rounded for the wire
    asyncio.run(scenario())


def test_the_recording_through_the_websocket_replays(tmp_path: Any) -> None:
    """Commands sent over a real WebSocket between uneven stretches of simulation replay exactly."""
    out = tmp_path / "rec"

    async def scenario() -> None:
        session = still_session(record_dir=out, figures=False)
        async with live(session) as server, aiohttp.ClientSession() as http, http.ws_connect(ws_url(server)) as ws:
            await receive(ws, lambda m: m["type"] == "hello")
            for text, seconds in (('{"type": "command", "speed": 0.2}', 1.713),
                                  ('{"type": "command", "speed": 0.2, "curvature": 1.5}', 1.689),
                                  ('{"type": "push", "direction": "backward", "delta_v_m_s": 0.1}', 1.77),
                                  ('{"type": "command", "speed": 0.1, "curvature": -0.5}', 1.701)):
                await send(ws, text)
                await simulate(session, seconds, chunk_steps=37)
        assert session.closed and session.written == [out]
    asyncio.run(scenario())
    scenario = load_scenario(out / "scenario.toml")
    replayed = scenario.simulator().run(scenario.duration_s)
    recorded = SimulationResult.load(out)
    a, b = recorded.table(), replayed.table()
    assert a.shape == b.shape
    assert np.array_equal(a, b, equal_nan=True)             # bit for bit (within 1e-9 was asked)
    assert recorded.duration_s > 6.0
    assert len(recorded.events_of("push")) == 1


def test_bad_settings_are_refused(tmp_path: Any) -> None:
    """A non-empty record directory, a silly time scale or frame rate are refused up front."""
    (tmp_path / "taken").mkdir()
    (tmp_path / "taken" / "file.txt").write_text("x")
    with pytest.raises(LiveError, match="already exists and is not empty"):
        LiveSession(None, record_dir=tmp_path / "taken")
    with pytest.raises(LiveError, match="time_scale"):
        LiveSession(None, time_scale=0.0)
    with pytest.raises(LiveError, match="frame_rate_hz"):
        LiveServer(LiveSession(None), frame_rate_hz=1000.0)


def test_missing_aiohttp_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without aiohttp the server says which extra to install."""
    monkeypatch.setitem(sys.modules, "aiohttp", None)
    monkeypatch.setitem(sys.modules, "aiohttp.web", None)
    with pytest.raises(MissingExtraError, match=r'pip install "morphwalk\[web\]"'):
        LiveServer(LiveSession(None))

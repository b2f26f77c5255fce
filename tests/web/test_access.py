"""Who may talk to the live server: raw HTTP and WebSocket handshakes with chosen Host and Origin headers.

Each case is one handshake written byte for byte on a plain socket, so what a browser (or an
attacker's page after DNS rebinding) would send is exactly what the server sees.
"""

from __future__ import annotations

import asyncio
import base64
import contextlib
import logging
import os
import socket
from collections.abc import AsyncIterator
from typing import Any

import pytest

pytest.importorskip("aiohttp", reason="the live view needs aiohttp: pip install 'morphwalk[web]'")

from morphwalk.web.access import AccessPolicy, is_loopback, split_host_header
from morphwalk.web.server import LiveError, LiveServer, LiveSession, run_live, startup_lines


def frozen_clock() -> float:
    """A wall clock that stands still: the simulation does not advance by itself."""
    return 0.0


@contextlib.asynccontextmanager
async def live(host: str = "127.0.0.1", **kwargs: Any) -> AsyncIterator[LiveServer]:
    stop = asyncio.Event()
    ready: asyncio.Future[LiveServer] = asyncio.get_running_loop().create_future()
    task = asyncio.create_task(run_live(LiveSession(None, clock=frozen_clock), host=host, port=0, stop=stop,
                                        on_ready=ready.set_result, **kwargs))
    server = await asyncio.wait_for(ready, 30)
    try:
        yield server
    finally:
        stop.set()
        await asyncio.wait_for(task, 30)


async def handshake(address: str, port: int, path: str, headers: dict[str, str], *, websocket: bool = True
                    ) -> tuple[int, str]:
    """Send one GET (a WebSocket upgrade if ``websocket``) with exactly ``headers``; ``(status, response head)``."""
    reader, writer = await asyncio.open_connection(address, port)
    try:
        lines = [f"GET {path} HTTP/1.1", *(f"{k}: {v}" for k, v in headers.items())]
        if websocket:
            key = base64.b64encode(os.urandom(16)).decode()
            lines += ["Upgrade: websocket", "Connection: Upgrade", f"Sec-WebSocket-Key: {key}",
                      "Sec-WebSocket-Version: 13"]
        else:
            lines.append("Connection: close")
        writer.write(("\r\n".join(lines) + "\r\n\r\n").encode("latin-1"))
        await writer.drain()
        head = (await asyncio.wait_for(reader.readuntil(b"\r\n\r\n"), 30)).decode("latin-1")
    finally:
        writer.close()
        with contextlib.suppress(Exception):
            await writer.wait_closed()
    return int(head.split()[1]), head


def test_only_this_servers_host_and_origin_open_the_websocket(caplog: pytest.LogCaptureFixture) -> None:
    """101 for the server's own names; 403 (and a log line) for a rebinding Host, a foreign Origin, a wrong port."""
    async def scenario() -> dict[str, int]:
        async with live() as server:
            p = server.port
            cases = {
                "own-ip": {"Host": f"127.0.0.1:{p}", "Origin": f"http://127.0.0.1:{p}"},
                "localhost": {"Host": f"localhost:{p}", "Origin": f"http://localhost:{p}"},
                "no-origin": {"Host": f"127.0.0.1:{p}"},
                "rebinding": {"Host": f"evil.example:{p}", "Origin": f"http://evil.example:{p}"},
                "evil-origin": {"Host": f"127.0.0.1:{p}", "Origin": f"http://evil.example:{p}"},
                "other-port-origin": {"Host": f"127.0.0.1:{p}", "Origin": f"http://127.0.0.1:{p + 1}"},
                "null-origin": {"Host": f"127.0.0.1:{p}", "Origin": "null"},
                "wrong-port": {"Host": f"127.0.0.1:{p + 1}", "Origin": f"http://127.0.0.1:{p + 1}"},
                "no-port": {"Host": "localhost", "Origin": "http://localhost"},
                "no-host": {},
                "https-origin": {"Host": f"127.0.0.1:{p}", "Origin": f"https://127.0.0.1:{p}"},
                "userinfo": {"Host": f"127.0.0.1@evil.example:{p}"},
            }
            return {name: (await handshake("127.0.0.1", p, "/ws", headers))[0] for name, headers in cases.items()}
    with caplog.at_level(logging.WARNING, logger="morphwalk.web"):
        status = asyncio.run(scenario())
    assert status == {"own-ip": 101, "localhost": 101, "no-origin": 101, "rebinding": 403, "evil-origin": 403,
                      "other-port-origin": 403, "null-origin": 403, "wrong-port": 403, "no-port": 403,
                      "no-host": 400, "https-origin": 403, "userinfo": 403}   # aiohttp itself answers 400 there
    refusals = [r.getMessage() for r in caplog.records if r.name == "morphwalk.web" and "refused" in r.getMessage()]
    assert len(refusals) == 8
    assert any("GET /ws" in m and "evil.example" in m and "DNS rebinding" in m for m in refusals), refusals


def test_the_page_and_the_state_answer_only_this_servers_host() -> None:
    """GET /, /api/state and the static files: 200 for the server's own Host, 403 for another name."""
    async def scenario() -> dict[tuple[str, str], int]:
        async with live() as server:
            p = server.port
            out = {}
            for path in ("/", "/api/state", "/static/app.js"):
                for label, host in (("own", f"127.0.0.1:{p}"), ("evil", f"evil.example:{p}")):
                    out[(path, label)] = (await handshake("127.0.0.1", p, path, {"Host": host}, websocket=False))[0]
            return out
    status = asyncio.run(scenario())
    assert status == {("/", "own"): 200, ("/", "evil"): 403, ("/api/state", "own"): 200,
                      ("/api/state", "evil"): 403, ("/static/app.js", "own"): 200, ("/static/app.js", "evil"): 403}


def _ipv6_loopback_available() -> bool:
    if not socket.has_ipv6:
        return False
    try:
        with socket.socket(socket.AF_INET6, socket.SOCK_STREAM) as s:
            s.bind(("::1", 0))
    except OSError:
        return False
    return True


@pytest.mark.skipif(not _ipv6_loopback_available(), reason="no IPv6 loopback on this machine")
def test_ipv6_loopback() -> None:
    """Bound to ::1, the server takes Host [::1]:PORT with its Origin and refuses a rebinding name."""
    async def scenario() -> tuple[int, int, int, str]:
        async with live(host="::1") as server:
            p = server.port
            good = await handshake("::1", p, "/ws", {"Host": f"[::1]:{p}", "Origin": f"http://[::1]:{p}"})
            bad = await handshake("::1", p, "/ws", {"Host": f"evil.example:{p}", "Origin": f"http://evil.example:{p}"})
            bare = await handshake("::1", p, "/ws", {"Host": f"::1:{p}"})        # unbracketed: malformed
            return good[0], bad[0], bare[0], server.url
    good, bad, bare, url = asyncio.run(scenario())
    assert (good, bad, bare) == (101, 403, 403)
    assert url.startswith("http://[::1]:")


def test_a_token_is_needed_when_one_is_set() -> None:
    """With a token, the page, /api/state and /ws need ?token=...; a wrong token is refused; static files need none."""
    token = "s3cret-Token_123"

    async def scenario() -> dict[str, int]:
        async with live(token=token) as server:
            p = server.port
            own = {"Host": f"127.0.0.1:{p}", "Origin": f"http://127.0.0.1:{p}"}
            assert server.url == f"http://127.0.0.1:{p}/?token={token}"
            return {
                "ws-none": (await handshake("127.0.0.1", p, "/ws", own))[0],
                "ws-wrong": (await handshake("127.0.0.1", p, "/ws?token=guess", own))[0],
                "ws-right": (await handshake("127.0.0.1", p, f"/ws?token={token}", own))[0],
                "page-none": (await handshake("127.0.0.1", p, "/", own, websocket=False))[0],
                "page-right": (await handshake("127.0.0.1", p, f"/?token={token}", own, websocket=False))[0],
                "state-none": (await handshake("127.0.0.1", p, "/api/state", own, websocket=False))[0],
                "state-right": (await handshake("127.0.0.1", p, f"/api/state?token={token}", own,
                                                websocket=False))[0],
                "static": (await handshake("127.0.0.1", p, "/static/app.js", own, websocket=False))[0],
                "rebinding-with-token": (await handshake("127.0.0.1", p, f"/ws?token={token}",
                                                         {"Host": f"evil.example:{p}",
                                                          "Origin": f"http://evil.example:{p}"}))[0],
            }
    assert asyncio.run(scenario()) == {"ws-none": 403, "ws-wrong": 403, "ws-right": 101, "page-none": 403,
                                       "page-right": 200, "state-none": 403, "state-right": 200, "static": 200,
                                       "rebinding-with-token": 403}


def test_policy_of_a_non_loopback_address() -> None:
    """Bound to a LAN address or a wildcard: a token is required; IP literals and the machine's names are hosts."""
    with pytest.raises(ValueError, match="token is required"):
        AccessPolicy("192.168.1.5", 8765)
    lan = AccessPolicy("192.168.1.5", 8765, token="t")
    assert lan.check("192.168.1.5:8765", "http://192.168.1.5:8765", "t") is None
    assert lan.check("192.168.1.5:8765", "http://192.168.1.5:8765", None) is not None
    assert lan.check("10.0.0.9:8765", None, "t") is not None                       # another address
    assert "rebinding" in (lan.check("evil.example:8765", "http://evil.example:8765", "t") or "")
    anywhere = AccessPolicy("0.0.0.0", 8765, token="t", machine_names=("robotbox", "robotbox.lan"))
    for host in ("10.0.0.9:8765", "[fe80::1]:8765", "robotbox:8765", "ROBOTBOX.lan:8765", "localhost:8765"):
        assert anywhere.check(host, f"http://{host.lower()}", "t") is None, host
    assert anywhere.check("evil.example:8765", "http://evil.example:8765", "t") is not None
    assert anywhere.check("10.0.0.9:8765", "http://10.0.0.10:8765", "t") is not None   # Origin must match Host
    extra = AccessPolicy("127.0.0.1", 8765, extra_hosts=("robot.lan",))
    assert extra.check("robot.lan:8765", "http://robot.lan:8765", None) is None
    assert split_host_header("[::1]:80") == ("::1", 80) and split_host_header("LocalHost") == ("localhost", 80)
    assert split_host_header("a:b") is None and split_host_header("1:2:3") is None
    assert is_loopback("127.0.0.2") and is_loopback("::1") and not is_loopback("0.0.0.0")


def test_a_wildcard_address_warns_and_never_suggests_0_0_0_0() -> None:
    """--host 0.0.0.0: a token is made, the start-up text warns that anyone on the network can steer, no 0.0.0.0 URL."""
    server = LiveServer(LiveSession(None, clock=frozen_clock), host="0.0.0.0", port=8765)
    assert server.token is not None and len(server.token) >= 20
    lines = startup_lines(server, scenario="live", record_dir=None)
    text = "\n".join(lines)
    assert "0.0.0.0:" not in text.replace("listening on 0.0.0.0:8765", "")
    assert f"http://127.0.0.1:8765/?token={server.token}" in text
    assert "warning" in text and "anyone" in text and "steer" in text
    assert server.url == f"http://127.0.0.1:8765/?token={server.token}"
    local = LiveServer(LiveSession(None, clock=frozen_clock), host="127.0.0.1", port=8765)
    assert local.token is None
    assert startup_lines(local, scenario="live", record_dir=None) == [
        "morphwalk live: open http://127.0.0.1:8765/ (scenario live); Ctrl-C to stop"]


def test_the_live_command_takes_a_token_and_extra_host_names() -> None:
    """``morphwalk live --token T --allow-host NAME`` (repeatable) reaches serve(); a bad token is refused."""
    from morphwalk.cli import build_parser

    args = build_parser().parse_args(["live", "--host", "0.0.0.0", "--token", "abc", "--allow-host", "robot.lan",
                                      "--allow-host", "robot"])
    assert (args.host, args.token, args.allow_host) == ("0.0.0.0", "abc", ["robot.lan", "robot"])
    assert build_parser().parse_args(["live"]).allow_host == []
    with pytest.raises(LiveError, match="token must be"):
        LiveServer(LiveSession(None, clock=frozen_clock), token="has space")

"""End to end in a real headless Chromium: keys walk and turn the robot, P + arrow pushes it, it recovers.

Needs Debian's chromium (``apt-get install -y chromium``) and the playwright Python package
(``pip install playwright``; no ``playwright install``: the system browser is used). Skipped with
the reason when either is missing. The screenshot goes to ``$MORPHWALK_ARTIFACTS`` (default
``runs/ci-artifacts/``); the frame rate reached in the browser and the sim/wall time ratio are printed
and saved, never asserted (they measure the machine; benchmarks/bench_live.py measures them on
purpose). The page runs against the wall clock, so the waits are long bounds, not speed requirements.
"""

from __future__ import annotations

import asyncio
import json
import os
import shutil
import threading
import time
import urllib.request
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("aiohttp", reason="the live view needs aiohttp: pip install 'morphwalk[web]'")
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed: pip install playwright")

from morphwalk.web.server import LiveServer, LiveSession, run_live  # noqa: E402

CHROMIUM = os.environ.get("MORPHWALK_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync"]
REPO = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.skipif(not Path(CHROMIUM).is_file(),
                                reason=f"no Chromium at {CHROMIUM}: apt-get install -y chromium")


def artifacts_dir() -> Path:
    path = Path(os.environ.get("MORPHWALK_ARTIFACTS") or REPO / "runs" / "ci-artifacts")
    path.mkdir(parents=True, exist_ok=True)
    return path


#: Bound on waiting for the robot to have simulated a few seconds [s] (a loaded machine runs slower).
WAIT_S = 60.0


class ServerThread:
    """A live server on 127.0.0.1 (free port) in a background thread with its own event loop."""

    def __init__(self, session: LiveSession, token: str | None = None) -> None:
        self.session = session
        self.token = token
        self.server: LiveServer | None = None
        self._ready = threading.Event()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="morphwalk-live-test", daemon=True)

    def _run(self) -> None:
        async def main() -> None:
            self._loop = asyncio.get_running_loop()
            self._stop = asyncio.Event()

            def ready(server: LiveServer) -> None:
                self.server = server
                self._ready.set()
            await run_live(self.session, host="127.0.0.1", port=0, stop=self._stop, on_ready=ready, token=self.token)
        try:
            asyncio.run(main())
        except BaseException as exc:  # reported by the test
            self.error = exc
            self._ready.set()

    def __enter__(self) -> ServerThread:
        self._thread.start()
        assert self._ready.wait(15), "the server did not start"
        if self.error is not None:
            raise self.error
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._loop is not None and self._stop is not None:
            self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(15)

    @property
    def url(self) -> str:
        assert self.server is not None
        return self.server.url

    def state(self) -> dict[str, Any]:
        """The server's current state frame (GET /api/state)."""
        assert self.server is not None
        query = f"?token={self.token}" if self.token else ""
        with urllib.request.urlopen(f"{self.server.base_url}api/state{query}", timeout=30) as resp:
            return json.loads(resp.read())


def wait_for(predicate: Callable[[], bool], timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.fixture()
def browser_page(tmp_path: Path) -> Iterator[Any]:
    with sync_api.sync_playwright() as pw:
        context = pw.chromium.launch_persistent_context(
            str(tmp_path / "profile"), executable_path=CHROMIUM, headless=True, args=CHROMIUM_FLAGS,
            viewport={"width": 1280, "height": 800}, device_scale_factor=1)
        try:
            page = context.pages[0] if context.pages else context.new_page()
            yield page
        finally:
            context.close()


def test_keys_walk_turn_and_push_the_robot_in_a_real_browser(browser_page: Any, capsys: pytest.CaptureFixture[str]
                                                              ) -> None:
    """Arrow keys walk forward and turn left, P + ← pushes; the robot recovers; screenshot, fps and ratio reported."""
    page = browser_page
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.on("console", lambda msg: errors.append(msg.text) if msg.type == "error" else None)
    session = LiveSession(None)
    with ServerThread(session) as live:
        page.goto(live.url)
        page.wait_for_function("window.morphwalk && window.morphwalk.hello && window.morphwalk.state", timeout=15000)
        assert page.evaluate("window.morphwalk.youControl") is True
        frames0, clock0 = page.evaluate("[window.morphwalk.stats.frames, performance.now()]")

        for _ in range(4):                                   # 4 × 0.05 m/s
            page.keyboard.press("ArrowUp")
        wait_for(lambda: live.state()["commanded"]["speed"] == pytest.approx(0.2), 30, "the speed command")
        t0 = live.state()["time_s"]
        wait_for(lambda: live.state()["time_s"] > t0 + 3.5, WAIT_S, "3.5 s of walking")
        straight = live.state()
        assert straight["mode"] == "walking"
        assert straight["com"][0] > 0.35                     # forward along +x
        assert abs(straight["heading_rad"]) < 0.1

        for _ in range(2):                                   # 2 × 0.5 1/m to the left
            page.keyboard.press("ArrowLeft")
        wait_for(lambda: live.state()["commanded"]["curvature"] == pytest.approx(1.0), 30, "the turn command")
        t1 = live.state()["time_s"]
        wait_for(lambda: live.state()["time_s"] > t1 + 3.0, WAIT_S, "3 s of turning")
        turning = live.state()
        assert turning["heading_rad"] > straight["heading_rad"] + 0.4    # the heading rose: it turned left
        assert turning["com"][1] > straight["com"][1]

        pushes_before = len(session.simulator.pushes)
        page.keyboard.press("p")
        page.keyboard.press("ArrowLeft")
        wait_for(lambda: len(session.simulator.pushes) > pushes_before, 30, "the push")
        push = session.simulator.pushes[-1]
        wait_for(lambda: live.state()["push_force"] != [0.0, 0.0] or live.state()["time_s"] > push.end_s, 5,
                 "the push to act")
        time.sleep(0.35)
        shot = artifacts_dir() / "live.png"
        page.screenshot(path=str(shot))
        t2 = live.state()["time_s"]
        wait_for(lambda: live.state()["time_s"] > t2 + 3.0, WAIT_S, "3 s after the push")
        after = live.state()
        assert not after["fell"], after["fall_reason"]
        assert after["mode"] == "walking"                    # recovered and walking again
        assert after["applied"]["speed"] == pytest.approx(0.2)
        assert page.locator("#state").inner_text().lower() == "walking"
        assert int(page.locator("#steps").inner_text()) >= 15

        frames1, clock1 = page.evaluate("[window.morphwalk.stats.frames, performance.now()]")
        fps = (frames1 - frames0) / ((clock1 - clock0) / 1000.0)
        states = page.evaluate("window.morphwalk.stats.states")
        ratio = session.stats.realtime_ratio
        page.screenshot(path=str(artifacts_dir() / "live-end.png"))
    metrics = {"browser_fps": round(fps, 2), "state_frames_received": states, "sim_wall_ratio": round(ratio, 4),
               "dropped_s": session.stats.dropped_s, "screenshot": str(shot)}
    (artifacts_dir() / "live-metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    with capsys.disabled():                                  # shown in CI logs even when the test passes
        print(f"\nlive view: browser frame rate {fps:.1f} fps, {states} state frames received, "
              f"sim/wall time ratio {ratio:.3f} (dropped {session.stats.dropped_s:.3f} s), screenshot {shot}")
    assert shot.stat().st_size > 20_000
    assert not errors, errors
    assert states > 0 and frames1 > frames0                 # the page received frames and drew (no rate asserted)


FAKE_GAMEPAD = """
window.__pad = {axes: [0, 0, 0, 0], buttons: Array.from({length: 16}, () => ({pressed: false, value: 0}))};
navigator.getGamepads = () => [{id: "test pad", index: 0, connected: true, mapping: "standard",
                                axes: window.__pad.axes, buttons: window.__pad.buttons, timestamp: performance.now()}];
"""


def test_buttons_gamepad_and_handing_over_control(browser_page: Any) -> None:
    """On-screen buttons and gamepad sticks set the command; a second page is a viewer until it presses T."""
    page = browser_page
    page.add_init_script(FAKE_GAMEPAD)
    session = LiveSession(None)
    with ServerThread(session) as live:
        page.goto(live.url)
        page.wait_for_function("window.morphwalk && window.morphwalk.hello && window.morphwalk.state", timeout=15000)
        vmax = session.parameters.limits.max_speed_m_s
        page.click("button[data-action=faster]")
        page.click("button[data-action=faster]")
        page.click("button[data-action=left]")
        wait_for(lambda: live.state()["commanded"] == {"speed": 0.1, "curvature": 0.5, "yaw_rate": 0.0,
                                                       "lateral_speed": 0.0, "step": None}, 30, "the button commands")

        page.evaluate("window.__pad.axes[1] = -1.0; window.__pad.axes[2] = -0.5")     # full ahead, turn left
        wait_for(lambda: live.state()["commanded"]["speed"] == pytest.approx(vmax), 30, "the stick speed")
        kappa = (0.5 - 0.15) / (1 - 0.15) * 4.0                                    # dead zone, then ±4 1/m
        assert live.state()["commanded"]["curvature"] == pytest.approx(kappa, abs=1e-5)
        page.evaluate("window.__pad.axes[1] = 0.0; window.__pad.axes[2] = 0.0")       # sticks released
        wait_for(lambda: live.state()["commanded"]["speed"] == 0.0, 30, "the released stick")

        viewer = page.context.new_page()
        viewer.goto(live.url)
        viewer.wait_for_function("window.morphwalk && window.morphwalk.state", timeout=15000)
        assert viewer.locator("#role").inner_text() == "viewer"
        viewer.keyboard.press("ArrowUp")                    # a viewer: told how to take control, nothing sent
        viewer.wait_for_function("document.getElementById('toast').textContent.includes('press T')", timeout=5000)
        assert viewer.evaluate("window.morphwalk.stats.sent") == 0
        assert live.state()["commanded"]["speed"] == 0.0
        viewer.keyboard.press("t")
        viewer.wait_for_function("document.getElementById('role').textContent === 'you control'", timeout=5000)
        page.wait_for_function("document.getElementById('role').textContent === 'viewer'", timeout=5000)
        viewer.keyboard.press("ArrowUp")
        wait_for(lambda: live.state()["commanded"]["speed"] == pytest.approx(0.05), 30, "the new controller's command")
        viewer.close()


def test_keys_and_buttons_side_step_and_turn_on_the_spot(browser_page: Any) -> None:
    """Q / E side-step, Z / C turn on the spot (keys and buttons), the HUD shows both, the left stick's x
    axis side-steps; the robot really moves sideways and turns."""
    page = browser_page
    page.add_init_script(FAKE_GAMEPAD)
    session = LiveSession(None)
    lim = session.parameters.limits
    with ServerThread(session) as live:
        page.goto(live.url)
        page.wait_for_function("window.morphwalk && window.morphwalk.hello && window.morphwalk.state", timeout=15000)
        for _ in range(2):
            page.keyboard.press("q")                        # 2 × 0.025 m/s to the left
        wait_for(lambda: live.state()["commanded"]["lateral_speed"] == pytest.approx(0.05), 30, "the side-step")
        t0, y0 = live.state()["time_s"], live.state()["com"][1]
        wait_for(lambda: live.state()["time_s"] > t0 + 4.0, WAIT_S, "4 s of side-stepping")
        state = live.state()
        assert not state["fell"] and state["applied"]["lateral_speed"] == pytest.approx(0.05)
        assert state["com"][1] > y0 + 0.1                   # moved left (+y) while facing +x
        page.wait_for_function("document.getElementById('w-app').textContent === '0.050'", timeout=5000)
        assert page.locator("#w-cmd").inner_text() == "0.050"
        for _ in range(6):                                  # beyond the bound: the page stops at it
            page.keyboard.press("e")
        wait_for(lambda: live.state()["commanded"]["lateral_speed"] == pytest.approx(-0.1), 30, "the side-step right")
        page.click("button[data-action=step-left]")
        wait_for(lambda: live.state()["commanded"]["lateral_speed"] == pytest.approx(-0.075), 30, "the button")

        page.keyboard.press("Space")                       # stop clears every field
        wait_for(lambda: live.state()["commanded"]["lateral_speed"] == 0.0, 30, "the stop")
        for _ in range(2):
            page.keyboard.press("z")                        # 2 × 0.15 rad/s counter-clockwise
        page.click("button[data-action=spin-left]")
        wait_for(lambda: live.state()["commanded"]["yaw_rate"] == pytest.approx(0.45), 30, "the turn on the spot")
        h0, t1 = live.state()["heading_rad"], live.state()["time_s"]
        wait_for(lambda: live.state()["time_s"] > t1 + 3.0, WAIT_S, "3 s of turning on the spot")
        state = live.state()
        assert not state["fell"] and state["heading_rad"] > h0 + 0.6
        page.wait_for_function("document.getElementById('y-cmd').textContent === '0.45'", timeout=5000)
        for _ in range(8):
            page.keyboard.press("c")
        wait_for(lambda: live.state()["commanded"]["yaw_rate"] == pytest.approx(-lim.max_yaw_rate_rad_s), 30,
                 "the clockwise bound")

        page.keyboard.press("Space")
        page.evaluate("window.__pad.axes[0] = 1.0")         # left stick right: side-step right at the bound
        wait_for(lambda: live.state()["commanded"]["lateral_speed"] == pytest.approx(-lim.max_lateral_speed_m_s), 30,
                 "the stick side-step")
        page.evaluate("window.__pad.axes[0] = 0.0")
        wait_for(lambda: live.state()["commanded"]["lateral_speed"] == 0.0, 30, "the released stick")


def test_the_page_passes_its_token_to_the_websocket(browser_page: Any) -> None:
    """With a token (as on a non-loopback address) the page opened from the printed URL connects and steers."""
    page = browser_page
    session = LiveSession(None)
    with ServerThread(session, token="tok-123_abc") as live:
        assert live.url.endswith("/?token=tok-123_abc")
        page.goto(live.url)
        page.wait_for_function("window.morphwalk && window.morphwalk.hello && window.morphwalk.state", timeout=15000)
        page.keyboard.press("ArrowUp")
        wait_for(lambda: live.state()["commanded"]["speed"] == pytest.approx(0.05), WAIT_S, "the command")
        assert page.evaluate("window.morphwalk.youControl") is True


def test_the_page_shows_a_jointly_limited_warning(browser_page: Any) -> None:
    """The page has the joint limits from hello and shows the jointly-limited warning like the others (a toast)."""
    page = browser_page
    session = LiveSession(None)
    with ServerThread(session) as live:
        page.goto(live.url)
        page.wait_for_function("window.morphwalk && window.morphwalk.hello && window.morphwalk.state", timeout=15000)
        joint = page.evaluate("window.morphwalk.hello.limits.joint_limits")
        assert joint == session.parameters.limits.joint_limits()
        page.evaluate("window.morphwalk.send({type: 'command', yaw_rate: 0.6, lateral_speed: 0.1})")
        page.wait_for_function("document.getElementById('toast').textContent.includes('lateral_speed = 0.1 lowered')",
                               timeout=15000)
        warning = page.evaluate("window.morphwalk.stats.lastWarning")
        assert warning["code"] == "jointly-limited"
        assert warning["fields"]["lateral_speed"] == pytest.approx(0.1 * (1.0 - (0.6 / 0.8) ** 2) ** 0.5, rel=1e-12)
        page.evaluate("window.morphwalk.send({type: 'stop'})")

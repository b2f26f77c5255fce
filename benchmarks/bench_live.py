"""Live server timing on this machine: state frames a client receives, real-time ratio, worst frame gap.

Run: python benchmarks/bench_live.py [--seconds 10] [--cases quiet,push-flood,reset-spam]

Each case serves a real session on 127.0.0.1 against the wall clock (time scale 1, 60 Hz) with one
WebSocket client walking the robot at 0.2 m/s:

* ``quiet``: nothing else;
* ``push-flood``: the client also sends ``{"type": "push", "delta_v_m_s": 1e-9, "duration_s": 0.5}``
  85 times a second (issue 10: 4,444 such pushes once slowed the simulation to 0.8x real time);
* ``reset-spam``: recording with figures, the client sends 30 resets in 1.5 s, then walks on.

Prints one line per case; never asserts on time (the tests do not measure speed: this does).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import platform
import resource
import tempfile
import time
from pathlib import Path
from typing import Any

import morphwalk as mw
from morphwalk.web.server import LiveServer, LiveSession, run_live


async def run_case(case: str, seconds: float, workdir: Path, figures: bool) -> dict[str, Any]:
    import aiohttp

    record = workdir / case if case == "reset-spam" else None
    session = LiveSession(None, record_dir=record, figures=figures, write_in_background=True)
    stop = asyncio.Event()
    ready: asyncio.Future[LiveServer] = asyncio.get_running_loop().create_future()
    task = asyncio.create_task(run_live(session, host="127.0.0.1", port=0, stop=stop, on_ready=ready.set_result))
    server = await ready
    frames, gaps, errors = 0, [], {}
    async with aiohttp.ClientSession() as http, http.ws_connect(server.url.split("?")[0] + "ws") as ws:
        await ws.send_str(json.dumps({"type": "command", "speed": 0.2}))

        async def sender() -> None:
            if case == "push-flood":
                while True:
                    await ws.send_str('{"type": "push", "delta_v_m_s": 1e-9, "duration_s": 0.5}')
                    await asyncio.sleep(1.0 / 85.0)
            elif case == "reset-spam":
                await asyncio.sleep(2.0)
                for _ in range(30):
                    await ws.send_str('{"type": "reset"}')
                    await asyncio.sleep(0.05)
                await ws.send_str(json.dumps({"type": "command", "speed": 0.2}))

        send_task = asyncio.create_task(sender())
        t_end = time.monotonic() + seconds
        last = None
        while time.monotonic() < t_end:
            try:
                msg = await ws.receive(timeout=max(0.01, t_end - time.monotonic()))
            except TimeoutError:
                break
            if msg.type != aiohttp.WSMsgType.TEXT:
                break
            data = json.loads(msg.data)
            if data["type"] == "state":
                now = time.monotonic()
                if last is not None:
                    gaps.append(now - last)
                last = now
                frames += 1
            elif data["type"] == "error":
                errors[data["code"]] = errors.get(data["code"], 0) + 1
        send_task.cancel()
    stop.set()
    await task
    stats = session.stats
    return {"case": case, "frames_per_s": frames / seconds, "worst_gap_ms": 1000 * max(gaps, default=float("nan")),
            "realtime_ratio": stats.realtime_ratio, "dropped_s": stats.dropped_s,
            "pushes_left": len(session.simulator.pushes), "segments_written": len(session.written),
            "errors": errors, "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=10.0, help="wall time per case [s]")
    ap.add_argument("--cases", default="quiet,push-flood,reset-spam")
    ap.add_argument("--no-figures", action="store_true", help="record without figures (reset-spam)")
    args = ap.parse_args()
    print(f"# morphwalk {mw.__version__} live-server benchmark, Python {platform.python_version()}, "
          f"{platform.machine()}; {args.seconds:g} s wall per case, 60 Hz, time scale 1, "
          f"figures {'off' if args.no_figures else 'on'}")
    print(f"{'case':<11} {'frames/s':>8} {'worst gap':>10} {'sim/wall':>8} {'dropped':>8} {'pushes':>6} "
          f"{'segments':>8} {'max RSS':>8}  errors sent back")
    with tempfile.TemporaryDirectory() as tmp:
        for case in args.cases.split(","):
            r = asyncio.run(run_case(case.strip(), args.seconds, Path(tmp), not args.no_figures))
            print(f"{r['case']:<11} {r['frames_per_s']:>8.1f} {r['worst_gap_ms']:>8.0f}ms {r['realtime_ratio']:>8.3f} "
                  f"{r['dropped_s']:>7.2f}s {r['pushes_left']:>6} {r['segments_written']:>8} "
                  f"{r['max_rss_mb']:>6.0f}MB  {r['errors'] or '-'}", flush=True)


if __name__ == "__main__":
    main()

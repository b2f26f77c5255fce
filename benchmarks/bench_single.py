"""Single-robot speed: simulated seconds per wall second (dt = 1 ms), with and without logging.

Run: python benchmarks/bench_single.py [--seconds 30] [--repeat 3]
Prints a table; never asserts on time.
"""

from __future__ import annotations

import argparse
import platform
import time

import morphwalk as mw

CASES = {
    "stand": lambda: (mw.Command(), None),
    "step-in-place": lambda: (mw.Command(step=True), None),
    "straight 0.2 m/s": lambda: (mw.Command(speed=0.2), None),
    "arc κ=2 at 0.2 m/s": lambda: (mw.Command(speed=0.2, curvature=2.0), None),
    "figure-eight path": lambda: (mw.Command(speed=0.2), mw.figure_eight()),
}


def measure(seconds: float, repeat: int, log: bool) -> dict[str, float]:
    out = {}
    for name, make in CASES.items():
        best = float("inf")
        for _ in range(repeat):
            cmd, path = make()
            sim = mw.Simulator(commands=cmd, path=path)
            t0 = time.perf_counter()
            sim.run(seconds, log=log)
            best = min(best, time.perf_counter() - t0)
        out[name] = seconds / best
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"# morphwalk {mw.__version__} single-robot benchmark, Python {platform.python_version()}, "
          f"{platform.machine()}, {platform.processor() or 'cpu'}")
    print(f"# {args.seconds:g} s simulated per case, dt = 1 ms, best of {args.repeat}")
    with_log = measure(args.seconds, args.repeat, True)
    without = measure(args.seconds, args.repeat, False)
    print(f"{'case':<22} {'sim s / wall s (log)':>22} {'(no log)':>10} {'steps/s (log)':>14} {'log cost':>9}")
    for name in CASES:
        a, b = with_log[name], without[name]
        print(f"{name:<22} {a:>22.1f} {b:>10.1f} {a * 1000:>14.0f} {b / a:>8.2f}x")
    print(f"animation: {1000.0 * frame_time_s():.1f} ms per 720 x 720 top-view frame (60 frames of a 20 s walk)")


def frame_time_s(frames: int = 60) -> float:
    """Wall time [s] to draw one default-size animation frame (the figure artists are updated in place)."""
    import time

    import numpy as np

    from morphwalk.plotting.animation import _TopViewScene

    walk = mw.simulate(20.0, mw.Command(speed=0.2, curvature=0.3))
    scene = _TopViewScene(walk, (720, 720), window_m=1.2, speedup=1.0)
    start = time.perf_counter()
    for t in np.linspace(0.0, 20.0, frames):
        scene.update(t)
        scene.render_rgba()
    return (time.perf_counter() - start) / frames


if __name__ == "__main__":
    main()

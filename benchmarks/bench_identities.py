"""The step's equation functions against the forms they replaced, timed in one process (A/B, taking turns).

Run: nice -n 10 python benchmarks/bench_identities.py [--calls 200000] [--rounds 7]

For each function the kernel now calls in a cheaper form, the compiled twin of the new form and of the
former one (kept here, as they were before issue 12's fourth part) are called on the same random
inputs of a walking robot's range, in turns, ``--rounds`` times; prints the medians of CPU ns per call
and the saving. Both run in the same process under the same load, so the difference is the fairer
figure on a shared machine than two whole-step timings. Also times the maths library's calls the
step makes (one ``sincos``, ``atan2``, ``exp``, ``hypot``, ``sqrt``). Never asserts on time.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from morphwalk import _xp as xp  # noqa: E402
from morphwalk.engine.jit import njit, twin  # noqa: E402
from morphwalk.feet.landing import landing_target_on_side  # noqa: E402
from morphwalk.geometry.arc import arc_angle_and_offset  # noqa: E402
from morphwalk.geometry.frames import moving_frame_axes  # noqa: E402
from morphwalk.paths.arcs import advance_on_arc, advance_on_arc_cs  # noqa: E402


def former_moving_frame_axes(com_x, com_y, com_vx, com_vy, ref_x, ref_y, ref_heading, kappa):
    """``moving_frame_axes`` before: φ by ``atan2``, the frame's cos and sin from its heading."""
    c, s = math.cos(ref_heading), math.sin(ref_heading)
    dx, dy = com_x - ref_x, com_y - ref_y
    a = c * dx + s * dy
    b = -s * dx + c * dy
    ka, one_minus_kb = kappa * a, 1.0 - kappa * b
    ratio = math.sqrt(ka * ka + one_minus_kb * one_minus_kb)
    delta_w = (kappa * (a * a + b * b) - 2.0 * b) / (ratio + 1.0)
    phi = math.atan2(ka, one_minus_kb)
    delta_u = -(a if kappa == 0.0 else phi / kappa)
    heading = ref_heading + phi
    if phi == 0.0 and math.copysign(1.0, heading) == math.copysign(1.0, ref_heading):
        ch, sh = c, s
    else:
        ch, sh = math.cos(heading), math.sin(heading)
    v_u = ch * com_vx + sh * com_vy
    v_w = -sh * com_vx + ch * com_vy
    return delta_u, delta_w, v_u, v_w, heading, ratio, ch, sh


def former_landing_target_on_side(side_sign, u_sp, w_sp, delta_w, kappa, foot_distance):
    """``landing_target_on_side`` before: the angle φ_SP, then its sine and cosine."""
    phi_sp, delta_w_sp = arc_angle_and_offset(u_sp, w_sp, delta_w, kappa)
    if side_sign > 0.0:
        delta_r = xp.maximum(0.0, 0.5 * foot_distance + delta_w_sp)
    else:
        delta_r = xp.minimum(0.0, -0.5 * foot_distance + delta_w_sp)
    return u_sp - delta_r * xp.sin(phi_sp), w_sp + delta_r * xp.cos(phi_sp)


_frame_new, _frame_old = twin(moving_frame_axes), twin(former_moving_frame_axes)
_landing_new, _landing_old = twin(landing_target_on_side), twin(former_landing_target_on_side)
_advance_new, _advance_old = twin(advance_on_arc_cs), twin(advance_on_arc)


@njit(cache=False)
def _frames(x, new: bool) -> float:
    acc = 0.0
    for i in range(x.shape[0]):
        r = x[i]
        if new:
            out = _frame_new(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7])
            acc += out[2] + out[6]
        else:
            former = _frame_old(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7])
            acc += former[2] + former[6]
    return acc


@njit(cache=False)
def _landings(x, new: bool) -> float:
    acc = 0.0
    for i in range(x.shape[0]):
        r = x[i]
        if new:
            u, w = _landing_new(1.0, r[0], r[1], r[2], r[3], 0.1)
        else:
            u, w = _landing_old(1.0, r[0], r[1], r[2], r[3], 0.1)
        acc += u + w
    return acc


@njit(cache=False)
def _advances(x, new: bool) -> float:
    acc = 0.0
    for i in range(x.shape[0]):
        r = x[i]
        if new:
            px, py, _ = _advance_new(r[0], r[1], r[2], r[5], r[6], r[3], r[4])    # cos, sin given (the frame's)
        else:
            px, py, _ = _advance_old(r[0], r[1], r[2], r[3], r[4])
        acc += px + py
    return acc


@njit(cache=False)
def _maths(x, which: int) -> float:
    acc = 0.0
    for i in range(x.shape[0]):
        a, b = x[i, 0], x[i, 1]
        if which == 0:
            acc += math.cos(a) + math.sin(a)
        elif which == 1:
            acc += math.atan2(a, b)
        elif which == 2:
            acc += math.exp(a)
        elif which == 3:
            acc += math.hypot(a, b)
        elif which == 4:
            acc += math.sqrt(abs(a))
        else:
            acc += a * b
    return acc


def timed(f, x, arg) -> float:
    t0 = time.process_time()
    f(x, arg)
    return 1e9 * (time.process_time() - t0) / x.shape[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--calls", type=int, default=200_000)
    ap.add_argument("--rounds", type=int, default=7)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    n = args.calls
    frames = np.column_stack([rng.uniform(-1, 1, (n, 6)), rng.uniform(-math.pi, math.pi, n), rng.uniform(-2, 2, n)])
    frames[:, 4:6] = frames[:, 0:2] + rng.uniform(-5e-4, 5e-4, (n, 2))   # the reference a step's travel away
    landings = np.column_stack([rng.uniform(-0.2, 0.2, (n, 3)), rng.uniform(-2, 2, n)])
    advances = np.column_stack([rng.uniform(-5, 5, (n, 2)), rng.uniform(-math.pi, math.pi, n),
                                rng.uniform(-2, 2, n), rng.uniform(-4e-4, 4e-4, n)])
    advances = np.column_stack([advances, np.cos(advances[:, 2]), np.sin(advances[:, 2])])
    maths = rng.uniform(-1, 1, (n, 2))
    cases = [("moving frame (φ by its series, the frame's cos, sin)", _frames, frames),
             ("landing target (cos, sin of φ_SP)", _landings, landings),
             ("advance on the arc (the chord's direction)", _advances, advances)]
    for _, f, x in cases:                         # compile both forms first
        f(x[:10], True)
        f(x[:10], False)
    for k in range(6):
        _maths(maths[:10], k)
    print(f"# CPU ns per call, medians of {args.rounds} rounds of {n:,} calls (the forms taking turns)")
    print(f"{'before':>8} {'after':>8} {'saved':>8}  function")
    for name, f, x in cases:
        old, new = [], []
        for _ in range(args.rounds):
            old.append(timed(f, x, False))
            new.append(timed(f, x, True))
        a, b = statistics.median(old), statistics.median(new)
        print(f"{a:8.1f} {b:8.1f} {a - b:8.1f}  {name}")
    base = statistics.median(timed(_maths, maths, 5) for _ in range(args.rounds))
    for k, name in enumerate(("cos + sin (one sincos)", "atan2", "exp", "hypot", "sqrt")):
        t = statistics.median(timed(_maths, maths, k) for _ in range(args.rounds))
        print(f"{'':8} {t - base:8.1f} {'':8}  maths: {name} (the loop's own cost taken off)")


if __name__ == "__main__":
    main()

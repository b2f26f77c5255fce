"""Fall rate over a (v, κ) grid beyond the tested envelope, with no command limiting.

Run: nice -n 10 python scripts/envelope.py [--reps 4] [--hold 10] [--out docs/images/envelope.png] [--quiet]

The speed bound and the turn-rate bound |κ v| <= ω_max of the command filter are lifted
(``limits.max_speed_m_s = 5``, ``limits.max_turn_rate_rad_s = 20``); the acceleration and curvature
rate limits and the geometric bound |κ| l <= 1 − margin stay. Each replicate walks a random command
inside the envelope for 1–3 s, then holds the cell's (v, κ) for ``--hold`` seconds.
"""

from __future__ import annotations

import argparse
import random
import time
from pathlib import Path

import numpy as np

import morphwalk as mw
from morphwalk.batch import RobotSpec
from morphwalk.batch.chunked import run_in_chunks
from morphwalk.progress import progress_enabled

ROOT = Path(__file__).resolve().parent.parent
SPEEDS_M_S = np.round(np.arange(-0.6, 0.601, 0.1), 3) + 0.0   # + 0.0: no −0.0
CURVATURES_1_M = np.arange(-7.0, 7.01, 1.0)


def unlimited() -> mw.Parameters:
    """Default parameters with the speed and turn-rate limits of the command filter lifted."""
    return mw.Parameters().with_overrides({"limits.max_speed_m_s": 5.0, "limits.max_turn_rate_rad_s": 20.0})


def specs(reps: int, hold_s: float, seed: int = 0) -> tuple[list[RobotSpec], list[tuple[float, float]]]:
    params = unlimited()
    rng = random.Random(seed)
    out, cells = [], []
    for v in SPEEDS_M_S:
        for k in CURVATURES_1_M:
            for _ in range(reps):
                lead = rng.uniform(1.0, 3.0)
                start = mw.Command(speed=rng.uniform(-0.3, 0.3), curvature=rng.uniform(-3.0, 3.0))
                cell = mw.Command(speed=float(v), curvature=float(k), step=True)
                out.append(RobotSpec(parameters=params, commands=mw.CommandSchedule([(0.0, start), (lead, cell)]),
                                     label=f"v={v:+.2f} k={k:+.1f}"))
                cells.append((float(v), float(k)))
    return out, cells


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=4)
    ap.add_argument("--hold", type=float, default=10.0, help="time the cell's command is held [s]")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "images" / "envelope.png")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument("--progress", action="store_true", help="show the progress bar even if stderr is not a TTY")
    args = ap.parse_args()
    robots, cells = specs(args.reps, args.hold)
    t0 = time.perf_counter()
    result = run_in_chunks(robots, 3.0 + args.hold, desc="envelope", show_size=not args.quiet,
                           progress=progress_enabled(quiet=args.quiet, force=args.progress))
    print(f"# {len(robots)} robots, {result.robot_steps:,} robot-steps in {time.perf_counter() - t0:.1f} s")
    rate = np.zeros((len(SPEEDS_M_S), len(CURVATURES_1_M)))
    fell = result.fell
    for (v, k), f in zip(cells, fell, strict=True):
        rate[np.searchsorted(SPEEDS_M_S, v - 1e-9), np.searchsorted(CURVATURES_1_M, k - 1e-9)] += f / args.reps
    print("fall rate (rows v [m/s], columns κ [1/m]):")
    print("  v \\ κ " + " ".join(f"{k:+5.0f}" for k in CURVATURES_1_M))
    for i, v in enumerate(SPEEDS_M_S):
        print(f"  {v:+5.2f} " + " ".join(f"{r:5.2f}" for r in rate[i]))
    inside = (np.abs(SPEEDS_M_S)[:, None] <= 0.3) & (np.abs(CURVATURES_1_M)[None, :] <= 3.0)
    print(f"cells inside the tested envelope (|v| <= 0.3, |κ| <= 3): fall rate {rate[inside].mean():.3f}; "
          f"outside: {rate[~inside].mean():.3f}")
    reasons: dict[str, int] = {}
    for rec in result.records:
        if rec.fell:
            key = (rec.fall_reason or "").split(" by ")[0].split(" stayed")[0]
            reasons[key] = reasons.get(key, 0) + 1
    print("fall mechanisms:", reasons)
    plot(rate, args.out)
    print(f"wrote {args.out}")


def plot(rate: np.ndarray, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.0), dpi=120)
    dv, dk = 0.05, 0.5
    mesh = ax.pcolormesh(CURVATURES_1_M, SPEEDS_M_S, rate, vmin=0, vmax=1, cmap="Reds", shading="nearest")
    fig.colorbar(mesh, ax=ax, label="fall rate")
    ax.add_patch(plt.Rectangle((-3, -0.3), 6, 0.6, fill=False, lw=2, ls="--", color="tab:blue",
                               label="robustness suite: |v| ≤ 0.3 m/s, |κ| ≤ 3 1/m"))
    lim = mw.CommandLimits()
    vmax, turn = lim.max_speed_m_s, lim.max_turn_rate_rad_s
    k = np.linspace(-7.5, 7.5, 400)
    with np.errstate(divide="ignore"):
        v_turn = turn / np.abs(k)
    ax.plot(k, np.minimum(v_turn, vmax), color="tab:green", lw=1.5,
            label=f"default limits: |v| ≤ {vmax:g} m/s, |κv| ≤ {turn:g} rad/s")
    ax.plot(k, -np.minimum(v_turn, vmax), color="tab:green", lw=1.5)
    ax.set_xlim(CURVATURES_1_M[0] - dk, CURVATURES_1_M[-1] + dk)
    ax.set_ylim(SPEEDS_M_S[0] - dv, SPEEDS_M_S[-1] + dv)
    ax.set_xlabel("commanded curvature κ [1/m]")
    ax.set_ylabel("commanded speed v [m/s]")
    ax.set_title("Fall rate with the speed and turn-rate limits lifted")
    ax.legend(loc="lower center", fontsize=8, bbox_to_anchor=(0.5, -0.32), ncol=1)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)


if __name__ == "__main__":
    main()

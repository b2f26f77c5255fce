"""Push maps of the four gaits of issue 14 and their ratio to the time-aware bound, as markdown tables.

Runs ``python -m morphwalk.batch pushmap --json`` for standing, stepping in place and walking at
0.15 and 0.3 m/s (24 directions × 8 phases by default) and prints, per gait and direction, the largest
Δv survived at every phase, its mean over the phases, the time-aware N-step bound at every phase
(:mod:`morphwalk.capturability`) and the ratio survived / bound (at every phase, and the worst phase's
own ratio). Every option this script does not know is passed to the push-map tool, so controller
settings and presets reach it:

    nice -n 10 python scripts/pushmap_table.py
    nice -n 10 python scripts/pushmap_table.py --preset paper --label ", paper" --out runs/paper.json
    python scripts/pushmap_table.py --from runs/paper.json           # the tables again, nothing run
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
from pathlib import Path
from typing import Any

from morphwalk.results import atomic_write_text


def _pairs(rows: dict[str, Any], key: str, fmt: str) -> list[str]:
    """Cells for 0°, ±15°, …, 180° (left / right of each ± pair) of one quantity."""
    by_deg = {round(float(d)): r for d, r in rows.items()}
    cells = []
    for deg in sorted({abs(d) for d in by_deg}):
        keys = [deg] if deg in (0, 180) else [deg, -deg]
        keys = [k if k != 180 or 180 in by_deg else -180 for k in keys]
        vals = []
        for k in keys:
            v = by_deg.get(k, {}).get(key)
            vals.append("–" if v is None else format(v, fmt))
        cells.append(" / ".join(vals))
    return cells


def _angles(rows: dict[str, Any]) -> list[str]:
    degs = sorted({abs(round(float(d))) for d in rows})
    return [f"{d}°" if d in (0, 180) else f"±{d}°" for d in degs]


def markdown(report: dict[str, Any], label: str = "") -> str:
    """The tables of one ``pushmap --json`` report."""
    steps = report["parameters"]["ratio_steps"]
    out = []
    summary = ["| gait | every direction and phase [m/s] | bound, every direction [m/s] | survived/bound, worst "
               "cell | survived/bound, mean over directions (every phase) | largest survived/bound | cells above "
               "the bound |", "|---|---:|---:|---:|---:|---:|---:|"]
    for g in report["gaits"].values():
        rows = g["directions"]
        head = "| " + " | ".join(["", *_angles(rows)]) + " |"
        out += [f"**{g['title']}{label}** (left / right of each ± pair)", "", head,
                "|---" + "|---:" * (head.count("|") - 2) + "|"]
        for key, name, fmt in (("every_phase_m_s", "every phase [m/s]", ".2f"), ("mean_m_s", "mean over phases [m/s]",
                                                                                 ".2f")):
            out.append("| " + " | ".join([name, *_pairs(rows, key, fmt)]) + " |")
        bound_rows = {d: {"b": r["bound_m_s"][str(steps)]} for d, r in rows.items() if "bound_m_s" in r}
        if bound_rows:
            out.append("| " + " | ".join([f"{steps}-step bound, every phase [m/s]", *_pairs(bound_rows, "b", ".2f")])
                       + " |")
            ratio = {d: {"r": None if r["ratio_every_phase"] is None else 100 * r["ratio_every_phase"],
                         "w": 100 * r["ratio_worst_phase"]} for d, r in rows.items()}
            out.append("| " + " | ".join(["survived/bound, every phase [%]", *_pairs(ratio, "r", ".0f")]) + " |")
            out.append("| " + " | ".join(["survived/bound, worst phase [%]", *_pairs(ratio, "w", ".0f")]) + " |")
            worst = min(r["w"] for r in ratio.values())
            every = [r["r"] for r in ratio.values() if r["r"] is not None]
            bmin = min(r["b"] for r in bound_rows.values())
            cells = [(s, b) for r in rows.values() for s, b in zip(r["per_phase_m_s"], r["bound_per_phase_m_s"],
                                                                    strict=True) if b > 0]
            top = max(s / b for s, b in cells) if cells else 0.0
            above = sum(1 for s, b in cells if s > b)
            summary.append(f"| {g['title']}{label} | {g['every_direction_m_s']:.2f} | {bmin:.2f} | {worst:.0f} % | "
                           f"{sum(every) / max(len(every), 1):.0f} % | {100 * top:.0f} % | {above} of "
                           f"{sum(len(r['per_phase_m_s']) for r in rows.values())} |")
        out.append("")
    return "\n".join(out + summary) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0], epilog="other options go to the push map")
    ap.add_argument("--directions", default="24")
    ap.add_argument("--phases", default="8")
    ap.add_argument("--speeds", default="0.15,0.3", help="walking speeds [m/s]")
    ap.add_argument("--label", default="", help="text appended to each gait's name in the tables")
    ap.add_argument("--out", type=Path, default=None, help="also write the JSON report here")
    ap.add_argument("--figure", default="/dev/null", help="the push-map figure (default: none kept)")
    ap.add_argument("--from", dest="source", type=Path, default=None,
                    help="print the tables of a report written before (--out) instead of running the maps")
    args, rest = ap.parse_known_args(argv)
    if args.source is not None:
        print(markdown(json.loads(args.source.read_text(encoding="utf-8")), args.label))
        return 0
    from morphwalk.batch.pushmap import main as pushmap_main

    options = ["--json", "--gaits", "standing,stepping,walking", "--speeds", args.speeds, "--directions",
               args.directions, "--phases", args.phases, *rest]
    figure = args.figure
    if figure == "/dev/null":
        import tempfile

        tmp = tempfile.TemporaryDirectory()
        figure = str(Path(tmp.name) / "pushmap.png")
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        code = pushmap_main([*options, "--figure", figure])
    if code != 0:
        return code
    report = json.loads(buffer.getvalue())
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args.out, json.dumps(report, indent=1) + "\n")
    print(f"<!-- python scripts/pushmap_table.py {' '.join(argv if argv is not None else sys.argv[1:])} -->")
    print(markdown(report, args.label))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Compare runs with the golden files of scripts/make_goldens.py (shared by the golden tests)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from morphwalk.results import CHANNELS, SimulationResult

HERE = Path(__file__).resolve().parent

#: Largest difference allowed in any logged number, event datum or footprint [m, m/s, rad, N].
TOLERANCE = 1e-9


def load(group: str) -> dict[str, dict[str, np.ndarray]]:
    """``{case: {key: array}}`` of ``tests/golden/<group>.npz``."""
    with np.load(HERE / f"{group}.npz") as data:
        out: dict[str, dict[str, np.ndarray]] = {str(name): {} for name in data["names"]}
        for key in data.files:
            if key == "names":
                continue
            case, _, name = key.partition("/")
            out[case][name] = data[key]
    return out


def _close(a: object, b: object) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= TOLERANCE
    return a == b


def differences(golden: dict[str, np.ndarray], result: SimulationResult) -> list[str]:
    """What differs between a golden case and a run (empty: it reproduces it)."""
    out = []
    if int(golden["n"]) != result.n:
        out.append(f"{result.n} samples, golden {int(golden['n'])}")
        return out
    index = golden["index"]
    for name in CHANNELS:
        a = np.asarray(golden[f"log.{name}"], dtype=float)
        b = np.asarray(getattr(result, name), dtype=float)[index]
        if not np.array_equal(np.isnan(a), np.isnan(b)):
            out.append(f"{name}: NaN pattern differs")
            continue
        finite = ~np.isnan(a)
        worst = float(np.max(np.abs(a[finite] - b[finite]), initial=0.0))
        if worst > TOLERANCE:
            out.append(f"{name}: differs by {worst:.3g}")
    events = json.loads(str(golden["events"]))
    if [(e["kind"], e["foot"], e["time_s"]) for e in events] != [(e.kind, e.foot, e.time_s) for e in result.events]:
        out.append(f"events differ: {len(events)} golden, {len(result.events)} now")
    else:
        for g, e in zip(events, result.events, strict=True):
            if g["data"].keys() != e.data.keys() or not all(_close(v, e.data[k]) for k, v in g["data"].items()):
                out.append(f"event data differ at {e.time_s} {e.kind}: {g['data']} vs {e.data}")
    prints = golden["footprints"]
    if len(prints) != len(result.footprints):
        out.append(f"{len(result.footprints)} footprints, golden {len(prints)}")
    else:
        for g, f in zip(prints, result.footprints, strict=True):
            if (g[0], "left" if g[1] == 0.0 else "right") != (f.time_s, f.side) or \
                    max(abs(g[2] - f.x), abs(g[3] - f.y), abs(g[4] - f.yaw)) > TOLERANCE:
                out.append(f"footprint differs at {f.time_s}")
                break
    fall = json.loads(str(golden["fall"]))
    now = {"fell": result.fell, "fall_time_s": result.fall_time_s, "fall_reason": result.fall_reason,
           "simulated_s": result.simulated_s}
    if fall != now:
        out.append(f"fall differs: golden {fall}, now {now}")
    return out

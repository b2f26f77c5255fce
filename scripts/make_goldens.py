"""Freeze the engine's outputs as golden files: the batch equivalence set and every built-in scenario.

Run: nice -n 10 python scripts/make_goldens.py [--out tests/golden]

For every case it stores, in one compressed ``.npz`` per group (``cases.npz``, ``scenarios.npz``):
the logged channels decimated to every ``DECIMATE``-th sample (plus the last one), every event
(time, kind, foot, data as JSON), every footprint, the fall (reason and time), the number of samples
and the simulated time. ``tests/golden/test_golden.py`` checks that the engine reproduces them to
1e-9 with the same events, footprints and falls. Regenerate only when a behaviour change is meant
(and say why in the commit).
"""

from __future__ import annotations

import argparse
import io
import json
import os
import sys
import tempfile
from dataclasses import asdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "batch"))

import morphwalk as mw  # noqa: E402
from morphwalk.results import CHANNELS, SimulationResult  # noqa: E402
from morphwalk.scenarios.loader import builtin_names, load_scenario  # noqa: E402

#: Keep one logged sample out of this many (and the last).
DECIMATE = {"cases": 20, "scenarios": 50}


def decimated_index(n: int, every: int) -> np.ndarray:
    """Sample indices kept: ``0, every, 2·every, …`` and the last one."""
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    return np.unique(np.append(np.arange(0, n, every), n - 1))


def freeze(result: SimulationResult, every: int) -> dict[str, np.ndarray]:
    """The arrays stored for one run (keys without the case prefix)."""
    keep = decimated_index(result.n, every)
    out: dict[str, np.ndarray] = {"index": keep, "n": np.array(result.n)}
    for name in CHANNELS:
        out[f"log.{name}"] = np.asarray(getattr(result, name))[keep]
    out["events"] = np.array(json.dumps([asdict(e) for e in result.events]))
    out["footprints"] = np.array([(f.time_s, 0.0 if f.side == "left" else 1.0, f.x, f.y, f.yaw)
                                  for f in result.footprints], dtype=float).reshape(-1, 5)
    out["fall"] = np.array(json.dumps({"fell": result.fell, "fall_time_s": result.fall_time_s,
                                       "fall_reason": result.fall_reason, "simulated_s": result.simulated_s}))
    return out


def case_runs() -> dict[str, SimulationResult]:
    """The batch equivalence set (tests/batch/batch_cases.py), each robot through :class:`mw.Simulator`."""
    from batch_cases import EQUIVALENCE_S, mixed_specs

    out = {}
    for i, s in enumerate(mixed_specs()):
        sim = mw.Simulator(s.parameters, s.commands, s.path, s.pushes, s.initial_pose)
        out[f"{i:02d}-{s.label}"] = sim.run(EQUIVALENCE_S)
    return out


def scenario_runs() -> dict[str, SimulationResult]:
    """Every built-in scenario as ``morphwalk run NAME`` simulates it."""
    out = {}
    for name in builtin_names():
        sc = load_scenario(name)
        out[name] = sc.simulator().run(sc.duration_s)
    return out


def write_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """``np.savez_compressed`` written atomically."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    with os.fdopen(fd, "wb") as fh:
        fh.write(buf.getvalue())
    os.chmod(tmp, 0o644)                              # mkstemp makes 0600; give the usual mode
    os.replace(tmp, path)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "tests" / "golden")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for group, runs in (("cases", case_runs()), ("scenarios", scenario_runs())):
        arrays: dict[str, np.ndarray] = {"names": np.array(sorted(runs))}
        for key, result in runs.items():
            for name, value in freeze(result, DECIMATE[group]).items():
                arrays[f"{key}/{name}"] = value
        path = args.out / f"{group}.npz"
        write_npz(path, arrays)
        print(f"{path}: {len(runs)} runs, {path.stat().st_size / 1e6:.2f} MB")


if __name__ == "__main__":
    main()

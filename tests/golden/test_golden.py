"""The engine reproduces the frozen outputs of the former engines (scripts/make_goldens.py) to 1e-9:
the batch equivalence set and every built-in scenario, with the same events, footprints and falls."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from golden import differences, load

import morphwalk as mw
from morphwalk.batch import BatchSimulator
from morphwalk.scenarios.loader import builtin_names, load_scenario

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "batch"))

from batch_cases import EQUIVALENCE_S, mixed_specs  # noqa: E402

CASES = load("cases")
SCENARIOS = load("scenarios")
SPECS = mixed_specs()


def test_the_golden_files_cover_every_case_and_scenario_and_stay_small():
    assert sorted(CASES) == sorted(f"{i:02d}-{s.label}" for i, s in enumerate(SPECS))
    assert sorted(SCENARIOS) == sorted(builtin_names())
    size = sum(p.stat().st_size for p in Path(__file__).parent.glob("*.npz"))
    assert size < 5e6, size


@pytest.mark.parametrize("i", range(len(SPECS)), ids=[s.label for s in SPECS])
def test_the_simulator_reproduces_the_equivalence_set(i):
    s = SPECS[i]
    result = mw.Simulator(s.parameters, s.commands, s.path, s.pushes, s.initial_pose).run(EQUIVALENCE_S)
    assert differences(CASES[f"{i:02d}-{s.label}"], result) == []


def test_the_batch_reproduces_the_equivalence_set_on_two_threads():
    batch = BatchSimulator(SPECS, backend="threads", workers=2).run(EQUIVALENCE_S, log_every=1)
    for i, s in enumerate(SPECS):
        assert differences(CASES[f"{i:02d}-{s.label}"], batch.result(i)) == [], s.label


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_the_builtin_scenarios_are_reproduced(name):
    sc = load_scenario(name)
    assert differences(SCENARIOS[name], sc.simulator().run(sc.duration_s)) == []


def test_plain_python_runs_the_same_code_with_the_same_results():
    """NUMBA_DISABLE_JIT=1: the kernel as plain Python gives the golden numbers (a short pushed,
    reflex-stepping case, in a subprocess)."""
    code = (
        "import sys; sys.path[:0] = [{tests!r}, {golden!r}]\n"
        "import numba; assert numba.config.DISABLE_JIT\n"
        "import morphwalk as mw\n"
        "from batch_cases import mixed_specs\n"
        "from golden import differences, load\n"
        "i = [s.label for s in mixed_specs()].index('reflex-recovers')\n"
        "s = mixed_specs()[i]\n"
        "r = mw.Simulator(s.parameters, s.commands, s.path, s.pushes, s.initial_pose).run(8.0)\n"
        "print(differences(load('cases')[f'{{i:02d}}-reflex-recovers'], r))\n"
    ).format(tests=str(ROOT / "tests" / "batch"), golden=str(ROOT / "tests" / "golden"))
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"

"""Random command sequences inside the envelope, then a stop: no fall, ZMP in S, soles apart, at rest."""

from __future__ import annotations

import functools
import os

import numpy as np
import pytest

from morphwalk.batch import BatchSimulator
from morphwalk.batch.robustness import check_invariants, sequence, sequence_specs
from morphwalk.parameters import Parameters

LONG = os.environ.get("MORPHWALK_LONG") == "1"


@functools.cache
def short_form():
    """20 sequences × 20 s (16 s of random commands, then a stop), invariants checked every 2 steps."""
    return BatchSimulator(sequence_specs(range(20), 20.0)).run(20.0, monitor_every=2)


def test_short_form_keeps_every_invariant():
    """No fall; the ZMP never leaves the support region; soles never overlap; a foot is always down."""
    report = check_invariants(short_form())
    assert report.falls == []
    assert report.max_zmp_outside_support_m < 1e-9
    assert report.feet_overlap_robots == []
    assert report.airborne_robots == []


def test_short_form_with_the_stepping_reflex_keeps_every_invariant():
    """The same sequences (10 of them) with the stepping reflex on: no fall, ZMP in S, soles apart, at rest."""
    params = Parameters().with_overrides({"simulation.stepping_reflex": True})
    report = check_invariants(BatchSimulator(sequence_specs(range(10), 20.0, params)).run(20.0, monitor_every=2))
    assert report.ok, report


def test_short_form_never_hangs_in_single_support():
    """No swing lasts more than twice the nominal step period (a stuck swing preceded a fall, see report)."""
    report = check_invariants(short_form())
    period = short_form().specs[0].parameters.controller.lateral_period_s / 2
    assert 0.0 < report.longest_swing_s < 2 * period


def test_short_form_comes_to_rest_after_the_stop():
    """Every robot ends standing (ρ = 0 in double support) within 4 s of the stop."""
    assert check_invariants(short_form()).not_standing_at_end == []


def test_short_form_really_walks():
    """The sequences are not trivial: every robot steps about twice a second until the stop."""
    steps = np.array([short_form().metrics(i)["steps"] for i in range(20)])
    assert steps.min() >= 25
    assert all(r.monitor_checks == 10_000 for r in short_form().records)


def test_sequences_stay_in_the_envelope():
    """Speeds in [−0.3, 0.3] m/s, |κ| <= 3 1/m, a change every 0.5–3 s, the last command a stop."""
    for seed in range(20):
        s = sequence(seed, 20.0)
        cmds = s.commands[:-1]
        assert all(-0.3 <= c.speed <= 0.3 and abs(c.curvature) <= 3.0 for c in cmds)
        gaps = np.diff(s.times_s[:-1])
        assert np.all(gaps >= 0.5) and np.all(gaps <= 3.0)
        assert s.commands[-1].step is False and s.times_s[-1] == 16.0


def test_same_seed_gives_identical_arrays():
    """Determinism: the same seeds give bit-identical logs, events and footprints."""
    def run():
        return BatchSimulator(sequence_specs([3, 4, 5], 6.0), backend="serial").run(3.0, log_every=10)
    a, b = run(), run()
    assert a.logs is not None and b.logs is not None
    for name, values in a.logs.items():
        assert np.array_equal(values, b.logs[name], equal_nan=True), name
    assert [r.events for r in a.records] == [r.events for r in b.records]
    assert [r.footprints for r in a.records] == [r.footprints for r in b.records]


@pytest.mark.long
@pytest.mark.skipif(not LONG, reason="long robustness run: set MORPHWALK_LONG=1")
def test_long_form_keeps_every_invariant():
    """200 sequences × 60 s (56 s of commands, then a stop)."""
    result = BatchSimulator(sequence_specs(range(1000, 1200), 60.0)).run(60.0, monitor_every=5)
    report = check_invariants(result)
    assert report.falls == []
    assert report.max_zmp_outside_support_m < 1e-9
    assert report.feet_overlap_robots == [] and report.airborne_robots == []
    assert report.not_standing_at_end == []

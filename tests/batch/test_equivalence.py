"""The batch engine computes what the single-robot simulator computes, robot by robot."""

from __future__ import annotations

import math

import numpy as np
import pytest
from batch_cases import EQUIVALENCE_S, batch_run, mixed_specs, single_run

import morphwalk as mw
from morphwalk.batch import BatchSimulator, RobotSpec
from morphwalk.errors import ParameterError
from morphwalk.results import CHANNELS

N_MIXED = len(mixed_specs())
LABELS = [s.label for s in mixed_specs()]


def _max_difference(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert np.array_equal(np.isnan(a), np.isnan(b))
    finite = ~np.isnan(a)
    return float(np.max(np.abs(a[finite] - b[finite]), initial=0.0))


@pytest.mark.parametrize("i", range(N_MIXED), ids=LABELS)
def test_logs_equal_the_single_simulator(i):
    """Every logged channel agrees to 1e-9 (positions in m, velocities in m/s, angles in rad)."""
    single, batch = single_run(i), batch_run().result(i)
    assert batch.n == single.n
    for name in CHANNELS:
        assert _max_difference(getattr(single, name), getattr(batch, name)) < 1e-9, name
    for name in ("left_contact", "right_contact", "support_phase"):
        assert np.array_equal(getattr(single, name), getattr(batch, name)), name


@pytest.mark.parametrize("i", range(N_MIXED), ids=LABELS)
def test_events_and_footprints_equal_the_single_simulator(i):
    """Identical event kinds, feet and times (exact); event data and footprints to 1e-9."""
    single, batch = single_run(i), batch_run().result(i)
    assert [(e.kind, e.foot, e.time_s) for e in batch.events] == [(e.kind, e.foot, e.time_s) for e in single.events]
    for a, b in zip(single.events, batch.events, strict=True):
        assert a.data.keys() == b.data.keys()
        for key, value in a.data.items():
            if isinstance(value, float):
                assert b.data[key] == pytest.approx(value, abs=1e-9), (a.kind, key)
            else:
                assert b.data[key] == value
    assert len(batch.footprints) == len(single.footprints)
    for a, b in zip(single.footprints, batch.footprints, strict=True):
        assert (a.side, a.time_s) == (b.side, b.time_s)
        assert max(abs(a.x - b.x), abs(a.y - b.y), abs(a.yaw - b.yaw)) < 1e-9
    assert (batch.fell, batch.fall_time_s, batch.fall_reason) == (single.fell, single.fall_time_s, single.fall_reason)
    assert batch.simulated_s == single.simulated_s


def test_the_mixed_set_covers_what_it_claims():
    """The set walks, stops, stands, is pushed, follows a path and has one fall (so equality means something)."""
    kinds = {e.kind for i in range(N_MIXED) for e in batch_run().result(i).events}
    assert {"walk", "stop", "stand", "lift-off", "touch-down", "push", "fall"} <= kinds
    assert batch_run().fell.tolist() == [label in ("falls", "reflex-falls") for label in LABELS]
    assert batch_run().result(LABELS.index("turn-on-the-spot")).left_foot_pose_in_world[-1, 2] > 1.5


def test_metrics_equal_the_single_simulator():
    """With logs at every step, the batch metrics are SimulationResult.metrics()."""
    for i in (LABELS.index("sim-a:0"), LABELS.index("figure-eight")):
        m_single, m_batch = single_run(i).metrics(), batch_run().metrics(i)
        for key in ("distance_m", "steps", "step_period_s", "step_length_m", "lateral_error_rms_m", "fell"):
            assert m_batch[key] == pytest.approx(m_single[key], abs=1e-9), key


def test_processes_give_the_same_numbers_as_this_process():
    """Chunks in spawned processes change nothing: footprints and fall times are identical."""
    specs = mixed_specs()[6:10]
    serial = BatchSimulator(specs, backend="serial").run(1.0)
    pooled = BatchSimulator(specs, backend="processes", workers=2).run(1.0)
    for a, b in zip(serial.records, pooled.records, strict=True):
        assert a.footprints == b.footprints
        assert a.events == b.events


def test_without_logs_the_events_are_the_same():
    """Logging is observation only: a batch without logs gives the same events."""
    r = BatchSimulator(mixed_specs()[:4], backend="serial").run(3.0)
    assert r.logs is None
    for i in range(4):
        assert r.records[i].events == batch_run().records[i].events[: len(r.records[i].events)]
        assert r.metrics(i)["steps"] == sum(1 for e in r.records[i].events if e.kind == "touch-down")


def test_robots_with_different_control_periods_are_refused():
    fast = mw.Parameters().with_overrides({"simulation.dt_s": 0.002})
    with pytest.raises(ParameterError, match=r"robots of one batch must share simulation.dt_s; got \[0.001, 0.002\]"):
        BatchSimulator([RobotSpec(), RobotSpec(parameters=fast)])


def test_a_command_beyond_the_curvature_bound_is_refused_up_front():
    with pytest.raises(mw.CommandError, match="robot 1: schedule entry 0: command curvature κ = 9 1/m"):
        BatchSimulator([RobotSpec(), RobotSpec(commands=mw.Command(speed=0.1, curvature=9.0))],
                       backend="serial").run(0.1)


def test_bad_run_arguments_name_the_argument():
    sim = BatchSimulator([RobotSpec()], backend="serial")
    with pytest.raises(ParameterError, match="duration_s = -1"):
        sim.run(-1)
    with pytest.raises(ParameterError, match="log_every = 0"):
        sim.run(1.0, log_every=0)
    with pytest.raises(ParameterError, match="backend = 'gpu' is not known"):
        BatchSimulator([RobotSpec()], backend="gpu")


def test_duration_matches_the_single_simulator():
    """The same number of samples: round(duration / dt) steps, the sample at t = 0 included."""
    r = batch_run()
    assert r.n_steps == round(EQUIVALENCE_S / 0.001)
    assert r.result(0).time_s[-1] == pytest.approx(EQUIVALENCE_S - 0.001, abs=1e-12)
    assert math.isnan(r.fall_time_s[0])


def test_the_reflex_robots_take_reflex_steps():
    """The mixed set's reflex robots really exercise the stepping reflex (so the equivalence covers it):
    both lift feet by the reflex; one recovers, the other falls."""
    for label in ("reflex-recovers", "reflex-falls"):
        events = batch_run().records[LABELS.index(label)].events
        assert any(e.kind == "lift-off" and e.data.get("reflex") is True for e in events), label
    assert not batch_run().fell[LABELS.index("reflex-recovers")]

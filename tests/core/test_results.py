"""Results: save/load round trip, metrics, interrupted runs keep what they completed."""

import json

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.results import CHANNELS


@pytest.fixture(scope="module")
def short_run():
    pushes = [mw.Push.from_velocity_change(2.0, 0.2, 1.0, 6.0)]
    return mw.simulate(4.0, mw.Command(speed=0.2, curvature=1.0), pushes=pushes)


def test_save_and_load_round_trip(tmp_path, short_run):
    """Every channel, event and footprint comes back exactly (17 significant digits)."""
    short_run.save(tmp_path)
    back = mw.SimulationResult.load(tmp_path)
    for name in CHANNELS:
        assert np.array_equal(getattr(back, name), getattr(short_run, name), equal_nan=name == "zmp_phase"), name
    assert [(e.time_s, e.kind, e.foot) for e in back.events] == [(e.time_s, e.kind, e.foot) for e in short_run.events]
    assert back.footprints == short_run.footprints
    assert back.parameters == short_run.parameters
    assert not list(tmp_path.glob(".*.tmp"))
    header = (tmp_path / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["time_s", "com_position_in_world.x", "com_position_in_world.y"]
    assert json.loads((tmp_path / "events.json").read_text())["fell"] is False


def test_logged_samples_are_consistent(short_run):
    """One sample per control step, times increasing by dt, push force logged during the push only."""
    dt = short_run.parameters.simulation.dt_s
    assert short_run.n == 4000
    assert np.allclose(np.diff(short_run.time_s), dt)
    pushing = np.hypot(*short_run.push_force_in_world.T) > 0
    assert short_run.time_s[pushing].min() == pytest.approx(2.0, abs=dt)
    assert short_run.time_s[pushing].max() == pytest.approx(2.1 - dt, abs=dt)
    assert [e.kind for e in short_run.events].count("push") == 1


def test_metrics_keys(short_run):
    m = short_run.metrics(settle_s=1.0)
    for key in ("fell", "fall_time_s", "fall_reason", "distance_m", "mean_speed_error", "lateral_error_rms_m",
                "steps", "step_period_s", "step_length_m", "simulated_s", "wall_time_s"):
        assert key in m
    assert m["steps"] == short_run.steps > 5
    assert m["distance_m"] == pytest.approx(0.2 * 4.0, rel=0.3)


def test_interrupted_run_keeps_what_it_completed():
    """Ctrl-C (KeyboardInterrupt) mid-run returns the samples done so far, flagged interrupted."""
    def progress(fraction):
        if fraction > 0.5:
            raise KeyboardInterrupt

    r = mw.Simulator(commands=mw.Command(step=True)).run(4.0, progress=progress)
    assert r.interrupted
    assert 1.9 < r.duration_s < 2.2
    assert r.n == len(r.time_s) == len(r.com_position_in_world)


def test_fall_ends_the_run_cleanly():
    """A huge push: the fall is detected, reported with a reason, and the logs end at the fall."""
    push = mw.Push.from_velocity_change(1.0, 2.0, 1.57, 6.0)
    r = mw.simulate(5.0, mw.Command(step=True), pushes=[push])
    assert r.fell and r.fall_time_s is not None and 1.0 < r.fall_time_s < 2.0
    assert "capture point" in r.fall_reason or "COM left" in r.fall_reason
    assert r.duration_s <= r.fall_time_s
    assert r.events[-1].kind == "fall"


def test_dataframe_needs_pandas_or_works(short_run):
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(mw.MissingExtraError, match=r'pip install "morphwalk\[data\]"'):
            short_run.to_dataframe()
    else:
        df = short_run.to_dataframe()
        assert len(df) == short_run.n and "zmp_in_world.x" in df.columns


def test_events_json_is_written_one_event_at_a_time_as_json_dumps_would(tmp_path):
    """events.json of a day's walk holds hundreds of thousands of events: it is written event by event,
    byte for byte what ``json.dumps(..., indent=1)`` of the whole table gives (also with no events)."""
    import json
    from dataclasses import asdict

    from morphwalk.results import _write_events_json

    p = mw.Parameters()
    r = mw.Simulator(p, mw.Command(speed=0.15), pushes=[mw.Push.from_velocity_change(1.0, 0.3, 1.0, 6.0)]).run(3.0)
    rest = {"fell": r.fell, "fall_time_s": r.fall_time_s, "parameters": p.to_dict()}
    for events in (r.events, []):
        _write_events_json(tmp_path / "events.json", events, rest)
        expected = json.dumps({"events": [asdict(e) for e in events], **rest}, indent=1, default=float)
        assert (tmp_path / "events.json").read_text(encoding="utf-8") == expected
    assert not list(tmp_path.glob(".*.tmp"))

"""Short form of scripts/sidestep_grid.py: side-steps at the limits combined with speed and turns.

The full grid (7 speeds x 7 turns x 5 lateral speeds, 30 s each, 0 falls) is in docs/sidestep.md;
here the corners and edges of it, 4 s each (the falls of issue 10 came within 3 s), in one batch;
then random sequences of abrupt changes inside the advertised limits (docs/sidestep.md, "Changing
commands").
"""

import importlib.util
import os
import pathlib

import numpy as np
import pytest

import morphwalk as mw

_SCRIPT = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "sidestep_grid.py"
_spec = importlib.util.spec_from_file_location("sidestep_grid", _SCRIPT)
grid = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(grid)
LONG = os.environ.get("MORPHWALK_LONG") == "1"


def test_the_corners_of_the_grid_do_not_fall_and_stay_inside_the_joint_limits():
    p = mw.Parameters()
    lim = p.limits
    specs, result = grid.run_grid([-1.0, -0.5, 0.0, 0.5, 1.0], [-1.0, 1.0], ("none", "κ+", "yaw-", "κ+yaw+"),
                                  duration_s=4.0, backend="serial")
    assert len(specs) == 40
    assert not result.fell.any(), [s.label for s, f in zip(specs, result.fell, strict=True) if f]
    for i, spec in enumerate(specs):
        applied = result.result(i).command_applied
        v, k, yaw, lat = applied.T
        turn = (k * v + yaw) / lim.max_turn_rate_rad_s
        assert np.all(np.abs(k * v + yaw) <= lim.max_turn_rate_rad_s * (1 + 1e-12)), spec.label
        ellipsoid = (v / lim.max_speed_m_s) ** 2 + (lat / lim.max_lateral_speed_m_s) ** 2 + turn ** 2
        assert np.all((ellipsoid <= 1 + 1e-12) | (lat == 0.0)), spec.label
    # at rest the whole lateral range is applied; at full speed none of it
    at_rest = [i for i, s in enumerate(specs) if s.label.startswith("0|none|")]
    assert [result.result(i).command_applied[-1, 3] for i in at_rest] == [-0.1, 0.1]
    full = [i for i, s in enumerate(specs) if s.label.startswith("1|")]
    assert all(result.result(i).command_applied[-1, 3] == 0.0 for i in full)
    text = grid.table(specs, result, [-1.0, 1.0])
    assert text.count("| ok ") == 40 and "fell" not in text


def _joint_batch(count: int, duration_s: float):
    p = mw.Parameters()
    specs = grid.joint_specs(p, count, duration_s)
    return p, specs, mw.batch.BatchSimulator(specs, backend="serial").run(duration_s, log_every=10)


def test_random_abrupt_changes_inside_the_advertised_limits_do_not_fall():
    """Short form of ``scripts/sidestep_grid.py --joint 100``: 20 robots (seeds 0–19) whose four fields
    jump every 1–5 s to commands inside the advertised joint limits (30 % to a corner), 15 s each."""
    p, specs, result = _joint_batch(20, 15.0)
    assert not result.fell.any(), [s.label for s, f in zip(specs, result.fell, strict=True) if f]
    lim = p.limits
    jumps = sum(len(s.commands) for s in specs)
    assert jumps >= 20 * 4                                     # they do change: ~5 commands per robot
    for i in range(len(specs)):
        v, k, yaw, lat = result.result(i).command_applied.T
        bound = np.array([lim.turn_rate_bound(x) for x in v])
        assert np.all(np.abs(k * v + yaw) <= bound * (1 + 1e-12))
        turn = (k * v + yaw) / lim.max_turn_rate_rad_s
        ellipsoid = (v / lim.max_speed_m_s) ** 2 + (lat / lim.max_lateral_speed_m_s) ** 2 + turn ** 2
        assert np.all((ellipsoid <= 1 + 1e-9) | (lat == 0.0))


#: Hand-overs that fell before a side-step being cut back held the speed (``--handoff 1000`` on the
#: earlier filter: 66 of 1000 with the full turn, 100 of 1000 straight; these are the first of them).
HANDOFF_FELL_WITH_TURN = (17, 24, 49, 66, 68, 71, 72, 73)
HANDOFF_FELL_STRAIGHT = (19, 22, 25, 33, 63, 69, 81, 82)


def test_a_full_side_step_ended_straight_into_full_speed_does_not_fall():
    """Short form of ``scripts/sidestep_grid.py --handoff 1000``: a side-step at 0.1 m/s on the spot,
    then ±0.3 m/s with the full heading rate or straight, at once; 16 s each."""
    p = mw.Parameters()
    specs = [s for seed in HANDOFF_FELL_WITH_TURN for s in grid.handoff_specs(p, 1, first_seed=seed)]
    specs += [s for seed in HANDOFF_FELL_STRAIGHT for s in grid.handoff_specs(p, 1, first_seed=seed, turn=False)]
    result = mw.batch.BatchSimulator(specs, backend="serial").run(16.0, log_every=10)
    assert not result.fell.any(), [s.label for s, f in zip(specs, result.fell, strict=True) if f]
    for i, spec in enumerate(specs):
        r = result.result(i)
        applied = r.command_applied
        command = spec.commands.commands[-1]
        assert applied[-1, 0] == pytest.approx(command.speed)               # it does reach full speed
        assert applied[-1, 3] == 0.0
        v, lat = applied[:, 0], applied[:, 3]
        ending = (np.abs(lat) > 0.0) & (r.time_s > spec.commands.times_s[-1] + 0.02)
        assert np.all(np.abs(v[ending]) <= np.abs(v[ending][0]) + 1e-12)    # no speed while it ends


@pytest.mark.long
@pytest.mark.skipif(not LONG, reason="long run: set MORPHWALK_LONG=1")
def test_a_hundred_random_sequences_of_abrupt_changes_do_not_fall():
    """``scripts/sidestep_grid.py --joint 100``: seeds 0–99, 30 s each, 0 falls (docs/sidestep.md)."""
    _, specs, result = _joint_batch(100, 30.0)
    assert not result.fell.any(), [s.label for s, f in zip(specs, result.fell, strict=True) if f]

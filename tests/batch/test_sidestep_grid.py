"""Short form of scripts/sidestep_grid.py: side-steps at the limits combined with speed and turns.

The full grid (7 speeds x 7 turns x 5 lateral speeds, 30 s each, 0 falls) is in docs/sidestep.md;
here the corners and edges of it, 4 s each (the falls of issue 10 came within 3 s), in one batch.
"""

import importlib.util
import pathlib

import numpy as np

import morphwalk as mw

_SCRIPT = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "sidestep_grid.py"
_spec = importlib.util.spec_from_file_location("sidestep_grid", _SCRIPT)
grid = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(grid)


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

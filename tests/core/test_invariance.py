"""Moving/rotating the world moves/rotates the footprints; κ → −κ mirrors them."""

import math

import numpy as np
import pytest

import morphwalk as mw


def _footprints(r):
    return np.array([(f.x, f.y, f.yaw) for f in r.footprints]), [f.side for f in r.footprints]


SCHEDULE = mw.CommandSchedule([(0.0, mw.Command(speed=0.15, curvature=1.5)), (6.0, mw.Command(speed=0.25)),
                               (10.0, mw.Command(speed=0.1, curvature=-2.0)), (16.0, mw.Command.stop())])


@pytest.mark.parametrize("pose", [(3.0, -2.0, 1.1), (-10.0, 4.0, -2.5), (0.0, 0.0, math.pi)])
def test_translated_and_rotated_world_gives_moved_footprints(pose):
    """Same run from another initial pose: footprints equal the moved and rotated ones to 1e-9."""
    base = mw.simulate(20.0, SCHEDULE)
    moved = mw.simulate(20.0, SCHEDULE, initial_pose=pose)
    a, sides_a = _footprints(base)
    b, sides_b = _footprints(moved)
    assert sides_a == sides_b
    x0, y0, h = pose
    c, s = math.cos(h), math.sin(h)
    expected = np.column_stack([x0 + c * a[:, 0] - s * a[:, 1], y0 + s * a[:, 0] + c * a[:, 1], a[:, 2] + h])
    assert np.max(np.abs(b[:, :2] - expected[:, :2])) < 1e-9
    yaw_err = np.angle(np.exp(1j * (b[:, 2] - expected[:, 2])))
    assert np.max(np.abs(yaw_err)) < 1e-9
    assert [e.time_s for e in base.events] == pytest.approx([e.time_s for e in moved.events], abs=1e-12)


def test_given_path_is_invariant_too():
    """A figure-eight placed elsewhere gives the same footprints, moved and rotated."""
    pose = (1.5, 2.5, 0.8)
    a, _ = _footprints(mw.simulate(12.0, mw.Command(speed=0.2), path=mw.figure_eight()))
    b, _ = _footprints(mw.simulate(12.0, mw.Command(speed=0.2), path=mw.figure_eight(start_pose=pose)))
    c, s = math.cos(pose[2]), math.sin(pose[2])
    expected = np.column_stack([pose[0] + c * a[:, 0] - s * a[:, 1], pose[1] + s * a[:, 0] + c * a[:, 1]])
    assert np.max(np.abs(b[:, :2] - expected)) < 1e-9


def test_mirror_symmetry_of_footprints():
    """κ → −κ (and the start sway mirrored) mirrors the footprints: y → −y, yaw → −yaw, left ↔ right."""
    sched = mw.CommandSchedule([(0.0, mw.Command(speed=0.2, curvature=2.0)), (8.0, mw.Command(speed=0.1,
                                                                                               curvature=-1.0))])
    mirrored = mw.CommandSchedule([(0.0, mw.Command(speed=0.2, curvature=-2.0)), (8.0, mw.Command(speed=0.1,
                                                                                                  curvature=1.0))])
    params = mw.Parameters()
    shift = params.simulation.start_zmp_shift_m
    mparams = params.with_overrides({"simulation.start_zmp_shift_m": -shift})
    a, sa = _footprints(mw.simulate(15.0, sched, parameters=params))
    b, sb = _footprints(mw.simulate(15.0, mirrored, parameters=mparams))
    a, sa, b, sb = a[2:], sa[2:], b[2:], sb[2:]             # after the (symmetric) initial stance
    assert len(sa) > 30
    swap = {"left": "right", "right": "left"}
    assert sb == [swap[s] for s in sa]
    assert np.max(np.abs(b[:, 0] - a[:, 0])) < 1e-9
    assert np.max(np.abs(b[:, 1] + a[:, 1])) < 1e-9
    assert np.max(np.abs(b[:, 2] + a[:, 2])) < 1e-9

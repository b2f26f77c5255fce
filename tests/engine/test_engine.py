"""The compiled engine's plumbing: twins of the equations, the log sink and decimation, the cache folder."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

import morphwalk as mw
import morphwalk.engine as engine_package
from morphwalk.control.morphing import desired_zmp
from morphwalk.engine.jit import twin
from morphwalk.engine.layout import LOG, PARAMS, STATE
from morphwalk.feet.landing import landing_target_on_side
from morphwalk.geometry.frames import moving_frame_state
from morphwalk.results import CHANNELS


def test_a_twin_computes_what_its_equation_computes():
    """The compiled twin of desired_zmp (keyword-only parameters made positional) equals the function."""
    args = (0.01, -0.02, 0.21, 0.03)
    kw = dict(v_ref=0.2, kappa=1.5, zeta=6.14, q_u=0.5, q_w=1.5, k=1.0, dbar=0.05, rho=1.0)
    expected = desired_zmp(*args, **kw)
    got = twin(desired_zmp)(*args, *kw.values())
    assert got == pytest.approx(expected, abs=1e-15)
    assert twin(landing_target_on_side)(-1.0, 0.05, 0.01, 0.0, 0.0, 0.1) == pytest.approx((0.05, -0.05))
    assert twin(desired_zmp) is twin(desired_zmp)          # made once


def test_the_records_have_named_fields_for_every_log_channel():
    assert set(LOG.names) == set(CHANNELS)
    for name in ("com_x", "foot_x", "phase", "fall_code", "poly_x"):
        assert name in STATE.names
    assert "zeta" in PARAMS.names and "stepping_reflex" in PARAMS.names


def test_the_log_sink_sees_every_sample_and_decimation_keeps_every_nth():
    """A sink receives the same samples the result keeps; simulation.log_every = 5 logs every 5th step."""
    chunks = []
    full = mw.Simulator(commands=mw.Command(speed=0.2)).run(10.0, sink=lambda c: chunks.append(c.samples.copy()))
    samples = np.concatenate(chunks)
    assert len(samples) == full.n == 10_000
    assert np.array_equal(samples["com_position_in_world"], full.com_position_in_world)
    params = mw.Parameters().with_overrides({"simulation.log_every": 5})
    every5 = mw.Simulator(params, mw.Command(speed=0.2)).run(10.0)
    assert every5.n == 2_000
    assert np.array_equal(every5.time_s, full.time_s[::5])
    assert np.array_equal(every5.com_position_in_world, full.com_position_in_world[::5])


def test_step_by_step_equals_run():
    """Simulator.step() (one compiled step per call) and run() (chunks) give the same robot."""
    a = mw.Simulator(commands=mw.Command(speed=0.2, curvature=1.0))
    for _ in range(3000):
        a.step()
    b = mw.Simulator(commands=mw.Command(speed=0.2, curvature=1.0))
    b.run(3.0, log=False)
    assert (a.com_x, a.com_y, a.com_vx, a.com_vy) == (b.com_x, b.com_y, b.com_vx, b.com_vy)
    assert a.footprints == b.footprints and a.events == b.events


def test_a_python_callback_writes_the_command_before_each_step():
    """A callback source gives the same run as the schedule it follows."""
    schedule = mw.CommandSchedule([(0.0, mw.Command(speed=0.1)), (1.5, mw.Command(speed=0.2, curvature=-1.0)),
                                   (3.0, mw.Command.stop())])
    by_schedule = mw.Simulator(commands=schedule).run(5.0)
    by_callback = mw.Simulator(commands=lambda t, sim: schedule(t)).run(5.0)
    assert np.array_equal(by_schedule.table(), by_callback.table(), equal_nan=True)
    assert by_schedule.events == by_callback.events


def test_the_cache_goes_to_the_user_folder_when_the_package_is_read_only(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", "")          # unset for the test, restored afterwards
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    import numba

    monkeypatch.setattr(numba.config, "CACHE_DIR", numba.config.CACHE_DIR)    # restored afterwards
    monkeypatch.setattr(os, "access", lambda path, mode: False)
    engine_package._default_cache_dir()
    folder = str(tmp_path / "morphwalk" / "numba")
    assert os.environ["NUMBA_CACHE_DIR"] == folder
    assert folder == numba.config.CACHE_DIR


def test_a_geometry_fall_keeps_its_message():
    """The COM put at the centre of the path's arc: the kernel's fall code comes back as the message
    moving_frame_state raises for the same numbers, at the time of that step."""
    sim = mw.Simulator(commands=mw.Command(speed=0.1, curvature=5.0))
    sim.run(2.0, log=False)
    path = sim.path
    k = path.kappa
    assert k == 5.0
    cx, cy = path.x - math.sin(path.heading) / k, path.y + math.cos(path.heading) / k
    sim.set_estimated_state(cx, cy, sim.com_vx, sim.com_vy)
    with pytest.raises(mw.GeometryError) as expected:
        moving_frame_state(cx, cy, sim.com_vx, sim.com_vy, path.x, path.y, path.heading, k)
    t = sim.time_s
    sim.step()
    assert sim.fell
    assert sim.fall_reason == f"geometry: {expected.value}"
    assert sim.events[-1].kind == "fall" and sim.events[-1].time_s == t == sim.time_s

"""A time series of hours of walking: no polygon per step, and the legend says the shading is off."""

from __future__ import annotations

import numpy as np

import morphwalk as mw
from morphwalk.plotting import plot_time_series
from morphwalk.plotting.timeseries import MAX_SUPPORT_BANDS


def test_support_phases_are_shaded_up_to_a_bound_and_the_legend_says_so_beyond_it():
    short = mw.Simulator(mw.Parameters(), mw.Command(speed=0.15)).run(5.0)
    fig = plot_time_series(short)
    gids = {c.get_gid() for ax in fig.axes for c in ax.collections}
    assert {"support-left", "support-right", "support-double"} <= gids
    labels = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert "left support" in labels and not any("not shaded" in s for s in labels)
    long = mw.Simulator(mw.Parameters(), mw.Command(speed=0.15)).run(6.0)
    phases = np.arange(long.n) % 3                      # a phase change at every sample
    assert np.count_nonzero(np.diff(phases)) > MAX_SUPPORT_BANDS
    long.support_phase[:] = phases
    fig = plot_time_series(long)
    gids = {c.get_gid() for ax in fig.axes for c in ax.collections}
    assert not gids & {"support-left", "support-right", "support-double"}
    labels = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert any("support phases not shaded" in s for s in labels) and "left support" not in labels

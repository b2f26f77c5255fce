"""Property tests: random command sequences inside the envelope never make the robot fall."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import morphwalk as mw
from morphwalk import diagnostics

segment = st.tuples(st.floats(0.5, 3.0), st.floats(-0.3, 0.3), st.floats(-3.0, 3.0), st.booleans())


@settings(max_examples=10, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(segment, min_size=2, max_size=6))
def test_random_commands_then_stop_never_fall(segments):
    """v ∈ [−0.3, 0.3] m/s, |κ| ≤ 3 1/m, changed every 0.5–3 s (some in place), then a stop: no fall,
    ZMP in the support region, feet apart, and at rest between the feet at the end."""
    entries, t = [], 0.0
    for length, v, kappa, in_place in segments:
        entries.append((t, mw.Command(step=True) if in_place else mw.Command(speed=v, curvature=kappa)))
        t += length
    entries.append((t, mw.Command.stop()))
    r = mw.simulate(t + 4.0, mw.CommandSchedule(entries))
    assert not r.fell, r.fall_reason
    assert diagnostics.zmp_distance_outside_support(r).max() < 1e-9
    assert diagnostics.feet_overlap_samples(r, stride=10) == []
    mid = 0.5 * (r.left_foot_pose_in_world[-1, :2] + r.right_foot_pose_in_world[-1, :2])
    assert np.hypot(*(r.com_position_in_world[-1] - mid)) < 0.01

"""A physics run checks its log against the memory available before allocating it."""

from __future__ import annotations

import pytest

pytest.importorskip("mujoco", reason="physics needs the [mujoco] extra")

from morphwalk.body.physics import physics_log_buffer
from morphwalk.errors import ResourceError


def test_a_log_beyond_the_memory_is_refused_before_allocating(monkeypatch):
    """A day at 1 kHz with a 1 MB limit: a ResourceError naming the option, not a MemoryError."""
    monkeypatch.setenv("MORPHWALK_MEMORY_LIMIT", "1000000")
    with pytest.raises(ResourceError, match="log_every"):
        physics_log_buffer(86_400.0, 0.001, 1)


def test_the_buffer_has_one_row_per_logged_step():
    """10 s at 1 ms logged every 10th step: 1,001 rows, zeroed."""
    n_steps, every, buffer = physics_log_buffer(10.0, 0.001, 10)
    assert (n_steps, every, buffer.shape[0]) == (10_000, 10, 1_001)
    assert not buffer.any()

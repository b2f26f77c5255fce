"""Session set-up shared by every test folder."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session", autouse=True)
def compiled_engine() -> None:
    """Compile (or load from the on-disk cache) the engine's kernels once, before any test, so that
    tests starting subprocesses with time-outs (the live view) never wait for a first compile."""
    import morphwalk as mw
    from morphwalk.batch import BatchSimulator, RobotSpec

    sim = mw.Simulator(commands=mw.Command(step=True))
    sim.step()
    sim.run(0.01)
    mw.Simulator(commands=lambda t, s: mw.Command()).run(0.01)
    BatchSimulator([RobotSpec(), RobotSpec()], backend="threads", workers=2).run(0.01)

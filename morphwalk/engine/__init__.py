"""The walking engine: the control step written once as scalar code over a flat per-robot state,
compiled with numba, run for one robot (:class:`morphwalk.Simulator`) or for many
(:class:`morphwalk.batch.BatchSimulator`).

- :mod:`~morphwalk.engine.layout`: the per-robot records (state, parameters), events and log samples;
- :mod:`~morphwalk.engine.kernel`: the step, block by block, and the run loops;
- :mod:`~morphwalk.engine.robots`: robots in that layout, the input tables, draining the buffers;
- :mod:`~morphwalk.engine.jit`: compiled twins of the equation functions, ``NUMBA_DISABLE_JIT``.

The compiled code is cached on disk. When the installed package folder is not writable (a system
install), the cache goes to ``NUMBA_CACHE_DIR``, which is set here to ``~/.cache/morphwalk/numba``
(or under ``XDG_CACHE_HOME``) unless it is already set.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path


def _default_cache_dir() -> None:
    """Point numba's cache at the user's cache folder when the package folder is not writable."""
    if os.environ.get("NUMBA_CACHE_DIR") or os.access(Path(__file__).resolve().parent, os.W_OK):
        return
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    folder = str(base / "morphwalk" / "numba")
    os.environ["NUMBA_CACHE_DIR"] = folder
    if "numba" in sys.modules:                 # numba read its configuration already
        sys.modules["numba"].config.CACHE_DIR = folder


_default_cache_dir()

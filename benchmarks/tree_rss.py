"""Run a command and report the peak memory of its whole process tree (the parent and its workers).

``/usr/bin/time -v`` reports the largest single process; a push map or a sweep runs in spawned
worker processes, so this samples the summed resident set size (RSS) of the command and every
descendant twice a second and prints its peak, with the wall time and the exit code::

    python benchmarks/tree_rss.py -- python -m morphwalk pushmap --gaits walking --directions 50 ...

Needs ``psutil`` (present in the test environment; not a dependency of morphwalk).
"""

from __future__ import annotations

import contextlib
import subprocess
import sys
import time
from typing import Any


def main(argv: list[str]) -> int:
    """Run ``argv`` (after ``--``), print ``peak tree RSS``, wall time and exit code; return the exit code."""
    import psutil

    command = argv[argv.index("--") + 1:] if "--" in argv else argv
    if not command:
        print("usage: python benchmarks/tree_rss.py -- COMMAND [ARGS...]", file=sys.stderr)
        return 2
    start = time.perf_counter()
    proc = subprocess.Popen(command)
    root = psutil.Process(proc.pid)
    peak = 0
    while proc.poll() is None:
        try:
            peak = max(peak, _tree_rss(root))
            time.sleep(0.5)
        except KeyboardInterrupt:          # Ctrl-C reaches the whole process group: keep measuring the
            continue                       # command until it has handled it and exited
    wall = time.perf_counter() - start
    print(f"peak tree RSS {peak / 1e6:.0f} MB, wall {wall:.1f} s, exit {proc.returncode}", file=sys.stderr)
    return proc.returncode


def _tree_rss(root: Any) -> int:
    """Summed RSS of ``root`` and its descendants [B]."""
    import psutil

    total = 0
    with contextlib.suppress(psutil.Error):
        for p in [root, *root.children(recursive=True)]:
            with contextlib.suppress(psutil.Error):
                total += p.memory_info().rss
    return total


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))

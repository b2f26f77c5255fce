"""Progress of long jobs on stderr: a bar with an ETA, drawn by tqdm, shown only when a user waits.

Every long job (``morphwalk run``, ``sweep``, ``pushmap``, the scripts) reports through a
:class:`Progress`: nothing is drawn during the first second of wall time (short jobs stay silent),
nothing at all with ``--quiet``, and nothing when stderr is not a terminal unless ``--progress``
(or the environment variable ``MORPHWALK_PROGRESS=1``) asks for it. Big jobs print their size
first (:func:`print_job_size`): robots, simulated seconds, the estimated wall time and memory.

Example:
    >>> with Progress(10.0, desc="straight", unit="s sim", enabled=False) as bar:
    ...     bar.set_fraction(0.5)
"""

from __future__ import annotations

import os
import sys
from types import TracebackType
from typing import TextIO

#: Environment variable that forces the progress bar on when stderr is not a terminal.
PROGRESS_ENV = "MORPHWALK_PROGRESS"

#: Wall time before a bar is first drawn [s]: a job shorter than this prints nothing.
DEFAULT_DELAY_S = 1.0


def progress_enabled(*, quiet: bool = False, force: bool = False, stream: TextIO | None = None) -> bool:
    """Whether to draw progress: never with ``quiet``; with ``force`` or ``MORPHWALK_PROGRESS``; else on a TTY.

    Args:
        quiet: ``--quiet`` was given.
        force: ``--progress`` was given.
        stream: The stream drawn on (default stderr).

    Returns:
        ``True`` to draw.
    """
    if quiet:
        return False
    if force or os.environ.get(PROGRESS_ENV, "") not in ("", "0"):
        return True
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):            # a closed or unusual stream
        return False


class Progress:
    """A progress bar over a known total (simulated seconds, chunks, runs), with an ETA.

    Use it as a context manager (the bar is closed on exit, also after Ctrl-C), and report either
    increments (:meth:`update`) or the fraction done (:meth:`set_fraction`, or call the object: it is
    the ``progress`` callback of :meth:`morphwalk.simulator.Simulator.run`).

    Args:
        total: The whole job in ``unit`` (e.g. simulated seconds, chunks).
        desc: Text before the bar.
        unit: Unit of ``total`` shown next to the counts (e.g. ``"s sim"``, ``"chunks"``).
        enabled: Draw at all (see :func:`progress_enabled`).
        delay_s: Wall time before the first draw [s].
        stream: Where to draw (default stderr).
    """

    def __init__(self, total: float, *, desc: str = "", unit: str = "", enabled: bool = True,
                 delay_s: float = DEFAULT_DELAY_S, stream: TextIO | None = None) -> None:
        self.total = float(total)
        self.desc = desc
        self.unit = unit
        self.enabled = enabled
        self.delay_s = delay_s
        self.stream = sys.stderr if stream is None else stream
        self.done = 0.0
        self._bar = None
        if enabled:
            from tqdm import tqdm

            counts = "{n:.1f}/{total:.1f}" if not float(total).is_integer() or unit.startswith("s") \
                else "{n:.0f}/{total:.0f}"
            self._bar = tqdm(total=self.total, desc=desc or None, file=self.stream, delay=delay_s, leave=True,
                             dynamic_ncols=True, mininterval=0.1, ascii=False,
                             bar_format="{l_bar}{bar}| " + counts + f" {unit} " + "[{elapsed}<{remaining}]")

    def __repr__(self) -> str:
        return f"Progress({self.desc!r}, {self.fraction:.0%} of {self.total:g} {self.unit})"

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    @property
    def fraction(self) -> float:
        """Fraction done, 0 to 1."""
        return self.done / self.total if self.total > 0 else 1.0

    def update(self, amount: float = 1.0) -> None:
        """Add ``amount`` (in ``unit``) to what is done."""
        self.set_done(self.done + amount)

    def set_done(self, done: float) -> None:
        """Set what is done (in ``unit``), clipped to ``[0, total]``."""
        done = min(max(float(done), 0.0), self.total)
        step = done - self.done
        self.done = done
        if self._bar is not None and step > 0:
            self._bar.update(step)

    def set_fraction(self, fraction: float) -> None:
        """Set the fraction done (0 to 1)."""
        self.set_done(fraction * self.total)

    def __call__(self, fraction: float) -> None:
        """The fraction-done callback (as :meth:`set_fraction`)."""
        self.set_fraction(fraction)

    def write(self, text: str) -> None:
        """Print a line on the stream without breaking the bar."""
        if self._bar is not None:
            self._bar.write(text, file=self.stream)
        elif self.enabled:
            self.stream.write(text + "\n")

    def close(self) -> None:
        """End the bar (its line stays on the terminal if it was drawn)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def format_bytes(n_bytes: float) -> str:
    """``1.5 GB``-style text (powers of 1000)."""
    value = float(n_bytes)
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if abs(value) < 1000 or unit == "TB":
            return f"{value:.0f} {unit}" if unit == "B" else f"{value:.1f} {unit}"
        value /= 1000
    return f"{value:.1f} PB"  # pragma: no cover - unreachable


def format_duration(seconds: float) -> str:
    """``3.2 s``, ``4.5 min``, ``2.1 h`` or ``3.0 days``."""
    if seconds < 60:
        return f"{seconds:.1f} s"
    if seconds < 3600:
        return f"{seconds / 60:.1f} min"
    if seconds < 86400 * 2:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} days"


def print_job_size(text: str, *, enabled: bool = True, stream: TextIO | None = None) -> None:
    """Print the size of a job before it starts (one line on stderr), unless ``enabled`` is false."""
    if enabled:
        stream = sys.stderr if stream is None else stream
        stream.write(text.rstrip("\n") + "\n")
        stream.flush()

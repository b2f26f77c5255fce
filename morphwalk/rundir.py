"""A run directory written atomically: built in a hidden sibling folder, renamed into place at the end.

A bad input, a crash or an interrupted write therefore never leaves a half-written run behind::

    run_dir = RunDirectory(Path("runs/straight-20250101-120000"))
    with run_dir as staging:
        (staging / "summary.json").write_text("{}")
        run_dir.commit()                    # staging -> runs/straight-20250101-120000

Leaving the ``with`` block without :meth:`RunDirectory.commit` (an exception) removes the staging folder.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import os
import re
import shutil
import tempfile
from pathlib import Path
from types import TracebackType
from typing import Any

from morphwalk.errors import MorphwalkError

DEFAULT_ROOT = Path("runs")


class RunDirectoryError(MorphwalkError):
    """The run directory cannot be created (it exists, or its parent is not writable)."""


def safe_name(name: str) -> str:
    """``name`` reduced to characters safe in a folder name (letters, digits, ``.``, ``_``, ``-``)."""
    cleaned = re.sub(r"[^A-Za-z0-9._-]+", "-", name).strip("-.")
    return cleaned or "run"


def default_run_dir(name: str, root: str | os.PathLike[str] = DEFAULT_ROOT,
                    now: _dt.datetime | None = None) -> Path:
    """``root/<name>-<YYYYmmdd-HHMMSS>``, with ``-2``, ``-3``, ... appended if that folder exists.

    Args:
        name: Scenario name (made safe with :func:`safe_name`).
        root: Folder holding the runs.
        now: Time stamp (default: the current local time).
    """
    stamp = (now or _dt.datetime.now()).strftime("%Y%m%d-%H%M%S")
    base = Path(root) / f"{safe_name(name)}-{stamp}"
    candidate, i = base, 1
    while candidate.exists():
        i += 1
        candidate = base.with_name(f"{base.name}-{i}")
    return candidate


class RunDirectory:
    """Build a run in a temporary sibling of ``final`` and rename it into place on :meth:`commit`.

    Args:
        final: Where the run should end up. Its parent is created if needed.
        overwrite: Replace ``final`` if it exists (it is removed only after the new run is complete);
            otherwise an existing non-empty ``final`` is an error.
    """

    def __init__(self, final: str | os.PathLike[str], *, overwrite: bool = False) -> None:
        self.final = Path(final)
        self.overwrite = overwrite
        self.staging: Path | None = None
        self.committed = False
        check_target(self.final, overwrite=overwrite)

    def __repr__(self) -> str:
        state = "committed" if self.committed else f"staging in {self.staging}"
        return f"RunDirectory({str(self.final)!r}, {state})"

    def open(self) -> Path:
        """Create the staging folder and return it."""
        parent = self.final.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
            self.staging = Path(tempfile.mkdtemp(prefix=f".{self.final.name}.", suffix=".partial", dir=parent))
        except OSError as exc:
            raise RunDirectoryError(f"cannot create a run directory in {parent}: {exc.strerror or exc}") from exc
        return self.staging

    def commit(self) -> Path:
        """Rename the staging folder to :attr:`final` and return :attr:`final`."""
        if self.staging is None:
            raise RunDirectoryError("RunDirectory.commit() called before open()")
        check_target(self.final, overwrite=self.overwrite)
        _normal_modes(self.staging)
        trash: Path | None = None
        if self.final.exists() and any(self.final.iterdir()):
            trash = Path(tempfile.mkdtemp(prefix=f".{self.final.name}.", suffix=".old", dir=self.final.parent))
            os.replace(self.final, trash / "run")
        elif self.final.exists():
            self.final.rmdir()
        os.replace(self.staging, self.final)
        self.staging = None
        self.committed = True
        if trash is not None:
            shutil.rmtree(trash, ignore_errors=True)
        return self.final

    def discard(self) -> None:
        """Remove the staging folder (nothing is left behind)."""
        if self.staging is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging = None

    def __enter__(self) -> Path:
        return self.open()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if not self.committed:
            self.discard()


def _normal_modes(folder: Path) -> None:
    """Give the staging folder and its files the modes of ordinary new files (mkdtemp/mkstemp use 0700/0600)."""
    umask = os.umask(0)
    os.umask(umask)
    for path in [folder, *folder.rglob("*")]:
        mode = 0o777 if path.is_dir() else 0o666
        with contextlib.suppress(OSError):   # not ours to change: leave it
            os.chmod(path, mode & ~umask)


def check_target(final: Path, *, overwrite: bool) -> None:
    """Refuse a target the run cannot be renamed onto.

    Refused: a file; the current folder or one of its parents; a non-empty folder, unless
    ``overwrite`` and it is a run directory (it holds a ``summary.json``).

    Raises:
        RunDirectoryError: The target is refused.
    """
    if final.exists() and not final.is_dir():
        raise RunDirectoryError(f"{final} exists and is not a directory")
    if not final.is_dir() or not any(final.iterdir()):
        return
    here = Path.cwd().resolve()
    if final.resolve() == here or final.resolve() in here.parents:
        raise RunDirectoryError(f"{final} is the current folder or one of its parents; choose another --out")
    if not overwrite:
        raise RunDirectoryError(f"{final} already exists and is not empty; choose another --out or pass --overwrite")
    if not (final / "summary.json").is_file():
        raise RunDirectoryError(f"{final} is not a morphwalk run directory (no summary.json); --overwrite only "
                                "replaces runs")


def run_summary(scenario: Any, result: Any, run_dir: Path, *, source: str | None = None,
                metrics: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ``summary.json`` of a run: scenario identity, ``result.metrics()``, pushes and location.

    Args:
        scenario: The :class:`~morphwalk.scenarios.loader.Scenario` that was run.
        result: Its :class:`~morphwalk.results.SimulationResult`.
        run_dir: The final run directory.
        source: Where the scenario came from (default: ``scenario.source``).
        metrics: The run's figures (default: ``result.metrics()``; a streamed run's come from its
            accumulated logs).
    """
    from morphwalk import __version__

    summary: dict[str, Any] = {
        "scenario": scenario.name,
        "description": scenario.description,
        "morphwalk_version": __version__,
        "seed": scenario.seed,
        "duration_s": scenario.duration_s,
        "source": scenario.source if source is None else source,
    }
    summary.update(result.metrics() if metrics is None else metrics)
    summary["pushes"] = len(scenario.pushes)
    summary["run_dir"] = str(run_dir)
    return summary

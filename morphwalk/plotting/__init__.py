"""Figures and animations of morphwalk results (needs matplotlib: ``pip install "morphwalk[plot]"``).

- :func:`plot_top_view`: footprints to scale, COM, ZMP, reference path, pushes (paper Fig. 10, 11a).
- :func:`plot_time_series`: commands, speed, lateral offset, foot heights, ZMP phase over time.
- :func:`plot_push_comparison`: magnified footprints and foot heights around a push against an
  unpushed run (paper Fig. 11b, 11c).
- :func:`save_figures`: write the figures of a result as PNG files.
- :func:`render_animation`: top-view MP4 (or GIF) animation with a camera that follows the COM.

matplotlib is imported only when a function is called.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from morphwalk.plotting import _style
from morphwalk.plotting.animation import render_animation
from morphwalk.plotting.pushes import plot_push_comparison
from morphwalk.plotting.timeseries import plot_time_series
from morphwalk.plotting.topview import plot_top_view

__all__ = [
    "load_matplotlib",
    "plot_push_comparison",
    "plot_time_series",
    "plot_top_view",
    "render_animation",
    "save_figures",
]


_PNG_DPI = 150


def load_matplotlib() -> None:
    """Import the parts of matplotlib the figures use (they are imported on first use otherwise)."""
    _style.require_matplotlib()
    import matplotlib.backends.backend_agg
    import matplotlib.figure  # noqa: F401


def save_figures(result: Any, out_dir: str | os.PathLike[str], *, unpushed: Any | None = None) -> list[Path]:
    """Write the figures of a result as PNG files (150 dpi) into ``out_dir``.

    Writes ``top_view.png`` and ``time_series.png``, and ``push_comparison.png`` when ``unpushed``
    is given and ``result`` has at least one push. Each file is written to a temporary file in
    ``out_dir`` and then moved into place, so a reader never sees a partial PNG.

    Args:
        result: A ``SimulationResult`` (or any object with the same attributes).
        out_dir: Folder to write to; created if missing.
        unpushed: The same run without pushes, for the push comparison.

    Returns:
        The paths written, in the order above.
    """
    out_dir = Path(out_dir)
    figures = {"top_view.png": plot_top_view(result), "time_series.png": plot_time_series(result)}
    if unpushed is not None and _style.pushes(result):
        figures["push_comparison.png"] = plot_push_comparison(result, unpushed)
    written = []
    for name, figure in figures.items():

        def write(temporary: Path, figure: Any = figure) -> None:
            _style.save_png(figure, temporary, _PNG_DPI)

        written.append(_style.write_atomically(out_dir / name, write))
    return written

"""Shared colours, lazy imports and small geometry helpers of the plotting package.

Nothing here imports matplotlib at module level: :func:`require_matplotlib` does it on demand.
Every helper reads a simulation result by duck typing (the attributes of
``morphwalk.results.SimulationResult``), so the plots also accept a loaded or a synthetic result.
"""

from __future__ import annotations

import importlib
import math
import os
import secrets
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

import numpy as np

from morphwalk.errors import require_extra

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# Colours: one per side of the body, shared by every figure and the animation.
LEFT_COLOUR = "tab:blue"
RIGHT_COLOUR = "tab:red"
COM_COLOUR = "black"
ZMP_COLOUR = "tab:green"
ZMP_DESIRED_COLOUR = "tab:olive"
REFERENCE_COLOUR = "0.45"
PUSH_COLOUR = "tab:purple"
FALL_COLOUR = "black"
RAW_COMMAND_COLOUR = "0.55"
APPLIED_COMMAND_COLOUR = "tab:orange"
ACHIEVED_COLOUR = "black"

SIDE_COLOURS = {"left": LEFT_COLOUR, "right": RIGHT_COLOUR}

# Background bands of the support phases (values of ``support_phase``).
DOUBLE_SUPPORT = 0
LEFT_SUPPORT = 1
RIGHT_SUPPORT = 2
SUPPORT_BANDS = (
    # (value, gid, legend label, colour)
    (LEFT_SUPPORT, "support-left", "left support", "#cfe0f3"),
    (RIGHT_SUPPORT, "support-right", "right support", "#f6d3d3"),
    (DOUBLE_SUPPORT, "support-double", "double support", "#e4e4e4"),
)

# Push arrows: length [m] per unit of velocity change [m/s] (i.e. a time [s]).
PUSH_ARROW_SCALE_S = 0.5
# Push arrows when the mass is unknown: length [m] per unit of impulse [N s].
PUSH_ARROW_SCALE_M_PER_N_S = 0.15

VIDEO_EXTRA = "video"


def require(module_name: str, extra: str) -> ModuleType:
    """Import an optional module or raise :class:`~morphwalk.errors.MissingExtraError` naming the extra."""
    return require_extra(module_name, extra)


def require_matplotlib() -> ModuleType:
    """Import matplotlib (a dependency of morphwalk, needed only by this package).

    Returns:
        The ``matplotlib`` module.

    Raises:
        ImportError: matplotlib is not installed.
    """
    try:
        return importlib.import_module("matplotlib")
    except ImportError as error:
        raise ImportError(
            "morphwalk.plotting needs matplotlib, a dependency of morphwalk that is not installed: "
            'install it with: pip install "matplotlib>=3.7"'
        ) from error


def new_figure(figsize_in: tuple[float, float], **kwargs: Any) -> Figure:
    """Create a matplotlib Figure on an Agg canvas, outside pyplot's global state.

    Args:
        figsize_in: Width and height [inch].
        **kwargs: Passed on to ``matplotlib.figure.Figure``.

    Returns:
        A new figure; it is not registered with pyplot, so nothing needs closing.
    """
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=figsize_in, **kwargs)
    FigureCanvasAgg(figure)
    return figure


def save_png(figure: Figure, path: str | os.PathLike[str], dpi: float) -> None:
    """``figure.savefig(path, dpi=dpi, format="png")``, drawn once.

    With a layout engine (constrained layout) matplotlib draws the figure twice: once without
    rendering, where the layout is computed (every tick label measured), and once for the pixels.
    Here the layout is computed as that first draw does it, at the same dpi: the aspects applied
    (``Figure._get_draw_artists``, as its draw begins), then the engine run; the engine is then
    switched off while ``savefig`` draws, as it does for its second draw, so the figure is drawn once. The file is
    byte for byte what ``savefig`` writes. Without those matplotlib internals (another version),
    it is plain ``savefig``. The figure keeps its layout engine.
    """
    engine = figure.get_layout_engine()
    get_artists = getattr(figure, "_get_draw_artists", None)
    if engine is None or get_artists is None or not figure.axes or not hasattr(figure, "_layout_engine"):
        figure.savefig(path, dpi=dpi, format="png")
        return
    from matplotlib import cbook

    with cbook._setattr_cm(figure, dpi=dpi):
        get_artists(figure.canvas.get_renderer())
        engine.execute(figure)
    with cbook._setattr_cm(figure, _layout_engine=None):    # laid out: savefig draws once
        figure.savefig(path, dpi=dpi, format="png")


def write_atomically(path: str | os.PathLike[str], writer: Callable[[Path], None]) -> Path:
    """Write a file through a temporary file in the same folder, then move it into place.

    A reader never sees a half-written file, and a failed write leaves no temporary file.

    Args:
        path: Destination file.
        writer: Called with the temporary path; must write the complete file there.

    Returns:
        The destination path.
    """
    destination = Path(path)
    destination.parent.mkdir(parents=True, exist_ok=True)
    while True:
        temporary = destination.with_name(
            f".{destination.stem}.{os.getpid()}.{secrets.token_hex(4)}.tmp{destination.suffix}"
        )
        try:
            # Exclusive creation; unlike mkstemp it keeps the usual (umask) permissions.
            with open(temporary, "xb"):
                pass
        except FileExistsError:
            continue
        break
    try:
        writer(temporary)
        os.replace(temporary, destination)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    return destination


# --------------------------------------------------------------------------------------------
# Reading a result by duck typing
# --------------------------------------------------------------------------------------------


def field(item: Any, name: str, default: Any = None) -> Any:
    """Read ``name`` from an object attribute or a mapping key."""
    if isinstance(item, dict):
        return item.get(name, default)
    return getattr(item, name, default)


def sole_size_m(result: Any) -> tuple[float, float]:
    """Sole length and width [m] of the robot of ``result`` (paper defaults when unknown)."""
    robot = field(field(result, "parameters"), "robot")
    length_m = field(robot, "sole_length_m", 0.10)
    width_m = field(robot, "sole_width_m", 0.072)
    return float(length_m), float(width_m)


def mass_kg(result: Any) -> float | None:
    """Mass of the robot [kg], or None when the result does not say."""
    robot = field(field(result, "parameters"), "robot")
    mass = field(robot, "mass_kg")
    return None if mass is None else float(mass)


@dataclass(frozen=True)
class FootprintMark:
    """One footprint as plotted: where a sole was placed on the floor."""

    time_s: float
    side: str  # "left" | "right"
    x_m: float
    y_m: float
    yaw_rad: float


def footprints(result: Any) -> list[FootprintMark]:
    """Footprints of ``result`` (initial stance and every touch-down), in time order."""
    marks = [
        FootprintMark(
            time_s=float(field(item, "time_s", 0.0)),
            side=str(field(item, "side", "left")),
            x_m=float(field(item, "x")),
            y_m=float(field(item, "y")),
            yaw_rad=float(field(item, "yaw", 0.0)),
        )
        for item in (field(result, "footprints") or ())
    ]
    marks.sort(key=lambda mark: mark.time_s)
    return marks


@dataclass(frozen=True)
class PushMark:
    """One push as plotted.

    Attributes:
        time_s: Start of the push [s].
        duration_s: Duration [s] (NaN when unknown).
        force_n: Magnitude of the force [N].
        direction_rad: Direction of the force in the world frame [rad], 0 = +x.
        impulse_n_s: Impulse [N s] (NaN when unknown).
        delta_v_m_s: Velocity change of the COM [m/s], None when the mass is unknown.
        com_x_m, com_y_m: COM position at the start of the push [m].
    """

    time_s: float
    duration_s: float
    force_n: float
    direction_rad: float
    impulse_n_s: float
    delta_v_m_s: float | None
    com_x_m: float
    com_y_m: float

    def arrow_length_m(self, scale: float = 1.0) -> float:
        """Length [m] of the arrow that draws this push: proportional to its impulse.

        Args:
            scale: Multiplies the default lengths (``PUSH_ARROW_SCALE_S`` metres per m/s of Δv,
                or ``PUSH_ARROW_SCALE_M_PER_N_S`` per N s when the mass is unknown).
        """
        if self.delta_v_m_s is not None:
            return scale * PUSH_ARROW_SCALE_S * self.delta_v_m_s
        if math.isfinite(self.impulse_n_s):
            return scale * PUSH_ARROW_SCALE_M_PER_N_S * self.impulse_n_s
        return scale * 0.05

    def label(self) -> str:
        """Short text for the arrow, e.g. ``"Δv 0.25 m/s"``."""
        if self.delta_v_m_s is not None:
            return f"Δv {self.delta_v_m_s:.2f} m/s"
        if math.isfinite(self.impulse_n_s):
            return f"{self.impulse_n_s:.1f} N·s"
        return f"{self.force_n:.0f} N"


def _push_duration_from_log(result: Any, start_s: float) -> float:
    """Duration [s] of the non-zero run of ``push_force_in_world`` that starts at ``start_s``."""
    time_s = np.asarray(field(result, "time_s", ()), dtype=float)
    force = field(result, "push_force_in_world")
    if force is None or time_s.size < 2:
        return math.nan
    magnitude_n = np.hypot(*np.asarray(force, dtype=float).T)
    start = int(np.searchsorted(time_s, start_s - 1e-9))
    active = magnitude_n[start:] > 0.0
    if active.size == 0 or not active[0]:
        return math.nan
    stop = start + (int(np.argmin(active)) if not active.all() else active.size)
    step_s = float(np.median(np.diff(time_s)))
    return float(time_s[stop - 1] - time_s[start] + step_s)


def pushes(result: Any) -> list[PushMark]:
    """Pushes of ``result``, read from its events of kind ``"push"``, in time order."""
    time_s = np.asarray(field(result, "time_s", ()), dtype=float)
    com = np.asarray(field(result, "com_position_in_world", np.zeros((0, 2))), dtype=float)
    mass = mass_kg(result)
    marks = []
    for event in field(result, "events") or ():
        if field(event, "kind") != "push":
            continue
        data = field(event, "data") or {}
        start_s = float(field(event, "time_s", data.get("start_s", 0.0)))
        force_n = float(data.get("force_n", math.nan))
        direction_rad = float(data.get("direction_rad", 0.0))
        duration_s = float(data.get("duration_s", math.nan))
        if not math.isfinite(duration_s):
            duration_s = _push_duration_from_log(result, start_s)
        impulse_n_s = float(data.get("impulse_n_s", force_n * duration_s))
        delta_v = data.get("delta_v_m_s")
        if delta_v is None and mass and math.isfinite(impulse_n_s):
            delta_v = impulse_n_s / mass
        com_keys = next((keys for keys in (("com_x_m", "com_y_m"), ("com_x", "com_y")) if keys[0] in data), None)
        if com_keys is not None:
            com_xy = (float(data[com_keys[0]]), float(data[com_keys[1]]))
        elif time_s.size:
            com_xy = (
                float(np.interp(start_s, time_s, com[:, 0])),
                float(np.interp(start_s, time_s, com[:, 1])),
            )
        else:
            com_xy = (math.nan, math.nan)
        marks.append(
            PushMark(
                time_s=start_s,
                duration_s=duration_s,
                force_n=force_n,
                direction_rad=direction_rad,
                impulse_n_s=impulse_n_s,
                delta_v_m_s=None if delta_v is None else float(delta_v),
                com_x_m=com_xy[0],
                com_y_m=com_xy[1],
            )
        )
    marks.sort(key=lambda mark: mark.time_s)
    return marks


def given_path_m(result: Any) -> np.ndarray | None:
    """Points (K, 2) [m] of the given path of the run (``result.path_points``), or None."""
    points = field(result, "path_points")
    if points is None:
        return None
    xs, ys = points
    path = np.column_stack((np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)))
    return path if len(path) >= 2 else None


def fall_point_m(result: Any) -> tuple[float, float, float] | None:
    """``(time_s, x_m, y_m)`` of the COM when the robot fell, or None if it did not fall."""
    if not field(result, "fell", False):
        return None
    time_s = np.asarray(field(result, "time_s"), dtype=float)
    com = np.asarray(field(result, "com_position_in_world"), dtype=float)
    fall_time_s = field(result, "fall_time_s")
    if fall_time_s is None:
        fall_time_s = float(time_s[-1])
    index = min(int(np.searchsorted(time_s, fall_time_s)), time_s.size - 1)
    return float(fall_time_s), float(com[index, 0]), float(com[index, 1])


# --------------------------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------------------------


def sole_corners_m(x_m: float, y_m: float, yaw_rad: float, length_m: float, width_m: float) -> np.ndarray:
    """Corners (4, 2) [m] of a sole centred at ``(x_m, y_m)``, turned by ``yaw_rad``, counter-clockwise."""
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float) * (0.5 * length_m, 0.5 * width_m)
    cos_yaw, sin_yaw = math.cos(yaw_rad), math.sin(yaw_rad)
    rotation = np.array([[cos_yaw, -sin_yaw], [sin_yaw, cos_yaw]])
    return half @ rotation.T + (x_m, y_m)


def convex_hull(points: Iterable[Sequence[float]]) -> np.ndarray:
    """Convex hull (K, 2) of planar points, counter-clockwise (Andrew's monotone chain)."""
    unique = sorted({(float(p[0]), float(p[1])) for p in points})
    if len(unique) <= 2:
        return np.array(unique, dtype=float).reshape(-1, 2)

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for point in unique:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], point) <= 0:
            lower.pop()
        lower.append(point)
    upper: list[tuple[float, float]] = []
    for point in reversed(unique):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], point) <= 0:
            upper.pop()
        upper.append(point)
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def runs(values: np.ndarray) -> list[tuple[int, int, Any]]:
    """Contiguous runs ``(start, stop, value)`` of equal values (``stop`` exclusive)."""
    values = np.asarray(values)
    if values.size == 0:
        return []
    change = np.flatnonzero(values[1:] != values[:-1]) + 1
    starts = np.concatenate(([0], change))
    stops = np.concatenate((change, [values.size]))
    return [(int(a), int(b), values[a]) for a, b in zip(starts, stops, strict=True)]


def decimate_polyline(points: np.ndarray, max_points: int) -> np.ndarray:
    """Keep at most ``max_points`` evenly spaced points of a polyline (always the last one)."""
    points = np.asarray(points)
    if len(points) <= max_points:
        return points
    index = np.unique(np.linspace(0, len(points) - 1, max_points).round().astype(int))
    return points[index]


def mark_fall(ax: Any, time_s: float, x_m: float, y_m: float) -> Any:
    """Draw the fall marker (an X at the COM when the fall was detected) and return its artist."""
    (marker,) = ax.plot([x_m], [y_m], linestyle="none", marker="X", markersize=13, color=FALL_COLOUR,
                        markeredgecolor="white", zorder=6, label=f"fall at {time_s:.2f} s")
    marker.set_gid("fall")
    return marker


def finish_top_axes(ax: Any) -> None:
    """Equal metres on both axes, labelled in [m], with a light grid (every top view)."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, linewidth=0.4, alpha=0.6)

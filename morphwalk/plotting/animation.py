"""Top-view animation of a walk, written as MP4 (bundled ffmpeg) or GIF (Pillow)."""

from __future__ import annotations

import math
import os
import subprocess
import tempfile
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from morphwalk.plotting import _style

_DPI = 100
_FOOTPRINT_FADE_S = 4.0  # past footprints fade with this time constant [s]
_COM_TRAIL_S = 2.0  # length of the COM trail [s]
_ZMP_TRAIL_S = 0.6  # length of the ZMP trail [s]
_CAMERA_SMOOTHING_S = 1.0  # the camera follows the COM averaged over this time [s]
_TRAIL_POINTS = 150  # most points drawn in a trail
_MARGINS_PX = (64, 44, 12, 26)  # left, bottom, right, top margins of the axes [pixel]
_STATUS_CHARACTERS = 64  # width of the status line [characters]
_SUPPORT_FACE = "#f2d16b"  # support polygon
_SUPPORT_EDGE = "#b08f1f"


def _ffmpeg_executable() -> str | None:
    """Path of imageio-ffmpeg's bundled ffmpeg, or None when imageio-ffmpeg is not installed."""
    try:
        import imageio_ffmpeg
    except ImportError:
        return None
    return imageio_ffmpeg.get_ffmpeg_exe()


def frame_times_s(time_s: np.ndarray, *, speedup: float, fps: float, max_frames: int) -> np.ndarray:
    """Times [s] of the logged run shown by the frames of the video.

    One frame every ``speedup / fps`` seconds of simulated time, from the first to the last sample;
    when that would give more than ``max_frames`` frames, ``max_frames`` frames spread evenly over
    the run (the video then plays faster than ``speedup``).
    """
    start_s, end_s = float(time_s[0]), float(time_s[-1])
    step_s = speedup / fps
    count = math.floor((end_s - start_s) / step_s + 1e-9) + 1
    if count > max_frames:
        return np.linspace(start_s, end_s, max_frames)
    return start_s + step_s * np.arange(count)


def _smoothed(values: np.ndarray, time_s: np.ndarray, window_s: float) -> np.ndarray:
    """Centred moving average of ``values`` (N, 2) over ``window_s`` seconds."""
    if time_s.size < 2:
        return values.copy()
    window = max(1, round(window_s / float(np.median(np.diff(time_s)))))
    window = min(window, values.shape[0])
    cumulative = np.vstack((np.zeros((1, values.shape[1])), np.cumsum(values, axis=0)))
    index = np.arange(values.shape[0])
    low = np.clip(index - window // 2, 0, values.shape[0])
    high = np.clip(index - window // 2 + window, 0, values.shape[0])
    return (cumulative[high] - cumulative[low]) / (high - low)[:, None]


class _TickLabelStamps:
    """Tick labels pasted as cached pixel images instead of being laid out as text every frame.

    Tick labels lie on the figure's plain background outside the axes, so pasting the image of a
    label rendered once on the same background gives the same pixels as drawing the text.
    """

    def __init__(self, fontsize_pt: float, pad_pt: float) -> None:
        self.fontsize_pt = fontsize_pt
        self.pad_px = pad_pt * _DPI / 72.0
        self.images: dict[str, np.ndarray] = {}

    def image(self, text: str) -> np.ndarray:
        """RGBA pixels (rows from the top) of ``text``, cropped to its extent."""
        if text not in self.images:
            figure = _style.new_figure((2.0, 0.6), dpi=_DPI)
            label = figure.text(0.05, 0.3, text, fontsize=self.fontsize_pt)
            figure.canvas.draw()
            extent = label.get_window_extent()
            pixels = np.asarray(figure.canvas.buffer_rgba())
            height_px = pixels.shape[0]
            rows = slice(max(0, height_px - math.ceil(extent.y1)), height_px - math.floor(extent.y0))
            columns = slice(max(0, math.floor(extent.x0)), math.ceil(extent.x1))
            self.images[text] = pixels[rows, columns].copy()
        return self.images[text]

    @staticmethod
    def labels(locator: Any, low: float, high: float) -> list[tuple[float, str]]:
        """``(value, text)`` of the ticks between ``low`` and ``high``, with matching decimals."""
        values = [v for v in locator.tick_values(low, high) if low - 1e-9 <= v <= high + 1e-9]
        if len(values) >= 2:
            step = float(np.min(np.diff(values)))
            decimals = max(0, -math.floor(math.log10(step) + 1e-9))
            while decimals < 6 and abs(round(step, decimals) - step) > 1e-9:
                decimals += 1
        else:
            decimals = 2
        texts = []
        for value in values:
            text = f"{value:.{decimals}f}"
            if float(text) == 0.0:
                text = text.lstrip("-")
            texts.append((value, text.replace("-", "\N{MINUS SIGN}")))
        return texts

    def stamp(self, canvas: Any, ax: Any, frame: np.ndarray) -> None:
        """Paste the tick labels of ``ax`` under its x axis and left of its y axis into ``frame``."""
        box = ax.get_window_extent()
        height_px = frame.shape[0]
        to_pixels = ax.transData.transform
        x_low, x_high = ax.get_xlim()
        y_low, y_high = ax.get_ylim()
        for value, text in self.labels(ax.xaxis.get_major_locator(), x_low, x_high):
            image = self.image(text)
            centre_px = to_pixels((value, y_low))[0]
            self._paste(frame, image, top=height_px - (box.y0 - self.pad_px), left=centre_px - image.shape[1] / 2)
        for value, text in self.labels(ax.yaxis.get_major_locator(), y_low, y_high):
            image = self.image(text)
            middle_px = to_pixels((x_low, value))[1]
            self._paste(frame, image, top=height_px - middle_px - image.shape[0] / 2,
                        left=box.x0 - self.pad_px - image.shape[1])

    @staticmethod
    def _paste(frame: np.ndarray, image: np.ndarray, *, top: float, left: float) -> None:
        top_px, left_px = round(top), round(left)
        if top_px < 0 or left_px < 0 or top_px + image.shape[0] > frame.shape[0] \
                or left_px + image.shape[1] > frame.shape[1]:
            return  # a label that does not fit whole is left out, as at the edge of the frame
        rows = slice(max(0, top_px), min(frame.shape[0], top_px + image.shape[0]))
        columns = slice(max(0, left_px), min(frame.shape[1], left_px + image.shape[1]))
        if rows.stop > rows.start and columns.stop > columns.start:
            frame[rows, columns] = image[rows.start - top_px : rows.stop - top_px,
                                         columns.start - left_px : columns.stop - left_px]


class _TopViewScene:
    """The artists of one top-view frame, updated in place for each frame."""

    def __init__(self, result: Any, size_px: tuple[int, int], window_m: float, speedup: float) -> None:
        _style.require_matplotlib()
        from matplotlib.collections import PolyCollection
        from matplotlib.colors import to_rgba
        from matplotlib.patches import Polygon
        from matplotlib.ticker import MaxNLocator

        self.result = result
        self.speedup = speedup
        self.time_s = np.asarray(result.time_s, dtype=float)
        self.com_m = np.asarray(result.com_position_in_world, dtype=float)
        self.zmp_m = np.asarray(result.zmp_in_world, dtype=float)
        self.feet_pose = {
            "left": np.asarray(result.left_foot_pose_in_world, dtype=float),
            "right": np.asarray(result.right_foot_pose_in_world, dtype=float),
        }
        self.feet_height_m = {
            "left": np.asarray(result.left_foot_height_m, dtype=float),
            "right": np.asarray(result.right_foot_height_m, dtype=float),
        }
        self.feet_contact = {
            "left": np.asarray(result.left_contact, dtype=bool),
            "right": np.asarray(result.right_contact, dtype=bool),
        }
        self.command_speed_m_s = np.asarray(result.command_applied, dtype=float)[:, 0]
        heading_rad = np.asarray(result.reference_pose_in_world, dtype=float)[:, 2]
        velocity = np.asarray(result.com_velocity_in_world, dtype=float)
        self.speed_along_path_m_s = velocity[:, 0] * np.cos(heading_rad) + velocity[:, 1] * np.sin(heading_rad)
        push_force = getattr(result, "push_force_in_world", None)
        self.push_force_n = (
            np.zeros_like(self.com_m) if push_force is None else np.asarray(push_force, dtype=float)
        )
        self.sole_length_m, self.sole_width_m = _style.sole_size_m(result)
        self.fall = _style.fall_point_m(result)
        self.push_scale_m_per_n = self._push_scale_m_per_n()

        width_px, height_px = size_px
        self.figure = _style.new_figure((width_px / _DPI, height_px / _DPI), dpi=_DPI)
        self.canvas = self.figure.canvas
        left_px, bottom_px, right_px, top_px = _MARGINS_PX
        axes_width_px, axes_height_px = width_px - left_px - right_px, height_px - bottom_px - top_px
        ax = self.ax = self.figure.add_axes(
            (left_px / width_px, bottom_px / height_px, axes_width_px / width_px, axes_height_px / height_px)
        )
        # Equal scale on both axes by construction: the view's width follows from its height and the
        # axes' shape in pixels (no set_aspect, which would move the axes box after the static
        # pixels are captured).
        self.half_window_m = (0.5 * window_m * axes_width_px / axes_height_px, 0.5 * window_m)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        # Fixed label positions: matplotlib then skips measuring the tick labels for them each frame.
        ax.xaxis.set_label_coords(0.5, -28.0 / axes_height_px)
        ax.yaxis.set_label_coords(-50.0 / axes_width_px, 0.5)
        ax.xaxis.set_major_locator(MaxNLocator(nbins=5, steps=[1, 2, 2.5, 5, 10]))
        ax.yaxis.set_major_locator(MaxNLocator(nbins=5, steps=[1, 2, 2.5, 5, 10]))
        # Tick labels are stamped from cached images (see _TickLabelStamps), not drawn as text.
        ax.tick_params(labelbottom=False, labelleft=False)
        self.tick_labels = _TickLabelStamps(
            fontsize_pt=float(ax.xaxis.get_major_ticks()[0].label1.get_fontsize()),
            pad_pt=float(ax.xaxis.get_major_ticks()[0].get_tick_padding() + ax.xaxis.get_major_ticks()[0].get_pad()),
        )
        self._set_up_camera()
        self._capture_static_text()
        ax.grid(True, linewidth=0.4, alpha=0.5)

        reference_m = _style.given_path_m(result)
        if reference_m is None:
            reference_m = np.asarray(result.reference_pose_in_world, dtype=float)[:, :2]
        ax.plot(*_style.decimate_polyline(reference_m, 4000).T, linestyle="--", color=_style.REFERENCE_COLOUR,
                linewidth=1.0, zorder=1)

        # Past footprints: one collection, colours recomputed per frame.
        marks = _style.footprints(result)
        self.footprint_time_s = np.array([mark.time_s for mark in marks])
        self.footprint_rgba = np.array(
            [to_rgba(_style.SIDE_COLOURS.get(mark.side, "0.5")) for mark in marks], dtype=float
        ).reshape(-1, 4)
        self.footprints = PolyCollection(
            [
                _style.sole_corners_m(mark.x_m, mark.y_m, mark.yaw_rad, self.sole_length_m, self.sole_width_m)
                for mark in marks
            ],
            linewidths=0.8,
            zorder=2,
        )
        ax.add_collection(self.footprints, autolim=False)

        self.support = Polygon(np.zeros((3, 2)), closed=True, facecolor=_SUPPORT_FACE, edgecolor=_SUPPORT_EDGE,
                               alpha=0.45, linewidth=1.0, zorder=3)
        ax.add_patch(self.support)
        self.feet = {}
        self.height_text = {}
        for side in ("left", "right"):
            colour = _style.SIDE_COLOURS[side]
            foot = Polygon(np.zeros((4, 2)), closed=True, edgecolor=colour, facecolor=colour, linewidth=1.6, zorder=4)
            ax.add_patch(foot)
            self.feet[side] = foot
            self.height_text[side] = ax.text(0.0, 0.0, "", fontsize=8, color=colour, ha="center", va="center",
                                             zorder=7)
        (self.com_trail,) = ax.plot([], [], color=_style.COM_COLOUR, linewidth=1.2, zorder=5)
        (self.zmp_trail,) = ax.plot([], [], color=_style.ZMP_COLOUR, linewidth=0.8, zorder=5)
        (self.com_marker,) = ax.plot([], [], linestyle="none", marker="o", markersize=9, color=_style.COM_COLOUR,
                                     markerfacecolor="white", markeredgewidth=2.0, zorder=6)
        (self.zmp_marker,) = ax.plot([], [], linestyle="none", marker="D", markersize=6, color=_style.ZMP_COLOUR,
                                     zorder=6)
        self.push_arrow = ax.annotate(
            "", xy=(0.0, 0.0), xytext=(0.0, 0.0), zorder=8, annotation_clip=False,
            arrowprops={"arrowstyle": "-|>", "color": _style.PUSH_COLOUR, "linewidth": 2.2, "shrinkA": 0.0,
                        "shrinkB": 0.0, "mutation_scale": 16},
        )
        self.push_arrow.set_visible(False)
        (self.fall_marker,) = ax.plot([], [], linestyle="none", marker="X", markersize=16, color=_style.FALL_COLOUR,
                                      markeredgecolor="white", zorder=9)
        # Monospace characters are about 0.6 em wide: fit the status line in the figure's width.
        status_pt = min(9.0, (width_px - 16) / (0.6 * _STATUS_CHARACTERS) * 72.0 / _DPI)
        self.status = self.figure.text(8.0 / width_px, 1.0 - 6.0 / height_px, "", fontsize=status_pt,
                                       family="monospace", ha="left", va="top")

    def _capture_static_text(self) -> None:
        """Draw the static legend and axis labels once and keep their pixels.

        Text is the costliest part of a frame; these are pasted back onto every frame instead.
        """
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch

        legend = self.ax.legend(
            handles=[
                Patch(facecolor=_style.LEFT_COLOUR, label="left foot"),
                Patch(facecolor=_style.RIGHT_COLOUR, label="right foot"),
                Patch(facecolor=_SUPPORT_FACE, edgecolor=_SUPPORT_EDGE, alpha=0.6, label="support polygon"),
                Line2D([], [], marker="o", color=_style.COM_COLOUR, markerfacecolor="white", label="COM"),
                Line2D([], [], marker="D", color=_style.ZMP_COLOUR, label="ZMP"),
                Line2D([], [], linestyle="--", color=_style.REFERENCE_COLOUR, label="reference path"),
                Line2D([], [], color=_style.PUSH_COLOUR, marker=">", linewidth=2.0, label="push force"),
            ],
            loc="lower right", fontsize=7, framealpha=1.0, fancybox=False, ncol=2,
        )
        self.canvas.draw()
        self.static_pixels = [
            self.canvas.copy_from_bbox(artist.get_window_extent())
            for artist in (legend, self.ax.xaxis.label, self.ax.yaxis.label)
        ]
        for artist in (legend, self.ax.xaxis.label, self.ax.yaxis.label):
            artist.set_visible(False)

    def _push_scale_m_per_n(self) -> float:
        """Arrow length per newton of push force, so that the arrow of a push matches the top view's."""
        marks = _style.pushes(self.result)
        if marks and marks[0].force_n > 0:
            return marks[0].arrow_length_m() / marks[0].force_n
        mass = _style.mass_kg(self.result)  # no push event: as for a push of 0.1 s
        return _style.PUSH_ARROW_SCALE_S * 0.1 / mass if mass else 0.002

    def _set_up_camera(self) -> None:
        """Fixed view of everything when it fits in the window, else a camera following the COM."""
        marks = _style.footprints(self.result)
        points = np.vstack([self.com_m] + [[[mark.x_m, mark.y_m]] for mark in marks])
        points = points[np.isfinite(points).all(axis=1)]
        low, high = points.min(axis=0), points.max(axis=0)
        margin_m = self.sole_length_m
        half_x, half_y = self.half_window_m
        self.follow = bool(np.any(high - low + 2 * margin_m > 2 * np.array([half_x, half_y])))
        if self.follow:
            self.camera_m = _smoothed(self.com_m, self.time_s, _CAMERA_SMOOTHING_S)
            centre = self.camera_m[0]
        else:
            centre = 0.5 * (low + high)
        self.ax.set_xlim(centre[0] - half_x, centre[0] + half_x)
        self.ax.set_ylim(centre[1] - half_y, centre[1] + half_y)

    def update(self, frame_time_s: float) -> None:
        """Move every artist to the state at ``frame_time_s`` [s]."""
        i = max(0, min(int(np.searchsorted(self.time_s, frame_time_s + 1e-9, side="right")) - 1, self.time_s.size - 1))
        now_s = self.time_s[i]
        if self.follow:
            centre = self.camera_m[i]
            half_x, half_y = self.half_window_m
            self.ax.set_xlim(centre[0] - half_x, centre[0] + half_x)
            self.ax.set_ylim(centre[1] - half_y, centre[1] + half_y)

        # Footprints placed so far, fading with age.
        age_s = now_s - self.footprint_time_s
        alpha = np.where(age_s >= 0.0, 0.06 + 0.5 * np.exp(-np.clip(age_s, 0.0, None) / _FOOTPRINT_FADE_S), 0.0)
        face = self.footprint_rgba.copy()
        face[:, 3] = 0.6 * alpha
        edge = self.footprint_rgba.copy()
        edge[:, 3] = np.minimum(1.0, 1.5 * alpha)
        self.footprints.set_facecolor(face)
        self.footprints.set_edgecolor(edge)

        # Feet and support polygon.
        soles_in_contact = []
        for side, foot in self.feet.items():
            x_m, y_m, yaw_rad = self.feet_pose[side][i]
            corners = _style.sole_corners_m(x_m, y_m, yaw_rad, self.sole_length_m, self.sole_width_m)
            foot.set_xy(corners)
            text = self.height_text[side]
            if self.feet_contact[side][i]:
                soles_in_contact.append(corners)
                foot.set_alpha(0.75)
                foot.set_linestyle("-")
                text.set_text("")
            else:
                foot.set_alpha(0.3)
                foot.set_linestyle("--")
                outward_m = (0.5 * self.sole_width_m + 0.03) * (1.0 if side == "left" else -1.0)
                text.set_position((x_m - outward_m * math.sin(yaw_rad), y_m + outward_m * math.cos(yaw_rad)))
                text.set_text(f"{1000.0 * self.feet_height_m[side][i]:.0f} mm")
        if soles_in_contact:
            self.support.set_xy(_style.convex_hull(np.vstack(soles_in_contact)))
            self.support.set_visible(True)
        else:
            self.support.set_visible(False)

        # COM, ZMP and their trails.
        first = int(np.searchsorted(self.time_s, now_s - _COM_TRAIL_S))
        stride = max(1, (i + 1 - first) // _TRAIL_POINTS)
        self.com_trail.set_data(self.com_m[first : i + 1 : stride, 0], self.com_m[first : i + 1 : stride, 1])
        first = int(np.searchsorted(self.time_s, now_s - _ZMP_TRAIL_S))
        stride = max(1, (i + 1 - first) // _TRAIL_POINTS)
        self.zmp_trail.set_data(self.zmp_m[first : i + 1 : stride, 0], self.zmp_m[first : i + 1 : stride, 1])
        self.com_marker.set_data([self.com_m[i, 0]], [self.com_m[i, 1]])
        self.zmp_marker.set_data([self.zmp_m[i, 0]], [self.zmp_m[i, 1]])

        # Push arrow (head at the COM) and status line.
        force = self.push_force_n[i]
        force_n = float(np.hypot(*force))
        status = (
            f"t = {now_s:6.2f} s   v_cmd = {self.command_speed_m_s[i]:5.2f} m/s   "
            f"v = {self.speed_along_path_m_s[i]:5.2f} m/s   ×{self.speedup:g}"
        )
        if force_n > 0.0:
            head = self.com_m[i]
            self.push_arrow.xy = (float(head[0]), float(head[1]))
            tail = head - self.push_scale_m_per_n * force
            self.push_arrow.set_position((float(tail[0]), float(tail[1])))
            self.push_arrow.set_visible(True)
            status += f"   push {force_n:.0f} N"
        else:
            self.push_arrow.set_visible(False)
        if self.fall is not None and now_s >= self.fall[0] - 1e-9:
            self.fall_marker.set_data([self.fall[1]], [self.fall[2]])
            status += "   FALL"
        else:
            self.fall_marker.set_data([], [])
        self.status.set_text(status)

    def render_rgba(self) -> memoryview:
        """Draw the figure and return its Agg RGBA buffer (height x width x 4 bytes)."""
        self.canvas.draw()
        for pixels in self.static_pixels:
            self.canvas.restore_region(pixels)
        buffer = self.canvas.buffer_rgba()
        self.tick_labels.stamp(self.canvas, self.ax, np.asarray(buffer))
        return buffer


def _frames(scene: _TopViewScene, times_s: np.ndarray) -> Iterator[memoryview]:
    for frame_time_s in times_s:
        scene.update(float(frame_time_s))
        yield scene.render_rgba()


def _write_mp4(
    ffmpeg: str, frames: Iterator[memoryview], size_px: tuple[int, int], fps: float
) -> Callable[[Path], None]:
    def writer(temporary: Path) -> None:
        width_px, height_px = size_px
        command = [
            ffmpeg, "-y", "-loglevel", "error",
            "-f", "rawvideo", "-pix_fmt", "rgba", "-s", f"{width_px}x{height_px}", "-r", f"{fps:g}", "-i", "-",
            "-an", "-c:v", "libx264", "-preset", "veryfast", "-crf", "23", "-pix_fmt", "yuv420p",
            "-movflags", "+faststart", "-f", "mp4", str(temporary),
        ]
        with tempfile.TemporaryFile() as log:
            process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=log)
            assert process.stdin is not None
            try:
                for buffer in frames:
                    process.stdin.write(buffer)
            except BrokenPipeError:
                pass
            finally:
                process.stdin.close()
                return_code = process.wait()
            if return_code != 0:
                log.seek(0)
                message = log.read().decode(errors="replace").strip()
                raise RuntimeError(f"ffmpeg failed with exit code {return_code}: {message}")

    return writer


_GIF_MEMORY_BYTES = 256e6  # Pillow keeps every GIF frame in memory until it writes the file


def gif_reduction(frame_count: int, size_px: tuple[int, int]) -> int:
    """Integer factor by which GIF frames are shrunk so that all of them fit in ``_GIF_MEMORY_BYTES``."""
    return max(1, math.ceil(math.sqrt(frame_count * size_px[0] * size_px[1] / _GIF_MEMORY_BYTES)))


def _gif_palette(image_module: Any) -> Any:
    """A fixed 'P' palette image: every colour of the scene blended with white at 24 opacities.

    The frames are pale shades of a few colours (fading footprints, translucent feet), which a
    palette taken from one frame would miss; one fixed palette also keeps the GIF from flickering.
    """
    from matplotlib.colors import to_rgb

    colours = [
        _style.LEFT_COLOUR, _style.RIGHT_COLOUR, _style.COM_COLOUR, _style.ZMP_COLOUR, _style.PUSH_COLOUR,
        _style.REFERENCE_COLOUR, _SUPPORT_FACE, _SUPPORT_EDGE, "#b0b0b0",
    ]
    entries = [(255, 255, 255)]
    for colour in colours:
        rgb = np.array(to_rgb(colour))
        for opacity in np.linspace(1.0 / 24.0, 1.0, 24):
            entries.append(tuple(int(v) for v in np.rint(255.0 * (opacity * rgb + (1.0 - opacity)))))
    entries = list(dict.fromkeys(entries))[:256]
    palette = image_module.new("P", (1, 1))
    palette.putpalette([value for entry in entries for value in entry] + [0] * 3 * (256 - len(entries)))
    return palette


def _write_gif(
    frames: Iterator[memoryview], size_px: tuple[int, int], fps: float, reduction: int
) -> Callable[[Path], None]:
    image_module = _style.require("PIL.Image", _style.VIDEO_EXTRA)

    def writer(temporary: Path) -> None:
        width_px, height_px = size_px
        palette = _gif_palette(image_module)
        images = []
        for buffer in frames:
            image = image_module.frombuffer("RGBA", (width_px, height_px), bytes(buffer), "raw", "RGBA", 0, 1)
            image = image.convert("RGB")
            if reduction > 1:
                image = image.reduce(reduction)
            images.append(image.quantize(palette=palette, dither=image_module.Dither.NONE))
        images[0].save(temporary, format="GIF", save_all=True, append_images=images[1:],
                       duration=round(1000.0 / fps), loop=0, optimize=False, disposal=1)

    return writer


def render_animation(
    result: Any,
    path: str | os.PathLike[str],
    *,
    speedup: float = 1.0,
    fps: float = 25,
    max_frames: int = 1500,
    window_m: float = 1.2,
    size_px: tuple[int, int] = (720, 720),
) -> Path:
    """Render a top-view animation of the walk.

    Each frame shows the reference path (dashed; the given path when the result has one), the
    past footprints (fading with a 4 s time constant), both feet to scale (a lifted foot lighter,
    dashed, with its height in mm), the support polygon (convex hull of the soles in contact), the
    COM with a 2 s trail, the applied ZMP with a short trail, the push force as an arrow whose head
    is at the COM, an X after a fall, and a status line (time [s], commanded and achieved speed
    [m/s]). The camera follows the COM (averaged over 1 s so that the sway does not shake the
    picture) with a ``window_m`` high view, or shows everything when the whole walk fits in it.

    Frames are sampled from the log, one every ``speedup / fps`` seconds of simulated time (never
    every sample). The video is MP4 (H.264) written through imageio-ffmpeg's bundled ffmpeg when
    ``path`` does not end in ``.gif`` and imageio-ffmpeg is installed; otherwise a GIF is written
    with Pillow (to ``path`` with the suffix ``.gif``, with a warning when an MP4 was asked for);
    Pillow keeps all GIF frames in memory, so a long GIF is shrunk by an integer factor to stay
    under about 256 MB.
    The file is written to a temporary file in the same folder, then moved into place.

    Args:
        result: A ``SimulationResult`` (or any object with the same attributes).
        path: Output file, e.g. ``"walk.mp4"``.
        speedup: Simulated seconds per second of video.
        fps: Frames per second of the video [1/s].
        max_frames: Most frames; a longer run is shown with frames spread evenly over it (the video
            then plays faster than ``speedup``).
        window_m: Height of the view that follows the COM [m].
        size_px: Width and height of the video [pixel] (rounded up to even numbers).

    Returns:
        The path of the written file.

    Raises:
        ValueError: A non-positive ``speedup``, ``fps``, ``max_frames`` or ``window_m``, or an
            empty result.
        ImportError: Neither imageio-ffmpeg nor Pillow is installed (``pip install "morphwalk[video]"``).
    """
    for name, value in (("speedup", speedup), ("fps", fps), ("max_frames", max_frames), ("window_m", window_m)):
        if not value > 0:
            raise ValueError(f"{name} must be > 0, got {value!r}")
    time_s = np.asarray(result.time_s, dtype=float)
    if time_s.size == 0:
        raise ValueError("render_animation needs a result with at least one sample; result.time_s is empty")
    size_px = (int(size_px[0]) + int(size_px[0]) % 2, int(size_px[1]) + int(size_px[1]) % 2)
    destination = Path(path)
    ffmpeg = None if destination.suffix.lower() == ".gif" else _ffmpeg_executable()
    if ffmpeg is None and destination.suffix.lower() != ".gif":
        _style.require("PIL.Image", _style.VIDEO_EXTRA)
        warnings.warn(
            f'imageio-ffmpeg is not installed (pip install "morphwalk[{_style.VIDEO_EXTRA}]"): '
            f"writing a GIF instead of {destination.name}",
            stacklevel=2,
        )
        destination = destination.with_suffix(".gif")

    times_s = frame_times_s(time_s, speedup=speedup, fps=fps, max_frames=int(max_frames))
    scene = _TopViewScene(result, size_px, window_m, speedup)
    frames = _frames(scene, times_s)
    if ffmpeg is not None:
        writer = _write_mp4(ffmpeg, frames, size_px, fps)
    else:
        writer = _write_gif(frames, size_px, fps, gif_reduction(len(times_s), size_px))
    return _style.write_atomically(destination, writer)

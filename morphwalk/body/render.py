"""Videos of the humanoid: a point-mass run played through the whole-body IK, or a physics run.

Kinematic mode (:func:`body_trajectory`, :func:`render_body_video` on a
:class:`~morphwalk.results.SimulationResult`): the run is subsampled to the video frame rate and
every sample goes through :func:`~morphwalk.body.whole_body.solve_whole_body` — the whole-body COM
at the point mass's COM (x, y and the LIPM height z), the soles at the controller's poses and swing
heights, the pelvis upright with the heading between the feet, each solve warm-started from the
previous one. Physics mode: a :class:`~morphwalk.body.physics.PhysicsResult` carries the MuJoCo
``qpos`` at the video rate, which is shown as is.

Rendering is MuJoCo's offscreen OpenGL: EGL (GPU or Mesa's software EGL), falling back to OSMesa.
A backend is probed once in a subprocess (a failed EGL cannot be switched to OSMesa inside one
process); ``MUJOCO_GL`` set by the user is taken as is. On Debian the packages are ``libegl1`` and
``libegl-mesa0`` (with ``libgl1-mesa-dri``, ``libgbm1``) for EGL, ``libosmesa6`` for OSMesa. The MP4
is written by the ffmpeg binary bundled in ``imageio-ffmpeg``.

The frame shows the robot (camera following the COM), the planned footprints on the floor, the
ZMP (red post: the applied desired ZMP in kinematic mode, the measured one in physics) and the
COM's ground projection (blue post) and a line of text with the time,
the applied speed and curvature.
"""

from __future__ import annotations

import functools
import math
import os
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from morphwalk.errors import MissingExtraError, MorphwalkError, require_extra

from .mjcf import load_mujoco_model, mujoco_qpos
from .model import HumanoidModel, default_humanoid
from .whole_body import WholeBodySolution, solve_whole_body

#: Backends tried in this order when ``MUJOCO_GL`` is not set.
GL_BACKENDS: tuple[str, ...] = ("egl", "osmesa")


class RenderingError(MorphwalkError):
    """No offscreen OpenGL backend works here (the message says what was tried and what to install)."""


_PROBE = """
import mujoco, sys
backend = sys.argv[1]
if backend == "egl":
    from mujoco.egl import GLContext
else:
    from mujoco.osmesa import GLContext
ctx = GLContext(64, 48)
ctx.make_current()
m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1 1 0.1' type='plane'/></worldbody></mujoco>")
mujoco.MjrContext(m, mujoco.mjtFontScale.mjFONTSCALE_100)
ctx.free()
print("ok")
"""


@functools.lru_cache(maxsize=1)
def gl_backend() -> str:
    """The offscreen OpenGL backend to use: ``MUJOCO_GL`` if set, else the first of
    :data:`GL_BACKENDS` that creates a context in a subprocess.

    Raises:
        RenderingError: None works; the message lists the errors and the Debian packages.
    """
    chosen = os.environ.get("MUJOCO_GL", "").strip().lower()
    if chosen:
        if chosen not in GL_BACKENDS:
            raise RenderingError(f"MUJOCO_GL = {chosen!r} is not an offscreen backend: use one of {list(GL_BACKENDS)}")
        return chosen
    errors = []
    for backend in GL_BACKENDS:
        env = {**os.environ, "MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
        try:
            done = subprocess.run([sys.executable, "-c", _PROBE, backend], env=env, capture_output=True, text=True,
                                  timeout=120, check=False)
        except (OSError, subprocess.TimeoutExpired) as exc:
            errors.append(f"{backend}: {exc}")
            continue
        if done.returncode == 0 and "ok" in done.stdout:
            return backend
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        errors.append(f"{backend}: {last}")
    raise RenderingError("no offscreen OpenGL backend works (" + "; ".join(errors) + "); on Debian install "
                         "libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1 (EGL) or libosmesa6 (OSMesa)")


def prepare_offscreen(mj_model: Any, width: int, height: int) -> None:
    """Set a MuJoCo model up for offscreen frames of ``width`` × ``height`` pixels: a framebuffer at
    least that large, a near clipping plane of 1 cm and the videos' headlight."""
    mj_model.vis.global_.offwidth = max(width, int(mj_model.vis.global_.offwidth))
    mj_model.vis.global_.offheight = max(height, int(mj_model.vis.global_.offheight))
    mj_model.vis.map.znear = 0.01
    mj_model.vis.headlight.ambient[:] = (0.45, 0.45, 0.45)
    mj_model.vis.headlight.diffuse[:] = (0.6, 0.6, 0.6)


def _gl_context(backend: str, width: int, height: int) -> Any:
    os.environ.setdefault("PYOPENGL_PLATFORM", backend)
    if backend == "egl":
        from mujoco.egl import GLContext
    else:
        from mujoco.osmesa import GLContext
    return GLContext(width, height)


# ---------------------------------------------------------------------- kinematic playback
@dataclass(frozen=True, eq=False)
class BodyTrajectory:
    """Whole-body postures along a run, at the video rate.

    Attributes:
        time_s: Sample times of the run in [s], shape (N,).
        qpos: MuJoCo ``qpos`` of each sample (:func:`~morphwalk.body.mjcf.mujoco_qpos`), shape (N, 19).
        com_target_in_world: Desired whole-body COM in [m], shape (N, 3).
        com_residual_m: IK COM error (reached minus desired, norm) in [m], shape (N,).
        sample_index: Index of each sample in the source result's logs, shape (N,).
    """

    time_s: np.ndarray
    qpos: np.ndarray
    com_target_in_world: np.ndarray
    com_residual_m: np.ndarray
    sample_index: np.ndarray

    @property
    def max_com_residual_m(self) -> float:
        """Largest IK COM error over the trajectory in [m]."""
        return float(np.max(self.com_residual_m)) if self.com_residual_m.size else math.nan


def _frame_indices(time_s: np.ndarray, fps: float, speedup: float) -> np.ndarray:
    if not (fps > 0 and speedup > 0):
        raise MorphwalkError(f"fps = {fps!r} and speedup = {speedup!r} must be > 0")
    if time_s.size == 0:
        return np.zeros(0, dtype=int)
    frame_times = np.arange(time_s[0], time_s[-1] + 1e-9, speedup / fps)  # [s] of simulated time
    return np.unique(np.clip(np.searchsorted(time_s, frame_times), 0, time_s.size - 1))


def body_trajectory(result: Any, *, fps: float = 30.0, speedup: float = 1.0, model: HumanoidModel | None = None,
                    com_height_m: float | None = None) -> BodyTrajectory:
    """Play a point-mass run through :func:`~morphwalk.body.whole_body.solve_whole_body`.

    Args:
        result: A :class:`~morphwalk.results.SimulationResult` (logged every control step or sparser).
        fps: Samples per second of video; with ``speedup`` it sets the subsampling.
        speedup: Simulated seconds per video second.
        model: The humanoid; None for the default one.
        com_height_m: Height of the desired COM in [m]; None for the controller's LIPM height.

    Returns:
        The postures and the IK COM residuals.
    """
    model = default_humanoid() if model is None else model
    height = result.parameters.controller.com_height_m if com_height_m is None else float(com_height_m)
    indices = _frame_indices(np.asarray(result.time_s), fps, speedup)
    qpos = np.zeros((indices.size, 19))
    targets = np.zeros((indices.size, 3))
    residuals = np.zeros(indices.size)
    previous: WholeBodySolution | None = None
    for k, i in enumerate(indices):
        cx, cy = result.com_position_in_world[i]
        lx, ly, lyaw = result.left_foot_pose_in_world[i]
        rx, ry, ryaw = result.right_foot_pose_in_world[i]
        yaw = math.atan2(math.sin(lyaw) + math.sin(ryaw), math.cos(lyaw) + math.cos(ryaw))
        target = (float(cx), float(cy), height)
        previous = solve_whole_body(model, target, (lx, ly, result.left_foot_height_m[i], lyaw),
                                    (rx, ry, result.right_foot_height_m[i], ryaw), yaw, initial_pelvis=previous)
        qpos[k] = mujoco_qpos(previous.posture)
        targets[k] = target
        residuals[k] = float(np.linalg.norm(previous.com_error_in_world))
    return BodyTrajectory(np.asarray(result.time_s)[indices], qpos, targets, residuals, indices)


# ---------------------------------------------------------------------- rendering
def _add_geom(scene: Any, mujoco: Any, kind: int, size: Sequence[float], position: Sequence[float],
              rgba: Sequence[float], rotation: np.ndarray | None = None) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    matrix = (np.eye(3) if rotation is None else rotation).reshape(-1)
    mujoco.mjv_initGeom(scene.geoms[scene.ngeom], kind, np.asarray(size, dtype=float),
                        np.asarray(position, dtype=float), matrix, np.asarray(rgba, dtype=np.float32))
    scene.ngeom += 1


@dataclass(frozen=True)
class _Overlay:
    """What is drawn over the robot in one frame."""

    com_xy: tuple[float, float]
    zmp_xy: tuple[float, float] | None
    text: str
    footprints: tuple[tuple[str, float, float, float], ...]  # (side, x, y, yaw) landed so far


def _frames_from(result: Any, fps: float, speedup: float, model: HumanoidModel
                 ) -> tuple[np.ndarray, list[_Overlay], float, float]:
    """qpos per frame and the overlays, for a point-mass or a physics result."""
    from .physics import PhysicsResult

    if isinstance(result, PhysicsResult):
        if result.video_qpos.shape[0] == 0:
            raise MorphwalkError("this PhysicsResult has no video samples (video_fps was 0)")
        times = result.video_time_s
        keep = _frame_indices(times, fps, speedup)
        qpos = result.video_qpos[keep]
        log_index = np.clip(np.searchsorted(result.time_s, times[keep]), 0, max(result.n - 1, 0))
        com = result.com_measured_in_world[log_index, :2]
        zmp = result.zmp_measured_in_world[log_index]
        speeds = np.linalg.norm(result.com_velocity_measured_in_world[log_index], axis=1)
        text = [f"physics  t = {t:5.2f} s  |v| = {v:.2f} m/s" for t, v in zip(times[keep], speeds, strict=True)]
    else:
        trajectory = body_trajectory(result, fps=fps, speedup=speedup, model=model)
        qpos = trajectory.qpos
        log_index = trajectory.sample_index
        com = result.com_position_in_world[log_index]
        zmp = result.zmp_in_world[log_index]
        text = [f"kinematic  t = {result.time_s[i]:5.2f} s  v = {result.command_applied[i, 0]:.2f} m/s  "
                f"k = {result.command_applied[i, 1]:+.2f} 1/m" for i in log_index]
    times_of_frames = np.asarray(result.time_s)[log_index] if result.n else np.zeros(0)
    overlays = []
    prints = sorted(result.footprints, key=lambda f: f.time_s)
    for k in range(len(qpos)):
        t = float(times_of_frames[k]) if times_of_frames.size else 0.0
        landed = tuple((f.side, f.x, f.y, f.yaw) for f in prints if f.time_s <= t + 1e-9)[-24:]
        z = zmp[k]
        overlays.append(_Overlay((float(com[k, 0]), float(com[k, 1])),
                                 (float(z[0]), float(z[1])) if np.all(np.isfinite(z)) else None, text[k], landed))
    sole = (result.parameters.robot.sole_length_m, result.parameters.robot.sole_width_m)
    return qpos, overlays, sole[0], sole[1]


def render_body_video(result: Any, path: str | os.PathLike[str], *, speedup: float = 1.0, fps: int = 30,
                      width: int = 640, height: int = 480, model: HumanoidModel | None = None,
                      camera_distance_m: float = 1.25, camera_azimuth_deg: float = 135.0,
                      camera_elevation_deg: float = -18.0) -> Path:
    """Render a run of the humanoid to an MP4 with MuJoCo's offscreen renderer.

    Args:
        result: A point-mass :class:`~morphwalk.results.SimulationResult` (played through the
            whole-body IK, see :func:`body_trajectory`) or a
            :class:`~morphwalk.body.physics.PhysicsResult` (its recorded MuJoCo states).
        path: The ``.mp4`` file to write (parent folders are created).
        speedup: Simulated seconds per video second.
        fps: Frames per second of the video.
        width: Frame width in [pixel] (a multiple of 16 is best for H.264).
        height: Frame height in [pixel].
        model: The humanoid; None for the default one (physics results: the model they ran with
            only matters for its look, the joints are the same).
        camera_distance_m: Distance of the camera from the COM in [m].
        camera_azimuth_deg: Camera azimuth in the world in [deg] (fixed; the camera follows the COM).
        camera_elevation_deg: Camera elevation in [deg] (negative looks down).

    Returns:
        The path of the video.

    Raises:
        RenderingError: No offscreen OpenGL backend works.
        MissingExtraError: ``mujoco`` or ``imageio-ffmpeg`` is missing.
    """
    frames = list(iter_body_frames(result, speedup=speedup, fps=fps, width=width, height=height, model=model,
                                   camera_distance_m=camera_distance_m, camera_azimuth_deg=camera_azimuth_deg,
                                   camera_elevation_deg=camera_elevation_deg))
    return write_mp4(frames, path, fps=fps)


def write_mp4(frames: Sequence[np.ndarray], path: str | os.PathLike[str], *, fps: int = 30) -> Path:
    """Write RGB frames (H, W, 3) uint8 to an H.264 MP4 with imageio-ffmpeg's ffmpeg; returns the path."""
    try:
        import imageio_ffmpeg
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise MissingExtraError("writing an MP4 needs imageio-ffmpeg: pip install imageio-ffmpeg") from exc
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    if not frames:
        raise MorphwalkError("no frames to write")
    h, w = frames[0].shape[:2]
    writer = imageio_ffmpeg.write_frames(str(target), (w, h), fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                         quality=7, macro_block_size=1, ffmpeg_log_level="error")
    writer.send(None)
    try:
        for frame in frames:
            writer.send(np.ascontiguousarray(frame, dtype=np.uint8))
    finally:
        writer.close()
    return target


def iter_body_frames(result: Any, *, speedup: float = 1.0, fps: int = 30, width: int = 640, height: int = 480,
                     model: HumanoidModel | None = None, camera_distance_m: float = 1.25,
                     camera_azimuth_deg: float = 135.0, camera_elevation_deg: float = -18.0) -> Any:
    """The frames of :func:`render_body_video` as RGB arrays (H, W, 3) uint8 (a generator)."""
    mujoco = require_extra("mujoco", "mujoco")
    model = default_humanoid() if model is None else model
    qpos, overlays, sole_length, sole_width = _frames_from(result, fps, speedup, model)
    backend = gl_backend()
    mj_model = load_mujoco_model(model)
    prepare_offscreen(mj_model, width, height)
    data = mujoco.MjData(mj_model)
    context = _gl_context(backend, width, height)
    context.make_current()
    try:
        render_context = mujoco.MjrContext(mj_model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, render_context)
        scene = mujoco.MjvScene(mj_model, maxgeom=1000)
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        camera.distance = camera_distance_m
        camera.azimuth = camera_azimuth_deg
        camera.elevation = camera_elevation_deg
        option = mujoco.MjvOption()
        viewport = mujoco.MjrRect(0, 0, width, height)
        pixels = np.zeros((height, width, 3), dtype=np.uint8)
        cylinder, box = mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_BOX
        for frame_qpos, overlay in zip(qpos, overlays, strict=True):
            data.qpos[:] = frame_qpos
            mujoco.mj_kinematics(mj_model, data)
            mujoco.mj_comPos(mj_model, data)
            camera.lookat[:] = (overlay.com_xy[0], overlay.com_xy[1], 0.24)
            mujoco.mjv_updateScene(mj_model, data, option, None, camera, mujoco.mjtCatBit.mjCAT_ALL, scene)
            for side, x, y, yaw in overlay.footprints:
                c, s = math.cos(yaw), math.sin(yaw)
                rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
                rgba = (0.2, 0.65, 0.3, 0.45) if side == "left" else (0.55, 0.3, 0.7, 0.45)
                _add_geom(scene, mujoco, box, (sole_length / 2, sole_width / 2, 0.0005), (x, y, 0.0006), rgba, rotation)
            # COM ground projection (blue) and ZMP (red) as short posts, visible beside the soles
            _add_geom(scene, mujoco, cylinder, (0.006, 0.03, 0.0), (*overlay.com_xy, 0.03), (0.1, 0.35, 0.95, 1.0))
            if overlay.zmp_xy is not None:
                _add_geom(scene, mujoco, cylinder, (0.005, 0.045, 0.0), (*overlay.zmp_xy, 0.045), (0.95, 0.1, 0.1, 1.0))
            mujoco.mjr_render(viewport, scene, render_context)
            mujoco.mjr_overlay(mujoco.mjtFont.mjFONT_NORMAL, mujoco.mjtGridPos.mjGRID_TOPLEFT, viewport,
                               overlay.text, "", render_context)
            mujoco.mjr_readPixels(pixels, None, viewport, render_context)
            yield np.flipud(pixels).copy()
        render_context.free()
    finally:
        context.free()

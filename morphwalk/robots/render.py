"""Videos of a robot from a robot file, rendered by MuJoCo with the model's own meshes.

- :func:`robot_body_trajectory`: a point-mass run played through the robot's whole-body IK
  (kinematic mode, ``morphwalk run … --body --robot NAME``): the COM at the point mass's (x, y) and
  the stance height, the soles at the controller's poses, the torso upright;
- :func:`render_robot_video`: a physics run (its recorded MuJoCo states) or a kinematic trajectory
  to an MP4, the camera following the COM, with the planned footprints, the ZMP (red post) and the
  COM's ground projection (blue post) drawn over it (as :mod:`morphwalk.body.render` does for the
  humanoid; the same offscreen OpenGL backends).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from morphwalk.body.physics import PhysicsResult
from morphwalk.body.render import _add_geom, _frame_indices, _gl_context, gl_backend, prepare_offscreen, write_mp4
from morphwalk.errors import MorphwalkError, require_extra

from .derive import SOLE_SITES, Robot
from .ik import WholeBodyIK


def _heading(left_yaw: float, right_yaw: float) -> float:
    return math.atan2(math.sin(left_yaw) + math.sin(right_yaw), math.cos(left_yaw) + math.cos(right_yaw))


def robot_body_trajectory(robot: Robot, result: Any, *, fps: float = 30.0, speedup: float = 1.0
                          ) -> tuple[np.ndarray, np.ndarray, float]:
    """Whole-body configurations of a point-mass run at the video rate.

    Returns:
        ``(qpos, sample_index, max_com_residual_m)``: configurations (M, nq), the run's sample of
        each frame, and the largest COM residual of the IK in [m].
    """
    index = _frame_indices(np.asarray(result.time_s), fps, speedup)
    ik = WholeBodyIK(robot.mj_model, robot.file.torso, SOLE_SITES, robot.stance_qpos)
    out = []
    worst = 0.0
    for n, i in enumerate(index):
        lx, ly, lyaw = (float(v) for v in result.left_foot_pose_in_world[i])     # logged as (x, y, yaw)
        rx, ry, ryaw = (float(v) for v in result.right_foot_pose_in_world[i])
        left = (lx, ly, float(result.left_foot_height_m[i]), lyaw)                # the IK wants (x, y, z, yaw)
        right = (rx, ry, float(result.right_foot_height_m[i]), ryaw)
        com = result.com_position_in_world[i]
        ik.set_targets((float(com[0]), float(com[1]), robot.com_height_m), (left, right), _heading(left[3], right[3]))
        q = ik.converge(dt=0.05, max_iterations=200 if n == 0 else 30, tolerance_m=1e-6)
        worst = max(worst, ik.com_residual_m)
        out.append(q.copy())
    return np.array(out), index, worst


def render_robot_video(robot: Robot, result: Any, path: str | os.PathLike[str], *, speedup: float = 1.0,
                       fps: int = 30, width: int = 640, height: int = 480, camera_distance_m: float | None = None,
                       camera_azimuth_deg: float = 135.0, camera_elevation_deg: float = -18.0) -> Path:
    """Render a robot's run to an MP4.

    Args:
        robot: The robot (its model is rendered, meshes included).
        result: A :class:`~morphwalk.body.physics.PhysicsResult` of this robot (recorded states) or a
            point-mass :class:`~morphwalk.results.SimulationResult` (through :func:`robot_body_trajectory`).
        path: The ``.mp4`` to write.
        speedup: Simulated seconds per video second.
        fps: Frames per second.
        width: Frame width in [pixel].
        height: Frame height in [pixel].
        camera_distance_m: Camera distance in [m]; None: 4.5 times the COM height.
        camera_azimuth_deg: Camera azimuth in [deg].
        camera_elevation_deg: Camera elevation in [deg].

    Returns:
        The path of the video.
    """
    mujoco = require_extra("mujoco", "mujoco")
    if isinstance(result, PhysicsResult):
        if result.video_qpos.shape[0] == 0:
            raise MorphwalkError("this PhysicsResult has no video samples (video_fps was 0)")
        keep = _frame_indices(result.video_time_s, fps, speedup)
        qpos = result.video_qpos[keep]
        log_index = np.clip(np.searchsorted(result.time_s, result.video_time_s[keep]), 0, max(result.n - 1, 0))
        com = result.com_measured_in_world[log_index, :2]
        zmp = result.zmp_measured_in_world[log_index]
        label = f"{robot.name} physics"
    else:
        qpos, log_index, _ = robot_body_trajectory(robot, result, fps=fps, speedup=speedup)
        com = result.com_position_in_world[log_index]
        zmp = result.zmp_in_world[log_index]
        label = f"{robot.name} kinematic"
    times = np.asarray(result.time_s)[log_index] if len(log_index) else np.zeros(0)
    prints = sorted(result.footprints, key=lambda f: f.time_s)
    sole_l, sole_w = robot.sole_length_m, robot.sole_width_m
    m = robot.mj_model
    prepare_offscreen(m, width, height)
    data = mujoco.MjData(m)
    context = _gl_context(gl_backend(), width, height)
    context.make_current()
    frames = []
    try:
        render_context = mujoco.MjrContext(m, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, render_context)
        scene = mujoco.MjvScene(m, maxgeom=2000)
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        camera.distance = 4.5 * robot.com_height_m if camera_distance_m is None else camera_distance_m
        camera.azimuth, camera.elevation = camera_azimuth_deg, camera_elevation_deg
        option = mujoco.MjvOption()
        viewport = mujoco.MjrRect(0, 0, width, height)
        pixels = np.zeros((height, width, 3), dtype=np.uint8)
        post = 0.15 * robot.com_height_m
        for k, frame_qpos in enumerate(qpos):
            data.qpos[:] = frame_qpos
            mujoco.mj_kinematics(m, data)
            camera.lookat[:] = (float(com[k][0]), float(com[k][1]), 0.9 * robot.com_height_m)
            mujoco.mjv_updateScene(m, data, option, None, camera, mujoco.mjtCatBit.mjCAT_ALL, scene)
            t = float(times[k]) if times.size else 0.0
            for f in [f for f in prints if f.time_s <= t + 1e-9][-24:]:
                c, s = math.cos(f.yaw), math.sin(f.yaw)
                rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
                rgba = (0.2, 0.65, 0.3, 0.45) if f.side == "left" else (0.55, 0.3, 0.7, 0.45)
                _add_geom(scene, mujoco, mujoco.mjtGeom.mjGEOM_BOX, (sole_l / 2, sole_w / 2, 0.0005),
                          (f.x, f.y, 0.0006), rgba, rotation)
            _add_geom(scene, mujoco, mujoco.mjtGeom.mjGEOM_CYLINDER, (0.02 * post / 0.1, post, 0.0),
                      (float(com[k][0]), float(com[k][1]), post), (0.1, 0.35, 0.95, 1.0))
            if np.all(np.isfinite(zmp[k])):
                _add_geom(scene, mujoco, mujoco.mjtGeom.mjGEOM_CYLINDER, (0.015 * post / 0.1, 1.5 * post, 0.0),
                          (float(zmp[k][0]), float(zmp[k][1]), 1.5 * post), (0.95, 0.1, 0.1, 1.0))
            mujoco.mjr_render(viewport, scene, render_context)
            mujoco.mjr_overlay(mujoco.mjtFont.mjFONT_NORMAL, mujoco.mjtGridPos.mjGRID_TOPLEFT, viewport,
                               f"{label}  t = {t:5.2f} s", "", render_context)
            mujoco.mjr_readPixels(pixels, None, viewport, render_context)
            frames.append(np.flipud(pixels).copy())
        render_context.free()
    finally:
        context.free()
    return write_mp4(frames, path, fps=fps)

"""Checks of a finished run against the controller's invariants (used by tests and robustness suites).

- the applied ZMP never leaves the support region (3);
- the soles never overlap;
- a landing foot never lands in the band between the tracks (docs/spec-notes.md §4.2).
"""

from __future__ import annotations

import math

import numpy as np

from morphwalk.geometry.arc import arc_angle_and_offset
from morphwalk.geometry.frames import world_to_moving
from morphwalk.results import SimulationResult
from morphwalk.support import convex_hull, nearest_point, polygons_overlap, sole_corners


def _soles(result: SimulationResult, i: int) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
    r = result.parameters.robot
    lx, ly, lyaw = result.left_foot_pose_in_world[i]
    rx, ry, ryaw = result.right_foot_pose_in_world[i]
    return (sole_corners(lx, ly, lyaw, r.sole_length_m, r.sole_width_m),
            sole_corners(rx, ry, ryaw, r.sole_length_m, r.sole_width_m))


def zmp_distance_outside_support(result: SimulationResult) -> np.ndarray:
    """Per sample, how far the applied ZMP lies outside the hull of the soles in contact [m]."""
    out = np.zeros(result.n)
    cache: dict[tuple[float, ...], list[tuple[float, float]]] = {}
    for i in range(result.n):
        left, right = _soles(result, i)
        pts = (left if result.left_contact[i] else []) + (right if result.right_contact[i] else [])
        key = tuple(v for p in pts for v in p)
        poly = cache.get(key)
        if poly is None:
            poly = convex_hull(pts)
            cache = {key: poly}
        zx, zy = result.zmp_in_world[i]
        out[i] = nearest_point(poly, zx, zy)[2]
    return out


def feet_overlap_samples(result: SimulationResult, stride: int = 1) -> list[int]:
    """Samples at which the two soles overlap (checked every ``stride`` samples)."""
    bad = []
    for i in range(0, result.n, stride):
        left, right = _soles(result, i)
        if polygons_overlap(left, right):
            bad.append(i)
    return bad


def landing_offsets_from_path(result: SimulationResult) -> list[tuple[float, str, float]]:
    """For every touch-down: ``(time_s, side, offset)``, the landing foot's offset from the path toward
    its own side [m] (>= l/2 means outside the forbidden band). Valid for first-person runs and given
    paths (the referential point is abreast of the COM)."""
    out = []
    times = result.time_s
    for e in result.events:
        if e.kind != "touch-down":
            continue
        i = int(np.searchsorted(times, e.time_s - 1e-12))
        if i >= result.n:
            continue
        cx, cy = result.com_position_in_world[i]
        _, _, heading = result.reference_pose_in_world[i]
        _delta_u, delta_w = result.state_in_moving_frame[i, :2]
        kappa = float(result.reference_curvature_1_m[i])
        u, w = world_to_moving(e.data["x"], e.data["y"], cx, cy, heading)
        _, dw_p = arc_angle_and_offset(u, w, float(delta_w), kappa)
        sign = -1.0 if e.foot == "left" else 1.0
        out.append((e.time_s, e.foot or "", sign * dw_p))
    return out


def yaw_difference_between_feet(result: SimulationResult) -> float:
    """Final yaw difference between the feet [rad] (wrapped)."""
    a = result.left_foot_pose_in_world[-1, 2] - result.right_foot_pose_in_world[-1, 2]
    return math.atan2(math.sin(a), math.cos(a))

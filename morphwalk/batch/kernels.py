"""Array versions of the core's plain-float geometry (support region, frames, arcs, reach).

Each function mirrors a scalar function of the core operation by operation, over arrays whose
leading axis is the robot, so that a batch of robots computes what the single-robot simulator
computes (up to the last-ulp differences of numpy's transcendental functions):

- :func:`sole_corners` ← ``support.sole_corners``; :func:`convex_hull` ← ``support.convex_hull``
  (Andrew's monotone chain over ≤ 8 points, vectorised with masks);
- :func:`contains`, :func:`nearest_point` ← ``support.contains``, ``support.nearest_point``;
- :func:`polygons_overlap` ← ``support.polygons_overlap`` (separating axes of two rectangles);
- :func:`moving_frame_state` ← ``geometry.frames.moving_frame_state``;
- :func:`advance_on_arc` ← ``paths.arcs.advance_on_arc``;
- :func:`limit_to_reach` ← ``feet.reach.limit_to_reach``.

Polygons are padded arrays ``(R, 8, 2)`` of corners [m] in ΣW with a vertex count ``(R,)``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from morphwalk.feet.reach import SOLE_CLEARANCE_M

Array = np.ndarray

#: Largest number of hull vertices (two rectangular soles).
MAX_VERTICES = 8


def wrap_angle(angle: Array) -> Array:
    """Angle wrapped to (−π, π] [rad], as ``feet.reach.wrap_angle``."""
    return np.arctan2(np.sin(angle), np.cos(angle))


def sole_corners(x: Array, y: Array, yaw: Array, length: Array | float, width: Array | float) -> Array:
    """Corners ``(R, 4, 2)`` [m] of soles centred at ``(x, y)`` with heading ``yaw``, counter-clockwise."""
    c, s = np.cos(yaw), np.sin(yaw)
    hl, hw = 0.5 * length, 0.5 * width
    out = np.empty((*np.shape(x), 4, 2))
    out[..., 0, 0] = x + c * hl - s * -hw
    out[..., 0, 1] = y + s * hl + c * -hw
    out[..., 1, 0] = x + c * hl - s * hw
    out[..., 1, 1] = y + s * hl + c * hw
    out[..., 2, 0] = x - c * hl - s * hw
    out[..., 2, 1] = y - s * hl + c * hw
    out[..., 3, 0] = x - c * hl - s * -hw
    out[..., 3, 1] = y - s * hl + c * -hw
    return out


def _cross(o: Array, a: Array, b: Array) -> Array:
    return (a[:, 0] - o[:, 0]) * (b[:, 1] - o[:, 1]) - (a[:, 1] - o[:, 1]) * (b[:, 0] - o[:, 0])


def _chain(pts: Array, count: Array, order: Array) -> tuple[Array, Array]:
    """One half of the monotone chain: visit ``pts[:, order[:, j]]`` and keep left turns."""
    r = pts.shape[0]
    rows = np.arange(r)
    stack = np.zeros((r, MAX_VERTICES, 2))
    size = np.zeros(r, dtype=np.int64)
    for j in range(pts.shape[1]):
        active = j < count
        p = pts[rows, order[:, j]]
        while True:
            can = active & (size >= 2)
            if not can.any():
                break
            i1 = np.where(can, size - 1, 0)
            i2 = np.where(can, size - 2, 0)
            pop = can & (_cross(stack[rows, i2], stack[rows, i1], p) <= 0.0)
            if not pop.any():
                break
            size = size - pop
        idx = np.where(active, size, 0)
        sel = rows[active]
        stack[sel, idx[active]] = p[active]
        size = size + active
    return stack, size


def convex_hull(points: Array, valid: Array) -> tuple[Array, Array]:
    """Convex hull of up to 8 points per robot, as ``support.convex_hull`` (CCW, collinear dropped).

    Args:
        points: ``(R, M, 2)`` candidate points [m], ``M <= 8``.
        valid: ``(R, M)`` which points take part.

    Returns:
        ``(polygon, count)``: ``(R, 8, 2)`` vertices [m] (padded) and ``(R,)`` vertex counts.
    """
    r, m, _ = points.shape
    rows = np.arange(r)[:, None]
    x = np.where(valid, points[..., 0], np.inf)
    y = np.where(valid, points[..., 1], np.inf)
    order = np.lexsort((y, x), axis=1)                     # sorted(...) by (x, y); invalid last
    xs, ys = x[rows, order], y[rows, order]
    keep = np.isfinite(xs)
    keep[:, 1:] &= ~((xs[:, 1:] == xs[:, :-1]) & (ys[:, 1:] == ys[:, :-1]))   # set(): drop repeats
    order2 = np.argsort(~keep, axis=1, kind="stable")
    pts = np.stack([xs[rows, order2], ys[rows, order2]], axis=-1)
    count = keep.sum(axis=1)
    pts[np.arange(m)[None, :] >= count[:, None]] = 0.0     # padding: finite, never visited
    forward = np.broadcast_to(np.arange(m), (r, m))
    lower, n_lower = _chain(pts, count, forward)
    backward = np.clip(count[:, None] - 1 - np.arange(m), 0, m - 1)
    upper, n_upper = _chain(pts, count, backward)
    poly = np.zeros((r, MAX_VERTICES, 2))
    n_out = np.zeros(r, dtype=np.int64)
    small = count <= 2
    poly[small, :m] = pts[small]
    n_out[small] = count[small]
    big = ~small
    nl = n_lower - 1
    nu = n_upper - 1
    for k in range(MAX_VERTICES):
        from_lower = big & (k < nl)
        poly[from_lower, k] = lower[from_lower, k]
        j = k - nl
        from_upper = big & (k >= nl) & (j < nu)
        jj = np.clip(j, 0, MAX_VERTICES - 1)
        poly[from_upper, k] = upper[np.nonzero(from_upper)[0], jj[from_upper]]
    n_out[big] = nl[big] + nu[big]
    return poly, n_out


class Edges(NamedTuple):
    """Edges of padded polygons, precomputed once per polygon: each ``(R, M)``.

    Edge ``i`` runs from vertex ``i`` to vertex ``(i + 1) % count`` (as the loops of ``support``).
    """

    ax: Array          # start x [m]
    ay: Array          # start y [m]
    ex: Array          # edge vector x [m]
    ey: Array          # edge vector y [m]
    e2: Array          # squared length [m²]
    length: Array      # length [m] (hypot)
    valid: Array       # edge exists (i < count)


def polygon_edges(poly: Array, count: Array) -> Edges:
    """The :class:`Edges` of ``(R, M, 2)`` polygons with ``(R,)`` vertex counts."""
    r, m, _ = poly.shape
    i = np.arange(m)
    nxt = (i[None, :] + 1) % np.maximum(count, 1)[:, None]
    rows = np.arange(r)[:, None]
    ax, ay = poly[..., 0], poly[..., 1]
    ex, ey = poly[rows, nxt, 0] - ax, poly[rows, nxt, 1] - ay
    return Edges(ax, ay, ex, ey, ex * ex + ey * ey, np.hypot(ex, ey), i[None, :] < count[:, None])


def contains_edges(edges: Edges, x: Array, y: Array, tolerance: float = 1e-12) -> Array:
    """Whether ``(x, y)`` lies in each convex CCW polygon (on an edge is inside), as ``support.contains``."""
    xc, yc = x[:, None], y[:, None]
    out = edges.ex * (yc - edges.ay) - edges.ey * (xc - edges.ax) < -tolerance * edges.length
    return ~np.any(out & edges.valid, axis=1)


def nearest_point_edges(edges: Edges, x: Array, y: Array) -> tuple[Array, Array, Array]:
    """Nearest point of each polygon to ``(x, y)`` and the distance [m] (0 inside), as ``support.nearest_point``.

    The first edge with the least distance wins, as in the scalar loop.
    """
    inside = contains_edges(edges, x, y) | ~edges.valid[:, 0]      # no polygon: no constraint
    xc, yc = x[:, None], y[:, None]
    ex, ey, e2 = edges.ex, edges.ey, edges.e2
    t = np.where(e2 == 0.0, 0.0, ((xc - edges.ax) * ex + (yc - edges.ay) * ey) / np.where(e2 == 0.0, 1.0, e2))
    t = np.where(t < 0.0, 0.0, np.where(t > 1.0, 1.0, t))
    px, py = edges.ax + t * ex, edges.ay + t * ey
    d2 = np.where(edges.valid, (xc - px) ** 2 + (yc - py) ** 2, np.inf)
    k = np.argmin(d2, axis=1)
    rows = np.arange(k.shape[0])
    bx, by, bd2 = px[rows, k], py[rows, k], d2[rows, k]
    return np.where(inside, x, bx), np.where(inside, y, by), np.where(inside, 0.0, np.sqrt(np.where(inside, 0.0, bd2)))


def contains(poly: Array, count: Array, x: Array, y: Array, tolerance: float = 1e-12) -> Array:
    """:func:`contains_edges` for polygons given by their vertices."""
    return contains_edges(polygon_edges(poly, count), x, y, tolerance)


def nearest_point(poly: Array, count: Array, x: Array, y: Array) -> tuple[Array, Array, Array]:
    """:func:`nearest_point_edges` for polygons given by their vertices."""
    return nearest_point_edges(polygon_edges(poly, count), x, y)


def polygons_overlap(a: Array, b: Array, clearance: float = 0.0) -> Array:
    """Separating-axis test of convex CCW polygons ``(R, M, 2)``, as ``support.polygons_overlap``."""
    p0 = np.concatenate([a, b], axis=1)
    p1 = np.concatenate([np.roll(a, -1, axis=1), np.roll(b, -1, axis=1)], axis=1)
    nx, ny = p0[..., 1] - p1[..., 1], p1[..., 0] - p0[..., 0]     # outward normals of the CCW edges
    norm = np.hypot(nx, ny)
    ok = norm != 0.0
    safe = np.where(ok, norm, 1.0)
    nx, ny = (nx / safe)[..., None], (ny / safe)[..., None]
    pa = nx * a[:, None, :, 0] + ny * a[:, None, :, 1]
    pb = nx * b[:, None, :, 0] + ny * b[:, None, :, 1]
    sep = (_last_max(pa) + clearance <= _last_min(pb)) | (_last_max(pb) + clearance <= _last_min(pa))
    return ~np.any(ok & sep, axis=1)


def _last_max(v: Array) -> Array:
    """Max over the last (short) axis, faster than ``v.max(axis=-1)`` for 4 columns."""
    out = v[..., 0]
    for j in range(1, v.shape[-1]):
        out = np.maximum(out, v[..., j])
    return out


def _last_min(v: Array) -> Array:
    out = v[..., 0]
    for j in range(1, v.shape[-1]):
        out = np.minimum(out, v[..., j])
    return out


def moving_frame_state(com_x: Array, com_y: Array, com_vx: Array, com_vy: Array, ref_x: Array, ref_y: Array,
                       ref_heading: Array, kappa: Array) -> tuple[Array, ...]:
    """``(delta_u, delta_w, v_u, v_w, frame_heading, radius_ratio)``, as ``geometry.frames.moving_frame_state``.

    Robots whose ratio ``1 + κΔw`` is singular get finite placeholders; test ``radius_ratio`` against
    ``geometry.frames.MIN_RADIUS_RATIO`` to find them.
    """
    c, s = np.cos(ref_heading), np.sin(ref_heading)
    dx, dy = com_x - ref_x, com_y - ref_y
    a = c * dx + s * dy
    b = -s * dx + c * dy
    ka, one_minus_kb = kappa * a, 1.0 - kappa * b
    ratio = np.sqrt(ka * ka + one_minus_kb * one_minus_kb)
    delta_w = (kappa * (a * a + b * b) - 2.0 * b) / (ratio + 1.0)
    phi = np.arctan2(ka, one_minus_kb)
    zero = kappa == 0.0
    delta_u = -np.where(zero, a, phi / np.where(zero, 1.0, kappa))
    heading = ref_heading + phi
    ch, sh = np.cos(heading), np.sin(heading)
    v_u = ch * com_vx + sh * com_vy
    v_w = -sh * com_vx + ch * com_vy
    return delta_u, delta_w, v_u, v_w, heading, ratio


def moving_to_world(u: Array, w: Array, com_x: Array, com_y: Array, frame_heading: Array) -> tuple[Array, Array]:
    """A point of ΣM in ΣW [m], as ``geometry.frames.moving_to_world``."""
    c, s = np.cos(frame_heading), np.sin(frame_heading)
    return com_x + c * u - s * w, com_y + s * u + c * w


def world_to_moving(x: Array, y: Array, com_x: Array, com_y: Array, frame_heading: Array) -> tuple[Array, Array]:
    """A point of ΣW in ΣM [m], as ``geometry.frames.world_to_moving``."""
    c, s = np.cos(frame_heading), np.sin(frame_heading)
    dx, dy = x - com_x, y - com_y
    return c * dx + s * dy, -s * dx + c * dy


def sinc(x: Array) -> Array:
    """``sin(x)/x`` with its series near 0, as ``paths.arcs.sinc``."""
    x2 = x * x
    small = np.abs(x) < 1e-4
    return np.where(small, 1.0 - x2 / 6.0 + x2 * x2 / 120.0, np.sin(x) / np.where(small, 1.0, x))


def advance_on_arc(x: Array, y: Array, heading: Array, kappa: Array, ds: Array) -> tuple[Array, Array, Array]:
    """Pose after ``ds`` [m] along the arc of curvature ``kappa`` [1/m], as ``paths.arcs.advance_on_arc``."""
    half = 0.5 * kappa * ds
    chord = ds * sinc(half)
    mid = heading + half
    return x + chord * np.cos(mid), y + chord * np.sin(mid), heading + 2.0 * half


def limit_to_reach(left_kicks: Array, target_x: Array, target_y: Array, target_yaw: Array, support_x: Array,
                   support_y: Array, support_yaw: Array, robot: dict[str, Array | float]) -> tuple[Array, Array, Array]:
    """Landing pose clipped to the support foot's reach box and clear of its sole, as ``feet.reach.limit_to_reach``.

    Args:
        left_kicks: ``(R,)`` True where the left foot kicks.
        target_x, target_y, target_yaw: Wanted landing pose in ΣW [m, m, rad].
        support_x, support_y, support_yaw: Support foot pose in ΣW.
        robot: Robot parameters by field name (float, or per-robot arrays).

    Returns:
        The landing pose ``(x, y, yaw)`` in ΣW.
    """
    c, s = np.cos(support_yaw), np.sin(support_yaw)
    dx, dy = target_x - support_x, target_y - support_y
    forward = c * dx + s * dy
    lateral = -s * dx + c * dy
    side = np.where(left_kicks, 1.0, -1.0)
    forward = np.minimum(np.maximum(forward, -robot["max_step_backward_m"]), robot["max_step_forward_m"])
    width = np.minimum(np.maximum(side * lateral, robot["min_step_width_m"]), robot["max_step_width_m"])
    dyaw = wrap_angle(target_yaw - support_yaw)
    dyaw = np.minimum(np.maximum(dyaw, -robot["max_step_yaw_rad"]), robot["max_step_yaw_rad"])
    yaw = support_yaw + dyaw
    length, sole_width = robot["sole_length_m"], robot["sole_width_m"]
    support = sole_corners(support_x, support_y, support_yaw, length, sole_width)
    x = np.empty_like(forward)
    y = np.empty_like(forward)
    active = np.arange(forward.shape[0])
    for _ in range(64):
        cs, ss = c[active], s[active]
        xa = support_x[active] + cs * forward[active] - ss * side[active] * width[active]
        ya = support_y[active] + ss * forward[active] + cs * side[active] * width[active]
        x[active], y[active] = xa, ya
        sub = {k: (v[active] if isinstance(v, np.ndarray) else v) for k, v in (("l", length), ("w", sole_width))}
        sole = sole_corners(xa, ya, yaw[active], sub["l"], sub["w"])
        ov = polygons_overlap(sole, support[active], SOLE_CLEARANCE_M)
        if not ov.any():
            break
        active = active[ov]
        width[active] += 0.002
    return x, y, yaw

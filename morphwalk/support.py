"""The support region S (3): the convex hull of the soles in contact, and the ZMP clamp onto it.

Soles are rectangles (length along the foot's heading, width across). Polygons are lists of
``(x, y)`` tuples in counter-clockwise order. Each rule is written once, as a compiled function over
coordinate arrays (``*_xy``) that the engine's kernel calls; the list functions of this module are
thin views of them for Python callers.
"""

from __future__ import annotations

import math

import numpy as np

from morphwalk.engine.jit import njit

Point = tuple[float, float]
Polygon = list[Point]


@njit
def _corner(x: float, y: float, c: float, s: float, length: float, width: float, k: int) -> tuple[float, float]:
    hl = 0.5 * length if k < 2 else -0.5 * length
    hw = -0.5 * width if (k == 0 or k == 3) else 0.5 * width
    return x + c * hl - s * hw, y + s * hl + c * hw


@njit
def sole_corner(x: float, y: float, yaw: float, length: float, width: float, k: int) -> tuple[float, float]:
    """Corner ``k`` (0 front right, 1 front left, 2 rear left, 3 rear right) of a sole [m]."""
    return _corner(x, y, math.cos(yaw), math.sin(yaw), length, width, k)


@njit
def sole_xy(x: float, y: float, yaw: float, length: float,
            width: float) -> tuple[tuple[float, float, float, float], tuple[float, float, float, float]]:
    """The four corners of a sole as ``(xs, ys)`` tuples (see :func:`sole_corner`)."""
    return sole_xy_cs(x, y, math.cos(yaw), math.sin(yaw), length, width)


@njit
def sole_xy_cs(x: float, y: float, c: float, s: float, length: float,
               width: float) -> tuple[tuple[float, float, float, float], tuple[float, float, float, float]]:
    """:func:`sole_xy` from the cosine ``c`` and sine ``s`` of the sole's yaw."""
    x0, y0 = _corner(x, y, c, s, length, width, 0)
    x1, y1 = _corner(x, y, c, s, length, width, 1)
    x2, y2 = _corner(x, y, c, s, length, width, 2)
    x3, y3 = _corner(x, y, c, s, length, width, 3)
    return (x0, x1, x2, x3), (y0, y1, y2, y3)


def sole_corners(x: float, y: float, yaw: float, length: float, width: float) -> Polygon:
    """Corners of a sole centred at ``(x, y)`` [m] with heading ``yaw`` [rad], counter-clockwise."""
    xs, ys = sole_xy(x, y, yaw, length, width)
    return [(float(xs[k]), float(ys[k])) for k in range(4)]


@njit
def convex_hull_xy(xs: np.ndarray, ys: np.ndarray, n: int, out_x: np.ndarray, out_y: np.ndarray) -> int:
    """Convex hull (Andrew's monotone chain) of the first ``n`` points, counter-clockwise, collinear
    points dropped, into ``out_x, out_y`` (room for ``2n``); returns the vertex count.

    ``xs, ys`` are sorted in place (lexicographically) and exact duplicates removed first.
    """
    for i in range(1, n):                       # insertion sort by (x, y): at most 8 points
        kx, ky = xs[i], ys[i]
        j = i - 1
        while j >= 0 and (xs[j] > kx or (xs[j] == kx and ys[j] > ky)):
            xs[j + 1], ys[j + 1] = xs[j], ys[j]
            j -= 1
        xs[j + 1], ys[j + 1] = kx, ky
    m = 0
    for i in range(n):                          # drop exact duplicates (a set of points)
        if m > 0 and xs[i] == xs[m - 1] and ys[i] == ys[m - 1]:
            continue
        xs[m], ys[m] = xs[i], ys[i]
        m += 1
    if m <= 2:
        for i in range(m):
            out_x[i], out_y[i] = xs[i], ys[i]
        return m
    h = 0
    for i in range(m):                          # lower chain
        while h >= 2 and _cross(out_x[h - 2], out_y[h - 2], out_x[h - 1], out_y[h - 1], xs[i], ys[i]) <= 0.0:
            h -= 1
        out_x[h], out_y[h] = xs[i], ys[i]
        h += 1
    start = h - 1                               # the upper chain starts at the last lower point
    out_x[start], out_y[start] = xs[m - 1], ys[m - 1]
    h = start + 1
    for i in range(m - 2, -1, -1):              # upper chain
        while h - start >= 2 and _cross(out_x[h - 2], out_y[h - 2], out_x[h - 1], out_y[h - 1], xs[i], ys[i]) <= 0.0:
            h -= 1
        out_x[h], out_y[h] = xs[i], ys[i]
        h += 1
    return h - 1                                # the last point repeats the first


@njit
def _cross(ox: float, oy: float, ax: float, ay: float, bx: float, by: float) -> float:
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


def convex_hull(points: list[Point]) -> Polygon:
    """Convex hull (Andrew's monotone chain), counter-clockwise, collinear points dropped."""
    n = len(points)
    xs = np.array([p[0] for p in points], dtype=float)
    ys = np.array([p[1] for p in points], dtype=float)
    out_x, out_y = np.empty(2 * n + 1), np.empty(2 * n + 1)
    m = convex_hull_xy(xs, ys, n, out_x, out_y)
    return [(float(out_x[i]), float(out_y[i])) for i in range(m)]


@njit
def edge_lengths_xy(px: np.ndarray, py: np.ndarray, n: int, out: np.ndarray) -> None:
    """Length of each edge ``i → i+1`` of a polygon of ``n`` vertices into ``out`` [m] (the root of the
    sum of squares: the lengths scale the tolerance of :func:`contains_known_xy`, and the edges of a
    support region are neither tiny nor huge, so no ``hypot``)."""
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        ex, ey = px[j] - px[i], py[j] - py[i]
        out[i] = math.sqrt(ex * ex + ey * ey)


@njit
def _outside_edge(px: np.ndarray, py: np.ndarray, n: int, i: int, x: float, y: float, tolerance: float,
                  length: float) -> bool:
    """Whether ``(x, y)`` is right of edge ``i`` (of ``length``) by more than ``tolerance``."""
    j = i + 1 if i + 1 < n else 0
    ax, ay = px[i], py[i]
    ex, ey = px[j] - ax, py[j] - ay
    return ex * (y - ay) - ey * (x - ax) < -tolerance * length


@njit
def contains_xy(px: np.ndarray, py: np.ndarray, n: int, x: float, y: float, tolerance: float) -> bool:
    """True if ``(x, y)`` lies in the convex CCW polygon of ``n`` vertices (on an edge is inside,
    within ``tolerance`` [m])."""
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        ax, ay = px[i], py[i]
        ex, ey = px[j] - ax, py[j] - ay
        cross = ex * (y - ay) - ey * (x - ax)       # > 0 left of the edge (inside)
        if tolerance >= 0.0:                        # the edge's length only in the band where it decides:
            if cross >= 0.0:                        # inside this edge whatever it is
                continue
            if cross < -tolerance * (abs(ex) + abs(ey)):   # outside even for |ex| + |ey| >= the length
                return False
        if cross < -tolerance * math.hypot(ex, ey):
            return False
    return True


@njit
def contains_known_xy(px: np.ndarray, py: np.ndarray, lengths: np.ndarray, n: int, x: float, y: float,
                      tolerance: float) -> bool:
    """:func:`contains_xy` with the edge lengths known (:func:`edge_lengths_xy`)."""
    for i in range(n):  # noqa: SIM110  (a loop: the compiled code takes no generators)
        if _outside_edge(px, py, n, i, x, y, tolerance, lengths[i]):
            return False
    return True


@njit
def nearest_point_xy(px: np.ndarray, py: np.ndarray, n: int, x: float, y: float) -> tuple[float, float, float]:
    """Nearest point of the convex CCW polygon of ``n`` vertices to ``(x, y)`` and the distance [m]
    (0 inside; an empty polygon leaves the point where it is)."""
    if contains_xy(px, py, n, x, y, 1e-12):
        return x, y, 0.0
    return _nearest_on_edges(px, py, n, x, y)


@njit
def nearest_point_known_xy(px: np.ndarray, py: np.ndarray, lengths: np.ndarray, n: int, x: float,
                           y: float) -> tuple[float, float, float]:
    """:func:`nearest_point_xy` with the edge lengths known (:func:`edge_lengths_xy`)."""
    if contains_known_xy(px, py, lengths, n, x, y, 1e-12):
        return x, y, 0.0
    return _nearest_on_edges(px, py, n, x, y)


@njit
def _nearest_on_edges(px: np.ndarray, py: np.ndarray, n: int, x: float, y: float) -> tuple[float, float, float]:
    best_x, best_y, best_d2 = x, y, math.inf
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        ax, ay = px[i], py[i]
        ex, ey = px[j] - ax, py[j] - ay
        e2 = ex * ex + ey * ey
        t = 0.0 if e2 == 0.0 else ((x - ax) * ex + (y - ay) * ey) / e2
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        qx, qy = ax + t * ex, ay + t * ey
        d2 = (x - qx) ** 2 + (y - qy) ** 2
        if d2 < best_d2:
            best_x, best_y, best_d2 = qx, qy, d2
    return best_x, best_y, math.sqrt(best_d2)


@njit
def nearest_on_sole(x: float, y: float, cx: float, cy: float, c: float, s: float, length: float,
                    width: float) -> tuple[float, float, float]:
    """Nearest point of a sole (a rectangle centred at ``(cx, cy)`` [m], its heading's cosine ``c`` and
    sine ``s``) to ``(x, y)`` and the distance [m]: :func:`nearest_point_xy` of its corners in closed
    form (in the sole's frame, the point clamped to the half length and half width; a point inside is
    returned as it is, distance 0). Equal to :func:`nearest_point_xy` to rounding."""
    dx, dy = x - cx, y - cy
    a, b = c * dx + s * dy, -s * dx + c * dy       # along and across the sole
    hl, hw = 0.5 * length, 0.5 * width
    if -hl <= a <= hl and -hw <= b <= hw:
        return x, y, 0.0
    ca = -hl if a < -hl else (hl if a > hl else a)
    cb = -hw if b < -hw else (hw if b > hw else b)
    return cx + c * ca - s * cb, cy + s * ca + c * cb, math.sqrt((a - ca) ** 2 + (b - cb) ** 2)


@njit
def sole_distance(x: float, y: float, cx: float, cy: float, c: float, s: float, length: float,
                  width: float) -> float:
    """Distance [m] from ``(x, y)`` to a sole (0 inside): :func:`nearest_on_sole`'s, without the point."""
    dx, dy = x - cx, y - cy
    a = abs(c * dx + s * dy) - 0.5 * length
    b = abs(-s * dx + c * dy) - 0.5 * width
    a = a if a > 0.0 else 0.0
    b = b if b > 0.0 else 0.0
    return math.sqrt(a * a + b * b)


@njit
def in_gap(left_x: float, left_y: float, left_cos: float, left_sin: float, right_x: float, right_y: float,
           right_cos: float, right_sin: float, length: float, width: float, x: float, y: float) -> bool:
    """Whether ``(x, y)`` lies strictly inside the quadrilateral of the two soles' inner edges (the left
    sole's right edge and the right sole's left edge; centres [m], yaws by cosine and sine): the gap
    between the feet, a part of the hull of the two soles. A sufficient test of the point being in that
    hull, without building it: a point strictly left of every edge of a closed polygon of hull points
    (front of the right sole's inner edge → front of the left's → rear of the left's → rear of the
    right's) is inside the hull, whatever the polygon's shape (its winding number about the point is
    positive); for feet side by side, heading alike, the polygon is the gap itself."""
    ax, ay = _corner(right_x, right_y, right_cos, right_sin, length, width, 1)    # right sole, front left
    bx, by = _corner(left_x, left_y, left_cos, left_sin, length, width, 0)        # left sole, front right
    cx, cy = _corner(left_x, left_y, left_cos, left_sin, length, width, 3)        # left sole, rear right
    dx, dy = _corner(right_x, right_y, right_cos, right_sin, length, width, 2)    # right sole, rear left
    return (_cross(ax, ay, bx, by, x, y) > 0.0 and _cross(bx, by, cx, cy, x, y) > 0.0
            and _cross(cx, cy, dx, dy, x, y) > 0.0 and _cross(dx, dy, ax, ay, x, y) > 0.0)


def _arrays(polygon: Polygon) -> tuple[np.ndarray, np.ndarray]:
    return (np.array([p[0] for p in polygon], dtype=float), np.array([p[1] for p in polygon], dtype=float))


def contains(polygon: Polygon, x: float, y: float, tolerance: float = 1e-12) -> bool:
    """True if ``(x, y)`` lies in the convex CCW polygon (points on an edge count as inside)."""
    px, py = _arrays(polygon)
    return bool(contains_xy(px, py, len(polygon), float(x), float(y), float(tolerance)))


def nearest_point(polygon: Polygon, x: float, y: float) -> tuple[float, float, float]:
    """Nearest point of the convex CCW polygon to ``(x, y)`` and the distance to it [m] (0 inside)."""
    px, py = _arrays(polygon)
    nx, ny, d = nearest_point_xy(px, py, len(polygon), float(x), float(y))
    return float(nx), float(ny), float(d)


@njit
def _separated_along(nx: float, ny: float, ax: np.ndarray, ay: np.ndarray, na: int, bx: np.ndarray,
                     by: np.ndarray, nb: int, clearance: float) -> bool:
    lo_a, hi_a, lo_b, hi_b = math.inf, -math.inf, math.inf, -math.inf
    for k in range(na):
        v = nx * ax[k] + ny * ay[k]
        lo_a, hi_a = min(lo_a, v), max(hi_a, v)
    for k in range(nb):
        v = nx * bx[k] + ny * by[k]
        lo_b, hi_b = min(lo_b, v), max(hi_b, v)
    return hi_a + clearance <= lo_b or hi_b + clearance <= lo_a


@njit
def polygons_overlap_xy(ax: np.ndarray, ay: np.ndarray, na: int, bx: np.ndarray, by: np.ndarray, nb: int,
                        clearance: float) -> bool:
    """Separating-axis test of two convex CCW polygons; ``clearance`` [m] is a gap they must keep."""
    return not (_an_edge_separates(ax, ay, na, ax, ay, na, bx, by, nb, clearance)
                or _an_edge_separates(bx, by, nb, ax, ay, na, bx, by, nb, clearance))


@njit
def _an_edge_separates(px: np.ndarray, py: np.ndarray, n: int, ax: np.ndarray, ay: np.ndarray, na: int,
                       bx: np.ndarray, by: np.ndarray, nb: int, clearance: float) -> bool:
    """Whether the normal of an edge of polygon ``p`` (one of ``a``, ``b``) separates ``a`` and ``b``."""
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        nx, ny = py[i] - py[j], px[j] - px[i]   # outward normal of a CCW edge
        norm = math.hypot(nx, ny)
        if norm == 0.0:
            continue
        if _separated_along(nx / norm, ny / norm, ax, ay, na, bx, by, nb, clearance):
            return True
    return False


@njit
def soles_overlap_xy(ax: float, ay: float, a_cos: float, a_sin: float, bx: float, by: float, b_cos: float,
                     b_sin: float, length: float, width: float, clearance: float) -> bool:
    """:func:`polygons_overlap_xy` of two soles of the same size (rectangles), from their centres [m] and
    the cosine and sine of their yaws, without building their corners.

    The candidate separating axes are the soles' own axes (a rectangle's edge normals are its
    heading and the normal to it); along a unit axis ``n`` a sole whose axes are ``t`` (heading) and
    ``t⊥`` spans ``±(½ length |n·t| + ½ width |n·t⊥|)`` about its centre, and the two are apart along
    ``n`` when the centres' distance along ``n`` is at least both spans plus ``clearance`` [m].
    """
    dx, dy = bx - ax, by - ay
    dot = a_cos * b_cos + a_sin * b_sin           # cos of the yaw difference
    cross = a_cos * b_sin - a_sin * b_cos         # its sine
    hl, hw = 0.5 * length, 0.5 * width
    # along a sole's heading and across it, the other's span is hl|cos| + hw|sin| and hl|sin| + hw|cos|
    along = hl + hl * abs(dot) + hw * abs(cross) + clearance
    across = hw + hl * abs(cross) + hw * abs(dot) + clearance
    return not (abs(a_cos * dx + a_sin * dy) >= along or abs(-a_sin * dx + a_cos * dy) >= across
                or abs(b_cos * dx + b_sin * dy) >= along or abs(-b_sin * dx + b_cos * dy) >= across)


def polygons_overlap(a: Polygon, b: Polygon, clearance: float = 0.0) -> bool:
    """Separating-axis test of two convex polygons; ``clearance`` [m] is a gap they must keep."""
    ax, ay = _arrays(a)
    bx, by = _arrays(b)
    return bool(polygons_overlap_xy(ax, ay, len(a), bx, by, len(b), float(clearance)))

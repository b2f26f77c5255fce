"""The support region S (3): the convex hull of the soles in contact, and the ZMP clamp onto it.

Soles are rectangles (length along the foot's heading, width across). Polygons are lists of
``(x, y)`` tuples in counter-clockwise order. Everything is plain Python over floats: these run
every control step.
"""

from __future__ import annotations

import math

Point = tuple[float, float]
Polygon = list[Point]


def sole_corners(x: float, y: float, yaw: float, length: float, width: float) -> Polygon:
    """Corners of a sole centred at ``(x, y)`` [m] with heading ``yaw`` [rad], counter-clockwise."""
    c, s = math.cos(yaw), math.sin(yaw)
    hl, hw = 0.5 * length, 0.5 * width
    return [(x + c * hl - s * -hw, y + s * hl + c * -hw),   # front right
            (x + c * hl - s * hw, y + s * hl + c * hw),     # front left
            (x - c * hl - s * hw, y - s * hl + c * hw),     # rear left
            (x - c * hl - s * -hw, y - s * hl + c * -hw)]   # rear right


def _cross(o: Point, a: Point, b: Point) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def convex_hull(points: list[Point]) -> Polygon:
    """Convex hull (Andrew's monotone chain), counter-clockwise, collinear points dropped."""
    pts = sorted(set(points))
    if len(pts) <= 2:
        return pts
    lower: Polygon = []
    for p in pts:
        while len(lower) >= 2 and _cross(lower[-2], lower[-1], p) <= 0.0:
            lower.pop()
        lower.append(p)
    upper: Polygon = []
    for p in reversed(pts):
        while len(upper) >= 2 and _cross(upper[-2], upper[-1], p) <= 0.0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def contains(polygon: Polygon, x: float, y: float, tolerance: float = 1e-12) -> bool:
    """True if ``(x, y)`` lies in the convex CCW polygon (points on an edge count as inside)."""
    n = len(polygon)
    for i in range(n):
        ax, ay = polygon[i]
        bx, by = polygon[(i + 1) % n]
        ex, ey = bx - ax, by - ay
        if ex * (y - ay) - ey * (x - ax) < -tolerance * math.hypot(ex, ey):
            return False
    return True


def nearest_point(polygon: Polygon, x: float, y: float) -> tuple[float, float, float]:
    """Nearest point of the convex CCW polygon to ``(x, y)`` and the distance to it [m] (0 inside)."""
    if contains(polygon, x, y):
        return x, y, 0.0
    best_x, best_y, best_d2 = x, y, math.inf
    n = len(polygon)
    for i in range(n):
        ax, ay = polygon[i]
        bx, by = polygon[(i + 1) % n]
        ex, ey = bx - ax, by - ay
        e2 = ex * ex + ey * ey
        t = 0.0 if e2 == 0.0 else ((x - ax) * ex + (y - ay) * ey) / e2
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        px, py = ax + t * ex, ay + t * ey
        d2 = (x - px) ** 2 + (y - py) ** 2
        if d2 < best_d2:
            best_x, best_y, best_d2 = px, py, d2
    return best_x, best_y, math.sqrt(best_d2)


def polygons_overlap(a: Polygon, b: Polygon, clearance: float = 0.0) -> bool:
    """Separating-axis test of two convex polygons; ``clearance`` [m] is a gap they must keep."""
    for poly in (a, b):
        n = len(poly)
        for i in range(n):
            ax, ay = poly[i]
            bx, by = poly[(i + 1) % n]
            nx, ny = ay - by, bx - ax   # outward normal of a CCW edge
            norm = math.hypot(nx, ny)
            if norm == 0.0:
                continue
            nx, ny = nx / norm, ny / norm
            pa = [nx * px + ny * py for px, py in a]
            pb = [nx * px + ny * py for px, py in b]
            if max(pa) + clearance <= min(pb) or max(pb) + clearance <= min(pa):
                return False
    return True

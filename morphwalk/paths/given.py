"""Given reference paths: a curvature profile κ(s) or a polyline with rounded corners.

The path is stored as short segments of constant curvature (exact arcs between samples), so its
pose and curvature at any arc length are read in O(1) with a moving cursor.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

from morphwalk.errors import ParameterError
from morphwalk.paths.arcs import advance_on_arc


def _finite_list(name: str, values: Sequence[float]) -> list[float]:
    out = []
    for i, v in enumerate(values):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ParameterError(f"path.{name}[{i}] = {v!r} must be a finite number")
        out.append(float(v))
    return out


def pose_on_segments(xs: Sequence[float], ys: Sequence[float], hs: Sequence[float], kappas: Sequence[float],
                     segment_length_m: float, length_m: float, n_segments: int,
                     s: float) -> tuple[float, float, float, float]:
    """``(x, y, heading, kappa)`` at arc length ``s`` [m] (clamped to the ends) of a path of
    ``n_segments`` constant-curvature segments starting at ``(xs[i], ys[i], hs[i])`` with ``kappas[i]``."""
    s = min(max(s, 0.0), length_m)
    i = min(int(s / segment_length_m), n_segments - 1)
    k = kappas[i]
    x, y, h = advance_on_arc(xs[i], ys[i], hs[i], k, s - i * segment_length_m)
    return x, y, h, k


class GivenPath:
    """A path sampled as constant-curvature segments.

    Args:
        kappa_per_segment: Curvature of each segment [1/m].
        segment_length_m: Length of every segment [m].
        start_pose: ``(x, y, heading)`` of the path start in ΣW.
    """

    is_given = True

    def __init__(self, kappa_per_segment: Sequence[float], segment_length_m: float,
                 start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        self.segment_length_m = float(segment_length_m)
        self.kappas = [float(k) for k in kappa_per_segment]
        if not self.kappas:
            raise ParameterError("path has no segments")
        x, y, h = (float(v) for v in start_pose)
        self.xs, self.ys, self.hs = [x], [y], [h]
        for k in self.kappas:
            x, y, h = advance_on_arc(x, y, h, k, self.segment_length_m)
            self.xs.append(x)
            self.ys.append(y)
            self.hs.append(h)
        self.length_m = self.segment_length_m * len(self.kappas)
        self.start_pose = tuple(float(v) for v in start_pose)
        self.s = 0.0
        self._update_pose()

    # -- the referential point --------------------------------------------------------------
    def _update_pose(self) -> None:
        self.x, self.y, self.heading, self.kappa = pose_on_segments(
            self.xs, self.ys, self.hs, self.kappas, self.segment_length_m, self.length_m, len(self.kappas), self.s)

    def move_along(self, ds: float) -> None:
        """Move the referential point ``ds`` [m] along the path (clamped to its ends)."""
        self.s = min(max(self.s + ds, 0.0), self.length_m)
        self._update_pose()

    def pose_at(self, s: float) -> tuple[float, float, float, float]:
        """``(x, y, heading, kappa)`` at arc length ``s`` [m]."""
        saved = self.s
        self.s = s
        self._update_pose()
        out = (self.x, self.y, self.heading, self.kappa)
        self.s = saved
        self._update_pose()
        return out

    def at_end(self, margin_m: float = 1e-9) -> bool:
        """Whether the referential point is within ``margin_m`` of the path's end."""
        return self.s >= self.length_m - margin_m

    def reset_at(self, x: float, y: float, heading: float) -> None:
        """A given path does not move; the referential point is re-projected by the simulator."""

    def set_curvature(self, kappa: float) -> None:
        """The curvature of a given path is the path's own."""

    def turn(self, dpsi: float) -> None:
        """A given path cannot be turned."""

    def shift(self, dlateral: float) -> None:
        """A given path cannot be shifted."""

    def sample(self, spacing_m: float = 0.01) -> tuple[list[float], list[float]]:
        """Points along the path for drawing."""
        n = max(2, int(self.length_m / spacing_m) + 1)
        pts = [self.pose_at(self.length_m * i / (n - 1)) for i in range(n)]
        return [p[0] for p in pts], [p[1] for p in pts]


class CurvatureProfilePath(GivenPath):
    """A path from a curvature profile κ(s), linear between the given points.

    Args:
        arc_length_m: Increasing arc lengths ``s_i`` [m], starting at 0.
        curvature_1_m: Curvature ``κ_i`` [1/m] at each ``s_i``.
        start_pose: Start pose ``(x, y, heading)``.
        resolution_m: Segment length of the sampled path [m].
    """

    def __init__(self, arc_length_m: Sequence[float], curvature_1_m: Sequence[float],
                 start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0), resolution_m: float = 0.005) -> None:
        s = _finite_list("arc_length_m", arc_length_m)
        k = _finite_list("curvature_1_m", curvature_1_m)
        if len(s) != len(k) or len(s) < 2:
            raise ParameterError(f"path: arc_length_m and curvature_1_m must have the same length >= 2 "
                                 f"(got {len(s)} and {len(k)})")
        if s[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(s)):
            raise ParameterError("path.arc_length_m must start at 0 and increase strictly")
        if not 0.0 < resolution_m <= 1.0:
            raise ParameterError(f"path.resolution_m = {resolution_m:g} m is out of range: must be in (0, 1] m")
        self.profile = (s, k)
        n = max(1, round(s[-1] / resolution_m))
        ds = s[-1] / n
        # each segment gets the exact mean of the piecewise-linear κ over it, so the heading
        # (the integral of κ) is exact at every segment end
        edges = [ds * i for i in range(n + 1)]
        integral = [self._integral(s, k, e) for e in edges]
        kappas = [(b - a) / ds for a, b in itertools.pairwise(integral)]
        super().__init__(kappas, ds, start_pose)

    @staticmethod
    def _integral(s: list[float], k: list[float], x: float) -> float:
        """∫_0^x κ(s) ds of the piecewise-linear profile [rad]."""
        total = 0.0
        for j in range(len(s) - 1):
            a, b = s[j], s[j + 1]
            if x <= a:
                break
            hi = min(x, b)
            k_hi = k[j] + (k[j + 1] - k[j]) * (hi - a) / (b - a)
            total += 0.5 * (k[j] + k_hi) * (hi - a)
        return total

    def to_dict(self) -> dict[str, object]:
        return {"type": "curvature", "arc_length_m": self.profile[0], "curvature_1_m": self.profile[1],
                "start_pose": list(self.start_pose)}


def _polyline_profile(points: Sequence[Sequence[float]], corner_radius_m: float,
                      ramp_m: float) -> tuple[list[float], list[float], tuple[float, float, float]]:
    pts = [tuple(_finite_list("points", p)) for p in points]
    if len(pts) < 2 or any(len(p) != 2 for p in pts):
        raise ParameterError("path.points must be at least two [x, y] pairs")
    seg = []
    for (x0, y0), (x1, y1) in itertools.pairwise(pts):
        length = math.hypot(x1 - x0, y1 - y0)
        if length <= 1e-9:
            raise ParameterError("path.points has two equal consecutive points")
        seg.append((length, math.atan2(y1 - y0, x1 - x0)))
    turns = []
    for (_, h0), (_, h1) in itertools.pairwise(seg):
        turns.append(math.atan2(math.sin(h1 - h0), math.cos(h1 - h0)))
    # fillet radius per corner, limited so that fillets fit in half of each adjacent segment
    cut = []
    for i, th in enumerate(turns):
        t = math.tan(abs(th) / 2.0)
        room = 0.5 * min(seg[i][0], seg[i + 1][0])
        radius = corner_radius_m if t * corner_radius_m <= room else room / max(t, 1e-12)
        cut.append((radius * t, radius, th))
    s_pts, k_pts = [0.0], [0.0]
    s = 0.0
    for i, (length, _) in enumerate(seg):
        start_cut = cut[i - 1][0] if i > 0 else 0.0
        end_cut = cut[i][0] if i < len(cut) else 0.0
        s += length - start_cut - end_cut
        if i < len(cut):
            _, radius, th = cut[i]
            if abs(th) > 1e-12 and radius > 0:
                kappa = math.copysign(1.0 / radius, th)
                arc = radius * abs(th)
                r = min(ramp_m, 0.25 * arc)
                s_pts += [s - r, s + r, s + arc - r, s + arc + r]
                k_pts += [0.0, kappa, kappa, 0.0]
                s += arc
    s_pts.append(s)
    k_pts.append(0.0)
    # merge points that fell on each other (zero-length straights)
    ms, mk = [s_pts[0]], [k_pts[0]]
    for a, b in zip(s_pts[1:], k_pts[1:], strict=False):
        if a <= ms[-1] + 1e-9:
            continue
        ms.append(a)
        mk.append(b)
    return ms, mk, (pts[0][0], pts[0][1], seg[0][1])


class PolylinePath(CurvatureProfilePath):
    """A polyline whose corners are rounded with arcs of ``corner_radius_m`` (curvature ramps of ``ramp_m``)."""

    def __init__(self, points: Sequence[Sequence[float]], corner_radius_m: float = 0.3, ramp_m: float = 0.05,
                 resolution_m: float = 0.005) -> None:
        if not corner_radius_m > 0:
            raise ParameterError(f"path.corner_radius_m = {corner_radius_m!r} m is out of range: must be > 0 m")
        self.points = [list(p) for p in points]
        self.corner_radius_m = corner_radius_m
        s, k, start = _polyline_profile(points, corner_radius_m, ramp_m)
        super().__init__(s, k, start, resolution_m)

    def to_dict(self) -> dict[str, object]:
        return {"type": "polyline", "points": self.points, "corner_radius_m": self.corner_radius_m}


def figure_eight(radius_m: float = 0.5, lead_m: float = 0.3, ramp_m: float = 0.1,
                 start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> CurvatureProfilePath:
    """A figure-eight: a left loop then a right loop of radius ``radius_m``, as a κ(s) profile."""
    if not radius_m > 0:
        raise ParameterError(f"radius_m = {radius_m!r} m is out of range: must be > 0 m")
    if not 0 < ramp_m < math.pi * radius_m:
        raise ParameterError(f"ramp_m = {ramp_m!r} m is out of range: must be in (0, π·radius_m) = "
                             f"(0, {math.pi * radius_m:.4g}) m")
    if not lead_m > ramp_m:
        raise ParameterError(f"lead_m = {lead_m!r} m is out of range: must be > ramp_m = {ramp_m:g} m")
    k = 1.0 / radius_m
    loop = 2.0 * math.pi * radius_m
    s = [0.0, lead_m - ramp_m, lead_m + ramp_m, lead_m + loop - ramp_m, lead_m + loop + ramp_m,
         lead_m + 2 * loop - ramp_m, lead_m + 2 * loop + ramp_m, 2 * lead_m + 2 * loop]
    kap = [0.0, 0.0, k, k, -k, -k, 0.0, 0.0]
    return CurvatureProfilePath(s, kap, start_pose)


def slalom(amplitude_1_m: float = 1.5, wavelength_m: float = 2.0, periods: int = 3,
           start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> CurvatureProfilePath:
    """A slalom: sinusoidal curvature ``κ(s) = A sin(2π s/λ)`` over ``periods`` wavelengths."""
    if not wavelength_m > 0:
        raise ParameterError(f"wavelength_m = {wavelength_m!r} m is out of range: must be > 0 m")
    if isinstance(periods, bool) or not isinstance(periods, int) or periods < 1:
        raise ParameterError(f"periods = {periods!r} is out of range: must be a whole number >= 1")
    n = 16 * periods
    length = wavelength_m * periods
    s = [length * i / n for i in range(n + 1)]
    kap = [amplitude_1_m * math.sin(2.0 * math.pi * si / wavelength_m) for si in s]
    return CurvatureProfilePath(s, kap, start_pose)

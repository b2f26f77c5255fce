"""N independent robots simulated at once: the single-robot step over arrays of robots.

:class:`BatchEngine` runs :meth:`morphwalk.Simulator.step` for every robot of a batch in lockstep,
each quantity an array over robots. Branches of the single simulator become masks; the foot state
machine, the mode logic (standing / walking / stopping), the command filter, the referential point
on commanded and given paths, the support polygon (convex hull of ≤ 8 corners) and the ZMP clamp
are all vectorised. The equation functions of the core (``control/``, ``feet/``, ``geometry/arc.py``)
are called with arrays; the plain-float helpers of the core have array twins in
:mod:`morphwalk.batch.kernels`. The float operations are the single simulator's, in the same order,
so results agree to the last few ulps (numpy's sin/cos/exp may differ from ``math`` by an ulp).

Robots that fall are recorded and dropped from the arrays; the others go on.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from morphwalk.commands import TURN_WEIGHT
from morphwalk.control.morphing import desired_zmp
from morphwalk.control.regulator import regulator_zmp
from morphwalk.errors import CommandError, ParameterError
from morphwalk.feet.controller import INSIDE_TOLERANCE_M
from morphwalk.feet.landing import landing_target
from morphwalk.feet.phase import zmp_phase, zmp_phase_point
from morphwalk.feet.reflex import predicted_capture_point, reflex_horizon_s
from morphwalk.feet.sidestep import sidestep_track
from morphwalk.feet.swing import lift_height, swing_fraction
from morphwalk.geometry.arc import arc_angle_and_offset
from morphwalk.geometry.frames import MIN_RADIUS_RATIO
from morphwalk.geometry.frames import moving_frame_state as moving_frame_state_scalar
from morphwalk.results import CHANNELS, DOUBLE_SUPPORT, LEFT_SUPPORT, RIGHT_SUPPORT, Event, Footprint
from morphwalk.simulator import END_MARGIN_M

from . import kernels as K
from .params import ParameterTable, Value, sub, uniform
from .spec import RobotSpec

STANDING, WALKING, STOPPING = 0, 1, 2

#: A push overlapping a control period by less than this [s] is a rounding sliver (as the simulator).
PUSH_SLIVER_S = 1e-12
LEFT, RIGHT = 0, 1

Array = np.ndarray


@dataclass
class RobotRecord:
    """What one robot of a batch leaves behind besides its logs: events, footprints, fall, monitors."""

    events: list[Event] = field(default_factory=list)
    footprints: list[Footprint] = field(default_factory=list)
    fell: bool = False
    fall_time_s: float | None = None
    fall_reason: str | None = None
    steps_simulated: int = 0
    max_zmp_outside_support_m: float = 0.0
    feet_overlap_checks: int = 0
    both_feet_lifted_checks: int = 0
    monitor_checks: int = 0


class _State:
    """Arrays over the active robots; :meth:`take` keeps a subset of rows of every array."""

    def take(self, index: Array) -> None:
        for name, value in vars(self).items():
            if isinstance(value, np.ndarray):
                setattr(self, name, value[index])


class _PathTable:
    """The distinct given paths of a batch, padded to the longest."""

    def __init__(self, paths: list[Any]) -> None:
        n_seg = max((len(p.kappas) for p in paths), default=1)
        g = max(len(paths), 1)
        self.xs = np.zeros((g, n_seg + 1))
        self.ys = np.zeros((g, n_seg + 1))
        self.hs = np.zeros((g, n_seg + 1))
        self.kappas = np.zeros((g, n_seg))
        self.segment_length_m = np.ones(g)
        self.length_m = np.zeros(g)
        self.n_segments = np.ones(g, dtype=np.int64)
        for i, p in enumerate(paths):
            n = len(p.kappas)
            self.xs[i, : n + 1] = p.xs
            self.ys[i, : n + 1] = p.ys
            self.hs[i, : n + 1] = p.hs
            self.kappas[i, :n] = p.kappas
            self.segment_length_m[i] = p.segment_length_m
            self.length_m[i] = p.length_m
            self.n_segments[i] = n

    def pose(self, pid: Array, s: Array) -> tuple[Array, Array, Array, Array]:
        """``GivenPath._update_pose``: ``(x, y, heading, kappa)`` at arc length ``s`` [m] of paths ``pid``."""
        length = self.length_m[pid]
        seg = self.segment_length_m[pid]
        s = np.minimum(np.maximum(s, 0.0), length)
        i = np.minimum((s / seg).astype(np.int64), self.n_segments[pid] - 1)
        k = self.kappas[pid, i]
        x, y, h = K.advance_on_arc(self.xs[pid, i], self.ys[pid, i], self.hs[pid, i], k, s - i * seg)
        return x, y, h, k


def _approach(current: Array, target: Array, max_step: Value) -> Array:
    """``commands._approach`` over arrays."""
    up = current + max_step
    down = current - max_step
    return np.where(target > up, up, np.where(target < down, down, target))


def _clip_symmetric(value: Array, bound: Value) -> Array:
    """``bound if v > bound else (-bound if v < -bound else v)``."""
    return np.where(value > bound, bound, np.where(value < -bound, -bound, value))


def yaw_rate_bounds(turn_rate: Array, *, max_turn_rate: Value, max_yaw_rate: Value) -> tuple[Array, Array]:
    """``commands.yaw_rate_bounds`` over arrays."""
    lo = -max_turn_rate - turn_rate
    hi = max_turn_rate - turn_rate
    lo = np.where(lo > 0.0, 0.0, np.where(lo > -max_yaw_rate, lo, -max_yaw_rate))
    hi = np.where(hi < 0.0, 0.0, np.where(hi < max_yaw_rate, hi, max_yaw_rate))
    return lo, hi


def lateral_speed_bound(speed: Array, turn_rate: Array, *, max_speed: Value, max_lateral_speed: Value,
                        max_turn_rate: Value) -> Array:
    """``commands.lateral_speed_bound`` over arrays."""
    ratio = speed / max_speed
    turn = turn_rate / max_turn_rate
    rest = 1.0 - ratio * ratio - TURN_WEIGHT * turn * turn
    return np.where(rest > 0.0, max_lateral_speed * np.sqrt(np.maximum(rest, 0.0)), 0.0)


class BatchEngine:
    """Steps a batch of robots in one process (see :class:`morphwalk.batch.BatchSimulator` for the API).

    Args:
        specs: The robots.
        log_every: Log one sample every this many control steps; ``None``: no logs.
        monitor_every: Check the invariants (ZMP in the support region, feet apart, a foot down)
            every this many steps; ``0``: never.
    """

    def __init__(self, specs: Sequence[RobotSpec], *, log_every: int | None = None, monitor_every: int = 0) -> None:
        self.specs = list(specs)
        n = len(self.specs)
        self.table = ParameterTable([s.parameters for s in self.specs])
        self.dt_s = self.table.dt_s
        self.log_every = log_every
        self.monitor_every = monitor_every
        self.records = [RobotRecord() for _ in range(n)]
        self._setup_paths()
        self._setup_schedules()
        self._setup_pushes()
        self._reset()
        self.time_s = 0.0
        self.step_index = 0
        self.logs: dict[str, Array] | None = None
        self.n_logged = np.zeros(n, dtype=np.int64)

    # -- set-up --------------------------------------------------------------------------------
    def _setup_paths(self) -> None:
        ids: dict[int, int] = {}
        paths = []
        pid = np.full(len(self.specs), -1, dtype=np.int64)
        for i, s in enumerate(self.specs):
            if s.path is not None:
                kmax = self.table.max_curvature_1_m[i]
                worst = max(abs(k) for k in s.path.kappas)
                if worst > kmax:
                    raise ParameterError(
                        f"robot {i}: the given path's curvature reaches |κ| = {worst:g} 1/m, out of range: must be "
                        f"<= (1 - limits.curvature_margin)/robot.foot_distance_m = {kmax:g} 1/m")
                if id(s.path) not in ids:
                    ids[id(s.path)] = len(paths)
                    paths.append(s.path)
                pid[i] = ids[id(s.path)]
        self.paths = _PathTable(paths)
        self._pid0 = pid

    def _setup_schedules(self) -> None:
        n = len(self.specs)
        kmax = self.table.max_curvature_1_m
        sizes = [len(s.schedule) for s in self.specs]
        m = max(sizes)
        times = np.full((n, m), np.inf)
        cmds = np.zeros((n, m, 4))
        wants = np.zeros((n, m), dtype=bool)
        for i, s in enumerate(self.specs):
            sched = s.schedule
            for j, (t, c) in enumerate(zip(sched.times_s, sched.commands, strict=True)):
                if abs(c.curvature) > kmax[i]:
                    raise CommandError(f"robot {i}: schedule entry {j}: command curvature κ = {c.curvature:g} 1/m "
                                       f"is out of range: |κ| must be <= {kmax[i]:g} 1/m")
                times[i, j] = t
                cmds[i, j] = (c.speed, c.curvature, c.yaw_rate, c.lateral_speed)
                wants[i, j] = c.wants_to_walk
        self._sched = (times, cmds, wants)

    def _setup_pushes(self) -> None:
        n = len(self.specs)
        m = max(1, max(len(s.pushes) for s in self.specs))
        start = np.full((n, m), np.inf)
        end = np.full((n, m), np.inf)
        fx = np.zeros((n, m))
        fy = np.zeros((n, m))
        for i, s in enumerate(self.specs):
            for j, p in enumerate(s.pushes):
                start[i, j], end[i, j] = p.start_s, p.end_s
                fx[i, j], fy[i, j] = p.force_in_world()
        self._push = (start, end, fx, fy)

    def _reset(self) -> None:
        """``Simulator.reset`` for every robot."""
        n = len(self.specs)
        S = _State()
        self.state = S
        S.ids = np.arange(n)
        pose = np.array([s.initial_pose for s in self.specs], dtype=float)
        x0, y0, h0 = pose[:, 0], pose[:, 1], pose[:, 2]
        feet = np.zeros((n, 2, 3))
        for i, s in enumerate(self.specs):
            half = 0.5 * s.parameters.robot.foot_distance_m
            sn, c = math.sin(h0[i]), math.cos(h0[i])
            feet[i, LEFT] = (x0[i] - sn * half, y0[i] + c * half, h0[i])
            feet[i, RIGHT] = (x0[i] + sn * half, y0[i] - c * half, h0[i])
            rec = self.records[i]
            rec.footprints = [Footprint(0.0, "left", *map(float, feet[i, LEFT])),
                              Footprint(0.0, "right", *map(float, feet[i, RIGHT]))]
        S.foot_x, S.foot_y, S.foot_yaw = feet[..., 0].copy(), feet[..., 1].copy(), feet[..., 2].copy()
        S.foot_z = np.zeros((n, 2))
        S.lift_x, S.lift_y, S.lift_yaw = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))
        S.target_x, S.target_y, S.target_yaw = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))
        S.progress = np.zeros((n, 2))
        S.lift_time = np.zeros((n, 2))
        S.reflex = np.zeros((n, 2), dtype=bool)
        S.reflex_lift = np.zeros((n, 2), dtype=bool)
        S.phase = np.full(n, DOUBLE_SUPPORT, dtype=np.int64)
        S.zmp_phase = np.full(n, np.nan)
        S.com_x, S.com_y = x0.copy(), y0.copy()
        S.com_vx, S.com_vy = np.zeros(n), np.zeros(n)
        S.mode = np.full(n, STANDING, dtype=np.int64)
        S.rho = np.zeros(n)
        S.filter = np.zeros((n, 4))                      # speed, curvature, yaw rate, lateral speed
        S.stand_x, S.stand_y, S.stand_heading = x0.copy(), y0.copy(), h0.copy()
        S.lifted = np.zeros(n, dtype=bool)
        S.kick_left_s = np.zeros(n)
        S.fall_timer_s = np.zeros(n)
        S.applied = np.zeros((n, 4))
        S.raw = np.zeros((n, 4))
        S.kappa = np.zeros(n)
        S.zmp_desired = np.stack([x0, y0], axis=1)
        S.zmp = np.stack([x0, y0], axis=1)
        S.push_force = np.zeros((n, 2))
        st = [moving_frame_state_scalar(x0[i], y0[i], 0.0, 0.0, x0[i], y0[i], h0[i], 0.0) for i in range(n)]
        S.st = np.array([[s.delta_u, s.delta_w, s.v_u, s.v_w, s.frame_heading] for s in st], dtype=float)
        # the referential point: commanded paths start at the pose, given paths at s = 0
        S.pid = self._pid0.copy()
        S.given = S.pid >= 0
        S.path_s = np.zeros(n)
        S.ref = np.stack([x0, y0, h0, np.zeros(n)], axis=1)
        for i in np.nonzero(S.given)[0]:
            S.ref[i] = self.specs[i].path.pose_at(0.0)
        S.sched_times, S.sched_cmds, S.sched_wants = self._sched
        S.sched_ptr = np.zeros(n, dtype=np.int64)
        S.push_start, S.push_end, S.push_fx, S.push_fy = self._push
        S.poly = np.zeros((n, K.MAX_VERTICES, 2))
        S.poly_count = np.zeros(n, dtype=np.int64)
        for name in K.Edges._fields:                     # edges of the support polygon, (R, 8) each
            setattr(S, f"edge_{name}", np.zeros((n, K.MAX_VERTICES), dtype=bool if name == "valid" else float))
        S.poly_key = np.full((n, 8), np.nan)              # contact flags and poses the hull was built for
        S.mon_checks = np.zeros(n, dtype=np.int64)
        S.mon_zmp_out = np.zeros(n)
        S.mon_overlap = np.zeros(n, dtype=np.int64)
        S.mon_airborne = np.zeros(n, dtype=np.int64)
        self._update_polygon(np.ones(n, dtype=bool))

    # -- support region --------------------------------------------------------------------------
    def _contact(self) -> Array:
        """``(R, 2)`` whether each foot touches the floor (``FootController.in_contact``)."""
        tol = self.table["contact_tolerance_m"]
        return self.state.foot_z <= (tol if uniform(tol) else tol[:, None])

    def _sole(self, foot: int, index: Array | None = None) -> Array:
        S, p = self.state, self.table
        sel = slice(None) if index is None else index
        length = p["sole_length_m"] if index is None else sub(p["sole_length_m"], index)
        width = p["sole_width_m"] if index is None else sub(p["sole_width_m"], index)
        return K.sole_corners(S.foot_x[sel, foot], S.foot_y[sel, foot], S.foot_yaw[sel, foot], length, width)

    def _update_polygon(self, force: Array | None = None) -> None:
        """``Simulator.support_polygon`` (rebuilt only for robots whose contacts or soles changed)."""
        S = self.state
        contact = self._contact()
        key = np.concatenate([contact.astype(float), np.where(contact[:, :1], S.foot_x[:, :1], 0.0),
                              np.where(contact[:, :1], S.foot_y[:, :1], 0.0),
                              np.where(contact[:, :1], S.foot_yaw[:, :1], 0.0),
                              np.where(contact[:, 1:], S.foot_x[:, 1:], 0.0),
                              np.where(contact[:, 1:], S.foot_y[:, 1:], 0.0),
                              np.where(contact[:, 1:], S.foot_yaw[:, 1:], 0.0)], axis=1)
        changed = np.any(key != S.poly_key, axis=1)
        if force is not None:
            changed |= force
        if not changed.any():
            return
        idx = np.nonzero(changed)[0]
        pts = np.concatenate([self._sole(LEFT, idx), self._sole(RIGHT, idx)], axis=1)
        valid = np.repeat(contact[idx], 4, axis=1)
        poly, count = K.convex_hull(pts, valid)
        S.poly[idx] = poly
        S.poly_count[idx] = count
        for name, value in zip(K.Edges._fields, K.polygon_edges(poly, count), strict=True):
            getattr(S, f"edge_{name}")[idx] = value
        S.poly_key[idx] = key[idx]

    def _edges(self) -> K.Edges:
        S = self.state
        return K.Edges(*(getattr(S, f"edge_{name}") for name in K.Edges._fields))

    def _clamp(self, x: Array, y: Array) -> tuple[Array, Array]:
        """``Simulator._clamp``."""
        cx, cy, _ = K.nearest_point_edges(self._edges(), x, y)
        constrain = self.table.constrain_zmp
        return np.where(constrain, cx, x), np.where(constrain, cy, y)

    # -- one control step ------------------------------------------------------------------------
    def step(self) -> None:
        """``Simulator.step`` for every active robot."""
        S, p = self.state, self.table
        dt = self.dt_s
        t = self.time_s
        n = S.ids.shape[0]
        rows = np.arange(n)
        records = self.records
        mode_events: list[tuple[int, Event]] = []

        # commands: the schedule entry in force at t (bisect_right(times, t) - 1)
        while True:
            nxt = np.minimum(S.sched_ptr + 1, S.sched_times.shape[1] - 1)
            adv = (S.sched_ptr + 1 < S.sched_times.shape[1]) & (S.sched_times[rows, nxt] <= t)
            if not adv.any():
                break
            S.sched_ptr = S.sched_ptr + adv
        raw = S.sched_cmds[rows, S.sched_ptr]
        wants_raw = S.sched_wants[rows, S.sched_ptr]
        S.raw = raw

        # modes (Simulator._update_mode)
        length = np.where(S.given, self.paths.length_m[np.maximum(S.pid, 0)], np.inf)
        wants = wants_raw & ~(S.given & (S.path_s >= length - 2 * END_MARGIN_M))
        standing, walking_mode, stopping = S.mode == STANDING, S.mode == WALKING, S.mode == STOPPING
        start_walk = standing & wants
        to_stop = walking_mode & ~wants
        resume = stopping & wants
        applied_zero = (S.applied[:, 0] == 0.0) & (S.applied[:, 2] == 0.0) & (S.applied[:, 3] == 0.0)
        to_stand = stopping & ~wants & applied_zero & (S.phase == DOUBLE_SUPPORT) \
            & (np.abs(S.st[:, 2]) < p["stop_speed_threshold_m_s"])
        if start_walk.any():
            S.mode = np.where(start_walk, WALKING, S.mode)
            S.rho = np.where(start_walk, 1.0, S.rho)
            S.lifted &= ~start_walk
            S.kick_left_s = np.where(start_walk, p["start_zmp_shift_duration_s"], S.kick_left_s)
            reset = start_walk & ~S.given
            S.ref[reset, 0], S.ref[reset, 1], S.ref[reset, 2] = S.stand_x[reset], S.stand_y[reset], \
                S.stand_heading[reset]
            mode_events += [(i, Event(t, "walk")) for i in np.nonzero(start_walk)[0]]
        if to_stop.any():
            S.mode = np.where(to_stop, STOPPING, S.mode)
            mode_events += [(i, Event(t, "stop")) for i in np.nonzero(to_stop)[0]]
        if resume.any():
            S.mode = np.where(resume, WALKING, S.mode)
        if to_stand.any():
            S.mode = np.where(to_stand, STANDING, S.mode)
            S.rho = np.where(to_stand, 0.0, S.rho)
            fx_, fy_, fyaw = S.foot_x, S.foot_y, S.foot_yaw
            sx = 0.5 * (fx_[:, LEFT] + fx_[:, RIGHT])
            sy = 0.5 * (fy_[:, LEFT] + fy_[:, RIGHT])
            sh = np.arctan2(np.sin(fyaw[:, LEFT]) + np.sin(fyaw[:, RIGHT]),
                            np.cos(fyaw[:, LEFT]) + np.cos(fyaw[:, RIGHT]))
            S.stand_x = np.where(to_stand, sx, S.stand_x)
            S.stand_y = np.where(to_stand, sy, S.stand_y)
            S.stand_heading = np.where(to_stand, sh, S.stand_heading)
            S.filter[to_stand] = 0.0
            mode_events += [(i, Event(t, "stand", None, {"x": float(sx[i]), "y": float(sy[i])}))
                            for i in np.nonzero(to_stand)[0]]
        for i, e in mode_events:
            records[S.ids[i]].events.append(e)

        standing = S.mode == STANDING
        walking = (S.mode == WALKING) & S.lifted
        delta_w_prev = S.st[:, 1]

        # command targets, then the rate limits (CommandFilter.update)
        tgt = np.where(walking[:, None], raw, 0.0)
        tgt[:, 1] = raw[:, 1]
        if S.given.any():
            speed = np.where(walking, raw[:, 0], 0.0)
            ahead = np.where(speed >= 0.0, length - S.path_s, S.path_s)
            vcap = np.sqrt(2.0 * p["max_acceleration_m_s2"] * np.maximum(ahead - END_MARGIN_M, 0.0))
            speed = np.minimum(np.maximum(speed, -vcap), vcap)
            pk = S.ref[:, 3]
            with np.errstate(divide="ignore"):
                vmax = p["max_turn_rate_rad_s"] / np.abs(pk)
            speed = np.where(pk != 0.0, np.minimum(np.maximum(speed, -vmax), vmax), speed)
            g = S.given
            tgt[g] = 0.0
            tgt[g, 0] = speed[g]
        f = S.filter
        speed_t = _clip_symmetric(tgt[:, 0], p["max_speed_m_s"])
        f_speed = _approach(f[:, 0], speed_t, p["dv"])
        kappa = _approach(f[:, 1], tgt[:, 1], p["dk"])
        v_abs = np.abs(f_speed)
        turn = p["max_turn_rate_rad_s"]
        over = v_abs * np.abs(kappa) > turn
        with np.errstate(divide="ignore", invalid="ignore"):
            kappa = np.where(over, np.copysign(turn / v_abs, kappa), kappa)
        reach = np.maximum(np.abs(delta_w_prev), p["foot_distance_m"])
        kgeo = p["one_minus_margin"] / reach
        kappa = np.where(np.abs(kappa) > kgeo, np.copysign(kgeo, kappa), kappa)
        # joint limits (CommandFilter.update): |κ v + yaw_rate| <= ω_max, the lateral-speed ellipsoid
        ylo, yhi = yaw_rate_bounds(kappa * f_speed, max_turn_rate=turn, max_yaw_rate=p["max_yaw_rate_rad_s"])
        yaw_t = np.minimum(np.maximum(tgt[:, 2], ylo), yhi)
        f_yaw = np.minimum(np.maximum(_approach(f[:, 2], yaw_t, p["dyaw"]), ylo), yhi)
        lat_max, vmax = p["max_lateral_speed_m_s"], p["max_speed_m_s"]
        lmax = lateral_speed_bound(speed_t, kappa * speed_t + yaw_t, max_speed=vmax, max_lateral_speed=lat_max,
                                   max_turn_rate=turn)
        lat_t = np.minimum(np.maximum(tgt[:, 3], -lmax), lmax)
        lmax = lateral_speed_bound(f_speed, kappa * f_speed + f_yaw, max_speed=vmax, max_lateral_speed=lat_max,
                                   max_turn_rate=turn)
        f_lat = np.minimum(np.maximum(_approach(f[:, 3], lat_t, p["dlat"]), -lmax), lmax)
        S.filter = np.stack([f_speed, kappa, f_yaw, f_lat], axis=1)
        v_d, kappa_cmd, yaw_rate, lateral = f_speed, np.where(S.given, S.ref[:, 3], kappa), f_yaw, f_lat
        S.applied = np.stack([v_d, kappa_cmd, yaw_rate, lateral], axis=1)

        # reference update (spec-notes §5) and the state in ΣM
        cx, cy, cvx, cvy = S.com_x, S.com_y, S.com_vx, S.com_vy
        moving = ~standing
        cmd = moving & ~S.given
        ref = S.ref
        ref[cmd, 3] = kappa_cmd[cmd]
        turn_now = cmd & (yaw_rate != 0.0)
        ref[turn_now, 2] += yaw_rate[turn_now] * dt
        shift = cmd & (lateral != 0.0)
        if shift.any():
            d_lat = lateral[shift] * dt
            ref[shift, 0] -= d_lat * np.sin(ref[shift, 2])
            ref[shift, 1] += d_lat * np.cos(ref[shift, 2])
        rx = np.where(standing, S.stand_x, ref[:, 0])
        ry = np.where(standing, S.stand_y, ref[:, 1])
        rh = np.where(standing, S.stand_heading, ref[:, 2])
        rk = np.where(standing, 0.0, ref[:, 3])
        st = K.moving_frame_state(cx, cy, cvx, cvy, rx, ry, rh, rk)
        singular = ~(st[5] >= MIN_RADIUS_RATIO) | ~np.isfinite(st[5])
        ds = -st[0]
        if cmd.any():
            nx, ny, nh = K.advance_on_arc(ref[cmd, 0], ref[cmd, 1], ref[cmd, 2], ref[cmd, 3], ds[cmd])
            ref[cmd, 0], ref[cmd, 1], ref[cmd, 2] = nx, ny, nh
        gm = moving & S.given
        if gm.any():
            pid = S.pid[gm]
            s_new = np.minimum(np.maximum(S.path_s[gm] + ds[gm], 0.0), self.paths.length_m[pid])
            S.path_s[gm] = s_new
            gx, gy, gh, gk = self.paths.pose(pid, s_new)
            ref[gm, 0], ref[gm, 1], ref[gm, 2], ref[gm, 3] = gx, gy, gh, gk
            st2 = K.moving_frame_state(cx[gm], cy[gm], cvx[gm], cvy[gm], gx, gy, gh, gk)
            st = tuple(a.copy() for a in st)
            for a, b in zip(st, st2, strict=True):
                a[gm] = b
            singular[gm] |= ~(st2[5] >= MIN_RADIUS_RATIO) | ~np.isfinite(st2[5])
        st_du, st_dw, st_vu, st_vw, heading, _ = st
        delta_u = np.where(standing | S.given, st_du, 0.0)
        kappa_now = np.where(standing, 0.0, ref[:, 3])
        S.st = np.stack([st_du, st_dw, st_vu, st_vw, heading], axis=1)
        S.kappa = kappa_now
        v_w_rel = st_vw - lateral

        # COM controller: desired ZMP, eqs. (28)(29); 1 + κΔw <= 0 is a fall (GeometryError)
        ratio = 1.0 + kappa_now * st_dw
        geometry_fall = ~(ratio > 0.0) | singular
        dw_at_fall = st_dw
        if geometry_fall.any():                  # finite stand-ins for the rows that fall now
            kappa_safe = np.where(geometry_fall, 0.0, kappa_now)
            delta_u, st_dw, st_vu, v_w_rel = (np.where(geometry_fall, 0.0, a) for a in (delta_u, st_dw, st_vu, v_w_rel))
            heading = np.where(geometry_fall, 0.0, heading)
        else:
            kappa_safe = kappa_now
        u_z, w_z = desired_zmp(delta_u, st_dw, st_vu, v_w_rel, v_ref=v_d, kappa=kappa_safe, zeta=p["zeta"],
                               q_u=p["q_u"], q_w=p["q_w"], k=p["k"], dbar=p["dbar"], rho=S.rho)
        kick_on = S.kick_left_s > 0.0
        w_z = np.where(kick_on, w_z + p["start_zmp_shift_m"], w_z)
        S.kick_left_s = np.where(kick_on, S.kick_left_s - dt, S.kick_left_s)
        # the ZMP is held over the period: placed relative to the COM at mid-period (as the simulator)
        half_dt = 0.5 * dt
        zdx, zdy = K.moving_to_world(u_z, w_z, cx + half_dt * cvx, cy + half_dt * cvy, heading)
        S.zmp_desired = np.stack([zdx, zdy], axis=1)

        # foot control with the ZMP as applied in the current support region
        zx, zy = self._clamp(zdx, zdy)
        alive = ~geometry_fall
        self._feet(t, cx, cy, heading, delta_u, st_dw, st_vu, v_w_rel, kappa_safe, zx, zy, ~standing, S.rho, alive,
                   S.com_vx, S.com_vy, lateral)

        # support region after foot control, and the ZMP applied to the dynamics
        self._update_polygon()
        zx, zy = self._clamp(zdx, zdy)
        S.zmp = np.stack([zx, zy], axis=1)
        if self.monitor_every and self.step_index % self.monitor_every == 0:
            self._monitor(zx, zy, alive)

        # external pushes over [t, t + dt] (an input, logged with this sample)
        fx = np.zeros(n)
        fy = np.zeros(n)
        t_end = t + dt
        for j in range(S.push_start.shape[1]):
            start, end = S.push_start[:, j], S.push_end[:, j]
            overlap = np.minimum(t_end, end) - np.maximum(t, start)
            on = overlap > PUSH_SLIVER_S
            if not on.any():
                continue
            fx = np.where(on, fx + S.push_fx[:, j] * overlap / dt, fx)
            fy = np.where(on, fy + S.push_fy[:, j] * overlap / dt, fy)
            begins = on & (start >= t) & (start < t_end) & alive
            for i in np.nonzero(begins)[0]:
                rid = S.ids[i]
                push = self.specs[rid].pushes[j]
                records[rid].events.append(Event(push.start_s, "push", None, {
                    "force_n": push.force_n, "direction_rad": push.direction_rad, "duration_s": push.duration_s,
                    "delta_v_m_s": push.velocity_change(self.specs[rid].parameters.robot.mass_kg),
                    "com_x": float(cx[i]), "com_y": float(cy[i])}))
        S.push_force = np.stack([fx, fy], axis=1)
        if self.logs is not None and self.step_index % self.log_every == 0:
            self._log(alive)

        # dynamics: closed-form LIPM over dt with the ZMP and external force held
        m = p["mass_kg"]
        S.com_x, S.com_vx = self._lipm(cx, cvx, zx, fx / m)
        S.com_y, S.com_vy = self._lipm(cy, cvy, zy, fy / m)
        self.step_index += 1
        self.time_s = self.step_index * dt

        # falls (spec-notes §7)
        fell = np.zeros(n, dtype=bool)
        reasons: dict[int, str] = {}
        for i in np.nonzero(geometry_fall)[0]:
            fell[i] = True
            if singular[i]:
                reasons[i] = (f"geometry: 1 + κΔw = {st[5][i]:g} <= 0: the COM is at the centre of the path's arc "
                              f"(κ = {ref[i, 3]:g} 1/m); reduce the curvature")
            else:
                reasons[i] = (f"geometry: 1 + κΔw must be > 0 (the COM may not reach the arc centre); got "
                              f"κ = {float(kappa_now[i])}, Δw = {float(dw_at_fall[i])}")
        check = self.table.constrain_zmp & alive
        if check.any():
            self._check_fall(check, fell, reasons)
        if fell.any():
            for i in np.nonzero(fell)[0]:
                rec = records[S.ids[i]]
                self._close_record(i, self.step_index - int(geometry_fall[i]))   # no time step after a geometry fall
                rec.fell = True
                rec.fall_reason = reasons[i]
                fall_t = t if geometry_fall[i] else self.time_s
                rec.fall_time_s = fall_t
                rec.events.append(Event(fall_t, "fall", None, {"reason": reasons[i]}))
            keep = np.nonzero(~fell)[0]
            S.take(keep)
            self.table.take(keep)

    def _lipm(self, x: Array, v: Array, zmp: Array, accel: Array) -> tuple[Array, Array]:
        """``dynamics.lipm_advance`` over arrays."""
        p = self.table
        offset = x - (zmp - accel / p["lipm_zeta2"])
        new_offset = offset * p["lipm_cosh"] + v * p["lipm_sinh_over_zeta"]
        new_v = offset * p["lipm_zeta_sinh"] + v * p["lipm_cosh"]
        return x + (new_offset - offset), new_v

    def _check_fall(self, check: Array, fell: Array, reasons: dict[int, str]) -> None:
        """``Simulator._check_fall``."""
        S, p = self.state, self.table
        zeta = p["zeta"]
        xi_x, xi_y = S.com_x + S.com_vx / zeta, S.com_y + S.com_vy / zeta
        edges = self._edges()
        _, _, d_cp = K.nearest_point_edges(edges, xi_x, xi_y)
        _, _, d_com = K.nearest_point_edges(edges, S.com_x, S.com_y)
        com_limit, cp_margin, fall_time = p["fall_com_distance_m"], p["fall_capture_margin_m"], p["fall_time_s"]
        com_out = check & (d_com > com_limit)
        cp_out = check & ~com_out & (d_cp > cp_margin)
        S.fall_timer_s = np.where(cp_out, S.fall_timer_s + self.dt_s,
                                  np.where(check & ~com_out, 0.0, S.fall_timer_s))
        cp_fall = cp_out & (S.fall_timer_s >= fall_time)
        for i in np.nonzero(com_out)[0]:
            fell[i] = True
            reasons[i] = (f"the COM left the support region by {d_com[i]:.3f} m "
                          f"(> {sub(com_limit, i):g} m)")
        for i in np.nonzero(cp_fall)[0]:
            fell[i] = True
            reasons[i] = (f"the capture point stayed more than {sub(cp_margin, i):g} m outside the "
                          f"support region for {sub(fall_time, i):g} s")

    def _reflex_landing(self, left_kicks: Array, kick_x: Array, kick_y: Array, yaw: Array, px: Array, py: Array,
                        support_x: Array, support_y: Array, support_yaw: Array, xi_x: Array, xi_y: Array,
                        elapsed_s: Array, robot: dict[str, Any], p: ParameterTable,
                        index: Array | None = None) -> tuple[Array, Array, Array, Array, Array]:
        """``FootController._reflex_landing``: landing ``(x, y, yaw)`` of reflex steps and the capture
        point predicted at their touch-down with the ZMP held at ``(px, py)``, the support sole's point
        nearest ξ (for the robots at ``index``, default all)."""
        pick = (lambda name: p[name]) if index is None else (lambda name: sub(p[name], index))
        zeta, swing, speed = pick("zeta"), pick("reflex_swing_s"), pick("max_foot_speed_m_s")
        lx, ly, _ = K.limit_to_reach(left_kicks, xi_x, xi_y, yaw, support_x, support_y, support_yaw, robot)
        horizon = reflex_horizon_s(elapsed_s, np.hypot(lx - kick_x, ly - kick_y), swing_floor_s=swing,
                                   max_foot_speed_m_s=speed)
        ex, ey = predicted_capture_point(xi_x, xi_y, px, py, omega=zeta, horizon_s=horizon)
        lx, ly, lyaw = K.limit_to_reach(left_kicks, ex, ey, yaw, support_x, support_y, support_yaw, robot)
        return lx, ly, lyaw, ex, ey

    # -- the foot state machine (FootController.update) ------------------------------------------
    def _phase_in(self, foot: int, c_z: Array, zmp_u: Array, delta_w: Array, heading: Array, cx: Array,
                  cy: Array) -> Array:
        """``FootController._phase_in`` with ``foot`` supporting."""
        S, p = self.state, self.table
        su, sw = K.world_to_moving(S.foot_x[:, foot], S.foot_y[:, foot], cx, cy, heading)
        yaw_in_frame = S.foot_yaw[:, foot] - heading
        c, s = np.cos(yaw_in_frame), np.sin(yaw_in_frame)
        half = 0.5 * p["sole_width_m"] if foot == RIGHT else -0.5 * p["sole_width_m"]
        edge_u, edge_w = su - s * half, sw + c * half
        small = np.abs(c) < 1e-9
        with np.errstate(divide="ignore", invalid="ignore"):
            w_in = np.where(small, edge_w, edge_w + (zmp_u - edge_u) * s / np.where(small, 1.0, c))
        return zmp_phase(c_z, w_in - delta_w, "left" if foot == LEFT else "right")

    def _feet(self, t: float, cx: Array, cy: Array, heading: Array, delta_u: Array, delta_w: Array, v_u: Array,
              v_w: Array, kappa: Array, zx: Array, zy: Array, stepping: Array, lift_scale: Array,
              alive: Array, cvx: Array, cvy: Array, lateral: Array) -> None:
        S, p = self.state, self.table
        n = S.ids.shape[0]
        zmp_u, zmp_w = K.world_to_moving(zx, zy, cx, cy, heading)
        q_w, zeta = p["q_w"], p["zeta"]
        if uniform(q_w) and uniform(zeta):
            c_z = zmp_phase_point(zmp_w, delta_w, v_w, zeta=zeta, q_w=q_w)
        else:
            c_z = np.empty(n, dtype=complex)
            c_z.real = zmp_w - delta_w
            c_z.imag = -(q_w + 1.0) * v_w / (zeta * np.sqrt(q_w))
        c_z = np.asarray(c_z, dtype=complex)
        phi_left = self._phase_in(LEFT, c_z, zmp_u, delta_w, heading, cx, cy)
        phi_right = self._phase_in(RIGHT, c_z, zmp_u, delta_w, heading, cx, cy)
        S.zmp_phase = np.full(n, np.nan)
        reflex_on = self.table.stepping_reflex & stepping
        zeta_all = p["zeta"]
        xi_x, xi_y = cx + cvx / zeta_all, cy + cvy / zeta_all

        # double support: lift the other foot when the ZMP enters a sole on its way out (φ < ½)
        ds = (S.phase == DOUBLE_SUPPORT) & stepping
        lifted_now = np.zeros(n, dtype=bool)
        if ds.any():
            four = np.full(n, 4)
            sole_left, sole_right = self._sole(LEFT), self._sole(RIGHT)
            in_left = contains4(sole_left, four, zx, zy)
            in_right = contains4(sole_right, four, zx, zy)
            reflex_ds = ds & reflex_on
            reflex_right = np.zeros(n, dtype=bool)
            reflex_left = np.zeros(n, dtype=bool)
            if reflex_ds.any():               # stepping reflex: ξ out of the double-support hull
                # the hull is at least as near ξ as either sole: only robots whose ξ is farther than the
                # trigger distance margin·e^{−ζT} from both soles need the hull (an exact shortcut)
                margin, swing = p["reflex_margin_m"], p["reflex_swing_s"]
                near = np.minimum(K.nearest_point(sole_left, four, xi_x, xi_y)[2],
                                  K.nearest_point(sole_right, four, xi_x, xi_y)[2])
                cand = np.nonzero(reflex_ds & (near > margin * np.exp(-zeta_all * swing)))[0]
                reflex_ds = np.zeros(n, dtype=bool)
                if cand.shape[0]:
                    sl, sr = sole_left[cand], sole_right[cand]
                    hull, count = K.convex_hull(np.concatenate([sl, sr], axis=1),
                                                np.ones((cand.shape[0], 8), dtype=bool))
                    cx_, cy_ = xi_x[cand], xi_y[cand]
                    hx, hy, _ = K.nearest_point(hull, count, cx_, cy_)
                    ex, ey = predicted_capture_point(cx_, cy_, hx, hy, omega=sub(zeta_all, cand),
                                                     horizon_s=sub(swing, cand))
                    reflex_ds[cand] = np.hypot(ex - hx, ey - hy) > sub(margin, cand)
                trig = np.nonzero(reflex_ds)[0]
                if trig.shape[0]:
                    # FootController._reflex_foot: the step that leaves the predicted ξ nearer the new
                    # support region; on a tie the foot farther from ξ
                    fx_, fy_, fyaw = S.foot_x[trig], S.foot_y[trig], S.foot_yaw[trig]
                    tx_, ty_ = xi_x[trig], xi_y[trig]
                    reach = {k: sub(v, trig) for k, v in p.robot().items()}
                    m = trig.shape[0]
                    miss = []
                    for kick, sole_support in ((LEFT, sole_right[trig]), (RIGHT, sole_left[trig])):
                        sup = 1 - kick
                        hold_x, hold_y, _ = K.nearest_point(sole_support, np.full(m, 4), tx_, ty_)
                        lx, ly, lyaw, ex, ey = self._reflex_landing(
                            np.full(m, kick == LEFT), fx_[:, kick], fy_[:, kick], fyaw[:, kick], hold_x, hold_y,
                            fx_[:, sup], fy_[:, sup], fyaw[:, sup], tx_, ty_, np.zeros(m), reach, p, trig)
                        landing = K.sole_corners(lx, ly, lyaw, reach["sole_length_m"], reach["sole_width_m"])
                        hull, count = K.convex_hull(np.concatenate([sole_support, landing], axis=1),
                                                    np.ones((m, 8), dtype=bool))
                        miss.append(K.nearest_point(hull, count, ex, ey)[2])
                    miss_left, miss_right = miss
                    d_left = np.hypot(fx_[:, LEFT] - tx_, fy_[:, LEFT] - ty_)
                    d_right = np.hypot(fx_[:, RIGHT] - tx_, fy_[:, RIGHT] - ty_)
                    pick_left = np.where(miss_left < miss_right - 1e-6, True,
                                         np.where(miss_right < miss_left - 1e-6, False, d_left > d_right))
                    reflex_left[trig] = pick_left
                    reflex_right[trig] = ~pick_left
            plain = ds & ~reflex_ds
            lift_right = plain & in_left & (phi_left < 0.5)          # left supports, the right foot kicks
            lift_left = plain & ~lift_right & in_right & (phi_right < 0.5)
            for mask, kick, phase, by_reflex in ((lift_right, RIGHT, LEFT_SUPPORT, False),
                                                 (lift_left, LEFT, RIGHT_SUPPORT, False),
                                                 (reflex_right, RIGHT, LEFT_SUPPORT, True),
                                                 (reflex_left, LEFT, RIGHT_SUPPORT, True)):
                if not mask.any():
                    continue
                S.phase = np.where(mask, phase, S.phase)
                S.lift_x[mask, kick] = S.foot_x[mask, kick]
                S.lift_y[mask, kick] = S.foot_y[mask, kick]
                S.lift_yaw[mask, kick] = S.foot_yaw[mask, kick]
                S.progress[mask, kick] = 0.0
                S.lift_time[mask, kick] = t
                S.reflex[mask, kick] = by_reflex
                S.reflex_lift[mask, kick] = by_reflex
                lifted_now |= mask
                side = "left" if kick == LEFT else "right"
                for i in np.nonzero(mask & alive)[0]:
                    rec = self.records[S.ids[i]]
                    data: dict[str, object] = {"x": float(S.foot_x[i, kick]), "y": float(S.foot_y[i, kick])}
                    if by_reflex:
                        data["reflex"] = True
                    rec.events.append(Event(t, "lift-off", side, data))
        ss = S.phase != DOUBLE_SUPPORT
        if not ss.any():
            S.lifted |= lifted_now
            return
        idx = np.nonzero(ss)[0]
        left_supports = S.phase[idx] == LEFT_SUPPORT
        ki = np.where(left_supports, RIGHT, LEFT)                  # kicking foot
        si = 1 - ki                                                # supporting foot
        phi = np.where(left_supports, phi_left[idx], phi_right[idx])
        defined = phi == phi
        S.zmp_phase[idx[defined]] = phi[defined]
        prog = S.progress[idx, ki]

        # landing target from the regulator point SP, eqs. (37)–(42)
        q = {name: sub(p[name], idx) for name in ("zeta", "q_u", "q_w", "foot_distance_m")}
        c_x, c_y, hd = cx[idx], cy[idx], heading[idx]
        d_w, kap = delta_w[idx], kappa[idx]
        u_sp, w_sp = regulator_zmp(delta_u[idx], d_w, v_u[idx], v_w[idx], kappa=kap, zeta=q["zeta"], q_u=q["q_u"],
                                   q_w=q["q_w"])
        left_kicks = ki == LEFT
        # side-steps: the tracks lead by v_w λT and are l + |v_w| T/2 apart (exactly the paper's at v_w = 0)
        track_w, track_distance = d_w, q["foot_distance_m"]
        lat = lateral[idx]
        side_stepping = lat != 0.0
        if side_stepping.any():
            lead_w, lead_distance = sidestep_track(d_w, lat, foot_distance=track_distance,
                                                   lateral_period_s=sub(p["lateral_period_s"], idx),
                                                   lead=sub(p["sidestep_lead"], idx))
            track_w = np.where(side_stepping, lead_w, d_w)
            track_distance = np.where(side_stepping, lead_distance, track_distance)
        ul, wl = landing_target("left", u_sp, w_sp, track_w, kappa=kap, foot_distance=track_distance)
        ur, wr = landing_target("right", u_sp, w_sp, track_w, kappa=kap, foot_distance=track_distance)
        u_kf, w_kf = np.where(left_kicks, ul, ur), np.where(left_kicks, wl, wr)
        phi_kf, _ = arc_angle_and_offset(u_kf, w_kf, d_w, kap)
        tx, ty = K.moving_to_world(u_kf, w_kf, c_x, c_y, hd)
        robot = {k: sub(v, idx) for k, v in p.robot().items()}
        tx, ty, tyaw = K.limit_to_reach(left_kicks, tx, ty, hd + phi_kf, S.foot_x[idx, si], S.foot_y[idx, si],
                                        S.foot_yaw[idx, si], robot)
        # stepping reflex: a swing whose planned support region misses the predicted ξ steps towards
        # where ξ will be at its touch-down; a reflex step keeps its target once its time is up
        on = reflex_on[idx]
        rflx = S.reflex[idx, ki]                                   # a copy (fancy indexing)
        frozen = rflx & (prog >= 1.0)
        if on.any():
            sx, sy, syaw = S.foot_x[idx, si], S.foot_y[idx, si], S.foot_yaw[idx, si]
            kx0, ky0 = S.foot_x[idx, ki], S.foot_y[idx, ki]
            support_sole = K.sole_corners(sx, sy, syaw, robot["sole_length_m"], robot["sole_width_m"])
            elapsed = t - S.lift_time[idx, ki]
            q_r = {name: sub(p[name], idx) for name in ("reflex_margin_m", "reflex_swing_s", "max_foot_speed_m_s")}
            four_ss = np.full(idx.shape[0], 4)
            px, py, _ = K.nearest_point(support_sole, four_ss, xi_x[idx], xi_y[idx])   # p*: the ZMP's best hold
            check = on & ~rflx
            if check.any():
                planned = K.sole_corners(tx, ty, tyaw, robot["sole_length_m"], robot["sole_width_m"])
                horizon = reflex_horizon_s(elapsed, np.hypot(tx - kx0, ty - ky0), swing_floor_s=q_r["reflex_swing_s"],
                                           max_foot_speed_m_s=q_r["max_foot_speed_m_s"])
                ex, ey = predicted_capture_point(xi_x[idx], xi_y[idx], px, py, omega=q["zeta"], horizon_s=horizon)
                # ξ̂ lies on the ray from p* through ξ, so p* is its nearest support point too; the hull is
                # needed only where ξ̂ is beyond the margin from both soles (an exact shortcut)
                near = np.minimum(np.hypot(ex - px, ey - py), K.nearest_point(planned, four_ss, ex, ey)[2])
                cand = np.nonzero(check & (near > q_r["reflex_margin_m"]))[0]
                if cand.shape[0]:
                    hull, count = K.convex_hull(np.concatenate([support_sole[cand], planned[cand]], axis=1),
                                                np.ones((cand.shape[0], 8), dtype=bool))
                    _, _, d_xi = K.nearest_point(hull, count, ex[cand], ey[cand])
                    rflx[cand] |= d_xi > sub(q_r["reflex_margin_m"], cand)
            go = on & rflx & ~frozen
            if go.any():
                rx, ry, ryaw, ex, ey = self._reflex_landing(left_kicks, kx0, ky0, tyaw, px, py, sx, sy, syaw,
                                                            xi_x[idx], xi_y[idx], elapsed, robot, p, idx)
                go &= np.hypot(rx - ex, ry - ey) < np.hypot(tx - ex, ty - ey)
                tx, ty, tyaw = np.where(go, rx, tx), np.where(go, ry, ty), np.where(go, ryaw, tyaw)
        if frozen.any():
            tx = np.where(frozen, S.target_x[idx, ki], tx)
            ty = np.where(frozen, S.target_y[idx, ki], ty)
            tyaw = np.where(frozen, S.target_yaw[idx, ki], tyaw)
        S.target_x[idx, ki], S.target_y[idx, ki], S.target_yaw[idx, ki] = tx, ty, tyaw
        # progress: the largest φ (not for a swing the reflex lifted, which is timed), then the swing
        # time floors: robot.max_swing_s always, simulation.reflex_swing_s for a reflex swing; at most 1
        prog = np.where(defined & (phi > prog) & ~S.reflex_lift[idx, ki], phi, prog)
        elapsed = t - S.lift_time[idx, ki]
        floor = elapsed / sub(p["max_swing_s"], idx)
        prog = np.where(floor > prog, floor, prog)
        floor = elapsed / sub(p["reflex_swing_s"], idx)
        prog = np.where(rflx & (floor > prog), floor, prog)
        prog = np.minimum(prog, 1.0)                               # the floors pass 1 when the foot is late
        S.progress[idx, ki] = prog

        # where the smooth swing profile wants the foot, reached at a bounded foot speed
        frac = swing_fraction(prog)
        lx, ly, lyaw = S.lift_x[idx, ki], S.lift_y[idx, ki], S.lift_yaw[idx, ki]
        want_x = lx + (tx - lx) * frac
        want_y = ly + (ty - ly) * frac
        want_yaw = lyaw + K.wrap_angle(tyaw - lyaw) * frac
        kx, ky, kyaw = S.foot_x[idx, ki], S.foot_y[idx, ki], S.foot_yaw[idx, ki]
        dx, dy = want_x - kx, want_y - ky
        dist = np.hypot(dx, dy)
        max_step = sub(p["max_foot_step_m"], idx)
        fast = dist > max_step
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = max_step / dist
        dx, dy = np.where(fast, dx * scale, dx), np.where(fast, dy * scale, dy)
        kx, ky = kx + dx, ky + dy
        dyaw = K.wrap_angle(want_yaw - kyaw)
        max_turn = sub(p["max_foot_turn_rad"], idx)
        kyaw = kyaw + np.minimum(np.maximum(dyaw, -max_turn), max_turn)
        done = prog >= 1.0 - 1e-12
        land = done & (np.hypot(tx - kx, ty - ky) <= 1e-12) & (np.abs(K.wrap_angle(tyaw - kyaw)) <= 1e-12)
        hover = sub(p["hover_m"], idx)
        z = lift_scale[idx] * lift_height(prog, np.abs(c_z[idx]), max_height=sub(p["max_lift_height_m"], idx),
                                          dbar=sub(p["dbar"], idx))
        z = np.where((fast | rflx) & (z < hover), hover, z)
        z = np.where(done, hover, z)
        kx, ky, kyaw = np.where(land, tx, kx), np.where(land, ty, ky), np.where(land, tyaw, kyaw)
        z = np.where(land, 0.0, z)
        landed_reflex = rflx & land
        rflx = rflx & ~land
        S.reflex[idx, ki] = rflx
        S.foot_x[idx, ki], S.foot_y[idx, ki], S.foot_yaw[idx, ki], S.foot_z[idx, ki] = kx, ky, kyaw, z
        if land.any():
            landed = idx[land]
            S.phase[landed] = DOUBLE_SUPPORT
            for j in np.nonzero(land & alive[idx])[0]:
                rec = self.records[S.ids[idx[j]]]
                side = "left" if ki[j] == LEFT else "right"
                x_, y_, yaw_ = float(tx[j]), float(ty[j]), float(tyaw[j])
                data = {"x": x_, "y": y_, "yaw": yaw_}
                if landed_reflex[j]:
                    data["reflex"] = True
                rec.events.append(Event(t, "touch-down", side, data))
                rec.footprints.append(Footprint(t, side, x_, y_, yaw_))
        S.lifted |= lifted_now

    # -- logs and monitors -----------------------------------------------------------------------
    def allocate_logs(self, n_steps: int) -> None:
        """Preallocate the logs for ``n_steps`` control steps (``log_every`` set)."""
        if self.log_every is None:
            return
        n = len(self.specs)
        n_samples = n_steps // self.log_every + 1
        self.logs = {}
        for name, ncols in CHANNELS.items():
            dtype = {"left_contact": bool, "right_contact": bool, "support_phase": np.int8}.get(name, float)
            shape = (n, n_samples) if ncols == 1 else (n, n_samples, ncols)
            self.logs[name] = np.zeros(shape, dtype=dtype)

    def _log(self, alive: Array) -> None:
        """``Simulator._log`` for the robots still standing up (after a geometry fall: no sample)."""
        S, logs = self.state, self.logs
        assert logs is not None
        ids = S.ids[alive]
        j = self.n_logged[ids]
        contact = self._contact()
        standing = S.mode == STANDING
        ref_pose = np.where(standing[:, None], np.stack([S.stand_x, S.stand_y, S.stand_heading], axis=1),
                            S.ref[:, :3])
        values = {
            "time_s": np.full(S.ids.shape[0], self.time_s),
            "com_position_in_world": np.stack([S.com_x, S.com_y], axis=1),
            "com_velocity_in_world": np.stack([S.com_vx, S.com_vy], axis=1),
            "zmp_desired_in_world": S.zmp_desired, "zmp_in_world": S.zmp,
            "left_foot_pose_in_world": np.stack([S.foot_x[:, LEFT], S.foot_y[:, LEFT], S.foot_yaw[:, LEFT]], axis=1),
            "right_foot_pose_in_world": np.stack([S.foot_x[:, RIGHT], S.foot_y[:, RIGHT], S.foot_yaw[:, RIGHT]],
                                                 axis=1),
            "left_foot_height_m": S.foot_z[:, LEFT], "right_foot_height_m": S.foot_z[:, RIGHT],
            "left_contact": contact[:, LEFT], "right_contact": contact[:, RIGHT],
            "support_phase": S.phase, "zmp_phase": S.zmp_phase, "reference_pose_in_world": ref_pose,
            "reference_curvature_1_m": S.kappa, "command_raw": S.raw, "command_applied": S.applied,
            "state_in_moving_frame": S.st[:, :4], "rho": S.rho, "push_force_in_world": S.push_force,
        }
        for name, v in values.items():
            logs[name][ids, j] = v[alive]
        self.n_logged[ids] = j + 1

    def _monitor(self, zx: Array, zy: Array, alive: Array) -> None:
        """Online invariant checks: applied ZMP vs support region, soles apart, a foot on the floor."""
        S = self.state
        constrain = self.table.constrain_zmp & alive
        _, _, d = K.nearest_point_edges(self._edges(), zx, zy)
        overlap = K.polygons_overlap(self._sole(LEFT), self._sole(RIGHT))
        contact = self._contact()
        airborne = ~contact[:, LEFT] & ~contact[:, RIGHT]
        S.mon_checks = S.mon_checks + alive
        S.mon_zmp_out = np.where(constrain, np.maximum(S.mon_zmp_out, d), S.mon_zmp_out)
        S.mon_overlap = S.mon_overlap + (overlap & alive)
        S.mon_airborne = S.mon_airborne + (airborne & alive)

    def _close_record(self, i: int, steps: int) -> None:
        """Copy the counters of active row ``i`` into its robot's record."""
        S = self.state
        rec = self.records[S.ids[i]]
        rec.steps_simulated = steps
        rec.monitor_checks = int(S.mon_checks[i])
        rec.max_zmp_outside_support_m = float(S.mon_zmp_out[i])
        rec.feet_overlap_checks = int(S.mon_overlap[i])
        rec.both_feet_lifted_checks = int(S.mon_airborne[i])

    def finish(self) -> None:
        """Close the records of the robots still walking at the end."""
        for i in range(self.state.ids.shape[0]):
            self._close_record(i, self.step_index)

    # -- running ---------------------------------------------------------------------------------
    def run(self, duration_s: float) -> float:
        """Simulate ``duration_s`` seconds (each robot stops at its fall); returns the wall time [s]."""
        n_steps = round(duration_s / self.dt_s)
        self.allocate_logs(n_steps)
        wall0 = _time.perf_counter()
        with np.errstate(all="ignore"):       # rows of robots that just fell may hold NaN
            for _ in range(n_steps):
                if self.state.ids.shape[0] == 0:
                    break
                self.step()
        self.finish()
        return _time.perf_counter() - wall0


def contains4(sole: Array, count: Array, x: Array, y: Array) -> Array:
    """``support.contains(sole, x, y, INSIDE_TOLERANCE_M)`` for ``(R, 4, 2)`` soles."""
    return K.contains(sole, count, x, y, INSIDE_TOLERANCE_M)

"""Side-steps combined with every other command field, up to and at the limits (batch engine).

Every robot starts at rest and gets one command for the whole run: a speed in ``--speeds`` (fractions
of ``limits.max_speed_m_s``), a lateral speed in ``--laterals`` (fractions of
``limits.max_lateral_speed_m_s``) and one of the turns below, where "at the limit" means the largest
raw value a command may carry (the filter then applies the joint limits):

    none         κ = 0, yaw rate 0
    κ±½          κ = ±½ ω_max/|v| (half the turn rate; ±½ of the geometric bound at v = 0)
    κ±           κ = ±(1 − margin)/l (the geometric bound; the turn-rate limit cuts κ v to ±ω_max)
    yaw±½        yaw rate ±½ max_yaw_rate
    yaw±         yaw rate ±max_yaw_rate
    κ±yaw±       κ and yaw rate both at their bounds, same sign (for v > 0 the heading-rate limit
                 then cuts the yaw rate; for v < 0 κ v and the yaw rate have opposite signs)

It prints, for each (speed, turn) row and lateral column, ``ok`` and the lateral speed the filter
applied at the end [m/s], or the fall time [s]; then the number of falls (0 expected). With
``--random N`` it also runs N robots whose four command fields jump every 0.5–2 s to random values in
±1.2 times their bounds (seeds 0..N−1), to check the transitions between the grid's points, and
the same schedules without yaw rate, without lateral speed, and with neither.
``--joint N`` runs N robots (seeds ``--first-seed`` …) whose four fields jump every 1–5 s to commands
inside the advertised joint limits, 30 % of the jumps to a corner (``--set key=value`` overrides a
parameter for them). ``--corners N`` holds each corner command after N disturbed starts, ``--trace``
prints one transition step by step and ``--response`` the response times of command steps
(``docs/sidestep.md``, "Changing commands").
``--handoff N`` runs N robots that end a full side-step straight into full speed (the transition
that still fell, ``handoff_specs``), with and without the full turn.
``--capacity`` instead scans lateral speeds alone (from rest, 20 s each, the limit raised to what
the geometry allows) to find what the controller really carries sideways.

Usage (from the repository root)::

    PYTHONPATH=. python scripts/sidestep_grid.py                  # the full grid, 30 s each
    PYTHONPATH=. python scripts/sidestep_grid.py --duration 4 --speeds=-1,0,1 --laterals=-1,1
    PYTHONPATH=. python scripts/sidestep_grid.py --random 40 --speeds= --laterals=   # random schedules only
    PYTHONPATH=. python scripts/sidestep_grid.py --joint 100 --speeds= --laterals=   # abrupt changes, 0 falls
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import random
import sys
import time
from collections.abc import Sequence

import numpy as np

import morphwalk as mw
from morphwalk.batch import BatchSimulator, RobotSpec

TURNS = ("none", "κ+½", "κ-½", "κ+", "κ-", "yaw+½", "yaw-½", "yaw+", "yaw-", "κ+yaw+", "κ-yaw-")


def grid_specs(parameters: mw.Parameters, speeds: Sequence[float], laterals: Sequence[float],
               turns: Sequence[str] = TURNS) -> list[RobotSpec]:
    """One robot per (speed fraction, turn, lateral fraction), labelled ``"v|turn|v_w"``."""
    lim = parameters.limits
    kmax = parameters.max_curvature_1_m
    specs = []
    for fv in speeds:
        for turn in turns:
            sign = -1.0 if "-" in turn else 1.0
            half = turn.endswith("½")
            kappa = sign * kmax if "κ" in turn else 0.0
            if half and "κ" in turn:
                v = abs(fv) * lim.max_speed_m_s
                kappa = sign * (0.5 * lim.max_turn_rate_rad_s / v if v > 0.0 else 0.5 * kmax)
            yaw = sign * lim.max_yaw_rate_rad_s * (0.5 if half else 1.0) if "yaw" in turn else 0.0
            for fw in laterals:
                command = mw.Command(speed=fv * lim.max_speed_m_s, curvature=kappa, yaw_rate=yaw,
                                     lateral_speed=fw * lim.max_lateral_speed_m_s, step=True)
                specs.append(RobotSpec(parameters=parameters, commands=command, label=f"{fv:g}|{turn}|{fw:g}"))
    return specs


def run_grid(speeds: Sequence[float], laterals: Sequence[float], turns: Sequence[str] = TURNS, *,
             duration_s: float = 30.0, parameters: mw.Parameters | None = None,
             backend: str = "auto") -> tuple[list[RobotSpec], mw.batch.BatchResult]:
    """Run the grid; returns the specs and the batch result (logged every 0.1 s)."""
    p = parameters if parameters is not None else mw.Parameters()
    specs = grid_specs(p, speeds, laterals, turns)
    every = max(1, round(0.1 / p.simulation.dt_s))
    return specs, BatchSimulator(specs, backend=backend).run(duration_s, log_every=every)


def random_specs(parameters: mw.Parameters, count: int, duration_s: float) -> list[RobotSpec]:
    """Robots whose four command fields jump every 0.5–2 s to values in ±1.2 times their bounds."""
    lim = parameters.limits
    bounds = (lim.max_speed_m_s, parameters.max_curvature_1_m, lim.max_yaw_rate_rad_s, lim.max_lateral_speed_m_s)
    specs = []
    for seed in range(count):
        rng = random.Random(seed)
        entries, t = [], 0.0
        while t < duration_s:
            v, k, yaw, lat = (rng.uniform(-1.2, 1.2) * b for b in bounds)
            k = max(-bounds[1], min(bounds[1], k))          # a raw κ beyond the geometric bound is refused
            entries.append((t, mw.Command(speed=v, curvature=k, yaw_rate=yaw, lateral_speed=lat, step=True)))
            t += rng.uniform(0.5, 2.0)
        specs.append(RobotSpec(parameters=parameters, commands=mw.CommandSchedule(entries), label=f"random:{seed}"))
    return specs


def joint_sample(rng: random.Random, parameters: mw.Parameters, extreme: bool) -> mw.Command:
    """One command inside the advertised joint limits (``CommandLimits.joint_limits``).

    Uniform: each field uniform in its bound, rejected until the heading-rate limit (at the speed's
    ``turn_rate_bound``) and the lateral ellipsoid hold. Extreme: every field at −its bound, 0 or +its
    bound (κ at the geometric bound), then brought onto the joint limits in the filter's order (κ v to
    ±ω(v), the yaw rate into the heading-rate range,
    the lateral speed onto the ellipsoid), so the command sits on a corner of the limits.
    """
    from morphwalk.commands import lateral_speed_bound, yaw_rate_bounds
    lim = parameters.limits
    kmax = parameters.max_curvature_1_m
    vmax, wmax = lim.max_speed_m_s, lim.max_turn_rate_rad_s
    ymax, lmax = lim.max_yaw_rate_rad_s, lim.max_lateral_speed_m_s
    while True:
        if extreme:
            v, k, yaw, lat = (rng.choice((-1.0, 0.0, 1.0)) * b for b in (vmax, kmax, ymax, lmax))
            turn = lim.turn_rate_bound(v)
            if abs(k * v) > turn:
                k = turn / v if k * v > 0 else -turn / v
        else:
            v, k, yaw, lat = (rng.uniform(-b, b) for b in (vmax, kmax, ymax, lmax))
            turn = lim.turn_rate_bound(v)
            if abs(k * v) > turn:
                continue
        lo, hi = yaw_rate_bounds(k * v, max_turn_rate=turn, max_yaw_rate=ymax)
        if extreme:
            yaw = min(max(yaw, lo), hi)
        elif not lo <= yaw <= hi:
            continue
        bound = lateral_speed_bound(v, k * v + yaw, max_speed=vmax, max_lateral_speed=lmax, max_turn_rate=wmax)
        if extreme:
            lat = math.copysign(bound, lat) if lat else 0.0
        elif abs(lat) > bound:
            continue
        return mw.Command(speed=v, curvature=k, yaw_rate=yaw, lateral_speed=lat, step=True)


def joint_specs(parameters: mw.Parameters, count: int, duration_s: float, *, first_seed: int = 0,
                interval_s: tuple[float, float] = (1.0, 5.0), extreme_share: float = 0.3) -> list[RobotSpec]:
    """Robots whose four command fields jump every ``interval_s`` to commands inside the advertised joint
    limits (:func:`joint_sample`; a share ``extreme_share`` of the jumps go to a corner), seeds
    ``first_seed`` … ``first_seed + count − 1``, labelled ``"joint:seed"``."""
    specs = []
    for seed in range(first_seed, first_seed + count):
        rng = random.Random(seed)
        entries, t = [], 0.0
        while t < duration_s:
            entries.append((t, joint_sample(rng, parameters, rng.random() < extreme_share)))
            t += rng.uniform(*interval_s)
        specs.append(RobotSpec(parameters=parameters, commands=mw.CommandSchedule(entries), label=f"joint:{seed}"))
    return specs


def handoff_specs(parameters: mw.Parameters, count: int, *, first_seed: int = 0,
                  turn: bool = True) -> list[RobotSpec]:
    """Robots that end a full side-step straight into full speed: one random command inside the joint
    limits for 1–4 s, then a side-step at ±``max_lateral_speed`` on the spot (κ −8, 0 or 8 1/m) for
    2–5 s, then ±``max_speed`` with the full heading rate ``turn_rate_bound(v_max)`` by curvature or
    by yaw rate (``turn=True``) or straight; seeds ``first_seed`` …, labelled ``"handoff:seed"``."""
    lim = parameters.limits
    specs = []
    for seed in range(first_seed, first_seed + count):
        rng = random.Random(seed)
        t0 = rng.uniform(1.0, 4.0)
        first = joint_sample(rng, parameters, False)
        lateral = rng.choice((-1.0, 1.0)) * lim.max_lateral_speed_m_s
        kappa = rng.choice((-1.0, 0.0, 1.0)) * parameters.max_curvature_1_m
        side = mw.Command(curvature=kappa, lateral_speed=lateral, step=True)
        t1 = t0 + rng.uniform(2.0, 5.0)
        v = rng.choice((-1.0, 1.0)) * lim.max_speed_m_s
        w = rng.choice((-1.0, 1.0)) * lim.turn_rate_bound(v) * (1.0 if turn else 0.0)
        by_curvature = rng.random() < 0.5
        last = mw.Command(speed=v, curvature=w / v if by_curvature else 0.0,
                          yaw_rate=0.0 if by_curvature else w, step=True)
        schedule = mw.CommandSchedule([(0.0, first), (t0, side), (t1, last)])
        specs.append(RobotSpec(parameters=parameters, commands=schedule, label=f"handoff:{seed}"))
    return specs


def _without(specs: Sequence[RobotSpec], name: str) -> list[RobotSpec]:
    """The same robots with the command field ``name`` set to 0 in every entry."""
    out = []
    for spec in specs:
        schedule = spec.commands
        entries = [(t, dataclasses.replace(c, **{name: 0.0}))
                   for t, c in zip(schedule.times_s, schedule.commands, strict=True)]
        out.append(RobotSpec(parameters=spec.parameters, commands=mw.CommandSchedule(entries), label=spec.label))
    return out


def table(specs: Sequence[RobotSpec], result: mw.batch.BatchResult, laterals: Sequence[float],
          parameters: mw.Parameters | None = None) -> str:
    """Markdown table: rows (speed, turn), columns lateral speed; cells ``ok v_w`` or ``fell t``."""
    p = parameters if parameters is not None else mw.Parameters()
    lim = p.limits
    head = "| v [m/s] | turn | " + " | ".join(f"v_w = {fw * lim.max_lateral_speed_m_s:+.3f}" for fw in laterals) + " |"
    lines = [head, "|" + "---|" * (2 + len(laterals))]
    fell = result.fell
    for row in range(0, len(specs), len(laterals)):
        fv, turn, _ = specs[row].label.split("|")
        cells = []
        for i in range(row, row + len(laterals)):
            if fell[i]:
                cells.append(f"**fell {result.fall_time_s[i]:.2f} s**")
            else:
                applied = result.result(i).command_applied[-1]
                cells.append(f"ok {applied[3]:+.3f}")
        lines.append(f"| {float(fv) * lim.max_speed_m_s:+.2f} | {turn} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def capacity(backend: str = "auto") -> int:
    """Print which lateral speeds alone (both signs, 20 s from rest) walk with the rule's geometric bound
    as the limit (:func:`morphwalk.feet.sidestep.max_sidestep_speed`)."""
    from morphwalk.feet.sidestep import max_sidestep_speed
    base = mw.Parameters()
    ctrl, robot = base.controller, base.robot
    bound = max_sidestep_speed(foot_distance=robot.foot_distance_m, max_step_width=robot.max_step_width_m,
                               sole_width=robot.sole_width_m, dbar=ctrl.dbar_m,
                               lateral_period_s=ctrl.lateral_period_s)
    p = base.with_overrides({"limits.max_lateral_speed_m_s": bound})
    speeds = [0.10, 0.11, 0.12, 0.125, 0.13, 0.14, 0.15, 0.16]
    specs = [RobotSpec(parameters=p, commands=mw.Command(lateral_speed=s * v), label=f"{s * v:+.3f}")
             for v in speeds for s in (1.0, -1.0)]
    result = BatchSimulator(specs, backend=backend).run(20.0)
    print(f"geometric bound of the rule: {bound:.4f} m/s")
    for spec, fell, t in zip(specs, result.fell, result.fall_time_s, strict=True):
        print(f"v_w {spec.label} m/s: " + (f"fell at {t:.2f} s" if fell else "walks 20 s"))
    return 0


RESPONSES = {
    "speed 0 → 0.3 m/s": (mw.Command(step=True), mw.Command(speed=0.3, step=True), "speed"),
    "speed 0.1 → 0.3 m/s, κ = 2 1/m": (mw.Command(speed=0.1, curvature=2.0), mw.Command(speed=0.3, curvature=2.0),
                                       "speed"),
    "lateral 0 → 0.1 m/s": (mw.Command(step=True), mw.Command(lateral_speed=0.1, step=True), "lateral"),
    "side-step 0.1 m/s → speed 0.3 m/s": (mw.Command(lateral_speed=0.1, step=True), mw.Command(speed=0.3, step=True),
                                          "speed"),
}


def responses(backend: str = "auto", settle_s: float = 6.0, after_s: float = 8.0) -> int:
    """Print the response time of command steps: each robot holds the first command ``settle_s``, then
    the second; the time [s] until the COM's speed (along the heading, or sideways), averaged over one
    lateral period, first reaches 90 % of the step, and the final heading rate [rad/s]."""
    p = mw.Parameters()
    specs = [RobotSpec(parameters=p, commands=mw.CommandSchedule([(0.0, a), (settle_s, b)]), label=name)
             for name, (a, b, _) in RESPONSES.items()]
    result = BatchSimulator(specs, backend=backend).run(settle_s + after_s, log_every=1)
    for i, (name, (a, b, field)) in enumerate(RESPONSES.items()):
        r = result.result(i)
        h = r.reference_pose_in_world[:, 2]
        vel = r.com_velocity_in_world
        along = vel[:, 0] * np.cos(h) + vel[:, 1] * np.sin(h)
        side = -vel[:, 0] * np.sin(h) + vel[:, 1] * np.cos(h)
        signal = r.cycle_average(along if field == "speed" else side)
        t = r.time_s[: len(signal)] + 0.5 * p.controller.lateral_period_s
        start = getattr(a, "speed" if field == "speed" else "lateral_speed")
        end = getattr(b, "speed" if field == "speed" else "lateral_speed")
        reached = np.flatnonzero((t >= settle_s) & (signal >= start + 0.9 * (end - start)))
        rise = f"{t[reached[0]] - settle_s:.2f} s" if len(reached) else "never"
        applied = r.command_applied[-1]
        print(f"{name}: 90 % after {rise}; applied at the end v = {applied[0]:.3f} m/s, "
              f"κ v + yaw = {applied[0] * applied[1] + applied[2]:.3f} rad/s, v_w = {applied[3]:.3f} m/s"
              + (f" (fell at {r.fall_time_s:.2f} s)" if r.fell else ""))
    return 0


def corners(count: int, backend: str = "auto") -> int:
    """Print how often a held command falls after a disturbed start: each of ``count`` robots first
    follows one random command inside the limits (:func:`joint_sample`, 1–5 s), then holds the
    corner command 15 s (speed v and heading rate ω by curvature, or a side-step alone)."""
    p = mw.Parameters()
    held = {f"v {v:+.2f} m/s, ω {w:.1f} rad/s": {"speed": v, "curvature": w / v}
            for v in (0.2, 0.25, 0.3, -0.3) for w in (0.0, 0.4, 0.6, 0.8)}
    held.update({f"v_w {w:.2f} m/s": {"lateral_speed": w} for w in (0.07, 0.1)})
    specs = []
    for name, fields in held.items():
        for seed in range(count):
            rng = random.Random(1000 + seed)
            first = joint_sample(rng, p, rng.random() < 0.3)
            entries = [(0.0, first), (rng.uniform(1.0, 5.0), mw.Command(step=True, **fields))]
            specs.append(RobotSpec(parameters=p, commands=mw.CommandSchedule(entries), label=name))
    result = BatchSimulator(specs, backend=backend).run(20.0)
    for k, name in enumerate(held):
        print(f"{name}: {int(result.fell[k * count:(k + 1) * count].sum())} falls / {count}")
    return 0


def trace(backend: str = "auto") -> int:
    """Print one transition step by step: 2.46 s at 0.02 m/s with κ = 7.65 1/m, yaw rate −0.44 rad/s and
    0.034 m/s sideways, then "0.3 m/s straight": the applied command every 0.05 s from 2.4 s, the
    touch-downs (foot relative to the COM, along and across the heading) and the fall."""
    p = mw.Parameters()
    first = mw.Command(speed=0.02, curvature=7.65, yaw_rate=-0.44, lateral_speed=0.034, step=True)
    schedule = mw.CommandSchedule([(0.0, first), (2.46, mw.Command(speed=0.3, step=True))])
    r = BatchSimulator([RobotSpec(parameters=p, commands=schedule)], backend=backend).run(8.0, log_every=1).result(0)
    for j in range(2400, min(r.n, 4500), 50):
        v, k, yaw, lat = r.command_applied[j]
        print(f"t {r.time_s[j]:5.2f} s: v {v:.3f} m/s, κ {k:5.2f} 1/m, heading rate {k * v + yaw:+.3f} rad/s, "
              f"v_w {lat:.3f} m/s, ZMP phase {r.zmp_phase[j]:.2f}, COM lateral velocity "
              f"{r.state_in_moving_frame[j, 3]:+.3f} m/s")
    for e in r.events:
        if e.time_s >= 2.4 and e.kind in ("touch-down", "lift-off", "fall"):
            j = min(int(np.searchsorted(r.time_s, e.time_s)), r.n - 1)
            h, (cx, cy) = r.reference_pose_in_world[j, 2], r.com_position_in_world[j]
            where = ""
            if "x" in e.data:
                dx, dy = e.data["x"] - cx, e.data["y"] - cy
                ahead, left = dx * math.cos(h) + dy * math.sin(h), -dx * math.sin(h) + dy * math.cos(h)
                where = f" at {ahead:+.3f} m ahead, {left:+.3f} m left"
            print(f"{e.time_s:6.3f} s {e.kind} {e.foot or ''}{where} {e.data.get('reason', '')}")
    return 0


def _fractions(text: str) -> list[float]:
    return [float(x) for x in text.split(",") if x.strip()]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=30.0, help="simulated time per robot [s] (30)")
    parser.add_argument("--speeds", type=_fractions, default=[-1.0, -2 / 3, -1 / 3, 0.0, 1 / 3, 2 / 3, 1.0],
                        help="speed fractions of limits.max_speed_m_s (default -1,-2/3,...,1)")
    parser.add_argument("--laterals", type=_fractions, default=[-1.0, -0.5, 0.0, 0.5, 1.0],
                        help="lateral speed fractions of limits.max_lateral_speed_m_s (default -1,-0.5,0,0.5,1)")
    parser.add_argument("--random", type=int, default=0, help="also run this many random schedules")
    parser.add_argument("--joint", type=int, default=0,
                        help="also run this many schedules jumping every 1-5 s inside the advertised joint limits")
    parser.add_argument("--handoff", type=int, default=0,
                        help="also run this many side-steps at the limit ended straight into full speed "
                             "(with and without the full turn)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="parameter override for --joint, e.g. limits.max_lateral_acceleration_m_s2=0.25")
    parser.add_argument("--first-seed", type=int, default=0, help="first seed of --joint (0)")
    parser.add_argument("--capacity", action="store_true", help="scan lateral speeds alone beyond the limit")
    parser.add_argument("--response", action="store_true", help="response times of command steps")
    parser.add_argument("--corners", type=int, default=0, help="held corners after N disturbed starts each")
    parser.add_argument("--trace", action="store_true", help="one transition step by step")
    parser.add_argument("--backend", default="auto", help="batch backend (auto, serial, processes)")
    args = parser.parse_args(argv)
    if args.capacity:
        return capacity(args.backend)
    if args.response:
        return responses(args.backend)
    if args.corners:
        return corners(args.corners, args.backend)
    if args.trace:
        return trace(args.backend)
    falls = 0
    if args.speeds and args.laterals:
        wall = time.perf_counter()
        specs, result = run_grid(args.speeds, args.laterals, duration_s=args.duration, backend=args.backend)
        print(table(specs, result, args.laterals))
        falls += int(result.fell.sum())
        print(f"\ngrid: {len(specs)} robots x {args.duration:g} s: {int(result.fell.sum())} falls "
              f"(wall {time.perf_counter() - wall:.0f} s)")
    if args.random:
        wall = time.perf_counter()
        specs = random_specs(mw.Parameters(), args.random, args.duration)
        variants = {"all four fields": specs, "no yaw rate": _without(specs, "yaw_rate"),
                    "no lateral speed": _without(specs, "lateral_speed"),
                    "speed and curvature only": _without(_without(specs, "yaw_rate"), "lateral_speed")}
        every = [s for group in variants.values() for s in group]
        result = BatchSimulator(every, backend=args.backend).run(args.duration)
        for k, (name, group) in enumerate(variants.items()):
            fell = result.fell[k * len(specs):(k + 1) * len(specs)]
            labels = [s.label.split(":")[1] for s, f in zip(group, fell, strict=True) if f]
            print(f"random schedules, {name}: {len(group)} robots x {args.duration:g} s: {len(labels)} falls "
                  f"(seeds {', '.join(labels) or '-'})")
            falls += len(labels)
        print(f"(wall {time.perf_counter() - wall:.0f} s)")
    if args.joint:
        wall = time.perf_counter()
        overrides = {k: float(v) for k, v in (item.split("=", 1) for item in args.set)}
        specs = joint_specs(mw.Parameters().with_overrides(overrides), args.joint, args.duration,
                            first_seed=args.first_seed)
        result = BatchSimulator(specs, backend=args.backend).run(args.duration)
        fell = [(s.label.split(":")[1], t) for s, f, t in zip(specs, result.fell, result.fall_time_s, strict=True) if f]
        where = ", ".join(f"seed {k} at {t:.2f} s" for k, t in fell) or "-"
        print(f"joint-limit schedules: {len(specs)} robots x {args.duration:g} s: {len(fell)} falls "
              f"({where}; wall {time.perf_counter() - wall:.0f} s)")
        falls += len(fell)
    if args.handoff:
        wall = time.perf_counter()
        overrides = {k: float(v) for k, v in (item.split("=", 1) for item in args.set)}
        p = mw.Parameters().with_overrides(overrides)
        for turn in (True, False):
            specs = handoff_specs(p, args.handoff, first_seed=args.first_seed, turn=turn)
            result = BatchSimulator(specs, backend=args.backend).run(16.0)
            fell = [s.label.split(":")[1] for s, f in zip(specs, result.fell, strict=True) if f]
            print(f"side-step then full speed {'with the full turn' if turn else 'straight'}: {len(specs)} robots "
                  f"x 16 s: {len(fell)} falls (seeds {', '.join(fell[:12]) or '-'}{' ...' if len(fell) > 12 else ''})")
            falls += len(fell)
        print(f"(wall {time.perf_counter() - wall:.0f} s)")
    return 1 if falls else 0


if __name__ == "__main__":
    sys.exit(main())

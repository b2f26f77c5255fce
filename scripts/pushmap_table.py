"""Push maps of the four gaits of issue 14 and their ratio to the time-aware bound, as markdown tables.

Runs ``python -m morphwalk.batch pushmap --json`` for standing, stepping in place and walking at
0.15 and 0.3 m/s (24 directions × 8 phases by default) and prints, per gait and direction, the largest
Δv survived at every phase, its mean over the phases, the time-aware N-step bound at every phase
(:mod:`morphwalk.capturability`) and the ratio survived / bound (at every phase, and the worst phase's
own ratio). Every option this script does not know is passed to the push-map tool, so controller
settings and presets reach it:

    nice -n 10 python scripts/pushmap_table.py
    nice -n 10 python scripts/pushmap_table.py --preset paper --label ", paper" --out runs/paper.json
    python scripts/pushmap_table.py --from runs/paper.json           # the tables again, nothing run
    python scripts/pushmap_table.py --from runs/new.json --against runs/old.json   # cell by cell
    python scripts/pushmap_table.py --cell 180:6:0.75 --speeds 0.3    # one robot of the map, logged
    python scripts/pushmap_table.py --replay=-30:5:0.6 --speeds 0.3   # its steps in the bound's model

``--against`` compares two reports of the same grid cell by cell (a cell: one direction and phase, its
largest Δv survived at that phase and every smaller one): per gait, the cells up and down, the worst
cell's ratio to the bound, the cells below 70 % of it and the mean over directions of the every-phase
ratio, before → after, and every cell that changed. ``--cell DIRECTION:PHASE:DV`` runs one robot of the
walking map (direction [deg], phase index of ``--phases``, Δv [m/s]; the first of ``--speeds``) with
the single simulator and prints its fall, its steps after the push and, every 50 ms, its speed ``v_u``,
the applied speed and the lateral offset Δw. ``--replay DIRECTION:PHASE:DV`` runs the same robot and
replays its first four steps after the push in the bound's model: whether they capture the push there,
and ξ at each touch-down in the model and in the robot.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
from pathlib import Path
from typing import Any

from morphwalk.results import atomic_write_text


def _pairs(rows: dict[str, Any], key: str, fmt: str) -> list[str]:
    """Cells for 0°, ±15°, …, 180° (left / right of each ± pair) of one quantity."""
    by_deg = {round(float(d)): r for d, r in rows.items()}
    cells = []
    for deg in sorted({abs(d) for d in by_deg}):
        keys = [deg] if deg in (0, 180) else [deg, -deg]
        keys = [k if k != 180 or 180 in by_deg else -180 for k in keys]
        vals = []
        for k in keys:
            v = by_deg.get(k, {}).get(key)
            vals.append("–" if v is None else format(v, fmt))
        cells.append(" / ".join(vals))
    return cells


def _angles(rows: dict[str, Any]) -> list[str]:
    degs = sorted({abs(round(float(d))) for d in rows})
    return [f"{d}°" if d in (0, 180) else f"±{d}°" for d in degs]


def markdown(report: dict[str, Any], label: str = "") -> str:
    """The tables of one ``pushmap --json`` report."""
    steps = report["parameters"]["ratio_steps"]
    out = []
    summary = ["| gait | every direction and phase [m/s] | bound, every direction [m/s] | survived/bound, worst "
               "cell | survived/bound, mean over directions (every phase) | largest survived/bound | cells above "
               "the bound |", "|---|---:|---:|---:|---:|---:|---:|"]
    for g in report["gaits"].values():
        rows = g["directions"]
        head = "| " + " | ".join(["", *_angles(rows)]) + " |"
        out += [f"**{g['title']}{label}** (left / right of each ± pair)", "", head,
                "|---" + "|---:" * (head.count("|") - 2) + "|"]
        for key, name, fmt in (("every_phase_m_s", "every phase [m/s]", ".2f"), ("mean_m_s", "mean over phases [m/s]",
                                                                                 ".2f")):
            out.append("| " + " | ".join([name, *_pairs(rows, key, fmt)]) + " |")
        bound_rows = {d: {"b": r["bound_m_s"][str(steps)]} for d, r in rows.items() if "bound_m_s" in r}
        if bound_rows:
            out.append("| " + " | ".join([f"{steps}-step bound, every phase [m/s]", *_pairs(bound_rows, "b", ".2f")])
                       + " |")
            ratio = {d: {"r": None if r["ratio_every_phase"] is None else 100 * r["ratio_every_phase"],
                         "w": 100 * r["ratio_worst_phase"]} for d, r in rows.items()}
            out.append("| " + " | ".join(["survived/bound, every phase [%]", *_pairs(ratio, "r", ".0f")]) + " |")
            out.append("| " + " | ".join(["survived/bound, worst phase [%]", *_pairs(ratio, "w", ".0f")]) + " |")
            worst = min(r["w"] for r in ratio.values())
            bmin = min(r["b"] for r in bound_rows.values())
            cells = [(s, b) for r in rows.values() for s, b in zip(r["per_phase_m_s"], r["bound_per_phase_m_s"],
                                                                    strict=True) if b > 0]
            top = max(s / b for s, b in cells) if cells else 0.0
            above = sum(1 for s, b in cells if s > b)
            summary.append(f"| {g['title']}{label} | {g['every_direction_m_s']:.2f} | {bmin:.2f} | {worst:.0f} % | "
                           f"{100 * _mean_every_phase(g):.0f} % | {100 * top:.0f} % | {above} of "
                           f"{sum(len(r['per_phase_m_s']) for r in rows.values())} |")
        out.append("")
    return "\n".join(out + summary) + "\n"


#: A cell below this ratio of its bound is a weak cell (the goal of issue 14).
WEAK_RATIO = 0.7


def _cells(report: dict[str, Any]) -> dict[str, dict[tuple[float, int], tuple[float, float]]]:
    """``{gait title: {(direction [deg], phase index): (survived, bound) [m/s]}}`` of a report."""
    return {g["title"]: {(float(d), i): (s, b) for d, r in g["directions"].items()
                         for i, (s, b) in enumerate(zip(r["per_phase_m_s"], r["bound_per_phase_m_s"], strict=True))}
            for g in report["gaits"].values()}


def _mean_every_phase(report_gait: dict[str, Any]) -> float:
    every = [r["ratio_every_phase"] for r in report_gait["directions"].values() if r["ratio_every_phase"] is not None]
    return sum(every) / max(len(every), 1)


def comparison(before: dict[str, Any], after: dict[str, Any]) -> str:
    """Cell by cell, the gaits the two reports share: cells up and down, worst cell, weak cells and mean
    ratio before → after (markdown), then every changed cell."""
    old, new = _cells(before), _cells(after)
    means = {g["title"]: _mean_every_phase(g) for g in before["gaits"].values()}
    means_after = {g["title"]: _mean_every_phase(g) for g in after["gaits"].values()}
    rows = ["| gait | cells up | cells down | worst cell survived/bound | cells below 70 % of the bound | mean over "
            "directions (every phase) |", "|---|---:|---:|---:|---:|---:|"]
    changed = []
    for title, cells in old.items():
        if title not in new:
            continue
        if new[title].keys() != cells.keys():
            raise SystemExit(f"{title}: the two reports are not on the same grid")
        up = down = 0
        for key in sorted(cells):
            (s0, b), s1 = cells[key], new[title][key][0]
            if abs(s1 - s0) > 1e-9:
                up, down = up + (s1 > s0), down + (s1 < s0)
                changed.append(f"- {title}, {key[0]:g}°, phase {key[1]}: {s0:.2f} → {s1:.2f} m/s (bound {b:.2f})")

        def worst(c: dict[tuple[float, int], tuple[float, float]]) -> float:
            return min(s / b for s, b in c.values() if b > 0)

        def weak(c: dict[tuple[float, int], tuple[float, float]]) -> int:
            return sum(1 for s, b in c.values() if b > 0 and s / b < WEAK_RATIO)

        rows.append(f"| {title} | {up} | {down} | {100 * worst(cells):.0f} → {100 * worst(new[title]):.0f} % | "
                    f"{weak(cells)} → {weak(new[title])} | "
                    f"{100 * means[title]:.0f} → {100 * means_after[title]:.0f} % |")
    return "\n".join([*rows, "", *changed]) + "\n"


def _cell_run(speed_m_s: float, direction_deg: float, phase: int, phases: int, delta_v_m_s: float,
              preset: str) -> tuple[Any, Any, float, float]:
    """One robot of the walking push map, pushed as the map pushes it, run for 3 s after its push:
    ``(parameters, result, push time [s], heading at the push [rad])``."""
    import math

    import numpy as np

    from morphwalk.batch.pushmap import SETTLE_S, _reference_times
    from morphwalk.commands import Command
    from morphwalk.parameters import Parameters
    from morphwalk.pushes import Push
    from morphwalk.simulator import Simulator

    params = Parameters.preset(preset)
    command = Command(speed=speed_m_s)
    times, headings = _reference_times("walking", command, params, np.arange(phases) / phases, SETTLE_S)
    t_push, heading = float(times[phase]), float(headings[phase])
    push = Push.from_velocity_change(t_push, delta_v_m_s, heading + math.radians(direction_deg),
                                     params.robot.mass_kg, 0.1)
    return params, Simulator(params, command, pushes=[push]).run(t_push + 3.0), t_push, heading


def cell_log(speed_m_s: float, direction_deg: float, phase: int, phases: int, delta_v_m_s: float,
             preset: str = "default", every_s: float = 0.05) -> str:
    """One robot of the walking push map, pushed as the map pushes it, logged after its push (text): every
    lift-off and touch-down from the lift-off before the push, with the capture point ξ = p + v/ζ then
    (at a touch-down also ξ along the landed sole's outward lateral axis from its centre, > 0: toward its
    outer edge), then Δw and the speeds."""
    import numpy as np

    from morphwalk.feet.controller import outward_of

    params, run, t_push, _ = _cell_run(speed_m_s, direction_deg, phase, phases, delta_v_m_s, preset)
    fall = f"fell at {run.fall_time_s:.3f} s: {run.fall_reason}" if run.fell else "no fall"
    out = [f"walking {speed_m_s:g} m/s, pushed {delta_v_m_s:g} m/s toward {direction_deg:g}° at phase "
           f"{phase}/{phases} (t = {t_push:.3f} s), preset {preset}: {fall}"]
    zeta = params.controller.zeta
    lifts = [e.time_s for e in run.events if e.kind == "lift-off" and e.time_s < t_push]
    t_from = lifts[-1] if lifts else t_push                  # from the lift-off of the foot swinging then
    for e in run.events:
        if e.time_s >= t_from and e.kind in ("lift-off", "touch-down"):
            k = min(int(np.searchsorted(run.time_s, e.time_s)), run.n - 1)
            xi_x, xi_y = run.com_position_in_world[k] + run.com_velocity_in_world[k] / zeta
            line = (f"  {e.time_s:7.3f} s {e.kind:10s} {e.foot:5s} x = {e.data['x']:.3f} m, y = {e.data['y']:+.3f} m, "
                    f"ξ = ({xi_x:.3f}, {xi_y:+.3f}) m")
            if e.kind == "touch-down":
                # ξ along the landed sole's outward lateral axis (away from the other foot), from its centre
                outward = outward_of(1.0 if e.foot == "left" else -1.0, xi_x - e.data["x"], xi_y - e.data["y"],
                                     e.data.get("yaw", 0.0))
                line += f", ξ {outward:+.3f} m outward of its centre"
            out.append(line + (" (reflex)" if e.data.get("reflex") else ""))
    i0 = int(np.searchsorted(run.time_s, t_push))
    stride = max(1, round(every_s / params.simulation.dt_s))
    out.append("  t [s], v_u [m/s], applied speed [m/s], Δw [m]:")
    for i in range(i0, run.n, stride):
        st = run.state_in_moving_frame[i]
        out.append(f"  {run.time_s[i]:7.3f} {st[2]:+.3f} {run.command_applied[i, 0]:+.3f} {st[1]:+.3f}")
    return "\n".join(out) + "\n"


def bound_replay(speed_m_s: float, direction_deg: float, phase: int, phases: int, delta_v_m_s: float,
                 preset: str = "default", steps: int = 4) -> str:
    """The robot's own steps after its push, replayed in the time-aware bound's model (text): whether
    the bound captures the push (:func:`morphwalk.capturability.is_capturable`), then, for each of the
    robot's first ``steps`` steps, ξ at its touch-down in the model and in the robot (the bound's
    frame: the heading at the push, the COM then at the origin) and whether the steps so far, as an
    explicit plan, capture the push in that model (:func:`~morphwalk.capturability.plan_captures`:
    the same landings and times, the ZMP at ξ's nearest point of the support), up to the first that
    does."""
    import math

    import numpy as np

    from morphwalk import capturability as cap
    from morphwalk.batch.pushmap import _states_at

    params, run, t_push, heading = _cell_run(speed_m_s, direction_deg, phase, phases, delta_v_m_s, preset)
    limits = cap.limits_from_parameters(params)
    state = _states_at(run, [t_push], [heading], params)[0]
    i0 = min(round(t_push / params.simulation.dt_s), run.n - 1)
    origin = run.com_position_in_world[i0]
    c, sn = math.cos(heading), math.sin(heading)

    def frame(x: float, y: float) -> tuple[float, float]:
        dx, dy = x - float(origin[0]), y - float(origin[1])
        return c * dx + sn * dy, -sn * dx + c * dy

    zeta = params.controller.zeta
    plan, robot_xi = [], []
    lifted = {"left": -math.inf, "right": -math.inf}
    for e in run.events:
        if e.kind == "lift-off":
            lifted[e.foot] = e.time_s
        elif e.kind == "touch-down" and e.time_s > t_push and len(plan) < steps:
            k = min(int(np.searchsorted(run.time_s, e.time_s)), run.n - 1)
            xi = run.com_position_in_world[k] + run.com_velocity_in_world[k] / zeta
            # the foot already moves in the control step of its lift-off: it lifts one step earlier in the model
            lift_s = max(lifted[e.foot] - params.simulation.dt_s - t_push, 0.0)
            plan.append((e.foot, lift_s, e.time_s - t_push, *frame(e.data["x"], e.data["y"])))
            robot_xi.append(frame(float(xi[0]), float(xi[1])))
    direction = math.radians(direction_deg)
    fall = f"fell at {run.fall_time_s:.3f} s" if run.fell else "no fall"
    bound = cap.is_capturable(state, delta_v_m_s, direction, limits, steps=steps)
    out = [f"walking {speed_m_s:g} m/s, pushed {delta_v_m_s:g} m/s toward {direction_deg:g}° at phase "
           f"{phase}/{phases}, preset {preset}: the robot {fall}",
           f"  the {steps}-step bound captures it: {bound}"]
    model = cap.plan_capture_points(state, delta_v_m_s, direction, limits, plan)
    if len(model) < len(plan):
        out.append(f"  (step {len(model) + 1} is not feasible in the bound's model: reach, swing floor or foot speed)")
    for k, ((side, lift_s, td_s, x, y), (mx, my), (rx, ry)) in enumerate(zip(plan, model, robot_xi, strict=False)):
        # a plan that has captured the push is done: the model then holds ξ still, the robot walks on
        done = cap.plan_captures(state, delta_v_m_s, direction, limits, plan[:k + 1])
        out.append(f"  {side:5s} lifts {lift_s:6.3f} s, lands {td_s:6.3f} s at ({x:+.3f}, {y:+.3f}) m: ξ then "
                   f"({mx:+.3f}, {my:+.3f}) m in the model, ({rx:+.3f}, {ry:+.3f}) m in the robot; the steps so far "
                   f"capture it in the model: {done}")
        if done:
            break
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0], epilog="other options go to the push map")
    ap.add_argument("--directions", default="24")
    ap.add_argument("--phases", default="8")
    ap.add_argument("--speeds", default="0.15,0.3", help="walking speeds [m/s]")
    ap.add_argument("--dv-max", default="1.8",
                    help="largest Δv of the grid [m/s] (default 1.8: above the largest 4-step bound of these maps, "
                         "1.74 m/s, so that the grid cuts off no cell's ratio)")
    ap.add_argument("--label", default="", help="text appended to each gait's name in the tables")
    ap.add_argument("--out", type=Path, default=None, help="also write the JSON report here")
    ap.add_argument("--figure", default="/dev/null", help="the push-map figure (default: none kept)")
    ap.add_argument("--from", dest="source", type=Path, default=None,
                    help="print the tables of a report written before (--out) instead of running the maps")
    ap.add_argument("--against", type=Path, default=None,
                    help="with --from: compare it cell by cell with this earlier report of the same grid")
    ap.add_argument("--cell", default=None, metavar="DIRECTION:PHASE:DV",
                    help="log one robot of the walking map (the first of --speeds) instead of running the maps")
    ap.add_argument("--replay", default=None, metavar="DIRECTION:PHASE:DV",
                    help="replay the steps of one robot of the walking map in the bound's model instead")
    ap.add_argument("--preset", default="default", help="parameter preset (goes to the push map too)")
    args, rest = ap.parse_known_args(argv)
    if args.replay is not None:
        direction, phase, dv = args.replay.split(":")
        print(bound_replay(float(args.speeds.split(",")[0]), float(direction), int(phase), int(args.phases), float(dv),
                           args.preset), end="")
        return 0
    if args.cell is not None:
        direction, phase, dv = args.cell.split(":")
        print(cell_log(float(args.speeds.split(",")[0]), float(direction), int(phase), int(args.phases), float(dv),
                       args.preset), end="")
        return 0
    rest = [*rest, "--preset", args.preset]
    if args.against is not None and args.source is None:
        ap.error("--against needs --from")
    if args.source is not None:
        report = json.loads(args.source.read_text(encoding="utf-8"))
        if args.against is not None:
            print(comparison(json.loads(args.against.read_text(encoding="utf-8")), report))
        else:
            print(markdown(report, args.label))
        return 0
    from morphwalk.batch.pushmap import main as pushmap_main

    options = ["--json", "--gaits", "standing,stepping,walking", "--speeds", args.speeds, "--directions",
               args.directions, "--phases", args.phases, "--dv-max", args.dv_max, *rest]
    figure = args.figure
    if figure == "/dev/null":
        import tempfile

        tmp = tempfile.TemporaryDirectory()
        figure = str(Path(tmp.name) / "pushmap.png")
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        code = pushmap_main([*options, "--figure", figure])
    if code != 0:
        return code
    report = json.loads(buffer.getvalue())
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args.out, json.dumps(report, indent=1) + "\n")
    print(f"<!-- python scripts/pushmap_table.py {' '.join(argv if argv is not None else sys.argv[1:])} -->")
    print(markdown(report, args.label))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

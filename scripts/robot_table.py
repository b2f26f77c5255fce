"""The robot table of docs/robots.md: a robot from a robot file walking the standard cases in MuJoCo.

Usage (from the repository root, in the README's venv)::

    .venv/bin/python scripts/robot_table.py --robot op3 --json runs/robot-table-op3.json
    .venv/bin/python scripts/robot_table.py --robot t1 --cases straight-0.3 arc+1 --json runs/robot-table-t1.json
    .venv/bin/python scripts/robot_table.py --robot op3 --cases push --push-levels 0.3 0.45 0.6
    .venv/bin/python scripts/robot_table.py --robot op3 --cases push --push-speed 0 --preset paper
    .venv/bin/python scripts/robot_table.py --robot op3 --cases step-in-place --force-difference response_s=0
    .venv/bin/python scripts/robot_table.py --robot op3 --cases side-step-0.05 --leveling pitch_gain=1
    .venv/bin/python scripts/robot_table.py --robot op3 --cases arc+1 --loop zmp_distribution=soles

Each case is a scenario run by :func:`morphwalk.robots.physics.run_robot_physics` with the robot's
servos as published and the default settings (leg-odometry estimator). Printed per case: fall, steps,
measured ZMP vs the applied desired ZMP (RMS over the whole run and outside 30 ms after each
touch-down), measured COM vs the controller's point mass (RMS), the largest peak leg torque as a
fraction of its limit (and which joint), the share of the run the most saturated leg servo spent at
99 % of its torque limit or more (and which), the real-time factor (simulated over wall time, and over CPU
time) and the mean speed of the measured COM.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from morphwalk.body.stabilizer import Stabilizer
from morphwalk.robots import load_robot
from morphwalk.robots.physics import RobotPhysicsSettings, run_robot_physics
from morphwalk.robots.posture import TorsoFeedbackGains
from morphwalk.robots.stabilization import AnkleAdmittanceGains, ForceDifferenceGains, SwingLevelingGains
from morphwalk.scenarios import load_scenario
from morphwalk.scenarios.loader import Override, loads_scenario


def _walk(name: str, duration: float, **command: float | bool) -> tuple[str, str]:
    fields = ", ".join(f"{k} = {str(v).lower() if isinstance(v, bool) else v}" for k, v in command.items())
    return name, f'name = "{name}"\nduration_s = {duration}\n[commands]\nentries = [{{ time_s = 0.0, {fields} }}]\n'


def cases(duration: float, top_speed: float) -> dict[str, object]:
    """Case name -> scenario (TOML text or (built-in name, overrides))."""
    out: dict[str, object] = {}
    for name, text in (
            _walk("step-in-place", duration, step=True),
            _walk("straight-0.1", duration, speed=0.1),
            _walk("straight-0.2", duration, speed=0.2),
            _walk("straight-0.25", duration, speed=0.25),
            _walk("straight-0.3", duration, speed=0.3),
            _walk("backward-0.1", duration, speed=-0.1),
            _walk("arc+1", duration, speed=0.2, curvature=1.0),
            _walk("arc-1", duration, speed=0.2, curvature=-1.0),
            _walk("arc+2", duration, speed=0.2, curvature=2.0),
            _walk("arc-2", duration, speed=0.2, curvature=-2.0),
            _walk("side-step-0.05", duration, lateral_speed=0.05),
            _walk("side-step+0.07", duration, lateral_speed=0.07),
            _walk("side-step-0.07", duration, lateral_speed=-0.07),
            _walk("side-step+0.09", duration, lateral_speed=0.09),
            _walk("side-step-0.09", duration, lateral_speed=-0.09),
            _walk("turn-0.4", duration, yaw_rate=0.4)):
        out[name] = text
    out["figure-eight"] = ("figure-eight", [])
    for seed in (0, 1, 2):
        out[f"sim-a-seed{seed}"] = ("sim-a", [Override("seed", seed, "--seed")])
    out["stop-from-top"] = (f'name = "stop-from-top"\nduration_s = 12.0\n[commands]\nentries = [\n'
                            f'  {{ time_s = 0.0, speed = {top_speed} }},\n  {{ time_s = 8.0, step = false }},\n]\n')
    return out


def push_case(direction_deg: float, delta_v: float, preset: str = "default", speed_m_s: float = 0.15) -> str:
    """Walking at ``speed_m_s`` (0: standing), one push of ``delta_v`` [m/s] for 0.1 s at 8 s, with the
    parameter ``preset`` (``default`` or ``paper``)."""
    return (f'name = "push"\nduration_s = 15.0\n[parameters]\npreset = "{preset}"\n[commands]\n'
            f'entries = [{{ time_s = 0.0, speed = {speed_m_s} }}]\n'
            f'[[pushes]]\nstart_s = 8.0\ndelta_v_m_s = {delta_v}\ndirection_deg = {direction_deg}\nduration_s = 0.1\n')


def run_scenario(robot, scenario, settings: RobotPhysicsSettings, observer=None):
    """One scenario on a robot in physics (its commands, path, pushes, duration and pose)."""
    return run_robot_physics(robot, scenario.parameters, scenario.commands, path=scenario.build_path(),
                             pushes=scenario.pushes, duration_s=scenario.duration_s,
                             initial_pose=scenario.resolved_initial_pose(), settings=settings, observer=observer)


def outcome_line(result) -> str:
    """The physics outcome in one line: fall, steps, ZMP and COM errors."""
    o = result.outcome()
    return (f"fell {o['fell']} at {o['fall_time_s']} s ({o['fall_reason']}), {o['steps']} steps, "
            f"ZMP {1e3 * o['zmp_rms_m']:.1f} mm ({1e3 * o['zmp_rms_excluding_impacts_m']:.1f} outside impacts), "
            f"COM {1e3 * o['com_rms_m']:.1f} mm")


def run_case(robot, spec: object, settings: RobotPhysicsSettings) -> dict:
    if isinstance(spec, tuple):
        scenario = load_scenario(spec[0], spec[1])
    else:
        scenario = loads_scenario(str(spec), file="<robot_table>")
    result = run_scenario(robot, scenario, settings)
    legs = set()
    for joint in robot.legs:
        j = robot.mj_model.joint(joint.name).id
        legs.update(robot.mj_model.actuator(a).name for a in range(robot.mj_model.nu)
                    if robot.mj_model.actuator_trnid[a, 0] == j)
    ratios = {name: result.peak_joint_torque_n_m[name] / result.torque_limit_n_m[name] for name in legs
              if math.isfinite(result.torque_limit_n_m[name])}
    at_limit = {name: result.saturated_time_s[name] for name in legs}
    # ties at the limit (several servos reach 1.00): the one that stayed there longest
    worst = max(ratios, key=lambda name: (round(ratios[name], 2), at_limit[name])) if ratios else None
    longest = max(at_limit, key=at_limit.get) if at_limit else None
    # mean speed: the COM path sampled at the left foot's touch-downs (once per gait cycle: no sway)
    touch = [e.time_s for e in result.events if e.kind == "touch-down" and e.foot == "left"]
    index = np.searchsorted(result.time_s, touch) if touch else np.zeros(0, dtype=int)
    index = index[index < result.n]
    com = result.com_measured_in_world[index, :2]
    distance = float(np.sum(np.linalg.norm(np.diff(com, axis=0), axis=1))) if len(index) > 1 else 0.0
    span = float(result.time_s[index[-1]] - result.time_s[index[0]]) if len(index) > 1 else 0.0
    speeds = np.linalg.norm(result.com_velocity_point_mass_in_world, axis=1)
    return {**result.outcome(), "simulated_s": result.simulated_s, "duration_s": scenario.duration_s,
            "real_time_factor_cpu": result.real_time_factor_cpu,
            "peak_torque_fraction": ratios[worst] if worst else math.nan, "peak_torque_joint": worst,
            "saturated_fraction": at_limit[longest] / result.simulated_s if longest and result.simulated_s > 0
            else 0.0, "saturated_joint": longest if longest and at_limit[longest] > 0.0 else None,
            "mean_speed_m_s": distance / span if span > 0 else 0.0,
            "max_planned_speed_m_s": float(np.max(speeds)) if speeds.size else math.nan,
            "ik_solve_ms": result.ik_mean_solve_time_s * 1e3}


def _row(name: str, r: dict) -> str:
    state = f"fell at {r['fall_time_s']:.1f} s" if r["fell"] else "no"
    joint = r["peak_torque_joint"] or "-"
    return (f"| {name} | {state} | {r['steps']} | {r['zmp_rms_m'] * 1e3:.1f} "
            f"| {r['zmp_rms_excluding_impacts_m'] * 1e3:.1f} | {r['com_rms_m'] * 1e3:.1f} "
            f"| {r['peak_torque_fraction']:.2f} ({joint}) | {100 * r['saturated_fraction']:.1f} % "
            f"({r['saturated_joint'] or '-'}) | "
            f"{r['real_time_factor']:.1f}x / {r['real_time_factor_cpu']:.1f}x | {r['mean_speed_m_s']:.3f} |")


HEADER = ("| case | fell | steps | ZMP RMS [mm] | ZMP RMS outside impacts [mm] | COM RMS to point mass [mm] | "
          "peak leg torque / limit (joint) | time at the torque limit, most (joint) | real time (wall / CPU) | "
          "mean COM speed [m/s] |\n"
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="op3", help="built-in robot or robot TOML")
    parser.add_argument("--cases", nargs="*", help="case names (default: all, and the pushes)")
    parser.add_argument("--duration", type=float, default=30.0, help="simulated time of the walking cases [s]")
    parser.add_argument("--push-levels", type=float, nargs="*", default=[0.3],
                        help="Δv of the pushes [m/s], tried in order per direction until one falls")
    parser.add_argument("--preset", default="default", choices=("default", "paper"),
                        help="parameter preset of the push cases (paper: no stepping reflex, no steps from standing)")
    parser.add_argument("--push-speed", type=float, default=0.15,
                        help="walking speed of the push cases [m/s] (0: pushed while standing)")
    parser.add_argument("--estimator", default="kinematic", choices=("kinematic", "ground-truth"))
    parser.add_argument("--max-speed", type=float, help="lift or lower the robot's top speed [m/s]")
    parser.add_argument("--stabilizer", nargs="*", default=[], metavar="KEY=VALUE",
                        help="stabiliser gains over the robot's (e.g. lead_s=0.015 dcm_gain=0.5)")
    parser.add_argument("--ankle", nargs="*", default=[], metavar="KEY=VALUE",
                        help="ankle admittance gains (e.g. response_s=0.1; off by default)")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                        help="controller parameters over the robot's derived ones (e.g. robot.max_lift_height_m=0.018)")
    parser.add_argument("--force-difference", nargs="*", default=[], metavar="KEY=VALUE",
                        help="foot force difference control gains over the robot's (e.g. response_s=0 turns it off)")
    parser.add_argument("--leveling", nargs="*", default=[], metavar="KEY=VALUE",
                        help="swing-foot leveling gains over the robot's (e.g. pitch_gain=0 turns it off)")
    parser.add_argument("--torso", nargs="*", default=[], metavar="KEY=VALUE",
                        help="torso feedback gains over the robot's (e.g. pitch_gain=1 roll_gain=1)")
    parser.add_argument("--loop", nargs="*", default=[], metavar="KEY=VALUE",
                        help="fields of RobotPhysicsSettings (e.g. zmp_distribution=soles ik_every=2)")
    parser.add_argument("--json", type=Path, help="write the numbers here")
    args = parser.parse_args(argv)
    robot = load_robot(args.robot)
    stabilizer = Stabilizer(**{**dict(robot.file.stabilizer), **_pairs(parser, args.stabilizer)})
    settings = RobotPhysicsSettings(estimator=args.estimator, video_fps=0.0, max_speed_m_s=args.max_speed,
                                    stabilizer=stabilizer, ankle=AnkleAdmittanceGains(**_pairs(parser, args.ankle)),
                                    force_difference=ForceDifferenceGains(**{**dict(robot.file.force_difference),
                                                                             **_pairs(parser, args.force_difference)}),
                                    swing_leveling=SwingLevelingGains(**{**dict(robot.file.swing_leveling),
                                                                         **_pairs(parser, args.leveling)}),
                                    parameter_overrides=tuple(_pairs(parser, args.set).items()),
                                    torso_feedback=TorsoFeedbackGains(**{**dict(robot.file.torso_feedback),
                                                                         **_pairs(parser, args.torso)}),
                                    **loop_settings(parser, args.loop))
    table = cases(args.duration, robot.max_speed_m_s)
    chosen = args.cases if args.cases else [*table, "push"]
    results: dict[str, dict] = {}
    top = robot.max_speed_m_s if args.max_speed is None else args.max_speed
    print(f"robot {robot.name}: {robot.mass_kg:.2f} kg, COM height {robot.com_height_m:.3f} m, top speed "
          f"{top:g} m/s, estimator {args.estimator}, {stabilizer}"
          + (f", {settings.ankle}" if args.ankle else "") + (f", {' '.join(args.set)}" if args.set else "")
          + (f", {settings.force_difference}" if settings.force_difference.active else "")
          + (f", {settings.swing_leveling}" if settings.swing_leveling.active else "")
          + (f", {settings.torso_feedback}" if args.torso else "")
          + (f", {' '.join(args.loop)}" if args.loop else ""), flush=True)
    print(HEADER, flush=True)
    t0 = time.perf_counter()
    for name in chosen:
        if name == "push":
            for direction, label in ((90.0, "left"), (0.0, "forward"), (180.0, "backward"), (-90.0, "right")):
                for dv in args.push_levels:
                    key = f"push-{label}-{dv:g}"
                    results[key] = run_case(robot, push_case(direction, dv, args.preset, args.push_speed), settings)
                    print(_row(key, results[key]), flush=True)
                    _save(args.json, robot.name, args.estimator, results)
                    if results[key]["fell"]:
                        break
            continue
        if name not in table:
            parser.error(f"unknown case {name!r} (known: {', '.join(table)}, push)")
        results[name] = run_case(robot, table[name], settings)
        print(_row(name, results[name]), flush=True)
        _save(args.json, robot.name, args.estimator, results)
    print(f"({time.perf_counter() - t0:.0f} s wall)", file=sys.stderr)
    return 0


def _pairs(parser: argparse.ArgumentParser, items: list[str]) -> dict[str, float]:
    """``KEY=VALUE`` arguments as a dict of numbers."""
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        try:
            out[key] = float(value)
        except ValueError:
            parser.error(f"{item!r}: expected KEY=NUMBER")
        if not sep or not key:
            parser.error(f"{item!r}: expected KEY=NUMBER")
    return out


def loop_settings(parser: argparse.ArgumentParser, items: list[str]) -> dict[str, int | float | str]:
    """``KEY=VALUE`` arguments for :class:`~morphwalk.robots.physics.RobotPhysicsSettings`: integers, numbers
    where they parse as one, else strings."""
    out: dict[str, int | float | str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            parser.error(f"{item!r}: expected KEY=VALUE")
        for kind in (int, float, str):
            try:
                out[key] = kind(value)
                break
            except ValueError:
                continue
    return out


def _save(path: Path | None, robot_name: str, estimator: str, results: dict[str, dict]) -> None:
    """Write the numbers so far (after every case: a long table that is stopped keeps what it has)."""
    if path is None:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"robot": robot_name, "estimator": estimator, "cases": results}, indent=2,
                               default=float) + "\n", encoding="utf-8")


if __name__ == "__main__":
    raise SystemExit(main())

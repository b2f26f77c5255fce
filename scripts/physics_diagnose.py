"""Diagnose a robot's physics run: which servos saturate and why, contacts planned vs measured, ZMP and COM.

Usage (from the repository root, in the README's venv)::

    .venv/bin/python scripts/physics_diagnose.py --robot op3 --case straight-0.3 --max-speed 0.3 --duration 3
    .venv/bin/python scripts/physics_diagnose.py --robot t1 --case straight-0.2 --duration 4 --every 40

Runs one case of ``scripts/robot_table.py`` (same names, same options ``--stabilizer``, ``--ankle``,
``--force-difference``, ``--leveling``, ``--loop``, ``--set``) through
:func:`morphwalk.robots.physics.run_robot_physics` with an observer and prints

1. the outcome, the share of the samples left out as impacts and the error outside the planned
   touch-downs only, where the ZMP error outside impacts is (:func:`error_breakdown`), the planned
   lift-offs and touch-downs;
2. per leg joint: RMS and peak actuator torque, RMS joint speed, RMS of the joint's passive torque
   (damping and friction loss, ``qfrc_passive``) and the share of the run at 99 % of the torque limit;
3. the landing foot's pitch just before each planned touch-down;
4. every ``--every`` control periods: base height, torso tilt, support planned / measured
   (left, right), measured − desired ZMP, measured − point-mass COM, planned / measured sole heights,
   the feet's pitch, and the servos at their torque limit.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import robot_table

from morphwalk.body.stabilizer import Stabilizer
from morphwalk.robots import load_robot
from morphwalk.robots.feedforward import _torque_limit
from morphwalk.robots.physics import RobotPhysicsSettings
from morphwalk.robots.stabilization import AnkleAdmittanceGains, ForceDifferenceGains, SwingLevelingGains, sole_tilt
from morphwalk.scenarios import load_scenario
from morphwalk.scenarios.loader import loads_scenario


def error_breakdown(result) -> dict[str, tuple[float, float, float]]:
    """Where the ZMP error outside impacts is: per phase (single support as planned; double support
    planned and measured; planned double support with only the foot that landed last measured in
    contact, or only the other), the share of those samples, the share of their squared error and
    its RMS [m]."""
    e = np.linalg.norm(result.zmp_measured_in_world[:, :2] - result.zmp_applied_in_world[:, :2], axis=1)
    keep = ~result.impact_mask() & np.isfinite(e)
    lp, rp = result.left_contact_planned, result.right_contact_planned
    lm, rm = result.left_contact_measured, result.right_contact_measured
    last = np.zeros(result.n, dtype=int)                   # the foot that touched down last: 1 left, 2 right
    for event in result.events:
        if event.kind == "touch-down":
            last[result.time_s >= event.time_s] = 1 if event.foot == "left" else 2
    landed = np.where(last == 1, lm & ~rm, rm & ~lm) & (last > 0)
    other = np.where(last == 1, rm & ~lm, lm & ~rm) & (last > 0)
    phases = {
        "single support, measured as planned": (lp ^ rp) & (lm == lp) & (rm == rp),
        "single support, measured otherwise": (lp ^ rp) & ~((lm == lp) & (rm == rp)),
        "double support, both feet measured": lp & rp & lm & rm,
        "double support, only the foot that landed last measured": lp & rp & landed,
        "double support, only the other foot measured": lp & rp & other,
    }
    phases["the rest (e.g. double support, neither measured)"] = ~np.logical_or.reduce(list(phases.values()))
    total = float(np.sum(e[keep] ** 2)) or 1.0
    count = max(1, int(keep.sum()))
    out = {}
    for label, mask in phases.items():
        m = mask & keep
        out[label] = (m.sum() / count, float(np.sum(e[m] ** 2)) / total,
                      float(np.sqrt(np.mean(e[m] ** 2))) if m.any() else 0.0)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="op3", help="built-in robot or robot TOML")
    parser.add_argument("--case", default="step-in-place", help="a case of scripts/robot_table.py")
    parser.add_argument("--duration", type=float, default=3.0, help="simulated time [s]")
    parser.add_argument("--max-speed", type=float, help="lift or lower the robot's top speed [m/s]")
    parser.add_argument("--every", type=int, default=20, help="print one line every this many control periods")
    parser.add_argument("--stabilizer", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--ankle", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--force-difference", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--leveling", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--loop", nargs="*", default=[], metavar="KEY=VALUE")
    args = parser.parse_args(argv)
    robot = load_robot(args.robot)
    table = robot_table.cases(args.duration, robot.max_speed_m_s if args.max_speed is None else args.max_speed)
    if args.case not in table:
        parser.error(f"unknown case {args.case!r} (known: {', '.join(table)})")
    spec = table[args.case]
    scenario = load_scenario(spec[0], spec[1]) if isinstance(spec, tuple) else loads_scenario(str(spec), file="<case>")
    pairs = robot_table._pairs
    settings = RobotPhysicsSettings(
        video_fps=0.0, max_speed_m_s=args.max_speed,
        stabilizer=Stabilizer(**{**dict(robot.file.stabilizer), **pairs(parser, args.stabilizer)}),
        ankle=AnkleAdmittanceGains(**pairs(parser, args.ankle)),
        force_difference=ForceDifferenceGains(**{**dict(robot.file.force_difference),
                                                 **pairs(parser, args.force_difference)}),
        swing_leveling=SwingLevelingGains(**{**dict(robot.file.swing_leveling), **pairs(parser, args.leveling)}),
        parameter_overrides=tuple(pairs(parser, args.set).items()), **robot_table.loop_settings(parser, args.loop))
    m = robot.mj_model
    names = [m.actuator(i).name for i in range(m.nu)]
    limit = np.array([_torque_limit(m, i) for i in range(m.nu)])
    dof = np.array([m.jnt_dofadr[int(m.actuator_trnid[i, 0])] for i in range(m.nu)])
    legs = [a for a in range(m.nu) if int(m.actuator_trnid[a, 0]) in {m.joint(j.name).id for j in robot.legs}]
    torque, speed, passive, at_limit = [], [], [], []
    foot_bodies = (m.body(robot.file.left_foot.body).id, m.body(robot.file.right_foot.body).id)
    foot_pitch: list[tuple[float, float]] = []              # the feet's pitch (MuJoCo's) [rad]

    def observe(time_s: float, data, sim) -> None:
        applied = data.qfrc_actuator[dof]
        torque.append(applied.copy())
        speed.append(data.qvel[dof].copy())
        passive.append(data.qfrc_passive[dof].copy())
        at_limit.append([names[i] for i in legs if abs(applied[i]) >= 0.99 * limit[i]])
        foot_pitch.append((sole_tilt(data.xmat[foot_bodies[0]])[0], sole_tilt(data.xmat[foot_bodies[1]])[0]))

    r = robot_table.run_scenario(robot, scenario, settings, observe)
    print(f"{robot.name} {args.case}: {robot_table.outcome_line(r)}")
    planned_only = r.zmp_rms_excluding_planned_touch_downs_m
    print(f"left out as impacts: {100 * r.impact_share:.1f} % of the samples, "
          f"{len(r.touch_down_times_s())} windows; outside the planned touch-downs only: {1e3 * planned_only:.1f} mm")
    print("ZMP error outside impacts by phase (share of the time, share of the squared error, RMS):")
    for label, (time_share, error_share, rms) in error_breakdown(r).items():
        print(f"  {label:58s} {100 * time_share:5.1f} %  {100 * error_share:5.1f} %  {1e3 * rms:5.1f} mm")
    pitch = np.array(foot_pitch)
    before = [abs(pitch[j, 0 if e.foot == "left" else 1]) for e in r.events if e.kind == "touch-down"
              for j in [int(np.searchsorted(r.time_s, e.time_s)) - 1] if 0 <= j < len(pitch)]
    if before:
        print(f"landing foot pitch just before the planned touch-down: mean {math.degrees(np.mean(before)):.2f} deg, "
              f"largest {math.degrees(np.max(before)):.2f} deg")
    print("events:", ", ".join(f"{e.time_s:.3f} {e.kind} {e.foot or ''}".strip() for e in r.events
                               if e.kind in ("lift-off", "touch-down", "fall")))
    tq, qd, pa = np.array(torque), np.array(speed), np.array(passive)
    print(f"{'joint':>22} {'limit':>7} {'rms tq':>7} {'peak tq':>7} {'rms vel':>8} {'rms passive':>11} {'at limit':>8}")
    for i in legs:
        share = sum(names[i] in row for row in at_limit) / max(1, len(at_limit))
        print(f"{names[i]:>22} {limit[i]:7.2f} {np.sqrt(np.mean(tq[:, i] ** 2)):7.2f} {np.max(np.abs(tq[:, i])):7.2f} "
              f"{np.sqrt(np.mean(qd[:, i] ** 2)):8.2f} {np.sqrt(np.mean(pa[:, i] ** 2)):11.2f} {100 * share:7.1f}%")
    print("   t [s]  base [m] tilt [deg] support planned/measured  ZMP meas-des [mm]  COM meas-pm [mm]  "
          "sole z planned/measured L, R [mm]  pitch L, R [deg]  at the torque limit")
    for i in range(0, r.n, args.every):
        zm, za = r.zmp_measured_in_world[i], r.zmp_applied_in_world[i]
        cm, cp = r.com_measured_in_world[i], r.com_point_mass_in_world[i]
        print(f"{r.time_s[i]:8.3f} {r.pelvis_height_m[i]:8.3f} {math.degrees(r.torso_tilt_rad[i]):9.1f}  "
              f"{int(r.left_contact_planned[i])}{int(r.right_contact_planned[i])}/"
              f"{int(r.left_contact_measured[i])}{int(r.right_contact_measured[i])}"
              f"  ({1e3 * (zm[0] - za[0]):6.1f}, {1e3 * (zm[1] - za[1]):6.1f})"
              f"  ({1e3 * (cm[0] - cp[0]):5.1f}, {1e3 * (cm[1] - cp[1]):5.1f})"
              f"  {1e3 * r.left_foot_pose_in_world[i, 2]:4.1f}/{1e3 * r.left_sole_measured_in_world[i, 2]:4.1f}"
              f" {1e3 * r.right_foot_pose_in_world[i, 2]:4.1f}/{1e3 * r.right_sole_measured_in_world[i, 2]:4.1f}"
              + (f"  {math.degrees(pitch[i, 0]):5.1f} {math.degrees(pitch[i, 1]):5.1f}" if i < len(pitch) else "")
              + f"  {' '.join(at_limit[i]) if i < len(at_limit) else ''}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

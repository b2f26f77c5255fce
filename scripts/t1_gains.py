"""The Booster T1's gait settings (issue 11): the robot file's choices against their neighbours, in MuJoCo.

Usage (from the repository root, in the README's venv)::

    .venv/bin/python scripts/t1_gains.py                                  # the sweep of docs/robots.md
    .venv/bin/python scripts/t1_gains.py --neighbours --cases straight-0.3 arc+1 arc-2 figure-eight
    .venv/bin/python scripts/t1_gains.py --cases straight-0.35 straight-0.4 --variants file
    .venv/bin/python scripts/t1_gains.py --cases straight-0.3 --variants "torso.pitch_gain=1.7"

Each variant is the built-in ``t1`` robot file with some of its settings replaced, written as
``TABLE.KEY=VALUE`` pairs separated by spaces: ``torso.KEY`` (``[torso_feedback]``, keys of
:class:`~morphwalk.robots.posture.TorsoFeedbackGains`), ``stabilizer.KEY`` (``[stabilizer]``),
``controller.KEY`` (``[controller]``, a field name of the parameter sections), ``stance.knee_bend_rad``;
``file`` is the file as it is. Each case (those of ``scripts/robot_table.py``, and ``straight-V`` for any
speed V [m/s]) is one run of :func:`morphwalk.robots.physics.run_robot_physics` with the published
actuators; one table row per variant and case (the columns of ``robot_table.py``).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import robot_table

from morphwalk.robots import load_robot, load_robot_file
from morphwalk.robots.file import RobotFile, controller_keys
from morphwalk.robots.physics import RobotPhysicsSettings

#: The sweep of docs/robots.md: the file, what it had before (torso pitch gain 1, no rate term, 0.5 m/s^2,
#: q_w 1.5), each change undone alone, and two neighbours of the torso gains at 0.5 m/s^2.
SWEEP = (
    "file",
    "torso.pitch_gain=1.0 torso.rate_gain_s=0 controller.max_acceleration_m_s2=0.5 controller.q_w=1.5",
    "controller.q_w=1.5",
    "torso.rate_gain_s=0",
    "torso.pitch_gain=1.0",
    "controller.max_acceleration_m_s2=0.5",
    "torso.pitch_gain=1.3 controller.max_acceleration_m_s2=0.5",
    "torso.pitch_gain=1.5 controller.max_acceleration_m_s2=0.5",
)
#: The neighbours of the chosen values (``--variants`` of docs/robots.md, with ``--cases straight-0.3 arc+1
#: arc-2 figure-eight``).
NEIGHBOURS = ("controller.q_w=1.6", "controller.q_w=1.8", "torso.rate_gain_s=0.07", "torso.rate_gain_s=0.09",
              "torso.pitch_gain=1.3", "torso.pitch_gain=1.5")
CASES = ("straight-0.3", "arc+1", "arc-1")


def variant(base: RobotFile, text: str) -> RobotFile:
    """The robot file ``base`` with the ``TABLE.KEY=VALUE`` settings of ``text`` (``file``: none)."""
    if text.strip() == "file":
        return base
    torso, stabilizer, controller = dict(base.torso_feedback), dict(base.stabilizer), dict(base.controller)
    changes: dict[str, object] = {}
    keys = controller_keys()
    for item in text.split():
        name, sep, value = item.partition("=")
        table, _, key = name.partition(".")
        if not sep or not key:
            raise SystemExit(f"{item!r}: expected TABLE.KEY=NUMBER")
        number = float(value)
        if table == "torso":
            torso[key] = number
        elif table == "stabilizer":
            stabilizer[key] = number
        elif table == "controller":
            if key not in keys:
                raise SystemExit(f"{item!r}: no [controller] key {key!r}")
            controller[keys[key]] = number
        elif name == "stance.knee_bend_rad":
            changes["knee_bend_rad"] = number
        else:
            raise SystemExit(f"{item!r}: TABLE must be torso, stabilizer, controller or stance")
    return dataclasses.replace(base, torso_feedback=tuple(torso.items()), stabilizer=tuple(stabilizer.items()),
                               controller=tuple(controller.items()), **changes)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="*", default=list(CASES), help="cases of robot_table.py or straight-V")
    parser.add_argument("--variants", nargs="*", default=list(SWEEP), help="settings over the t1 file")
    parser.add_argument("--neighbours", action="store_true", help="the variants of NEIGHBOURS instead")
    parser.add_argument("--duration", type=float, default=30.0, help="simulated time of each case [s]")
    parser.add_argument("--max-speed", type=float, help="lift or lower the robot's top speed [m/s]")
    args = parser.parse_args(argv)
    base = load_robot_file("t1")
    print(f"t1 file: torso feedback {dict(base.torso_feedback)}, stabilizer {dict(base.stabilizer)}, "
          f"controller {dict(base.controller)}", flush=True)
    print("| variant |" + robot_table.HEADER[1:].replace("\n| --- |", "\n| --- | --- |", 1), flush=True)
    t0 = time.perf_counter()
    for text in (NEIGHBOURS if args.neighbours else args.variants):
        robot = load_robot(variant(base, text))
        table = robot_table.cases(args.duration, robot.max_speed_m_s)
        for name in args.cases:
            speed = name[len("straight-"):]
            if name not in table and name.startswith("straight-") and speed.replace(".", "", 1).isdigit():
                table[name] = robot_table._walk(name, args.duration, speed=float(speed))[1]
            if name not in table:
                parser.error(f"unknown case {name!r} (known: {', '.join(table)}, straight-V)")
            settings = RobotPhysicsSettings(video_fps=0.0, max_speed_m_s=args.max_speed)
            result = robot_table.run_case(robot, table[name], settings)
            print(f"| {text} " + robot_table._row(name, result), flush=True)
    print(f"({time.perf_counter() - t0:.0f} s wall)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The robot videos of docs/robots.md: a physics run of a robot rendered with its meshes.

Usage (from the repository root, in the README's venv)::

    .venv/bin/python scripts/robot_videos.py --robot op3 --case figure-eight --out docs/videos/op3-figure-eight.mp4
    .venv/bin/python scripts/robot_videos.py --robot op3 --case pushes --out docs/videos/op3-pushes.mp4

``figure-eight`` is the built-in scenario (40 s); ``pushes`` walks at 0.15 m/s and is pushed with
Δv = 0.3 m/s for 0.1 s to the left (4 s), forward (8 s), backward (12 s) and to the right (16 s).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from morphwalk.robots import load_robot
from morphwalk.robots.physics import run_robot_physics
from morphwalk.robots.render import render_robot_video
from morphwalk.scenarios import load_scenario
from morphwalk.scenarios.loader import loads_scenario

PUSHES = """name = "pushes"
duration_s = 20.0
[commands]
entries = [{ time_s = 0.0, speed = 0.15 }]
""" + "".join(f"[[pushes]]\nstart_s = {t}\ndelta_v_m_s = 0.3\ndirection_deg = {d}\nduration_s = 0.1\n"
              for t, d in ((4.0, 90), (8.0, 0), (12.0, 180), (16.0, -90)))


def straight(speed_m_s: float) -> str:
    """20 s straight at ``speed_m_s`` [m/s] (the case ``straight-V``)."""
    return (f'name = "straight-{speed_m_s:g}"\nduration_s = 20.0\n[commands]\n'
            f'entries = [{{ time_s = 0.0, speed = {speed_m_s!r} }}]\n')


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="op3")
    parser.add_argument("--case", default="figure-eight",
                        help="a built-in scenario, 'pushes', or 'straight-V' (20 s at V m/s)")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--speedup", type=float, default=1.0)
    args = parser.parse_args(argv)
    robot = load_robot(args.robot)
    if args.case == "pushes":
        scenario = loads_scenario(PUSHES, file="<pushes>")
    elif args.case.startswith("straight-"):
        scenario = loads_scenario(straight(float(args.case.removeprefix("straight-"))), file=f"<{args.case}>")
    else:
        scenario = load_scenario(args.case)
    result = run_robot_physics(robot, scenario.parameters, scenario.commands, path=scenario.build_path(),
                               pushes=scenario.pushes, duration_s=scenario.duration_s,
                               initial_pose=scenario.resolved_initial_pose())
    print(result)
    render_robot_video(robot, result, args.out, speedup=args.speedup)
    print(f"wrote {args.out}")
    return 1 if result.fell else 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The Booster T1's diagnosis (issue 11): what its published servos do under its weight, and a walk per step.

Usage (from the repository root, in the README's venv)::

    .venv/bin/python scripts/t1_diagnose.py --statics
    .venv/bin/python scripts/t1_diagnose.py --plan --case straight-0.3 --duration 8
    .venv/bin/python scripts/t1_diagnose.py --plan --case straight-0.3 --set limits.max_acceleration_m_s2=0.5
    .venv/bin/python scripts/t1_diagnose.py --case straight-0.2 --duration 12
    .venv/bin/python scripts/t1_diagnose.py --case straight-0.2 --duration 12 --torso off
    .venv/bin/python scripts/t1_diagnose.py --case straight-0.2 --duration 12 --contact 0.02

``--statics`` prints what follows from the model alone: the torques the servo feedforward predicts at
the stance on both feet and on one foot, and the servo deflections ``τ / kp`` they mean; the lag
``kv / kp`` of the servos' own damping; how far the ZMP can be from the ankle before an ankle servo
reaches its torque limit, ``τ_max / (m g)``, against the sole's own extent; and the torso's pitch mode on
one supporting hip (the upper body as a rigid pendulum on the hip pitch servo, with the robot file's torso
feedback), against the gait's step rate. ``--plan`` prints the point-mass plan alone of a straight walk: per
single support, how far the applied ZMP goes ahead of and behind the support sole's centre.

A walk (``--case``, a case of ``scripts/robot_table.py``) prints, per step (between touch-downs): the
largest forward and backward torso pitch, the largest torso roll, the swing foot's pitch when it
lands, the leg servos that reached their torque limit, and the gap between the leg odometry's COM
estimate and MuJoCo's COM. The odometry is replayed in the observer by a second
:class:`~morphwalk.robots.estimation.KinematicEstimator` fed with the same sensors as the loop's
(IMU, encoders, foot forces), with the loop's loaded-foot threshold or the one ``--contact`` gives
(a share of the weight: the same walk, the odometry alone anchoring its feet differently).
``--torso off`` turns the robot file's torso feedback off; ``--stabilizer`` and ``--set`` are those of
``robot_table.py``; ``--case straight-V`` walks straight at any speed V [m/s].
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
from morphwalk.robots.derive import SOLE_SITES, Robot
from morphwalk.robots.estimation import KinematicEstimator
from morphwalk.robots.feedforward import ServoFeedforward, _torque_limit
from morphwalk.robots.physics import RobotPhysicsSettings
from morphwalk.robots.posture import TorsoFeedbackGains
from morphwalk.robots.sensing import FootForceSensor
from morphwalk.scenarios import load_scenario
from morphwalk.scenarios.loader import loads_scenario

GRAVITY_M_S2 = 9.80665


def statics(robot: Robot) -> None:
    """Print the servo torques and deflections at the stance and the ankle-limited ZMP range."""
    import mujoco

    m = robot.mj_model
    q = robot.stance_qpos.copy()
    data = mujoco.MjData(m)
    data.qpos[:] = q
    mujoco.mj_forward(m, data)
    soles = [data.site_xpos[m.site(s).id].copy() for s in SOLE_SITES]
    cops = ((soles[0][0], soles[0][1]), (soles[1][0], soles[1][1]))
    names = [m.actuator(i).name for i in range(m.nu)]
    leg_ids = {m.joint(j.name).id for j in robot.legs}
    legs = [a for a in range(m.nu) if int(m.actuator_trnid[a, 0]) in leg_ids]
    kp = m.actuator_gainprm[:, 0]
    print(f"{robot.name}: {robot.mass_kg:.2f} kg, weight {robot.mass_kg * GRAVITY_M_S2:.0f} N, "
          f"COM {robot.com_height_m:.3f} m")
    print(f"{'servo':>20} {'limit':>6} {'kp':>6} {'kv/kp':>6} | {'both feet: tau':>14} {'defl':>6} | "
          f"{'left foot: tau':>14} {'defl':>6}")
    rows = {}
    for label, shares in (("both", (0.5, 0.5)), ("left", (1.0, 0.0))):
        feedforward = ServoFeedforward(m, SOLE_SITES)
        for _ in range(2):                  # the second call has zero velocity and acceleration
            deflection = feedforward.deflection(q, 0.004, robot.mass_kg, (0.0, 0.0, GRAVITY_M_S2), shares, cops)
        rows[label] = (feedforward.torque_n_m.copy(), deflection.copy())
    for a in legs:
        kv = -m.actuator_biasprm[a, 2]
        print(f"{names[a]:>20} {_torque_limit(m, a):6.1f} {kp[a]:6.1f} {1e3 * kv / kp[a]:4.0f}ms | "
              f"{rows['both'][0][a]:12.2f}Nm {math.degrees(rows['both'][1][a]):5.1f}d | "
              f"{rows['left'][0][a]:12.2f}Nm {math.degrees(rows['left'][1][a]):5.1f}d")
    weight = robot.mass_kg * GRAVITY_M_S2
    half_length, half_width = 0.5 * robot.sole_length_m, 0.5 * robot.sole_width_m
    leg = robot.legs[:len(robot.file.left_leg)]
    ankles = ([j for j in leg if abs(j.axis_in_world[1]) > 0.9][-1],
              [j for j in leg if abs(j.axis_in_world[0]) > 0.9][-1])
    for joint in ankles:                           # the leg's last pitch and last roll joint: the ankle
        along_x = abs(joint.axis_in_world[1]) > 0.9   # a pitch joint moves the ZMP along x
        anchor = data.xanchor[m.joint(joint.name).id]
        offset = anchor[0] - soles[0][0] if along_x else anchor[1] - soles[0][1]
        reach = joint.torque_limit_n_m / weight
        kind, half = ("pitch (x)", half_length) if along_x else ("roll (y)", half_width)
        print(f"  {joint.name}: {kind}, the whole weight on this foot holds the ZMP within ±{1e3 * reach:.1f} mm of "
              f"the joint ({1e3 * (offset - reach):+.1f} .. {1e3 * (offset + reach):+.1f} mm from the sole centre; "
              f"the sole reaches ±{1e3 * half:.1f} mm)")
    torso_mode(robot, data)


def torso_mode(robot: Robot, data) -> None:
    """Print the torso's pitch mode on one supporting hip: the upper body (every body outside the legs) as a
    rigid pendulum on the hip pitch servo, stiffened by the torso feedback (``kp (1 + k_θ)``, less the
    gravity term ``m g l``) and damped by the servo's ``kv`` and the feedback's rate term ``kp k_ω``."""
    m = robot.mj_model
    hip_joint = m.joint(robot.file.left_leg[0])
    leg_roots = {int(m.joint(robot.file.left_leg[0]).bodyid[0]), int(m.joint(robot.file.right_leg[0]).bodyid[0])}
    legs: set[int] = set()
    for b in range(1, m.nbody):                      # bodies are numbered parents first
        if b in leg_roots or int(m.body_parentid[b]) in legs:
            legs.add(b)
    upper = [b for b in range(1, m.nbody) if b not in legs]
    mass = float(sum(m.body_mass[b] for b in upper))
    pitch = next(j for j in robot.legs[:len(robot.file.left_leg)] if abs(j.axis_in_world[1]) > 0.9)
    anchor = data.xanchor[m.joint(pitch.name).id]
    com = sum(m.body_mass[b] * data.xipos[b] for b in upper) / mass
    inertia = 0.0                                    # about the hip pitch axis (world y through the anchor)
    for b in upper:
        rotation = data.ximat[b].reshape(3, 3)
        arm = data.xipos[b] - anchor
        inertia += float((rotation @ np.diag(m.body_inertia[b]) @ rotation.T)[1, 1]
                         + m.body_mass[b] * (arm[0] ** 2 + arm[2] ** 2))
    height = float(com[2] - anchor[2])
    gains = robot.torso_feedback
    params = robot.parameters()
    step_hz = 2.0 / params.controller.lateral_period_s
    print(f"  upper body (outside the legs, {hip_joint.name} and its twin below it): {mass:.2f} kg, COM "
          f"{1e3 * height:.0f} mm above the hip pitch axis, {inertia:.3f} kg m^2 about it; the gait steps at "
          f"{step_hz:.2f} Hz (two steps per lateral period {params.controller.lateral_period_s:.3f} s)")
    for label, k_theta, k_omega in (("servo alone", 0.0, 0.0), ("file's pitch gain, no rate term", gains.pitch_gain,
                                                               0.0), ("file's gains", gains.pitch_gain,
                                                                      gains.rate_gain_s)):
        stiffness = pitch.kp_n_m_rad * (1.0 + k_theta) - mass * GRAVITY_M_S2 * height      # [N m/rad]
        damping = pitch.kv_n_m_s_rad + pitch.kp_n_m_rad * k_omega                         # [N m s/rad]
        if stiffness <= 0.0:
            print(f"  torso pitch on one hip, {label}: unstable (stiffness {stiffness:.0f} N m/rad)")
            continue
        natural = math.sqrt(stiffness / inertia)
        print(f"  torso pitch on one hip, {label} (k_theta {k_theta:g}, k_omega {k_omega:g} s): stiffness "
              f"{stiffness:.0f} N m/rad, damping {damping:.1f} N m s/rad, mode {natural / (2 * math.pi):.2f} Hz, "
              f"damping ratio {damping / (2.0 * math.sqrt(stiffness * inertia)):.2f}")


def plan(robot: Robot, args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    """Print the point-mass plan of a straight walk (no physics): per single support, the applied ZMP's
    largest offset ahead of and behind the support sole's centre along the foot, against what the ankle
    pitch servos hold under the whole weight."""
    from morphwalk.commands import Command
    from morphwalk.simulator import Simulator

    speed = args.case[len("straight-"):]
    if not (args.case.startswith("straight-") and speed.replace(".", "", 1).isdigit()):
        parser.error("--plan walks straight: --case straight-V")
    parameters = robot.parameters().with_overrides(robot_table._pairs(parser, args.set))
    sim = Simulator(parameters, Command(speed=float(speed)))
    phases: list[list[float]] = []
    previous = 0
    for _ in range(round(args.duration / parameters.simulation.dt_s)):
        sim.step()
        phase = sim.feet.phase
        if phase in (1, 2):                       # single support on the left (1) or the right (2) foot
            foot = sim.feet.left if phase == 1 else sim.feet.right
            if phase != previous:
                phases.append([sim.time_s, math.inf, -math.inf])
            along = (math.cos(foot.yaw) * (sim.zmp[0] - foot.x) + math.sin(foot.yaw) * (sim.zmp[1] - foot.y))
            phases[-1][1] = min(phases[-1][1], along)
            phases[-1][2] = max(phases[-1][2], along)
        previous = phase
        if sim.fell:
            break
    print(f"{robot.name} plan, {args.case} at {parameters.limits.max_acceleration_m_s2:g} m/s^2 (point mass, no "
          f"physics): the applied ZMP along the support sole, from its centre [mm] (the ankle pitch servos hold "
          f"-74.5 .. +54.5 mm on the T1: --statics)")
    for k, (start, behind, ahead) in enumerate(phases[:args.steps]):
        print(f"  single support {k + 1:2d} from {start:5.2f} s: {1e3 * behind:+6.1f} .. {1e3 * ahead:+6.1f}")


def _tilt(rotation: np.ndarray) -> tuple[float, float]:
    """Pitch (forward positive) and roll of a body's rotation matrix, in [rad]."""
    return math.asin(max(-1.0, min(1.0, -rotation[2, 0]))), math.atan2(rotation[2, 1], rotation[2, 2])


def walk(robot: Robot, args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    table = robot_table.cases(args.duration, robot.max_speed_m_s)
    speed = args.case[len("straight-"):]
    if args.case not in table and args.case.startswith("straight-") and speed.replace(".", "", 1).isdigit():
        table[args.case] = robot_table._walk(args.case, args.duration, speed=float(speed))[1]   # e.g. straight-0.15
    if args.case not in table:
        parser.error(f"unknown case {args.case!r} (known: {', '.join(table)})")
    spec = table[args.case]
    scenario = load_scenario(spec[0], spec[1]) if isinstance(spec, tuple) else loads_scenario(str(spec), file="<case>")
    pairs = robot_table._pairs
    torso = TorsoFeedbackGains() if args.torso == "off" else None
    settings = RobotPhysicsSettings(
        video_fps=0.0, stabilizer=Stabilizer(**{**dict(robot.file.stabilizer), **pairs(parser, args.stabilizer)}),
        parameter_overrides=tuple(pairs(parser, args.set).items()), torso_feedback=torso)
    m = robot.mj_model
    loop_fraction = settings.contact_fraction_of(robot)
    fraction = loop_fraction if args.contact is None else args.contact
    contact_n = fraction * robot.mass_kg * GRAVITY_M_S2
    names = [m.actuator(i).name for i in range(m.nu)]
    leg_ids = {m.joint(j.name).id for j in robot.legs}
    legs = [a for a in range(m.nu) if int(m.actuator_trnid[a, 0]) in leg_ids]
    limit = np.array([_torque_limit(m, a) for a in range(m.nu)])
    dof = np.array([m.jnt_dofadr[int(m.actuator_trnid[a, 0])] for a in range(m.nu)])
    torso_id = m.body(robot.file.torso).id
    feet = (m.body(robot.file.left_foot.body).id, m.body(robot.file.right_foot.body).id)
    sole_ids = tuple(m.site(s).id for s in SOLE_SITES)
    quat_adr = int(m.sensor("morphwalk_imu_orientation").adr[0])
    sensor = FootForceSensor(m, feet)
    replay: dict[str, KinematicEstimator] = {}
    samples: list[tuple] = []

    def observe(time_s: float, data, sim) -> None:
        forces = sensor.read(data)
        if "odometry" not in replay:
            replay["odometry"] = KinematicEstimator(m, sole_ids, np.array([data.site_xpos[i] for i in sole_ids]),
                                                    sim.parameters.simulation.dt_s, contact_n)
        estimate = replay["odometry"].update(data.sensordata[quat_adr:quat_adr + 4], data.qpos[7:],
                                             (forces.left_force_n, forces.right_force_n))
        pitch, roll = _tilt(data.xmat[torso_id].reshape(3, 3))
        foot_pitch = (_tilt(data.xmat[feet[0]].reshape(3, 3))[0], _tilt(data.xmat[feet[1]].reshape(3, 3))[0])
        saturated = [names[a] for a in legs if abs(data.qfrc_actuator[dof[a]]) >= 0.99 * limit[a]]
        com = data.subtree_com[1]
        samples.append((time_s, pitch, roll, foot_pitch, saturated, estimate[0] - com[0], estimate[1] - com[1]))

    result = robot_table.run_scenario(robot, scenario, settings, observe)
    print(f"{robot.name} {args.case}: {robot_table.outcome_line(result)}; "
          f"torso feedback {robot.torso_feedback if torso is None else torso}; a foot is loaded from "
          f"{100 * loop_fraction:.0f} % of the weight in the loop, {100 * fraction:.0f} % in the replayed odometry")
    downs = [(e.time_s, e.foot) for e in result.events if e.kind == "touch-down"]
    times = np.array([s[0] for s in samples])
    print(f"{'step':>4} {'t0-t1 [s]':>11} {'torso pitch fwd/back [deg]':>27} {'roll [deg]':>10} "
          f"{'landing foot pitch [deg]':>24} {'odometry - MuJoCo COM x, y [mm]':>32}  servos at the limit")
    edges = [0.0] + [t for t, _ in downs] + [float(times[-1]) if len(times) else 0.0]
    for k in range(len(edges) - 1):
        span = (times >= edges[k]) & (times < edges[k + 1])
        if not np.any(span):
            continue
        rows = [samples[i] for i in np.flatnonzero(span)]
        pitch = [r[1] for r in rows]
        roll = [abs(r[2]) for r in rows]
        landing = ""
        if k < len(downs):
            foot = 0 if downs[k][1] == "left" else 1
            at = int(np.searchsorted(times, downs[k][0]))
            landing = f"{downs[k][1]} {math.degrees(samples[min(at, len(samples) - 1)][3][foot]):+5.1f}"
        last = rows[-1]
        saturated = sorted({n for r in rows for n in r[4]})
        print(f"{k:4d} {edges[k]:5.2f}-{edges[k + 1]:5.2f} {math.degrees(max(pitch)):+13.1f} / "
              f"{math.degrees(min(pitch)):+5.1f}      {math.degrees(max(roll)):6.1f}   {landing:>22}   "
              f"{1e3 * last[5]:+12.1f} {1e3 * last[6]:+7.1f}          {' '.join(saturated)}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="t1", help="built-in robot or robot TOML")
    parser.add_argument("--statics", action="store_true", help="only what follows from the model at the stance")
    parser.add_argument("--plan", action="store_true",
                        help="the point-mass plan of --case straight-V: the ZMP along the support sole per step")
    parser.add_argument("--steps", type=int, default=8, help="single supports printed by --plan")
    parser.add_argument("--case", default="straight-0.2", help="a case of scripts/robot_table.py")
    parser.add_argument("--duration", type=float, default=12.0, help="simulated time [s]")
    parser.add_argument("--torso", choices=("file", "off"), default="file",
                        help="the robot file's torso feedback, or off")
    parser.add_argument("--contact", type=float,
                        help="loaded-foot threshold of the replayed odometry, share of the weight "
                             "(default: the loop's)")
    parser.add_argument("--stabilizer", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE")
    args = parser.parse_args(argv)
    robot = load_robot(args.robot)
    if args.statics:
        statics(robot)
    elif args.plan:
        plan(robot, args, parser)
    else:
        walk(robot, args, parser)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

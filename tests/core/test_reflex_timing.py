"""Step timing of the stepping reflex (beyond the paper; docs/spec-notes.md §12): a late swing lands,
a reflex swing flies at the foot speed bound, a push away from the stance foot widens the step."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.diagnostics import feet_overlap_samples, zmp_distance_outside_support
from morphwalk.feet.controller import outward_of

FAST = mw.Command(speed=0.3)
IN_PLACE = mw.Command(step=True)


def _right_lift_after(command: mw.Command, after_s: float = 4.0) -> float:
    """Time [s] of the first right lift-off after ``after_s`` in the unpushed run."""
    run = mw.Simulator(mw.Parameters(), command).run(after_s + 1.0)
    return next(e.time_s for e in run.events if e.kind == "lift-off" and e.foot == "right" and e.time_s > after_s)


def _pushed(params: mw.Parameters, command: mw.Command, time_s: float, delta_v: float, direction_rad: float,
            duration_s: float = 3.0) -> mw.SimulationResult:
    push = [mw.Push.from_velocity_change(time_s, delta_v, direction_rad, params.robot.mass_kg, 0.1)]
    return mw.Simulator(params, command, pushes=push).run(time_s + duration_s)


def _clean(result: mw.SimulationResult) -> bool:
    return float(np.max(zmp_distance_outside_support(result))) <= 1e-9 and feet_overlap_samples(result) == []


def test_outward_is_measured_across_the_support_heading_to_the_kicking_side():
    assert outward_of(1.0, 0.0, 0.2, 0.0) == pytest.approx(0.2)           # left foot kicks, point to the left
    assert outward_of(-1.0, 0.0, 0.2, 0.0) == pytest.approx(-0.2)         # right foot kicks: that is inward
    assert outward_of(1.0, 0.3, 0.0, 0.0) == 0.0                          # straight ahead: neither
    assert outward_of(-1.0, 0.1, 0.0, math.pi / 2) == pytest.approx(0.1)  # heading +y: +x is the right side


def test_a_late_swing_keeps_its_target_and_lands_instead_of_chasing_the_regulator_point():
    """Walking 0.3 m/s, pushed to the right by 0.1 m/s 26 ms after a right lift-off (push map phase 2/8):
    the paper's rule keeps moving the late right foot's target outward with the regulator point and the
    foot lands at the full step width; with the reflex the target stops when the swing's progress
    reaches 1, the foot lands near its nominal place and the robot walks on."""
    params = mw.Parameters()
    t_push = _right_lift_after(FAST) + 0.026
    push = [mw.Push.from_velocity_change(t_push, 0.1, -math.pi / 2, params.robot.mass_kg, 0.1)]
    sim = mw.Simulator(params, FAST, pushes=push)
    frozen: tuple[float, float, float] | None = None
    late_steps = 0
    while sim.time_s < t_push + 3.0 and not sim.fell:
        kick = sim.feet.kicking
        before = None if kick is None else (kick.side, kick.progress)
        events = sim.step()
        if kick is not None and before is not None and before[1] >= 1.0:
            target = (kick.target_x, kick.target_y, kick.target_yaw)
            if frozen is None:
                frozen, late_steps = target, late_steps + 1
            assert target == frozen                 # the late foot's target does not move any more
        if any(e.kind == "touch-down" for e in events) or kick is None:
            frozen = None
    assert late_steps > 0 and not sim.fell

    pushed = _pushed(params, FAST, t_push, 0.1, -math.pi / 2)
    paper = _pushed(mw.Parameters.preset("paper"), FAST, t_push, 0.1, -math.pi / 2)

    def first_right_width(result: mw.SimulationResult) -> float:
        td = next(e for e in result.events if e.kind == "touch-down" and e.foot == "right" and e.time_s > t_push)
        i = round(td.time_s / params.simulation.dt_s)
        left = result.left_foot_pose_in_world[i]
        return math.hypot(td.data["x"] - left[0], td.data["y"] - left[1])

    max_width = params.robot.max_step_width_m
    assert first_right_width(paper) > max_width - 0.02     # the paper's late foot chased SP to the full width
    assert first_right_width(pushed) < 0.15                 # the reflex's landed near the nominal 0.10 m
    assert paper.fell and not pushed.fell and _clean(pushed)


def test_a_reflex_swing_flies_at_the_foot_speed_bound():
    """Stepping in place, pushed toward the stance (left) foot by 0.45 m/s 26 ms after a right lift-off:
    the right foot lands early, the left steps outward at once; that swing lasts max(floor, distance /
    max foot speed) (the smooth profile alone would take longer), and the robot recovers (the paper's
    rule falls)."""
    params = mw.Parameters()
    t_push = _right_lift_after(IN_PLACE) + 0.026
    reflex = _pushed(params, IN_PLACE, t_push, 0.45, math.pi / 2)
    lift = next(e for e in reflex.events if e.kind == "lift-off" and e.foot == "left" and e.data.get("reflex"))
    land = next(e for e in reflex.events if e.kind == "touch-down" and e.foot == "left" and e.time_s > lift.time_s)
    distance = math.hypot(land.data["x"] - lift.data["x"], land.data["y"] - lift.data["y"])
    robot, sim = params.robot, params.simulation
    assert distance > sim.reflex_swing_s * robot.max_foot_speed_m_s          # the speed bound is what limits it
    expected = max(sim.reflex_swing_s, distance / robot.max_foot_speed_m_s)
    assert land.time_s - lift.time_s == pytest.approx(expected, abs=2 * sim.dt_s)
    assert not reflex.fell and _clean(reflex)
    assert _pushed(mw.Parameters.preset("paper"), IN_PLACE, t_push, 0.45, math.pi / 2).fell


def test_a_push_away_from_the_stance_foot_turns_the_swing_into_a_reflex_step():
    """Walking 0.3 m/s, pushed to the right by 0.3 m/s 26 ms after a right lift-off: the capture point
    predicted at touch-down lies outward of the paper's landing, so the right swing becomes a reflex
    swing (its touch-down says so) and the robot walks on; the paper's rule falls."""
    params = mw.Parameters()
    t_push = _right_lift_after(FAST) + 0.026
    reflex = _pushed(params, FAST, t_push, 0.3, -math.pi / 2)
    td = next(e for e in reflex.events if e.kind == "touch-down" and e.foot == "right" and e.time_s > t_push)
    assert td.data.get("reflex") is True
    assert not reflex.fell and _clean(reflex)
    assert _pushed(mw.Parameters.preset("paper"), FAST, t_push, 0.3, -math.pi / 2).fell


def _touch_down_after(command: mw.Command, after_s: float = 4.0) -> mw.Event:
    """The first touch-down after ``after_s`` in the unpushed run (the push map's phase 0)."""
    run = mw.Simulator(mw.Parameters(), command).run(after_s + 1.0)
    return next(e for e in run.events if e.kind == "touch-down" and e.time_s >= after_s)


def _lift_offs(result: mw.SimulationResult, after_s: float) -> list[str]:
    return [e.foot for e in result.events if e.kind == "lift-off" and e.time_s > after_s]


@pytest.mark.parametrize("command", [IN_PLACE, mw.Command(speed=0.15), FAST])
def test_an_undisturbed_gait_never_lifts_the_foot_that_just_landed(command):
    """The rule that keeps the phase rule from lifting the foot that just landed can only act after a
    push: unpushed, the feet alternate (so the rule never holds a lift there)."""
    run = mw.Simulator(mw.Parameters(), command).run(8.0)
    feet = _lift_offs(run, 0.0)
    assert len(feet) > 10
    assert all(a != b for a, b in itertools.pairwise(feet))


def test_after_a_push_at_touch_down_the_other_foot_steps_not_the_one_that_just_landed():
    """Walking 0.3 m/s, pushed back and to the right (−150°) by 0.55 m/s at a left touch-down: the push
    moves the ZMP back onto the right sole on its way out, so the paper's phase rule lifts the left foot
    again; it lands 0.15 s later and the gait stays out of phase (the paper preset, and the default
    controller before this rule, fell: 0.50 m/s survived in that cell of the push map). The reflex
    holds that lift, the right foot steps next and the robot walks on."""
    td = _touch_down_after(FAST)
    direction = -math.radians(150.0)
    pushed = _pushed(mw.Parameters(), FAST, td.time_s, 0.55, direction)
    paper = _pushed(mw.Parameters.preset("paper"), FAST, td.time_s, 0.55, direction)
    assert td.foot == "left"
    assert _lift_offs(paper, td.time_s)[0] == "left"      # the paper's rule lifts the foot that just landed
    assert _lift_offs(pushed, td.time_s)[0] == "right"
    assert not pushed.fell and _clean(pushed)
    feet = _lift_offs(pushed, td.time_s)
    assert all(a != b for a, b in itertools.pairwise(feet))


def _lift_before(result: mw.SimulationResult, foot: str, time_s: float) -> float:
    return max(e.time_s for e in result.events if e.kind == "lift-off" and e.foot == foot and e.time_s <= time_s)


def test_a_reflex_swing_rushed_by_the_push_lands_after_its_time_floor_where_the_capture_point_went():
    """Walking 0.3 m/s, pushed to the right (−105°) by 0.4 m/s 26 ms after a right lift-off (push map
    phase 2/8): the push rushes the ZMP phase φ of the right swing to 1 within 0.1 s. Held below 1
    until ``simulation.reflex_swing_s`` has passed (``feet.controller.reflex_timed``), the foot keeps
    following ξ̂ and lands under the capture point instead of next to its lift-off point with ξ on its
    outer edge (the cascade that followed felled the robot)."""
    params = mw.Parameters()
    t_push = _right_lift_after(FAST) + 0.026
    result = _pushed(params, FAST, t_push, 0.4, math.radians(-105))
    assert not result.fell and _clean(result)
    reflex_downs = [e for e in result.events if e.kind == "touch-down" and e.data.get("reflex") and e.time_s > t_push]
    assert reflex_downs
    for e in reflex_downs:                      # no reflex swing ends before its floor
        assert e.time_s - _lift_before(result, e.foot, e.time_s) >= params.simulation.reflex_swing_s - 1e-9
    first = next(e for e in result.events if e.kind == "touch-down" and e.foot == "right" and e.time_s > t_push)
    i = round(first.time_s / params.simulation.dt_s)
    xi = result.com_position_in_world[i] + result.com_velocity_in_world[i] / params.controller.zeta
    heading = first.data["yaw"]
    across = outward_of(-1.0, xi[0] - first.data["x"], xi[1] - first.data["y"], heading)
    assert abs(across) < 0.01                   # ξ near the sole's centre line (it was 33 mm outward, 3 mm in)
    # the step went out under ξ (it landed at −0.044 m; at −0.08 m or beyond until the catch step held ξ
    # along the heading, since when it lands sooner, with ξ less far out)
    assert first.data["y"] < -0.07


def test_pushed_back_mid_swing_the_swinging_foot_lands_at_once_and_the_other_steps_back():
    """Walking 0.15 m/s, pushed straight back by 0.8 m/s 81 ms into a right swing (push map phase 3/8):
    the paper's swing, timed by φ, would land 0.34 s after its lift-off with ξ already 2.6 cm behind the
    soles. Set back by more than ``SLOW_SWING_SPEED_GAP_M_S``, the swing is turned into a reflex swing
    because ξ̂ at the paper's landing time falls behind the planned support (``paper_swing_too_slow``):
    the right foot lands within 0.1 s of the push and the left foot steps back behind it."""
    params = mw.Parameters()
    slow = mw.Command(speed=0.15)
    t_push = _right_lift_after(slow) + 0.081
    result = _pushed(params, slow, t_push, 0.8, math.pi)
    assert not result.fell and _clean(result)
    after = [e for e in result.events if e.kind in ("lift-off", "touch-down") and e.time_s > t_push]
    assert (after[0].kind, after[0].foot) == ("touch-down", "right") and after[0].time_s - t_push < 0.1
    assert after[0].data.get("reflex")
    assert (after[1].kind, after[1].foot) == ("lift-off", "left")
    left_down = after[2]
    assert (left_down.kind, left_down.foot) == ("touch-down", "left")
    assert left_down.data["x"] < after[0].data["x"]    # behind the right foot: the step back


@pytest.mark.parametrize("speed", [-0.3, -0.15, 0.3])
def test_walking_undisturbed_the_slow_swing_test_never_acts(speed):
    """The COM follows its command far closer than ``SLOW_SWING_SPEED_GAP_M_S`` when nothing pushes, so
    no swing turns into a reflex swing, walking backward included."""
    from morphwalk.feet.controller import SLOW_SWING_SPEED_GAP_M_S

    params = mw.Parameters()
    run = mw.Simulator(params, mw.Command(speed=speed)).run(8.0)
    assert not run.fell
    assert not any(e.data.get("reflex") for e in run.events)
    i0 = round(3.0 / params.simulation.dt_s)
    v_along = run.com_velocity_in_world[i0:, 0]
    assert float(np.max(np.abs(v_along - speed))) < SLOW_SWING_SPEED_GAP_M_S


def test_the_late_reflex_horizon_counts_from_the_late_turn_with_its_head_start():
    """``reflex_elapsed_s``: the time since lift-off, unless the swing turned into a reflex swing after
    its lift-off as a late one; then the head start plus the time since that turn."""
    from morphwalk.engine.layout import STATE
    from morphwalk.feet.controller import LATE_REFLEX_HEAD_START_S, reflex_elapsed_s

    states = np.zeros(1, STATE)
    states["lift_time"][0, 1] = 4.33
    states["reflex_late_since"][0, 1] = 1.0             # a turn of an older swing: not this one's
    assert reflex_elapsed_s(states[0], 1, 4.50) == pytest.approx(0.17)
    states["reflex_late_since"][0, 1] = 4.57            # this swing turned late at 4.57 s
    assert reflex_elapsed_s(states[0], 1, 4.60) == pytest.approx(0.03 + LATE_REFLEX_HEAD_START_S)
    assert reflex_elapsed_s(states[0], 0, 4.60) == pytest.approx(4.60)   # the other foot: since its lift-off


def _pushed_in_a_right_swing(command: mw.Command, phase: int, direction_deg: float, delta_v: float):
    """Walking at ``command``, pushed at the push map's phase ``phase``/8 (0: a left touch-down, so
    the right foot swings) toward ``direction_deg`` [deg] from the heading by ``delta_v`` [m/s]; checks
    that the robot walks on and that the right foot's next touch-down is a reflex step. Returns the
    parameters, the push time [s], the run, that touch-down, ξ at it [m] and ξ's distance outward of
    its sole's centre [m]."""
    from morphwalk.batch.pushmap import SETTLE_S, _reference_times

    params = mw.Parameters()
    times, headings = _reference_times("walking", command, params, np.arange(8) / 8, SETTLE_S)
    t_push = float(times[phase])
    result = _pushed(params, command, t_push, delta_v, float(headings[phase]) + math.radians(direction_deg))
    assert not result.fell and _clean(result)
    first = next(e for e in result.events if e.kind == "touch-down" and e.foot == "right" and e.time_s > t_push)
    assert first.data.get("reflex")
    i = round(first.time_s / params.simulation.dt_s)
    xi = result.com_position_in_world[i] + result.com_velocity_in_world[i] / params.controller.zeta
    across = outward_of(-1.0, xi[0] - first.data["x"], xi[1] - first.data["y"], first.data["yaw"])
    return params, t_push, result, first, xi, across


def test_pushed_outward_late_in_a_swing_the_catch_step_lands_wider_and_the_robot_walks_on():
    """Walking 0.3 m/s, pushed to the right (−90°) by 0.45 m/s 183 ms into a right swing (push map phase
    5/8): the push rushes φ to 1 after the swing's time floor, while ξ̂ still lies inward of the paper's
    target; by the time the outward test fires the foot is about to land, and aimed with the usual
    horizon it came down 0.097 m from the left foot with ξ 25 mm outward of its centre, and a cascade
    to the right felled the robot. A late reflex swing aims at ξ̂ a head start further ahead
    (``feet.controller.reflex_elapsed_s``): it lands wider, the left foot lands on its own track with ξ
    well inboard of it, and the robot walks on."""
    params, t_push, result, first, xi, across = _pushed_in_a_right_swing(FAST, 5, -90.0, 0.45)
    assert t_push - _right_lift_after(FAST) == pytest.approx(0.183, abs=1e-3)   # 183 ms after a right lift-off
    assert across < 0.022                       # ξ farther in (it was 25 mm outward; on the centre line since
    #                                             the catch step holds ξ along the heading)
    assert first.data["y"] < -0.06              # the step went out wider (it landed at −0.047 m)
    left = next(e for e in result.events if e.kind == "touch-down" and e.foot == "left" and e.time_s > first.time_s)
    k = round(left.time_s / params.simulation.dt_s)
    xi = result.com_position_in_world[k] + result.com_velocity_in_world[k] / params.controller.zeta
    # the next step is not squeezed to the smallest width next to the right foot (it was, and ξ ran off)
    assert left.data["y"] - first.data["y"] > params.robot.min_step_width_m + 0.02
    assert outward_of(1.0, xi[0] - left.data["x"], xi[1] - left.data["y"], left.data["yaw"]) < -0.03


def _push_records(params: mw.Parameters, zmp: tuple[float, float], xi_before: tuple[float, float]):
    """A state and a parameter record for the push test: the applied ZMP ``zmp`` [m] and ξ one control
    step before ``xi_before`` [m]; returns the two records and e^{ζ dt}."""
    from morphwalk.engine.layout import PARAMS, STATE

    zeta, dt = params.controller.zeta, params.simulation.dt_s
    p = np.zeros(1, PARAMS)
    p["zeta"], p["dt"], p["xi_step_growth"] = zeta, dt, math.exp(zeta * dt)
    s = np.zeros(1, STATE)
    (s["zmp_x"], s["zmp_y"]), (s["reflex_xi_x"], s["reflex_xi_y"]) = zmp, xi_before
    return s[0], p[0], math.exp(zeta * dt)


def test_the_push_test_compares_the_capture_point_with_the_lipm_and_the_applied_zmp():
    """``pushed``: ξ where the LIPM with the applied ZMP held takes it, ``p + (ξ₋ − p) e^{ζ dt}``, is no
    push; ξ off that by more than ``PUSH_DRIFT_M_S`` dt is one. In a logged run the same residual is at
    rounding when nothing pushes and above the drift while the push acts."""
    from morphwalk.feet.controller import PUSH_DRIFT_M_S, pushed

    params = mw.Parameters()
    zeta, dt = params.controller.zeta, params.simulation.dt_s
    s, p, growth = _push_records(params, (1.00, 0.05), (1.02, 0.03))
    x, y = 1.00 + 0.02 * growth, 0.05 - 0.02 * growth
    assert not pushed(s, p, x, y)
    assert not pushed(s, p, x, y - 0.9 * PUSH_DRIFT_M_S * dt)
    assert pushed(s, p, x, y - 1.1 * PUSH_DRIFT_M_S * dt)

    t_push = 4.3
    run = _pushed(params, FAST, t_push, 0.05, -math.pi / 2)          # the push map's smallest push
    xi = run.com_position_in_world + run.com_velocity_in_world / zeta
    zmp = run.zmp_in_world
    residual = np.hypot(*(xi[1:] - (zmp[:-1] + (xi[:-1] - zmp[:-1]) * growth)).T)
    during = (run.time_s[:-1] >= t_push) & (run.time_s[:-1] < t_push + 0.1 - 1e-9)
    assert float(np.max(residual[~during])) < 1e-12
    assert float(np.min(residual[during])) > PUSH_DRIFT_M_S * dt


@pytest.mark.parametrize("speed, direction_deg, phase, delta_v", [(0.3, -75.0, 0, 0.45), (0.15, -90.0, 1, 0.65)])
def test_pushed_toward_the_rear_foot_just_after_a_touch_down_it_lifts_at_once(speed, direction_deg, phase,
                                                                               delta_v):
    """Walking, pushed to the right just after a left touch-down (push map phases 0–1): the right foot,
    the rear one, lifted only once ξ had left the hull of both soles, 67 ms (0.3 m/s, −75°, 0.45 m/s, the
    map's worst cell) or 84 ms (0.15 m/s, −90°, 0.65 m/s) after the push, and its catch step at the
    full width landed with ξ beyond its outer edge; the robot fell. Now it lifts while the push acts,
    as soon as ξ moving on would be ahead of its sole and outward of it (``feet.controller.outward_kick``),
    lands with ξ inside its sole and walks on. The `paper` preset falls."""
    from morphwalk.batch.pushmap import SETTLE_S, _reference_times

    command = mw.Command(speed=speed)
    for preset in ("default", "paper"):
        params = mw.Parameters.preset(preset)
        times, headings = _reference_times("walking", command, params, np.arange(8) / 8, SETTLE_S)
        t_push = float(times[phase])
        result = _pushed(params, command, t_push, delta_v, float(headings[phase]) + math.radians(direction_deg))
        if preset == "paper":
            assert result.fell
            continue
        assert not result.fell and _clean(result)
        lift = next(e for e in result.events if e.kind == "lift-off" and e.time_s >= t_push)
        assert lift.foot == "right" and lift.data.get("reflex") and lift.time_s - t_push < 0.01
        down = next(e for e in result.events if e.kind == "touch-down" and e.time_s > lift.time_s)
        i = round(down.time_s / params.simulation.dt_s)
        xi = result.com_position_in_world[i] + result.com_velocity_in_world[i] / params.controller.zeta
        across = outward_of(-1.0, xi[0] - down.data["x"], xi[1] - down.data["y"], down.data["yaw"])
        assert across < 0.5 * params.robot.sole_width_m                   # ξ inside the catch step's sole


def test_the_pushed_hold_is_the_zmp_moved_by_the_push_over_zeta():
    """``pushed_hold``: ξ̇ = ζ(ξ − p) + w over one control step moves ξ by (w/ζ)(e^{ζ dt} − 1) beyond the
    LIPM's own step; the hold returned is p − w/ζ, so ξ̂ = p' + (ξ − p') e^{ζT} keeps the push on."""
    from morphwalk.feet.controller import pushed_hold

    params = mw.Parameters()
    zeta = params.controller.zeta
    s, p, growth = _push_records(params, (0.60, 0.05), (0.60, 0.02))
    wx, wy = 0.1, -1.2                                                # [m/s]: a push to the right
    x = 0.60 + 0.0 * growth + wx / zeta * (growth - 1.0)
    y = 0.05 - 0.03 * growth + wy / zeta * (growth - 1.0)
    hx, hy = pushed_hold(s, p, 0.61, 0.014, x, y)
    assert hx == pytest.approx(0.61 - wx / zeta, abs=1e-9)
    assert hy == pytest.approx(0.014 - wy / zeta, abs=1e-9)


def test_a_rear_foot_lifted_by_a_push_aims_at_where_the_push_takes_the_capture_point():
    """Walking 0.15 m/s pushed toward −90° by 0.75 m/s 52 ms after a left touch-down (push map phase 1/8):
    the right foot lifts at the push (``outward_kick``). Aimed at ξ̂ without the push still acting, its
    target started at the smallest step width next to the left foot and ran out to the full width only
    0.14 s later; the foot chased it and landed 0.197 s after its lift-off with ξ 9 mm beyond its outer
    edge, and the robot fell (from 0.7 m/s). Aimed with the push kept on
    (``feet.controller.pushed_hold``) the target is at the full width from the first milliseconds, the
    foot lands within 0.17 s, and the robot walks on."""
    from morphwalk.batch.pushmap import SETTLE_S, _reference_times

    params = mw.Parameters()
    command = mw.Command(speed=0.15)
    times, headings = _reference_times("walking", command, params, np.arange(8) / 8, SETTLE_S)
    t_push = float(times[1])
    push = [mw.Push.from_velocity_change(t_push, 0.75, float(headings[1]) - math.pi / 2, params.robot.mass_kg, 0.1)]
    sim = mw.Simulator(params, command, pushes=push)
    widths = []
    while sim.time_s < t_push + 0.05:
        sim.step()
        kick = sim.feet.kicking
        if kick is not None and sim.time_s > t_push + 0.01:
            widths.append(sim.feet.left.y - kick.target_y)
    assert widths and min(widths) > params.robot.max_step_width_m - 1e-3     # at the full width at once
    result = _pushed(params, command, t_push, 0.75, float(headings[1]) - math.pi / 2)
    assert not result.fell and _clean(result)
    lift = next(e for e in result.events if e.kind == "lift-off" and e.time_s >= t_push)
    down = next(e for e in result.events if e.kind == "touch-down" and e.time_s > lift.time_s)
    assert lift.foot == down.foot == "right" and down.time_s - lift.time_s < 0.17


def test_a_late_swing_the_push_still_drives_aims_with_the_push_kept_on():
    """Walking 0.3 m/s, pushed toward −60° by 0.45 m/s 183 ms into a right swing (push map phase 5/8):
    the outward test turns the swing late (its progress at 1, its floor passed) 58 ms after the push,
    which acts 42 ms more. Aimed as if the push had ended (the head-start horizon, ``pushed_hold`` not
    used) the foot came down at −0.057 m, next to the paper's target, with ξ 34 mm outward of its
    centre; the left foot landed at the smallest width next to it and a cascade to the right felled
    the robot 1.2 s after the push. Aimed with the push kept on for the rest of the foot's way
    (``feet.controller.reflex_retarget``: that landing lies more than a quarter sole width farther
    out than the other, more out than ahead, and within reach), the step lands wider with ξ nearer
    its centre, the left foot lands on its own track with ξ well inboard of it, and the robot walks on."""
    params, _, result, first, _, across = _pushed_in_a_right_swing(FAST, 5, -60.0, 0.45)
    assert 0.0 < across < 0.025                 # ξ on the sole's outer half, inside it (it was 34 mm out)
    assert first.data["y"] < -0.075             # wider than the paper's target (it landed at −0.057 m)
    left = next(e for e in result.events if e.kind == "touch-down" and e.foot == "left" and e.time_s > first.time_s)
    assert left.data["y"] - first.data["y"] > params.robot.min_step_width_m + 0.05   # not squeezed in


def test_a_reflex_swing_past_its_time_follows_the_push_at_half_the_foot_speed_and_the_gait_goes_on():
    """Walking 0.3 m/s, pushed toward −60° by 0.40 m/s 79 ms into a right swing (push map phase 3/8):
    the swing turns into a reflex swing as its progress reaches 1, still 0.115 m from its landing,
    and its target used to freeze there: the foot came down at −0.051 m with ξ 33 mm outward of its
    centre, the left foot landed at the smallest width next to it, the right foot had to lift at once
    with ξ 0.1 m outward of the left sole and the sideways cascade felled the robot. While the push
    acts, the target of such a swing follows the landing aimed with the push kept on
    (``feet.controller.chase_pushed_landing``), by at most half the foot speed bound per control step:
    the step lands wider and the robot walks on. (Since the fresh-push rule the swing turns into a
    reflex swing already when the push starts; the right foot then lifts again at once after the left
    lands, for a wide catch step, where before it stayed down for 0.1 s.)"""
    from morphwalk.batch.pushmap import SETTLE_S, _reference_times
    from morphwalk.feet.controller import CHASE_FOOT_SPEED_SHARE

    params = mw.Parameters()
    times, headings = _reference_times("walking", FAST, params, np.arange(8) / 8, SETTLE_S)
    t_push = float(times[3])
    push = [mw.Push.from_velocity_change(t_push, 0.40, float(headings[3]) + math.radians(-60.0),
                                         params.robot.mass_kg, 0.1)]
    sim = mw.Simulator(params, FAST, pushes=push)
    step_m = CHASE_FOOT_SPEED_SHARE * params.robot.max_foot_speed_m_s * params.simulation.dt_s
    moves = []
    while sim.time_s < t_push + 0.25:
        right = sim.feet.right
        before = (right.target_x, right.target_y)
        late = right.reflex and right.progress >= 1.0 and right.z > 0.0
        sim.step()
        if late and sim.feet.right.z > 0.0:       # a reflex swing past its time, still flying
            moves.append(math.hypot(sim.feet.right.target_x - before[0], sim.feet.right.target_y - before[1]))
    assert moves and max(moves) <= step_m + 1e-12      # never faster than half the foot speed bound
    assert sum(m > 0.0 for m in moves) >= 10           # and it did follow the push
    result = _pushed(params, FAST, t_push, 0.40, float(headings[3]) + math.radians(-60.0))
    assert not result.fell and _clean(result)
    first = next(e for e in result.events if e.kind == "touch-down" and e.foot == "right" and e.time_s > t_push)
    assert first.data.get("reflex") and first.data["y"] < -0.054           # wider (it landed at −0.051 m)
    assert len([e for e in result.events if e.kind == "touch-down" and e.time_s > first.time_s]) >= 6


SLOW = mw.Command(speed=0.15)


@pytest.mark.parametrize(("direction_deg", "phase", "delta_v"), [(-90.0, 5, 0.65), (-105.0, 4, 0.70)])
def test_a_paper_swing_a_push_drives_toward_its_side_lands_wider_and_the_other_foot_walks_on(direction_deg, phase,
                                                                                            delta_v):
    """Walking 0.15 m/s, pushed to the right 47–56 ms before a right paper swing lands (push map phases
    5 and 4 of 8): ξ̂ stays inward of the paper's target, so no outward test fires, and the foot used
    to land at the usual 0.10 m width; the push then drove ξ past that sole's outer edge, the left foot
    landed at the smallest width next to it and the catch step, at the full reach, came down with ξ
    beyond its outer edge. While the push drives ξ toward the swing's side and the swing is late (its
    progress at 1, its floor passed) with ξ̂ inward of its target, a head-start landing more than a
    quarter sole width farther out turns it into a late reflex swing (``feet.controller.
    reflex_retarget``): it lands wider with ξ inside the sole, the left foot takes its own track
    (a paper swing) and the robot walks on."""
    params, _, result, first, _, across = _pushed_in_a_right_swing(SLOW, phase, direction_deg, delta_v)
    assert first.data["y"] < -0.065             # wider than the paper's −0.050 m
    assert abs(across) < 0.5 * params.robot.sole_width_m
    left = next(e for e in result.events if e.kind == "touch-down" and e.foot == "left" and e.time_s > first.time_s)
    assert not left.data.get("reflex")
    assert left.data["y"] - first.data["y"] > params.robot.min_step_width_m + 0.03   # not squeezed in


def test_a_catch_step_that_the_time_floor_times_lands_half_a_sole_wider_and_the_robot_walks_on():
    """Walking 0.15 m/s, pushed to the right (−90°) by 0.70 m/s near the end of a right swing (push map
    phase 6/8): the swing used to land at the usual −0.050 m with ξ 23 mm inboard of its centre; the
    push then drove ξ past that sole during the left swing, the left foot landed at the smallest width
    next to it and the cascade to the right felled the robot. A reflex landing that costs no flight
    time (the time floor, not the foot's way, sets the touch-down) and that the reach does not clip
    lands half a sole width outward of ξ̂ (``feet.controller.reflex_landing``): the swing turns into
    a reflex step that lands wider with ξ̂ on its inner edge, the left foot keeps its own track, and
    the robot walks on."""
    params, _, result, first, _, across = _pushed_in_a_right_swing(SLOW, 6, -90.0, 0.70)
    assert first.data["y"] < -0.06              # wider (it landed at −0.050 m)
    assert -0.5 * params.robot.sole_width_m - 0.005 < across < -0.02   # ξ inboard, near the inner edge
    left = next(e for e in result.events if e.kind == "touch-down" and e.foot == "left" and e.time_s > first.time_s)
    assert left.data["y"] > 0.045                                      # on its own track, not squeezed in


def test_a_push_is_fresh_for_its_first_20_ms_as_the_reflex_sees_it():
    """``note_push`` keeps the time a push was first seen while ξ drifts off the LIPM, forgets it at the
    first step without drift, and leaves it alone when ξ was not stored the step before;
    ``fresh_push`` is true for ``FRESH_PUSH_S`` after that time."""
    from morphwalk.feet.controller import FRESH_PUSH_S, PUSH_DRIFT_M_S, fresh_push, note_push

    params = mw.Parameters()
    dt = params.simulation.dt_s
    s, p, growth = _push_records(params, (1.00, 0.05), (1.02, 0.03))
    still = (1.00 + 0.02 * growth, 0.05 - 0.02 * growth)                 # where the LIPM takes ξ
    drifted = (still[0] + 2.0 * PUSH_DRIFT_M_S * dt, still[1])
    t0 = 4.0
    s["reflex_xi_time_s"] = t0 - dt
    note_push(s, p, t0, *drifted)
    assert s["push_since_s"] == t0 and fresh_push(s, p, t0)
    for k in range(1, 40):                                            # the push goes on: first seen at t0
        s["reflex_xi_time_s"] = t0 + (k - 1) * dt
        note_push(s, p, t0 + k * dt, *drifted)
        assert s["push_since_s"] == t0
        if abs(k * dt - FRESH_PUSH_S) > 0.5 * dt:                     # (at the boundary: rounding decides)
            assert fresh_push(s, p, t0 + k * dt) == (k * dt < FRESH_PUSH_S)
    note_push(s, p, t0 + 60 * dt, *still)                             # ξ not stored the step before
    assert s["push_since_s"] == t0
    s["reflex_xi_time_s"] = t0 + 59 * dt
    note_push(s, p, t0 + 60 * dt, *still)
    assert s["push_since_s"] == 0.0 and not fresh_push(s, p, t0 + 60 * dt)


def test_a_fresh_push_from_behind_turns_the_swing_into_a_catch_step_before_the_capture_point_leaves_the_sole():
    """Walking 0.3 m/s, pushed forward by 0.45 m/s 26 ms after a right lift-off (push map phase 2/8): ξ
    stays on the left sole for tens of milliseconds, so ξ̂ predicted with the ZMP holding it showed
    nothing and the right foot went on at the paper's slow pace. Its reflex step landed at the reach
    0.310 s after the push with ξ 86 mm ahead of the sole's centre, the next step could not catch up
    and the robot fell 0.8 s after the push. While the push is fresh, ξ̂ predicted with the push kept on lies
    ahead of the planned support (``ahead_with_push_kept_on``): the swing turns into a reflex swing at
    once and lands 26 ms sooner with ξ at the sole's front edge, and the robot walks on."""
    params, t_push, result, first, xi, _ = _pushed_in_a_right_swing(FAST, 2, 0.0, 0.45)
    assert _lift_before(result, "right", first.time_s) < t_push
    assert first.time_s - t_push < 0.295                              # it took 0.310 s
    c, sn = math.cos(first.data["yaw"]), math.sin(first.data["yaw"])
    ahead = (xi[0] - first.data["x"]) * c + (xi[1] - first.data["y"]) * sn
    assert 0.0 < ahead < 0.5 * params.robot.sole_length_m + 0.01      # at the front edge (it was 0.086 m)
    assert len([e for e in result.events if e.kind == "touch-down" and e.time_s > first.time_s]) >= 6


def test_a_fresh_push_from_behind_in_double_support_lifts_the_rear_foot_at_once():
    """Walking 0.3 m/s, pushed forward by 0.50 m/s in double support 52 ms after a left touch-down
    (push map phase 1/8): ξ is still on the soles, so the double-support reflex saw nothing and the
    paper's rule lifted the right foot 24 ms after the push, at its slow pace; the catch step landed
    at the reach 0.35 s after the push with ξ 44 mm beyond its front edge and the robot fell. While the
    push is fresh, ξ̂ with the push kept on lies ahead of both soles (``rear_kick_pushed_ahead``): the
    rear foot lifts as a reflex step at the first control step that sees the push, lands 0.28 s after
    it with ξ on its sole, and the robot walks on."""
    params, t_push, result, first, xi, _ = _pushed_in_a_right_swing(FAST, 1, 0.0, 0.50)
    lift = next(e for e in result.events if e.kind == "lift-off" and e.time_s > t_push)
    assert lift.foot == "right" and lift.data.get("reflex") and lift.time_s - t_push < 0.002
    assert first.time_s - t_push < 0.29                               # it took 0.347 s
    c, sn = math.cos(first.data["yaw"]), math.sin(first.data["yaw"])
    ahead = (xi[0] - first.data["x"]) * c + (xi[1] - first.data["y"]) * sn
    assert 0.0 < ahead < 0.5 * params.robot.sole_length_m            # on its sole (it was 0.094 m)
    assert len([e for e in result.events if e.kind == "touch-down" and e.time_s > first.time_s]) >= 6


def test_a_catch_step_holds_the_capture_point_along_the_stance_heading_and_lands_sooner():
    """Walking 0.3 m/s, pushed toward −75° by 0.55 m/s in double support (push map phase 1/8): the right
    foot lifts at the push for a catch step. While it flies, the desired ZMP along the left foot's
    heading is that of ξ's nearest point of the left sole (``engine.kernel.catch_step_hold``), not the
    walk's: ξ stays abreast of the stance sole instead of running ahead at the walking speed, and the
    step lands 0.169 s after the push (it took 0.226 s, 57 mm ahead of the left foot, with ξ 19 mm
    outward of its centre, and the robot fell 2 s later) with ξ on its centre line; the robot walks on."""
    params, t_push, result, first, _, across = _pushed_in_a_right_swing(FAST, 1, -75.0, 0.55)
    lift = _lift_before(result, "right", first.time_s)
    assert lift > t_push and first.time_s - t_push < 0.18
    assert abs(across) < 0.005
    dt, zeta = params.simulation.dt_s, params.controller.zeta
    half = 0.5 * params.robot.sole_length_m
    held = 0
    for i in range(round(lift / dt) + 1, round(first.time_s / dt)):
        lx, ly, yaw = result.left_foot_pose_in_world[i]
        c, sn = math.cos(yaw), math.sin(yaw)
        x_i = result.com_position_in_world[i] + result.com_velocity_in_world[i] / zeta
        along_xi = (x_i[0] - lx) * c + (x_i[1] - ly) * sn
        zd = result.zmp_desired_in_world[i]
        along_zmp = (zd[0] - lx) * c + (zd[1] - ly) * sn
        assert along_zmp == pytest.approx(min(max(along_xi, -half), half), abs=1e-12)
        held += 1
    assert held > 100
    assert first.data["x"] - result.left_foot_pose_in_world[round(first.time_s / dt) - 1, 0] < 0.03
    assert len([e for e in result.events if e.kind == "touch-down" and e.time_s > first.time_s]) >= 6


def test_a_swing_pushed_past_its_landing_at_the_reach_flies_there_at_once():
    """Walking 0.3 m/s, pushed toward 15° by 0.50 m/s late in a right swing (push map phase 7/8): the
    paper's target is at the forward reach and the push turns the ZMP phase back, so the swing's
    progress stalled at 0.85 for 80 ms, the foot creeping toward that target while ξ ran past it. The
    step landed 112 ms after the push with ξ 77 mm ahead of the sole's centre, beyond its front edge,
    and the robot fell. ξ̂ ahead of a target at the reach while the push acts turns the swing into a
    reflex swing (``pushed_past_reach``): it flies to the same landing at the foot speed bound, lands
    80 ms after the push (the bound's plan: 71 ms) with ξ on the sole, and the robot walks on."""
    params, t_push, result, first, xi, _ = _pushed_in_a_right_swing(FAST, 7, 15.0, 0.50)
    assert first.time_s - t_push < 0.09                               # it took 0.112 s
    dt = params.simulation.dt_s
    lx, ly, yaw = result.left_foot_pose_in_world[round(first.time_s / dt) - 1]
    c, sn = math.cos(yaw), math.sin(yaw)
    reach = (first.data["x"] - lx) * c + (first.data["y"] - ly) * sn
    assert reach == pytest.approx(params.robot.max_step_forward_m, abs=1e-6)   # the same landing, at the reach
    c, sn = math.cos(first.data["yaw"]), math.sin(first.data["yaw"])
    ahead = (xi[0] - first.data["x"]) * c + (xi[1] - first.data["y"]) * sn
    assert 0.0 < ahead < 0.5 * params.robot.sole_length_m           # on its sole (it was 0.077 m)
    assert len([e for e in result.events if e.kind == "touch-down" and e.time_s > first.time_s]) >= 6


def test_the_pushed_past_reach_test_needs_the_target_at_the_reach_and_the_capture_point_ahead_of_it():
    """``pushed_past_reach`` on records: a target at ``robot.max_step_forward_m`` ahead of the support
    foot with ξ̂ ahead of its centre, walking forward; not when the target is short of the reach, ξ̂
    not ahead of it, the robot standing still or side-stepping."""
    from morphwalk.engine.layout import PARAMS, STATE
    from morphwalk.feet.controller import LEFT, pushed_past_reach

    params = mw.Parameters()
    p = np.zeros(1, PARAMS)
    p["max_step_forward_m"] = params.robot.max_step_forward_m
    s = np.zeros(1, STATE)
    s["applied_speed"] = 0.3
    s["foot_x"][0, LEFT], s["foot_y"][0, LEFT] = 1.0, 0.05
    s, p = s[0], p[0]
    reach = params.robot.max_step_forward_m
    c, sn = math.cos(0.3), math.sin(0.3)                             # the left foot's heading: 0.3 rad
    tx, ty = 1.0 + reach * c + 0.1 * sn, 0.05 + reach * sn - 0.1 * c   # at the reach, 0.1 m to the right
    assert pushed_past_reach(s, p, LEFT, c, sn, tx, ty, tx + 0.002 * c, ty + 0.002 * sn)
    assert not pushed_past_reach(s, p, LEFT, c, sn, tx, ty, tx - 0.002 * c, ty - 0.002 * sn)
    assert not pushed_past_reach(s, p, LEFT, c, sn, tx - 0.01 * c, ty - 0.01 * sn, tx + 0.01 * c,
                                 ty + 0.01 * sn)                          # 1 cm short of the reach
    s["applied_speed"] = 0.0
    assert not pushed_past_reach(s, p, LEFT, c, sn, tx, ty, tx + 0.002 * c, ty + 0.002 * sn)
    s["applied_speed"], s["applied_lateral"] = 0.3, 0.1
    assert not pushed_past_reach(s, p, LEFT, c, sn, tx, ty, tx + 0.002 * c, ty + 0.002 * sn)


def test_the_bounded_return_is_renewed_at_each_touch_down_while_the_com_is_far_from_the_path():
    """``engine.kernel.hold_return`` on records: a reflex touch-down with |Δw| > d̄ starts the bound for
    one lateral period; any later touch-down renews it while |Δw| > d̄ and the bound still runs; a paper
    touch-down starts none, and none is renewed once the COM is within d̄ of the path."""
    from morphwalk.engine.kernel import RETURN_HOLD_PERIODS, hold_return
    from morphwalk.engine.layout import DOUBLE_SUPPORT_PHASE, PARAMS, STATE, WALKING

    params = mw.Parameters()
    p = np.zeros(1, PARAMS)
    p["dbar"], p["lateral_period_s"] = params.controller.dbar_m, params.controller.lateral_period_s
    s = np.zeros(1, STATE)
    s, p = s[0], p[0]
    s["phase"], s["mode"], s["delta_w"] = DOUBLE_SUPPORT_PHASE, WALKING, -0.2
    full = RETURN_HOLD_PERIODS * params.controller.lateral_period_s
    hold_return(s, p, True, False)                                   # a paper touch-down: no bound
    assert s["return_hold_left_s"] == 0.0
    hold_return(s, p, True, True)                                    # a reflex touch-down starts it
    assert s["return_hold_left_s"] == pytest.approx(full)
    s["return_hold_left_s"] = 0.1
    hold_return(s, p, False, False)                                  # no touch-down this step
    assert s["return_hold_left_s"] == 0.1
    hold_return(s, p, True, False)                                   # a paper touch-down renews it
    assert s["return_hold_left_s"] == pytest.approx(full)
    s["return_hold_left_s"], s["delta_w"] = 0.1, 0.9 * params.controller.dbar_m
    hold_return(s, p, True, True)
    assert s["return_hold_left_s"] == 0.1


def test_the_bounded_return_keeps_the_capture_point_at_the_landed_foot_in_double_support():
    """Walking 0.3 m/s, pushed left by 0.60 m/s late in a right swing (push map phase 7/8): the robot
    catches itself with three sideways reflex steps and stands 0.3 m left of the path, and the first
    paper step back lands the right foot with ξ on its centre line. In the 41–66 ms of double support
    that followed, the hull of both soles let the return drive ξ 39 mm outward of the right foot's
    centre line before the left foot lifted; no step could catch it and the robot ran off sideways in
    full-width steps. The bounded return now holds in double support too, with the foot that landed
    last as the stance: ξ stays within 3 mm of that line, and the robot walks on."""
    params, t_push, result, *_ = _pushed_in_a_right_swing(FAST, 7, 90.0, 0.60)
    dt, zeta = params.simulation.dt_s, params.controller.zeta
    back = next(e for e in result.events if e.kind == "touch-down" and e.foot == "right" and e.time_s > t_push + 1.0)
    assert not back.data.get("reflex")
    lift = next(e for e in result.events if e.kind == "lift-off" and e.time_s > back.time_s)
    assert lift.foot == "left" and lift.time_s - back.time_s > 0.03
    for i in range(round(back.time_s / dt) + 1, round(lift.time_s / dt)):
        x_i = result.com_position_in_world[i] + result.com_velocity_in_world[i] / zeta
        rx, ry, yaw = result.right_foot_pose_in_world[i]
        assert outward_of(-1.0, x_i[0] - rx, x_i[1] - ry, yaw) < 0.003   # it reached 0.039 m
    assert not result.fell


def test_a_swing_whose_landing_a_push_from_the_front_leaves_behind_turns_into_a_catch_step():
    """Walking 0.3 m/s, pushed toward −150° (back and to the right) by 1.10 m/s early in a right swing
    (push map phase 3/8): the push rushed the ZMP phase to its end 40 ms after it began, so the swing,
    now late, went on to the paper's target ahead of the left foot while ξ ran back past it; it turned
    into a reflex swing only once ξ̂ missed the planned support, had to come back 74 mm, landed 163 ms
    after the push with ξ beyond its heel, and the robot fell. ξ̂ behind the target's heel while the
    push acts turns it at once (``pushed_behind_landing``): it lands 117 ms after the push, 15 mm ahead
    of where it would have, with ξ 49 mm behind its centre, and the robot walks on."""
    params, t_push, result, first, xi, _ = _pushed_in_a_right_swing(FAST, 3, -150.0, 1.10)
    assert first.time_s - t_push < 0.125                              # it took 0.163 s
    c, sn = math.cos(first.data["yaw"]), math.sin(first.data["yaw"])
    behind = (first.data["x"] - xi[0]) * c + (first.data["y"] - xi[1]) * sn
    assert 0.0 < behind < 0.5 * params.robot.sole_length_m          # on its sole (it was 0.064 m behind)
    assert len([e for e in result.events if e.kind == "touch-down" and e.time_s > first.time_s]) >= 3


def test_the_pushed_behind_landing_test_needs_the_capture_point_near_the_heel_of_the_target():
    """``pushed_behind_landing`` on records: ξ̂ more than ``BEHIND_LANDING_SOLE_LENGTHS`` of the sole's
    length behind the target's centre, along the support foot's heading, walking forward; not nearer
    the centre than that, nor standing still or side-stepping."""
    from morphwalk.engine.layout import PARAMS, STATE
    from morphwalk.feet.controller import BEHIND_LANDING_SOLE_LENGTHS, pushed_behind_landing

    params = mw.Parameters()
    p = np.zeros(1, PARAMS)
    p["sole_length_m"] = params.robot.sole_length_m
    s = np.zeros(1, STATE)
    s["applied_speed"] = 0.3
    s, p = s[0], p[0]
    c, sn = math.cos(-0.4), math.sin(-0.4)
    tx, ty = 1.0, -0.1
    edge = BEHIND_LANDING_SOLE_LENGTHS * params.robot.sole_length_m
    for back, side, expected in ((edge + 1e-3, 0.0, True), (edge - 1e-3, 0.0, False), (edge + 1e-3, 0.05, True),
                                 (-0.05, 0.0, False)):
        ex, ey = tx - back * c - side * sn, ty - back * sn + side * c    # ``back`` behind, ``side`` to the left
        assert pushed_behind_landing(s, p, c, sn, tx, ty, ex, ey) == expected
    ex, ey = tx - (edge + 1e-3) * c, ty - (edge + 1e-3) * sn
    s["applied_speed"] = 0.0
    assert not pushed_behind_landing(s, p, c, sn, tx, ty, ex, ey)
    s["applied_speed"], s["applied_lateral"] = 0.3, -0.1
    assert not pushed_behind_landing(s, p, c, sn, tx, ty, ex, ey)


def test_the_bounded_return_holds_until_a_late_swing_is_down():
    """Walking 0.15 m/s, pushed left by 0.60 m/s late in a right swing (push map phase 6/8): two reflex
    steps catch the push 0.2 m left of the path, and the walk back begins. Its left swing is a late
    paper swing, 0.53 s in the air, longer than the half lateral period the bounded return counted on:
    once past it the bound lapsed, the return drove ξ 36 mm outward of the right foot's centre line
    (onto its outer edge) before the left foot was down, the right catch step landed with ξ 53 mm
    outward of its centre and the robot fell 2.1 s after the push. Held at least
    ``RETURN_LATE_SWING_S`` ahead while the foot is up, ξ is on the right foot's centre line when the
    left foot lands, and the robot walks on."""
    params, t_push, result, *_ = _pushed_in_a_right_swing(SLOW, 6, 90.0, 0.60)
    dt, zeta = params.simulation.dt_s, params.controller.zeta
    lefts = [e for e in result.events if e.kind == "touch-down" and e.foot == "left" and e.time_s > t_push]
    late = lefts[1]
    lift = max(e.time_s for e in result.events if e.kind == "lift-off" and e.foot == "left" and e.time_s < late.time_s)
    assert late.time_s - lift > 0.5 * params.controller.lateral_period_s + 0.05      # a late swing
    i = round(late.time_s / dt)
    x_i = result.com_position_in_world[i] + result.com_velocity_in_world[i] / zeta
    rx, ry, yaw = result.right_foot_pose_in_world[i]
    assert abs(outward_of(-1.0, x_i[0] - rx, x_i[1] - ry, yaw)) < 0.005                # it was 0.036 m outward
    assert not result.fell

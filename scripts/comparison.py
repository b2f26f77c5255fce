"""docs/comparison.md: morphwalk's controller against placo's planned footsteps, on the same point mass.

Runs every scenario of the comparison with both controllers (:mod:`morphwalk.compare`), the same
push map for both, and writes ``docs/comparison.md`` with its figures ``docs/images/comparison-*.png``.
Needs the ``[compare]`` extra (placo). Run from the repository root::

    nice -n 10 python scripts/comparison.py            # about 6 minutes on one core
    nice -n 10 python scripts/comparison.py --quick    # fewer seeds and a coarser push map, to try it
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.metadata
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from morphwalk.compare.adapter import matched_timing
from morphwalk.compare.figures import comparison_figures, push_maps_figure
from morphwalk.compare.placo_walker import PlacoSettings, PlacoWalker
from morphwalk.compare.runner import (
    CONTROLLERS,
    STEP_ADJUSTMENT,
    Comparison,
    PushGrid,
    compare_scenario,
    comparison_table,
    load_comparison_scenario,
    morphwalk_push_map,
    placo_push_map,
)
from morphwalk.parameters import Parameters
from morphwalk.results import atomic_write_text
from morphwalk.scenarios.loader import Override

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
IMAGES = DOCS / "images"
SCENARIOS = ("straight", "arc-left", "arc-right", "figure-eight", "slalom", "sim-a", "sim-b", "stop-from-speed",
             "speed-step", "curvature-step")
#: Scenarios whose figures go into the docs.
FIGURES = ("figure-eight", "sim-a", "sim-b", "speed-step", "curvature-step")
SIM_A_SEEDS = (0, 1, 2, 3, 4)
SIM_B_SEEDS = (0, 1, 2)


def _fmt(value: Any, scale: float = 1.0, fmt: str = ".2f") -> str:
    return "–" if value is None else format(value * scale, fmt)


def _mean(values: list[Any]) -> float | None:
    vals = [v for v in values if v is not None]
    return float(np.mean(vals)) if vals else None


def _run_all(seeds_a: tuple[int, ...], seeds_b: tuple[int, ...]) -> list[Comparison]:
    out: list[Comparison] = []
    for name in SCENARIOS:
        seeds = seeds_a if name == "sim-a" else seeds_b if name == "sim-b" else (None,)
        for seed in seeds:
            overrides = [Override("seed", seed, "--seed")] if seed is not None else []
            scenario = load_comparison_scenario(name, overrides)
            t0 = time.perf_counter()
            c = compare_scenario(scenario, step_adjustment=name == "sim-b")
            c.extra["label"] = f"{name} (seed {seed})" if seed is not None else name
            print(f"{c.extra['label']}: {time.perf_counter() - t0:.1f} s", flush=True)
            if name in FIGURES and seed in (None, 0):
                comparison_figures(c, IMAGES)
            out.append(c)
    return out


def _aggregate(comparisons: list[Comparison], name: str) -> dict[str, dict[str, Any]]:
    rows = [c for c in comparisons if c.scenario.name == name]
    agg: dict[str, dict[str, Any]] = {}
    for ctrl in rows[0].metrics:
        ms = [c.metrics[ctrl] for c in rows]
        agg[ctrl] = {"falls": sum(m["fell"] for m in ms), "runs": len(ms),
                     **{k: _mean([m[k] for m in ms]) for k in ("lateral_error_rms_m", "response_time_s",
                                                               "stop_time_s", "max_zmp_outside_support_m",
                                                               "compute_us_per_step")}}
    return agg


def _sim_text(agg: dict[str, dict[str, Any]]) -> str:
    parts = []
    for ctrl, a in agg.items():
        text = f"{ctrl} {a['falls']}/{a['runs']} falls, lateral error {_fmt(a['lateral_error_rms_m'], 1e3, '.1f')} mm"
        if a["response_time_s"] is not None:
            text += f", response {_fmt(a['response_time_s'])} s"
        parts.append(text)
    return "; ".join(parts)


def _push_table(maps: dict[str, Any]) -> str:
    pm0 = maps["morphwalk"]
    heads = [f"{math.degrees(d):.0f}°" for d in pm0.directions_rad]
    lines = ["| controller | Δv survived at | " + " | ".join(heads) + " | survived fraction |",
             "|---|---|" + "---|" * (len(heads) + 1)]
    for name, pm in maps.items():
        lv = pm.largest_survivable("walking")
        for label, values in (("every phase", lv.min(axis=1)), ("mean over phases", lv.mean(axis=1))):
            frac = f"{pm.survived_fraction('walking'):.2f}" if label == "every phase" else ""
            lines.append(f"| {name} | {label} | " + " | ".join(f"{v:.2f}" for v in values) + f" | {frac} |")
    return "\n".join(lines) + "\n"


GAINS = (1.5, 2.0, 3.0, 5.0)


def _gain_sensitivity(params: Parameters, quick: bool) -> dict[float, list[float]]:
    """Largest survivable Δv of placo for several DCM gains over a sample of pushes (3 directions × 2 phases)."""
    from morphwalk.commands import Command
    from morphwalk.pushes import Push

    out: dict[float, list[float]] = {}
    for gain in GAINS[1:3] if quick else GAINS:
        row = []
        for direction in (0.0, math.pi / 2, math.pi):
            for offset_s in (0.0, 0.2):
                best = 0.0
                for dv in (0.2, 0.3, 0.4, 0.5):
                    push = Push.from_velocity_change(5.1 + offset_s, dv, direction, params.robot.mass_kg)
                    res = PlacoWalker(params, Command(speed=0.15), pushes=[push],
                                      settings=PlacoSettings(dcm_gain=gain)).run(7.8, log=False)
                    if res.fell:
                        break
                    best = dv
                row.append(best)
        out[gain] = row
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two Sim A seeds, one Sim B seed, a coarser push map")
    args = ap.parse_args(argv)
    IMAGES.mkdir(parents=True, exist_ok=True)
    params = Parameters()
    settings = PlacoSettings()
    timing = matched_timing(params)
    probe = PlacoWalker(params, settings=settings)
    ds_steps = probe.humanoid_parameters.double_support_timesteps()
    t_start = time.perf_counter()
    seeds_a = SIM_A_SEEDS[:2] if args.quick else SIM_A_SEEDS
    seeds_b = SIM_B_SEEDS[:1] if args.quick else SIM_B_SEEDS
    comparisons = _run_all(seeds_a, seeds_b)
    grid = PushGrid(directions=4, delta_v_m_s=(0.2, 0.4, 0.6), phases=2) if args.quick else PushGrid()
    t0 = time.perf_counter()
    adjusting = dataclasses.replace(settings, step_adjustment=True)
    maps = {"morphwalk": morphwalk_push_map(grid, params), "placo": placo_push_map(grid, params, settings),
            STEP_ADJUSTMENT: placo_push_map(grid, params, adjusting)}
    print(f"push maps: {time.perf_counter() - t0:.1f} s", flush=True)
    gains = _gain_sensitivity(params, args.quick)
    gain_text = "; ".join(f"k_ξ = {g:g}: " + ", ".join(f"{v:.1f}" for v in row) for g, row in gains.items())
    push_maps_figure(maps, IMAGES / "comparison-pushmap.png")
    replan_ms = _mean([c.placo_replan_ms for c in comparisons])
    sim_a, sim_b = _aggregate(comparisons, "sim-a"), _aggregate(comparisons, "sim-b")
    by = {c.extra["label"]: c.metrics for c in comparisons}
    resp = {ctrl: _mean([c.metrics[ctrl]["response_time_s"] for c in comparisons
                         if c.scenario.name in ("speed-step", "curvature-step", "sim-a")]) for ctrl in CONTROLLERS}
    floor = _mean([c.metrics["morphwalk"]["command_response_time_s"] for c in comparisons
                   if c.scenario.name in ("speed-step", "curvature-step", "sim-a")])
    stops = {ctrl: _mean([c.metrics[ctrl]["stop_time_s"] for c in comparisons]) for ctrl in CONTROLLERS}
    stop_d = {ctrl: _mean([c.metrics[ctrl]["stop_distance_m"] for c in comparisons]) for ctrl in CONTROLLERS}
    zmp_out = {ctrl: max(c.metrics[ctrl]["max_zmp_outside_support_m"] or 0.0 for c in comparisons
                         if not c.scenario.pushes) for ctrl in CONTROLLERS}
    zmp_pushed = {ctrl: max(c.metrics[ctrl]["max_zmp_outside_support_m"] or 0.0 for c in comparisons
                            if c.scenario.pushes) for ctrl in CONTROLLERS}
    planned_out = max(c.metrics["placo"]["planned_zmp_outside_support_m"] or 0.0 for c in comparisons)
    compute = {ctrl: _mean([c.metrics[ctrl]["compute_us_per_step"] for c in comparisons]) for ctrl in CONTROLLERS}
    falls = {ctrl: sum(c.metrics[ctrl]["fell"] for c in comparisons) for ctrl in CONTROLLERS}
    worst = {n: float(pm.largest_survivable("walking").min()) for n, pm in maps.items()}
    mean_map = {n: float(pm.largest_survivable("walking").mean()) for n, pm in maps.items()}
    lat = {ctrl: _mean([by[n][ctrl]["lateral_error_rms_m"] for n in ("arc-left", "arc-right", "curvature-step")])
           for ctrl in CONTROLLERS}
    lat_given = {ctrl: _mean([by[n][ctrl]["lateral_error_rms_m"] for n in ("figure-eight", "slalom")])
                 for ctrl in CONTROLLERS}
    robot, robot_c = params.robot, params.controller
    placo_version = importlib.metadata.version("placo")
    dirs = ", ".join(f"{math.degrees(d):.0f}°" for d in grid.directions_rad)
    dv_text = ", ".join(f"{v:g}" for v in grid.delta_v_m_s)
    total_s = time.perf_counter() - t_start

    text = f"""# Side by side: dynamics morphing against planned footsteps (placo)

The claim of Atsuta, Nozaki and Sugihara's "Smooth-Path-Tracking Control of a Biped Robot at Variable
Speed Based on Dynamics Morphing" is responsiveness: there is no footstep plan, so a new speed or
curvature acts at once, the robot can stop at any moment, and a push is absorbed by the same law that walks. The usual
alternative plans footsteps from the command and tracks a ZMP/COM trajectory planned over them. This
page runs both on **the same work**: the same point mass (the closed-form LIPM of
`morphwalk.dynamics`), the same soles and support region, the ZMP clamped onto it, the same command
schedules and given paths, the same pushes and the same fall test. Only what decides the ZMP and the
feet differs. The peer is Rhoban's **placo** (its walk pattern generator, footstep planner and
trajectories, used through its Python API as its own examples use them). Generated by
`scripts/comparison.py` (this run: {total_s / 60:.1f} min); requires the `[compare]` extra
(`pip install "morphwalk[compare]"`: placo {placo_version} with pinocchio, coal and eigenpy, about
80 MB of wheels and 380 MB installed; its boost wheel pins numpy below 2.4, so pip may move numpy).
Reproduce with `nice -n 10 python scripts/comparison.py` from the repository root (`--quick` for a
short try); one scenario at a time with `morphwalk compare SCENARIO... [--out DIR] [--json]
[--step-adjustment]` (the extra scenarios `speed-step` and `curvature-step` are defined in
`morphwalk.compare.runner`). Timings are of the machine that generated the page.

## How placo is set up for our robot

- **Robot.** `morphwalk.compare.urdf` writes the URDF of the same humanoid as the MJCF (same link
  frames, masses, centres of mass, inertias and joint limits; total 6.00 kg) with the frames placo
  needs: `trunk` (the pelvis), `left_foot` and `right_foot` (the sole centres). placo's planner works on
  the footsteps and the LIPM; the URDF is what `HumanoidRobot` loads.
- **Geometry.** COM height {robot_c.com_height_m:g} m, feet spacing {robot.foot_distance_m:g} m,
  soles {robot.sole_length_m:g} × {robot.sole_width_m:g} m, ZMP margin {settings.zmp_margin_m:g} m,
  step reach as ours (dx ≤ {robot.max_step_forward_m:g} m,
  dy ≤ {robot.max_step_width_m - robot.foot_distance_m:g} m, dθ ≤ {robot.max_step_yaw_rad:g} rad).
- **Timing.** Our step period is half the lateral limit cycle,
  π/(ζ√q_w) = {robot_c.lateral_period_s / 2:.3f} s. How it splits into swing and double support
  emerges from the ZMP phase; `matched_timing` measures it on
  morphwalk walking straight at 0.2 m/s: single support {timing.single_support_s:.3f} s, double support
  {timing.double_support_s:.3f} s. placo gets these ({settings.single_support_timesteps} planner steps per single
  support, so its double support rounds to {ds_steps} steps and its step period is
  {probe.step_period_s:.3f} s); start and end double supports last one single support (placo's default
  ratio 1).
- **Commands.** Both controllers receive the same commands after the same rate limits
  (`CommandFilter`). placo's repetitive planner takes one displacement per step:
  dx = v T, dy = v_w T, dθ = (κ v + ω) T with T the step period, so a steady plan walks at v with
  curvature κ. A given path is followed by pure pursuit: each replan aims the steps at the path point
  {settings.lookahead_m:g} m ahead of the COM's projection (dθ = dx · 2 sin α / d).
- **Replanning** as placo's examples do: at most every {settings.replan_period_s:g} s and only when
  `can_replan_supports` allows it (in single support, not at the start or the end), with
  `replan_supports` (the swinging foot's landing is kept) and `replan`; horizon
  {settings.planned_timesteps} planner steps, {settings.steps_ahead} steps ahead. A stop is `configure(0, 0, 0, 1)`:
  one step to bring the feet together, then the end support. From standing, `plan` starts a new walk.
- **Step adjustment (variant `placo-adjust`).** placo can also re-optimise the next footstep and the
  current step's duration from the measured DCM (`update_supports`). A user fighting pushes would
  turn it on, so the push map and Simulation B also show placo with it: whenever the DCM is more than
  {adjusting.adjust_threshold_m * 1e3:g} mm from the plan (at most every
  {adjusting.adjust_period_s * 1e3:g} ms, in single support), the replan goes through
  `update_supports` with our reach as the landing region and the DCM kept between the
  next sole's centre and the feet's midpoint at touch-down. placo's `update_supports` takes the next
  support to be the next foot, so this variant walks without double support (the whole
  {timing.step_period_s:.3f} s step is single support).
- **Tracking.** The planned ZMP p_ref and DCM ξ_ref are tracked with DCM feedback,
  p = p_ref + k_ξ (ξ − ξ_ref) with ξ = x + ẋ/ω and k_ξ = {settings.dcm_gain:g}: the DCM error then decays as
  e^(−(k_ξ − 1) ω t), at the pendulum's own rate ω = {params.controller.zeta:.2f} 1/s. The result is clamped onto
  the planned support region exactly as morphwalk's desired ZMP is. The gain matters little: over a
  sample of pushes while walking at 0.15 m/s (forward, left, backward; at a touch-down and 0.2 s
  later; Δv 0.2 to 0.5 m/s in 0.1 steps) the largest survivable Δv [m/s] is {gain_text}.

The figures of merit (`morphwalk.compare.metrics`) are computed the same way from both logs: the
speed error along the reference heading, the RMS of the cycle-averaged lateral offset from the path
(for first-person commands the path the commands describe, its referential point kept abreast of
the COM for both), the response time (from a command change until the cycle-averaged speed or
curvature has covered 90 % of its own change; centred average over one lateral period), the stop
time (stop command → COM speed below 1 mm/s for good) and distance, the largest distance of the
desired ZMP outside the soles in contact (before the clamp), and the wall time of the whole control
loop per 1 ms control step.

## The table

{comparison_table(comparisons)}
Simulation A over seeds {", ".join(map(str, seeds_a))}
(mean; falls counted): {_sim_text(sim_a)}. Simulation B over seeds
{", ".join(map(str, seeds_b))}: {_sim_text(sim_b)}. A placo replan took {_fmt(replan_ms, 1.0, ".1f")} ms on average on
this machine.

![top views, figure-eight](images/comparison-top-figure-eight.png)
![tracking, curvature steps](images/comparison-series-curvature-step.png)
![footstep timing, speed steps](images/comparison-steps-speed-step.png)

More: `images/comparison-{{top,series,steps}}-{{figure-eight,sim-a,sim-b,speed-step,curvature-step}}.png`.

## The same push map for both

Walking straight at {grid.speed_m_s:g} m/s, pushes of {grid.push_duration_s:g} s in {grid.directions} directions
({dirs}; robot frame, 0° = forward, 90° = left) × Δv {dv_text} m/s × {grid.phases} phases of a
step (from a touch-down of each controller's own unpushed run), survived if still up {grid.after_s:g} s
after the push. morphwalk runs through its batch engine; placo one walker per push (along each
direction and phase the Δv grid stops at the first fall; the largest survivable Δv is unchanged by
that). The paper's rule without the stepping reflex. Largest survivable Δv [m/s]:

{_push_table(maps)}
![push maps](images/comparison-pushmap.png)

## What each approach does better, in numbers

- **Responsiveness.** Mean response time over the speed steps, the curvature steps and Simulation A:
  morphwalk {_fmt(resp["morphwalk"])} s, placo {_fmt(resp["placo"])} s; the rate-limited command itself scores
  {_fmt(floor)} s on this measure (the floor: rate limit plus the centred cycle average). placo's
  command reaches the footsteps only at a
  replan in single support, and the swinging foot's landing is already committed, so a change acts one
  to two steps later; morphwalk's desired ZMP changes the same millisecond.
- **Path tracking under first-person commands.** Lateral error RMS over the arcs and the curvature
  steps: morphwalk {_fmt(lat["morphwalk"], 1e3, ".1f")} mm, placo {_fmt(lat["placo"], 1e3, ".1f")} mm. In velocity mode
  placo has no path to return to: the heading lag of each late turn stays as an offset that grows
  along the arc. On the given paths (figure-eight, slalom; placo by pure pursuit): morphwalk
  {_fmt(lat_given["morphwalk"], 1e3, ".1f")} mm, placo {_fmt(lat_given["placo"], 1e3, ".1f")} mm.
- **Stopping.** Mean stop time morphwalk {_fmt(stops["morphwalk"])} s over
  {_fmt(stop_d["morphwalk"], 1e3, ".0f")} mm, placo {_fmt(stops["placo"])} s over
  {_fmt(stop_d["placo"], 1e3, ".0f")} mm. placo's end support is planned to bring the COM
  to rest exactly; morphwalk decelerates at the rate limit and lets its sway die out between the feet.
- **ZMP feasibility.** Without pushes the desired ZMP left the soles by at most
  {_fmt(zmp_out["morphwalk"], 1e3, ".1f")} mm with morphwalk (at abrupt command changes of Simulation A) and
  {_fmt(zmp_out["placo"], 1e3, ".1f")} mm with placo; under Simulation B's pushes by
  {_fmt(zmp_pushed["morphwalk"], 1e3, ".1f")} mm and {_fmt(zmp_pushed["placo"], 1e3, ".1f")} mm (morphwalk's desired
  ZMP is not bounded by the soles; the clamp is what the support region allows). placo's own planned ZMP left them by
  {_fmt(planned_out, 1e3, ".1f")} mm (its constraints hold at the planner's time points only; right after a double →
  single support switch the planned ZMP is briefly outside the new support foot).
- **Pushes.** Δv survived in every direction and phase: morphwalk {worst["morphwalk"]:.2f} m/s, placo
  {worst["placo"]:.2f} m/s; mean of the map morphwalk {mean_map["morphwalk"]:.2f} m/s, placo
  {mean_map["placo"]:.2f} m/s.
  With step adjustment placo survives {worst[STEP_ADJUSTMENT]:.2f} m/s in every direction and phase (map mean
  {mean_map[STEP_ADJUSTMENT]:.2f} m/s). Falls over all the table's runs: morphwalk {falls["morphwalk"]},
  placo {falls["placo"]}.
- **Compute.** The whole control loop per 1 ms step: morphwalk {_fmt(compute["morphwalk"], 1.0, ".0f")} µs, placo
  {_fmt(compute["placo"], 1.0, ".0f")} µs (placo's replans of about {_fmt(replan_ms, 1.0, ".0f")} ms each, every
  {settings.replan_period_s:g} s in single support, dominate; the rest is Python on both sides). These are
  wall times of a machine shared with other jobs: the ratio means more than the values.

What the comparison does not cover: placo's plan tracked by a whole-body controller on a physical
robot (the physics row), placo's step adjustment with double supports, and its other planners and
MPC options. The placo walker here is what its walk example does, plus the usual DCM feedback.
"""
    atomic_write_text(DOCS / "comparison.md", text)
    print(f"wrote {DOCS / 'comparison.md'} ({total_s:.0f} s)")


if __name__ == "__main__":
    main()

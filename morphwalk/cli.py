"""The ``morphwalk`` command line: run a scenario, list the built-ins, show, re-plot and validate.

::

    morphwalk run straight                      # -> runs/straight-<YYYYmmdd-HHMMSS>/
    morphwalk run my.toml --out out/ --set controller.q_w=1.2 --duration 10 --no-video
    morphwalk run runs/straight-.../scenario.toml --out again/   # reproduces trajectory.csv exactly
    morphwalk list | show RUN_DIR | plot RUN_DIR | validate FILE | --version

Exit codes: 0 success, 1 the robot fell (everything is still written), 2 bad input (a one-line
``error: <file>: <key>: <reason>`` on stderr, no run directory), 130 interrupted (the completed part
of the run is kept).
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as _dt
import gc
import importlib.util
import json
import math
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TextIO

from morphwalk import __version__, budget, progress, streaming
from morphwalk.errors import MorphwalkError, ScenarioError, require_extra
from morphwalk.results import SimulationResult, atomic_write_text
from morphwalk.rundir import DEFAULT_ROOT, RunDirectory, default_run_dir, run_summary
from morphwalk.scenarios.loader import (
    Override,
    Scenario,
    describe_builtins,
    load_scenario,
    parse_override,
)

EXIT_OK, EXIT_FELL, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130

#: Keys shown first by ``morphwalk show`` and in this order.
SUMMARY_ORDER = ("scenario", "description", "fell", "fall_time_s", "fall_reason", "interrupted", "simulated_s",
                 "distance_m", "mean_speed_m_s", "mean_commanded_speed_m_s", "mean_speed_error",
                 "lateral_error_rms_m", "lateral_sway_rms_m", "steps", "step_period_s", "step_length_m",
                 "max_zmp_outside_support_m", "pushes",
                 "wall_time_s", "seed", "duration_s", "morphwalk_version", "source", "run_dir", "created", "files")

PROGRESS_ENV = progress.PROGRESS_ENV


# -- progress ------------------------------------------------------------------------------------


class ProgressBar(progress.Progress):
    """The progress bar of a run over its simulated time (:class:`morphwalk.progress.Progress`, tqdm).

    Nothing is drawn during the first ``delay_s`` seconds of wall time, so short runs stay silent.

    Args:
        label: Text before the bar.
        total_s: Simulated time of the whole run [s] (shown next to the bar).
        stream: Where to draw (stderr).
        enabled: Draw at all.
        delay_s: Wall time before the first draw [s].
    """

    def __init__(self, label: str, total_s: float, stream: TextIO, *, enabled: bool,
                 delay_s: float = progress.DEFAULT_DELAY_S) -> None:
        super().__init__(total_s, desc=label, unit="s sim", enabled=enabled, delay_s=delay_s, stream=stream)

    def __call__(self, fraction: float) -> None:
        """Report the fraction done (0 to 1)."""
        self.set_fraction(fraction)


# -- helpers -------------------------------------------------------------------------------------


def _clean(value: Any) -> Any:
    """JSON-safe: numpy scalars to Python, NaN and infinities to ``None``."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return int(value)
    try:
        number = float(value)
    except (TypeError, ValueError):
        return str(value)
    return number if math.isfinite(number) else None


def _warn(message: str) -> None:
    print(f"warning: {message}", file=sys.stderr)


def _progress_enabled(args: argparse.Namespace) -> bool:
    return progress.progress_enabled(quiet=getattr(args, "quiet", False), force=getattr(args, "progress", False))


def _format_value(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return ", ".join(str(v) for v in value)
    if isinstance(value, dict):
        return ", ".join(f"{k}={_format_value(v)}" for k, v in value.items())
    return str(value)


def _run_overrides(args: argparse.Namespace) -> list[Override]:
    overrides = [parse_override(text) for text in args.set]
    if args.duration is not None:
        overrides.append(Override("duration_s", args.duration, "--duration"))
    if args.seed is not None:
        overrides.append(Override("seed", args.seed, "--seed"))
    if args.speedup is not None:
        overrides.append(Override("outputs.speedup", args.speedup, "--speedup"))
    if args.no_video:
        overrides.append(Override("outputs.video", False, "--no-video"))
    return overrides


def _scenario_header(scenario: Scenario) -> str:
    return (f"Resolved scenario written by morphwalk {__version__} from {scenario.source or '<scenario>'}.\n"
            "Every value is explicit (random commands and pushes are expanded): running this file again\n"
            "with `morphwalk run scenario.toml --out DIR` reproduces trajectory.csv exactly.")


def _summary(scenario: Scenario, result: SimulationResult, run_dir: Path,
             log: streaming.StreamingLog | None = None) -> dict[str, Any]:
    if log is None:
        summary = run_summary(scenario, result, run_dir)
    else:
        summary = run_summary(scenario, result, run_dir, metrics=result.metrics(logs=log.metrics))
        every = log.figures.every if log.figures is not None else None
        summary["streamed"] = {
            "trajectory_rows": log.rows,
            "log_rate_hz": scenario.log_rate_hz,
            "metrics_from": "every logged sample (accumulated chunk by chunk as the trajectory was written)",
            "figures_every": every,
            "figures_from": None if every is None else ("every logged sample" if every == 1 else
                                                        f"every {every}-th logged sample (decimated)"),
            "animation": "not made for a streamed run",
            "figures_footprints": (f"the last {streaming.FIGURE_MAX_FOOTPRINTS} of {len(result.footprints)}"
                                   if len(result.footprints) > streaming.FIGURE_MAX_FOOTPRINTS else "every one"),
        }
    summary["created"] = _dt.datetime.now().astimezone().isoformat(timespec="seconds")
    return summary


def _report(summary: dict[str, Any], stream: TextIO) -> None:
    """A few human lines about a finished run."""
    s = summary
    state = (f"FELL at {s['fall_time_s']:.2f} s ({s['fall_reason']})" if s["fell"] else "no fall")
    if s.get("interrupted"):
        state += ", interrupted"
    stream.write(f"{s['scenario']}: {s['distance_m']:.2f} m in {s['simulated_s']:.1f} s, {s['steps']} steps, "
                 f"{state}\n")
    details = []
    if s.get("step_period_s") is not None:
        details.append(f"step period {s['step_period_s']:.3f} s")
    if s.get("step_length_m") is not None:
        details.append(f"step length {s['step_length_m'] * 100:.1f} cm")
    if s.get("mean_speed_error") is not None:
        details.append(f"mean speed error {s['mean_speed_error'] * 1000:+.2f} mm/s")
    if s.get("lateral_error_rms_m") is not None:
        details.append(f"lateral error rms {s['lateral_error_rms_m'] * 1000:.2f} mm")
    if s.get("pushes"):
        details.append(f"{s['pushes']} pushes")
    if details:
        stream.write("  " + ", ".join(details) + "\n")
    if s.get("physics"):
        stream.write(_physics_line(s["physics"]) + "\n")
    stream.write(f"  wrote {s['run_dir']}/ ({', '.join(s['files'])})\n")


def _physics_line(p: dict[str, Any]) -> str:
    """The report line of a ``--physics`` run (``summary["physics"]``)."""
    state = f"FELL at {p['fall_time_s']:.2f} s ({p['fall_reason']})" if p["fell"] else "no fall"

    def mm(value: Any) -> str:
        return f"{value * 1e3:.1f}" if isinstance(value, (int, float)) else "n/a"

    rtf = p["real_time_factor"]
    rtf_text = f"{rtf:.1f}x" if isinstance(rtf, (int, float)) else "n/a"

    return (f"  physics ({p['robot']}): {p.get('simulated_s', 0.0):.1f} s, {p['steps']} steps, {state}; "
            f"ZMP RMS {mm(p['zmp_rms_m'])} mm ({mm(p['zmp_rms_excluding_impacts_m'])} mm outside impacts), "
            f"COM RMS {mm(p['com_rms_m'])} mm, {rtf_text} real time")


# -- run -----------------------------------------------------------------------------------------


class _Stage:
    """Runs optional output steps; a failure becomes a warning, Ctrl-C stops the remaining ones."""

    def __init__(self) -> None:
        self.interrupted = False
        self.skipped: dict[str, str] = {}

    def __call__(self, name: str, action: Callable[[], Any]) -> Any:
        if self.interrupted:
            self.skipped[name] = "interrupted"
            return None
        try:
            return action()
        except KeyboardInterrupt:
            self.interrupted = True
            self.skipped[name] = "interrupted"
        except (MorphwalkError, ImportError, OSError, RuntimeError, ValueError) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            self.skipped[name] = reason
            _warn(f"{name} skipped: {reason}")
        return None


#: Whether this process is the command's own (:func:`console_main`: the ``morphwalk`` script, ``python -m
#: morphwalk``), not a program or a test calling :func:`main`: only then may the command change
#: process-wide settings (the garbage collector, how numba starts).
_OWN_PROCESS = False


def _settle_gc() -> None:
    """Keep the objects alive now (the modules just imported: numba's registries, matplotlib) out of
    the garbage collector's passes (``gc.freeze``): in a process that has loaded numba those passes
    took about a tenth of the warm start of ``morphwalk run``, scanning objects that live as long as
    the process anyway. Only in the command's own process (:data:`_OWN_PROCESS`)."""
    if _OWN_PROCESS:
        gc.freeze()


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def _run_streamed(scenario: Scenario, simulator: Any, staging: Path, bar: ProgressBar
                  ) -> tuple[streaming.StreamingLog, SimulationResult]:
    """Run with the trajectory streamed into ``staging`` (``trajectory.csv``, and ``trajectory.parquet``
    with the ``[data]`` extra): the summary figures accumulated as it is written, every n-th sample kept
    for the figures. Returns the closed log and the result (events, footprints, fall; no logs)."""
    from morphwalk.results import LogMetrics

    samples = budget.logged_samples(scenario.duration_s, scenario.parameters.simulation.dt_s, scenario.log_decimation)
    formats = ("csv", "parquet") if importlib.util.find_spec("pyarrow") is not None else ("csv",)
    log = streaming.StreamingLog(staging, formats=formats, figure_every=streaming.figure_decimation(samples),
                                 metrics=LogMetrics(scenario.parameters))
    result: SimulationResult | None = None
    try:
        with log:
            result = simulator.run(scenario.duration_s, progress=bar, log=False, sink=log)
    except KeyboardInterrupt:          # Ctrl-C while the last rows were written: they are, the run is kept
        if result is None:
            raise
        result.interrupted = True
    return log, result


def _cmd_run(args: argparse.Namespace) -> int:
    """``morphwalk run``; SIGTERM is handled like Ctrl-C (the completed part of the run is kept)."""
    if threading.current_thread() is not threading.main_thread():
        return _run(args)
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        return _run(args)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario, _run_overrides(args))
    final = Path(args.out) if args.out else default_run_dir(scenario.name, DEFAULT_ROOT)
    run_dir = RunDirectory(final, overwrite=args.overwrite)
    simulator = scenario.simulator()
    compare = scenario.outputs.compare_unpushed and bool(scenario.pushes)
    show_progress = _progress_enabled(args)
    outputs = scenario.outputs
    if args.body or args.physics:                 # fail before anything is written
        require_extra("mujoco", "mujoco")
    robot: Any = None
    if args.robot is not None:
        if not (args.body or args.physics):
            raise ScenarioError("--robot", args.robot, "needs --physics or --body")
        from morphwalk.robots import load_robot

        robot = load_robot(args.robot)
    streamed = budget.should_stream(scenario.duration_s, forced=args.stream, choice=scenario.outputs.stream)
    if streamed and (args.body or args.physics):
        raise ScenarioError("--body" if args.body else "--physics", True,
                            "needs the whole trajectory in memory; not with a streamed run (--stream, or "
                            f"duration_s over {budget.STREAM_ABOVE_S:g} s)")
    dt = scenario.parameters.simulation.dt_s
    what = f"run '{scenario.name}'"
    if streamed:
        estimate = budget.streamed_run_estimate(scenario.duration_s, dt, scenario.log_decimation, what=what)
    else:
        estimate = budget.run_estimate(scenario.duration_s, dt, scenario.log_decimation, saving=True, what=what)
        estimate = dataclasses.replace(estimate, lower_with=f"{estimate.lower_with}, or --stream (the trajectory "
                                                            "written to disk as the run goes)")
        if compare:                               # the unpushed run is held beside the pushed one
            estimate = dataclasses.replace(estimate, memory_bytes=2 * estimate.memory_bytes)
    estimate.check()                              # before anything is allocated or written
    if estimate.big:
        progress.print_job_size(f"{estimate.describe()}; log {scenario.log_rate_hz:g} Hz"
                                f"{', streamed to disk' if streamed else ''}", enabled=not args.quiet)

    with run_dir as staging:
        atomic_write_text(staging / "scenario.toml", scenario.to_toml(_scenario_header(scenario)))
        bar = ProgressBar(scenario.name, scenario.duration_s, sys.stderr, enabled=show_progress)
        log: streaming.StreamingLog | None = None
        try:
            if streamed:
                log, result = _run_streamed(scenario, simulator, staging, bar)
            else:
                result = simulator.run(scenario.duration_s, progress=bar)
        finally:
            bar.close()
        interrupted = result.interrupted
        rows = log.rows if log is not None else result.n
        last_time_s = log.last_time_s if log is not None else (float(result.time_s[-1]) if result.n else None)
        if interrupted and rows >= 1 and last_time_s is not None:   # the resolved scenario reproduces the
            # completed part: the last sample is logged at the start of its step
            steps = round(last_time_s / dt) + 1
            pinned = dataclasses.replace(outputs, log_rate_hz=scenario.log_rate_hz)   # the rate of the long run
            done = dataclasses.replace(scenario, duration_s=steps * dt, outputs=pinned)
            header = (f"{_scenario_header(scenario)}\nThe run was interrupted: duration_s is the completed part "
                      f"of the requested {scenario.duration_s:g} s.")
            atomic_write_text(staging / "scenario.toml", done.to_toml(header))
        stage = _Stage()          # after Ctrl-C in the simulation: figures yes, unpushed run and video no
        if log is not None:       # the trajectory files are written: the events and footprints remain
            result.save_events(staging)
        else:
            result.save(staging)
            if importlib.util.find_spec("pyarrow") is not None:     # pyarrow alone: no pandas import
                stage("parquet", lambda: streaming.write_trajectory(result, staging / "trajectory.parquet"))

        unpushed: SimulationResult | None = None
        if compare and log is not None:
            stage.skipped["unpushed comparison run"] = "streamed run (it would hold a second run in memory)"
        elif compare and interrupted:
            stage.skipped["unpushed comparison run"] = "interrupted"
        elif compare:
            def run_unpushed() -> SimulationResult | None:
                ubar = ProgressBar(f"{scenario.name} (unpushed)", scenario.duration_s, sys.stderr,
                                   enabled=show_progress)
                try:
                    res = scenario.simulator(with_pushes=False).run(scenario.duration_s, progress=ubar)
                finally:
                    ubar.close()
                if res.interrupted:
                    raise KeyboardInterrupt
                res.save(staging / "unpushed")
                return res
            unpushed = stage("unpushed comparison run", run_unpushed)

        if outputs.figures:
            def figures() -> None:
                from morphwalk import plotting

                plotting.load_matplotlib()
                _settle_gc()

                if log is not None:              # the samples kept for the figures (every n-th)
                    if log.figures is not None and log.figures.seen > 1:
                        shown = streaming.reduced_result(scenario.parameters, log.figures.result(), template=result,
                                                         max_footprints=streaming.FIGURE_MAX_FOOTPRINTS)
                        plotting.save_figures(shown, staging)
                else:
                    plotting.save_figures(result, staging, unpushed=unpushed)
            stage("figures", figures)
        if outputs.video and log is not None:
            stage.skipped["animation"] = "streamed run (no animation; `morphwalk plot --video` can render one)"
        elif outputs.video and interrupted:
            stage.skipped["animation"] = "interrupted"
        elif outputs.video and result.n > 1:
            def video() -> None:
                from morphwalk import plotting

                if show_progress:
                    sys.stderr.write("rendering the animation ...\n")
                plotting.render_animation(result, staging / "animation.mp4", speedup=outputs.speedup,
                                          fps=outputs.fps, max_frames=outputs.max_frames)
            stage("animation", video)

        if args.body and not interrupted:
            def body_video() -> None:
                from morphwalk.body import render_body_video

                if show_progress:
                    sys.stderr.write(f"rendering the {robot.name if robot else 'humanoid'} (kinematic mode) ...\n")
                if robot is not None:
                    from morphwalk.robots.render import render_robot_video

                    render_robot_video(robot, result, staging / "body.mp4", speedup=outputs.speedup)
                else:
                    render_body_video(result, staging / "body.mp4", speedup=outputs.speedup)
            stage("body video", body_video)
        physics: Any = None
        if args.physics and not interrupted:
            def run_in_physics() -> Any:
                from morphwalk.body import plot_physics, render_body_video, run_physics

                pbar = ProgressBar(f"{scenario.name} (MuJoCo)", scenario.duration_s, sys.stderr,
                                   enabled=show_progress)
                try:
                    if robot is not None:
                        from morphwalk.robots.physics import run_robot_physics

                        res = run_robot_physics(robot, scenario.parameters, scenario.commands,
                                                path=scenario.build_path(), pushes=scenario.pushes,
                                                duration_s=scenario.duration_s,
                                                initial_pose=scenario.resolved_initial_pose(), progress=pbar)
                    else:
                        res = run_physics(scenario.parameters, scenario.commands, path=scenario.build_path(),
                                          pushes=scenario.pushes, duration_s=scenario.duration_s,
                                          initial_pose=scenario.resolved_initial_pose(), progress=pbar)
                finally:
                    pbar.close()
                folder = res.save(staging / "physics")
                plot_physics(res, folder / "physics.png", point_mass_run=result)
                if outputs.video:
                    if robot is not None:
                        from morphwalk.robots.render import render_robot_video

                        render_robot_video(robot, res, folder / "physics.mp4", speedup=outputs.speedup)
                    else:
                        render_body_video(res, folder / "physics.mp4", speedup=outputs.speedup)
                return res
            physics = stage("physics", run_in_physics)

        interrupted = interrupted or stage.interrupted
        summary = _summary(scenario, result, final, log)
        if physics is not None:
            summary["physics"] = {k: v for k, v in physics.summary().items() if k not in ("settings", "pushes")}
        summary["interrupted"] = interrupted
        if unpushed is not None:
            summary["unpushed"] = {k: v for k, v in unpushed.metrics().items()
                                   if k in ("fell", "fall_time_s", "distance_m", "steps", "step_period_s")}
        if stage.skipped:
            summary["skipped"] = stage.skipped
        fell = result.fell or (physics is not None and physics.fell)
        code = EXIT_INTERRUPTED if interrupted else (EXIT_FELL if fell else EXIT_OK)
        summary["exit_code"] = code
        files = sorted(p.relative_to(staging).as_posix() for p in staging.rglob("*") if p.is_file())
        summary["files"] = sorted([*files, "summary.json"])
        summary = _clean(summary)
        atomic_write_text(staging / "summary.json", json.dumps(summary, indent=2, ensure_ascii=False) + "\n")
        run_dir.commit()

    if args.json:
        sys.stdout.write(json.dumps(summary, indent=2, ensure_ascii=False) + "\n")
    elif not args.quiet:
        _report(summary, sys.stdout)
    if interrupted:
        done_s = (log.last_time_s or 0.0) if log is not None else result.duration_s
        print(f"interrupted at t = {done_s:.2f} s: kept the completed part in {final}", file=sys.stderr)
    elif result.fell:
        print(f"the robot fell at t = {result.fall_time_s:.2f} s: {result.fall_reason}", file=sys.stderr)
    elif physics is not None and physics.fell:
        print(f"the {physics.robot} fell in physics at t = {physics.fall_time_s:.2f} s: {physics.fall_reason}",
              file=sys.stderr)
    return code


# -- list, show, plot, validate --------------------------------------------------------------------


def _cmd_list(args: argparse.Namespace) -> int:
    rows = describe_builtins()
    if args.json:
        sys.stdout.write(json.dumps(rows, indent=2, ensure_ascii=False) + "\n")
        return EXIT_OK
    width = max(len(r["name"]) for r in rows)
    for r in rows:
        sys.stdout.write(f"{r['name']:<{width}}  {r['duration_s']:>5g} s  {r['description']}\n")
    return EXIT_OK


def _read_summary(run_dir: Path) -> dict[str, Any]:
    path = run_dir if run_dir.name == "summary.json" else run_dir / "summary.json"
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as exc:
        raise MorphwalkError(f"{run_dir}: not a morphwalk run directory (no summary.json)") from exc
    except (OSError, ValueError) as exc:
        raise MorphwalkError(f"{path}: cannot read the summary ({exc})") from exc


def _cmd_show(args: argparse.Namespace) -> int:
    summary = _read_summary(Path(args.run_dir))
    if args.json:
        sys.stdout.write(json.dumps(summary, indent=2, ensure_ascii=False) + "\n")
        return EXIT_OK
    keys = [k for k in SUMMARY_ORDER if k in summary] + [k for k in summary if k not in SUMMARY_ORDER]
    width = max(len(k) for k in keys)
    for key in keys:
        sys.stdout.write(f"{key:<{width}}  {_format_value(summary[key])}\n")
    return EXIT_OK


def _cmd_plot(args: argparse.Namespace) -> int:
    run_dir = Path(args.run_dir)
    if not run_dir.is_dir():
        raise MorphwalkError(f"{run_dir}: no such run directory")
    result = SimulationResult.load(run_dir)
    unpushed = SimulationResult.load(run_dir / "unpushed") if (run_dir / "unpushed" / "events.json").is_file() \
        else None
    if (run_dir / "scenario.toml").is_file():
        try:
            path = load_scenario(run_dir / "scenario.toml").build_path()
        except MorphwalkError as exc:
            _warn(f"the reference path is not drawn: {exc}")
            path = None
        if path is not None:
            result.path_points = path.sample()
    out = Path(args.out) if args.out else run_dir
    from morphwalk import plotting

    written = list(plotting.save_figures(result, out, unpushed=unpushed))
    if args.video:
        written.append(plotting.render_animation(result, out / "animation.mp4", speedup=args.speedup,
                                                 fps=args.fps))
    if not args.quiet:
        for p in written:
            sys.stdout.write(f"{p}\n")
    return EXIT_OK


def _cmd_validate(args: argparse.Namespace) -> int:
    code = EXIT_OK
    for file in args.files:
        try:
            scenario = load_scenario(file)
            scenario.simulator()          # what the run would build, without running it
        except MorphwalkError as exc:
            print(f"error: {exc}", file=sys.stderr)
            code = EXIT_BAD_INPUT
            continue
        if args.resolved:
            sys.stdout.write(scenario.to_toml())
        else:
            path = scenario.path_spec["type"] if scenario.path_spec else "none"
            sys.stdout.write(f"ok: {scenario.source}: {scenario.name}, {scenario.duration_s:g} s, "
                             f"{len(scenario.commands)} command entries, path {path}, "
                             f"{len(scenario.pushes)} pushes\n")
    return code


# -- parser --------------------------------------------------------------------------------------


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def _cmd_live(args: argparse.Namespace) -> int:
    """Serve the live browser view (needs the ``[web]`` extra)."""
    from morphwalk.web import serve

    serve(args.scenario, host=args.host, port=args.port, record_dir=args.record, time_scale=args.time_scale,
          figures=not args.no_figures, open_browser=args.open, quiet=args.quiet, token=args.token,
          allowed_hosts=tuple(args.allow_host))
    return EXIT_OK      # a recording that could not be written raises RecordingLostError: exit 2


def _cmd_sweep(args: argparse.Namespace) -> int:
    """``morphwalk sweep``: a grid or random sweep into a tidy table (resumable; Dask with --scheduler)."""
    from morphwalk.batch.sweep import run_sweep

    out = args.out or str(Path(DEFAULT_ROOT) / f"{Path(args.sweep).stem}-sweep.csv")
    try:
        result = run_sweep(args.sweep, out, scheduler=args.scheduler, workers=args.workers,
                           progress=_progress_enabled(args), show_size=not args.quiet)
    except KeyboardInterrupt:
        print(f"interrupted: the finished rows are kept in {Path(out).with_suffix('.csv')}: run the same command "
              "again to continue", file=sys.stderr)
        return EXIT_INTERRUPTED
    if not args.quiet:
        print(result)
    return EXIT_OK


def _cmd_pushmap(args: argparse.Namespace) -> int:
    """``morphwalk pushmap``: the push-recovery map (options as ``python -m morphwalk.batch pushmap``)."""
    from morphwalk.batch.pushmap import main as pushmap_main

    rest = list(args.options)
    if "--figure" not in rest and "-h" not in rest and "--help" not in rest:
        given = [rest[i + 1] for i, a in enumerate(rest[:-1]) if a == "--data"]   # resume into a given folder
        folder = Path(given[-1]) if given else default_run_dir("pushmap", DEFAULT_ROOT)
        rest += ["--figure", str(folder / "pushmap.png")]
        if not given:
            rest += ["--data", str(folder)]
    return pushmap_main(rest)


def _cmd_compare(args: argparse.Namespace) -> int:
    """``morphwalk compare``: each scenario with morphwalk and with placo's planned footsteps (extra [compare])."""
    from morphwalk.compare.figures import comparison_figures
    from morphwalk.compare.runner import compare_scenario, comparison_table, load_comparison_scenario

    require_extra("placo", "compare")
    scenarios = [load_comparison_scenario(name) for name in args.scenarios]   # all inputs checked first
    out = Path(args.out) if args.out else default_run_dir("compare", DEFAULT_ROOT)
    out.mkdir(parents=True, exist_ok=True)
    comparisons, written = [], []
    for scenario in scenarios:
        comparison = compare_scenario(scenario, duration_s=args.duration, step_adjustment=args.step_adjustment)
        comparisons.append(comparison)
        if not args.no_figures:
            written += comparison_figures(comparison, out)
    reports = [c.to_json() for c in comparisons]
    atomic_write_text(out / "comparison.json", json.dumps(reports if len(reports) > 1 else reports[0], indent=1))
    atomic_write_text(out / "comparison.md", comparison_table(comparisons))
    written += [out / "comparison.json", out / "comparison.md"]
    if args.json:
        print(json.dumps(reports if len(reports) > 1 else reports[0], indent=1))
    else:
        print(comparison_table(comparisons), end="")
        print(f"wrote {len(written)} files to {out}")
    return EXIT_OK


# -- robots ----------------------------------------------------------------------------------------


def _cmd_robots(args: argparse.Namespace) -> int:
    """``morphwalk robots``: the built-in robot files."""
    from morphwalk.robots import builtin_robot_names, load_robot_file

    rows = []
    for name in builtin_robot_names():
        robot = load_robot_file(name)
        try:
            where = "built in" if robot.is_own_humanoid else str(robot.resolve_mjcf())
        except MorphwalkError as exc:
            where = f"not available: {str(exc).split(': ', 2)[-1]}"
        rows.append({"name": name, "description": robot.description, "mjcf": robot.mjcf, "model": where})
    if args.json:
        sys.stdout.write(json.dumps(rows, indent=2, ensure_ascii=False) + "\n")
        return EXIT_OK
    width = max(len(r["name"]) for r in rows)
    for r in rows:
        sys.stdout.write(f"{r['name']:<{width}}  {r['description']}\n{'':<{width}}  model: {r['model']}\n")
    return EXIT_OK


def _cmd_robot_show(args: argparse.Namespace) -> int:
    """``morphwalk robot show NAME|FILE``: what is derived from the model."""
    from morphwalk.robots import load_robot

    info = load_robot(args.robot).describe()
    if args.json:
        sys.stdout.write(json.dumps(_clean(info), indent=2, ensure_ascii=False) + "\n")
        return EXIT_OK
    out = sys.stdout
    out.write(f"{info['name']}: {info['description']}\n  model  {info['mjcf']}\n")
    out.write(f"  base {info['base']}, torso {info['torso']}\n")
    out.write(f"  mass {info['mass_kg']:.3f} kg; stance: COM height {info['com_height_m']:.4f} m, knee bend "
              f"{info['knee_bend_rad']:.3f} rad, hip height {info['hip_height_m']:.4f} m "
              f"(IK residuals: COM {info['stance_ik_com_residual_m']:.1e} m, soles "
              f"{info['stance_ik_sole_residual_m']:.1e} m)\n")
    out.write(f"  soles {info['sole_length_m'] * 1e3:.1f} x {info['sole_width_m'] * 1e3:.1f} mm, foot distance "
              f"{info['foot_distance_m'] * 1e3:.1f} mm, leg length {info['leg_length_m'] * 1e3:.1f} mm, reach "
              f"{info['reach_m'] * 1e3:.1f} mm\n")
    out.write("  leg joints (range [rad], torque limit [N m], kp [N m/rad], kv, damping, armature, friction loss, "
              "stance [rad]):\n")
    for j in info["leg_joints"]:
        rng = "unlimited" if j["range_rad"] is None else f"[{j['range_rad'][0]:+.2f}, {j['range_rad'][1]:+.2f}]"
        out.write(f"    {j['name']:<20} {rng:<16} {j['torque_limit_n_m']:>6.2f} {j['kp_n_m_rad']:>7.2f} "
                  f"{j['kv_n_m_s_rad']:>5.2f} {j['damping_n_m_s_rad']:>6.3f} {j['armature_kg_m2']:>6.3f} "
                  f"{j['frictionloss_n_m']:>5.2f} {j['stance_rad']:+.3f}\n")
    out.write("  controller parameters derived:\n")
    for key, value in info["controller"].items():
        out.write(f"    {key} = {value:g}\n")
    for title, key in (("stabiliser gains", "stabilizer"), ("torso feedback gains", "torso_feedback")):
        gains = info.get(key) or {}
        out.write(f"  {title} set by the robot file: "
                  + (", ".join(f"{k} = {v:g}" for k, v in gains.items()) if gains else "none (the defaults)") + "\n")
    chosen = info.get("controller_file") or {}
    if chosen:                        # the file's [controller] table (also in the list above, over the derived)
        out.write("  controller parameters set by the robot file: "
                  + ", ".join(f"{k} = {v:g}" for k, v in chosen.items()) + "\n")
    if info.get("contact_force_fraction") is not None:
        out.write(f"  a foot counts as loaded from {info['contact_force_fraction']:g} of the weight (leg odometry)\n")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``morphwalk`` with its subcommands."""
    parser = argparse.ArgumentParser(
        prog="morphwalk",
        description="Simulate a point-mass biped walking with the dynamics-morphing controller.",
        epilog="exit codes: 0 ok, 1 the robot fell, 2 bad input, 130 interrupted")
    parser.add_argument("--version", action="version", version=f"morphwalk {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    run = sub.add_parser("run", help="run a scenario and write a run directory",
                         description="Run a scenario (a built-in name, a TOML file or a run directory) and "
                                     "write runs/<scenario>-<YYYYmmdd-HHMMSS>/ (or --out).")
    run.add_argument("scenario", metavar="SCENARIO", help="built-in name (see `morphwalk list`) or TOML file")
    run.add_argument("--out", metavar="DIR", help="run directory to write (default: runs/<scenario>-<time>/)")
    run.add_argument("--overwrite", action="store_true", help="replace --out if it exists")
    run.add_argument("--duration", type=_positive_float, metavar="S", help="simulated time [s]")
    run.add_argument("--seed", type=_seed, metavar="N", help="seed of random commands and pushes")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scenario value, e.g. controller.q_w=1.2 or duration_s=20 (TOML literal)")
    run.add_argument("--no-video", action="store_true", help="do not render the animation")
    run.add_argument("--stream", action="store_true",
                     help="write the trajectory to disk as the run goes instead of holding it in memory (the "
                          f"default for runs over {budget.STREAM_ABOVE_S:g} s simulated; figures from decimated "
                          "samples, no animation)")
    run.add_argument("--speedup", type=_positive_float, metavar="X", help="simulated seconds per video second")
    run.add_argument("--body", action="store_true",
                     help="also render the humanoid playing the run through the IK (body.mp4; extra [mujoco])")
    run.add_argument("--physics", action="store_true",
                     help="also walk the humanoid in MuJoCo physics (physics/; extra [mujoco])")
    run.add_argument("--robot", metavar="NAME|FILE",
                     help="walk this robot in --physics / --body: a built-in (see `morphwalk robots`) or a robot "
                          "TOML (extra [robots]); default: the humanoid of docs/physics.md")
    run.add_argument("--quiet", action="store_true", help="no progress bar and no report")
    run.add_argument("--progress", action="store_true", help="show the progress bar even if stderr is not a TTY")
    run.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    run.set_defaults(func=_cmd_run)

    lst = sub.add_parser("list", help="list the built-in scenarios")
    lst.add_argument("--json", action="store_true", help="as JSON")
    lst.set_defaults(func=_cmd_list)

    show = sub.add_parser("show", help="print the summary of a run")
    show.add_argument("run_dir", metavar="RUN_DIR")
    show.add_argument("--json", action="store_true", help="as JSON")
    show.set_defaults(func=_cmd_show)

    plot = sub.add_parser("plot", help="re-draw the figures of a run from its saved data")
    plot.add_argument("run_dir", metavar="RUN_DIR")
    plot.add_argument("--out", metavar="DIR", help="where to write the figures (default: RUN_DIR)")
    plot.add_argument("--video", action="store_true", help="also render the animation")
    plot.add_argument("--speedup", type=_positive_float, default=1.0, metavar="X")
    plot.add_argument("--fps", type=int, default=25)
    plot.add_argument("--quiet", action="store_true", help="do not list the files written")
    plot.set_defaults(func=_cmd_plot)

    val = sub.add_parser("validate", help="check scenario files without running them")
    val.add_argument("files", nargs="+", metavar="FILE", help="scenario file or built-in name")
    val.add_argument("--resolved", action="store_true", help="print the resolved scenario (TOML)")
    val.set_defaults(func=_cmd_validate)

    live = sub.add_parser("live", help="steer the robot from a browser in real time (extra [web])",
                          description="Serve a page that shows the walking robot and takes keyboard, gamepad "
                                      "and button commands over a WebSocket.")
    live.add_argument("scenario", metavar="SCENARIO", nargs="?", default=None,
                      help="built-in name, TOML file or run directory for parameters, path and pushes")
    live.add_argument("--host", default="127.0.0.1",
                      help="address to bind (default 127.0.0.1: this machine only; any other address lets anyone "
                      "on the network who has the URL token steer the robot)")
    live.add_argument("--token", default=None,
                      help="secret the page URL must carry as ?token= (default: none on 127.0.0.1, random otherwise)")
    live.add_argument("--allow-host", metavar="NAME", action="append", default=[],
                      help="another name clients use to reach this server (Host header), e.g. robot.lan; repeatable")
    live.add_argument("--port", type=int, default=8765)
    live.add_argument("--record", metavar="DIR", help="write the session as a run directory when it ends")
    live.add_argument("--time-scale", type=_positive_float, default=1.0, metavar="X",
                      help="simulated seconds per wall second")
    live.add_argument("--no-figures", action="store_true", help="do not draw figures into the recording")
    live.add_argument("--open", action="store_true", help="open the page in the default browser")
    live.add_argument("--quiet", action="store_true")
    live.set_defaults(func=_cmd_live)

    sweep = sub.add_parser("sweep", help="run many robots over a grid or random sweep into a table",
                           description="Run a sweep TOML (grid or random over parameters, commands and pushes) "
                                       "with the batch engine; finished rows are kept, so an interrupted sweep "
                                       "continues where it stopped.")
    sweep.add_argument("sweep", metavar="SWEEP.toml")
    sweep.add_argument("--out", metavar="TABLE", help="the table (.csv; Parquet beside it with pyarrow)")
    sweep.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler, e.g. tcp://host:8786 (extra [dask])")
    sweep.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar, no size and no summary line")
    sweep.add_argument("--progress", action="store_true", help="show the progress bar even if stderr is not a TTY")
    sweep.set_defaults(func=_cmd_sweep)

    robots = sub.add_parser("robots", help="list the built-in robot files (--robot NAME)")
    robots.add_argument("--json", action="store_true", help="as JSON")
    robots.set_defaults(func=_cmd_robots)
    robot = sub.add_parser("robot", help="inspect a robot file: `robot show NAME|FILE`")
    robot_sub = robot.add_subparsers(dest="robot_command", metavar="ACTION", required=True)
    robot_show = robot_sub.add_parser("show", help="print what is derived from the robot's model")
    robot_show.add_argument("robot", metavar="NAME|FILE", help="built-in robot (see `morphwalk robots`) or robot TOML")
    robot_show.add_argument("--json", action="store_true", help="as JSON")
    robot_show.set_defaults(func=_cmd_robot_show)

    pushmap = sub.add_parser("pushmap", add_help=False, help="push-recovery map: survival over direction × Δv × phase",
                             description="Push-recovery map; `morphwalk pushmap --help` lists its options.")
    pushmap.add_argument("options", nargs=argparse.REMAINDER)
    pushmap.set_defaults(func=_cmd_pushmap)

    compare = sub.add_parser("compare", help="a scenario with morphwalk and with placo's planned footsteps "
                                             "(extra [compare])",
                             description="Run each scenario with morphwalk and with placo's walk pattern generator "
                                         "on the same point mass; write figures, comparison.md and "
                                         "comparison.json. A fall is a result here: the exit code stays 0.")
    compare.add_argument("scenarios", nargs="+", metavar="SCENARIO",
                         help="built-in name, TOML file, run directory, or speed-step / curvature-step")
    compare.add_argument("--out", metavar="DIR", help="where to write (default: runs/compare-<time>/)")
    compare.add_argument("--duration", type=_positive_float, metavar="S", help="simulated time [s]")
    compare.add_argument("--no-figures", action="store_true", help="only the table and the JSON")
    compare.add_argument("--step-adjustment", action="store_true",
                         help="also run placo with its step adjustment (update_supports) as 'placo-adjust'")
    compare.add_argument("--json", action="store_true", help="print the figures of merit as JSON on stdout")
    compare.set_defaults(func=_cmd_compare)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``morphwalk``.

    Args:
        argv: Arguments without the program name (default: ``sys.argv[1:]``).

    Returns:
        The exit code (0 ok, 1 fell, 2 bad input, 130 interrupted).
    """
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if argv[:1] == ["pushmap"]:           # its options go to the push-map tool untouched
            args = argparse.Namespace(command="pushmap", func=_cmd_pushmap, options=argv[1:])
        else:
            args = parser.parse_args(argv)
    except SystemExit as exc:     # --help, --version, or a usage error (argparse exits with 2)
        return exc.code if isinstance(exc.code, int) else (EXIT_OK if exc.code is None else EXIT_BAD_INPUT)
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    if args.command == "run" and _OWN_PROCESS:   # the command's process: numba starts without SciPy (0.2 s)
        from morphwalk.engine.jit import start_numba

        start_numba(with_scipy=False)
        _settle_gc()
    try:
        return int(args.func(args))
    except MorphwalkError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted: nothing was written", file=sys.stderr)
        return EXIT_INTERRUPTED


def console_main() -> int:
    """The ``morphwalk`` script and ``python -m morphwalk``: :func:`main` in a process of its own, which
    it may tune (:data:`_OWN_PROCESS`: numba started without SciPy, the garbage collector settled)."""
    global _OWN_PROCESS
    _OWN_PROCESS = True
    return main()

"""The push map: survival over direction × Δv × phase, and the LIPM capturability comparison line."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import morphwalk as mw
from morphwalk.batch.pushmap import PushMapResult, one_step_capture_bound, push_map


@functools.cache
def small_map():
    """Standing, 4 directions, Δv 0.1 and 1.5 m/s: 8 robots pushed 1.5 s after the start."""
    return push_map(gaits=("standing",), directions=4, delta_v_m_s=[0.1, 1.5], phases=1, settle_s=1.5, after_s=2.0,
                    workers=1)


def test_small_pushes_are_survived_and_huge_ones_are_not():
    res = small_map()
    assert res.survived["standing"].shape == (4, 2, 1)
    assert res.survived["standing"][:, 0, 0].all()
    assert not res.survived["standing"][:, 1, 0].any()
    assert np.allclose(res.largest_survivable("standing")[:, 0], 0.1)
    assert res.summary()["standing"]["every_direction_m_s"] == pytest.approx(0.1)


def test_capture_bounds_follow_the_formula():
    """Δv₀ = ω d₀, Δv₁ = ω (d₀ + r₁ e^(−ω r₁/v_foot)): forward d₀ = L/2, r₁ = 0.16; left d₀ = (l+W)/2, r₁ = 0.14."""
    omega = mw.ControllerParameters().zeta
    b0, b1 = one_step_capture_bound(np.array([0.0, math.pi / 2]))
    assert b0 == pytest.approx([omega * 0.05, omega * 0.086])
    assert b1 == pytest.approx([omega * (0.05 + 0.16 * math.exp(-omega * 0.16)),
                                omega * (0.086 + 0.14 * math.exp(-omega * 0.14))])
    assert np.all(b1 > b0)
    x = omega * 0.1                                   # a 0.1 s push: both bounds scale by x eˣ/(eˣ − 1)
    b0_t, b1_t = one_step_capture_bound(np.array([0.0, math.pi / 2]), push_duration_s=0.1)
    assert b0_t == pytest.approx(b0 * x * math.exp(x) / math.expm1(x))
    assert b1_t == pytest.approx(b1 * x * math.exp(x) / math.expm1(x))


def test_save_writes_data_and_a_figure(tmp_path):
    written = small_map().save(tmp_path)
    assert [p.name for p in written] == ["pushmap.npz", "pushmap.json", "pushmap.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pushmap.json", "pushmap.npz", "pushmap.png"]  # no temp
    data = np.load(tmp_path / "pushmap.npz")
    assert data["survived_standing"].shape == (4, 2, 1)
    assert (tmp_path / "pushmap.png").stat().st_size > 10_000
    back = PushMapResult.load(tmp_path)
    assert np.array_equal(back.survived["standing"], small_map().survived["standing"])


def test_bad_grids_are_refused():
    with pytest.raises(mw.ParameterError, match="delta_v_m_s must be positive and increasing"):
        push_map(gaits=("standing",), delta_v_m_s=[0.2, 0.1])
    with pytest.raises(mw.ParameterError, match="gait = 'running' is not known"):
        push_map(gaits=("running",))


def _synthetic(survived: np.ndarray) -> PushMapResult:
    dirs = np.array([0.0, math.pi / 2])
    b0, b1 = one_step_capture_bound(dirs)
    return PushMapResult(("walking",), dirs, np.array([0.1, 0.2, 0.3]), np.array([0.0, 0.5]), {"walking": survived},
                         0.15, 0.0, 0.1, b0, b1)


def test_phase_mean_and_survived_fraction():
    """Largest survivable Δv counts only unbroken survival from the smallest Δv; the fraction is of the grid."""
    ok = np.zeros((2, 3, 2), dtype=bool)
    ok[0, :, 0] = True                 # forward, phase 0: every Δv
    ok[0, 0, 1] = ok[0, 2, 1] = True   # forward, phase ½: 0.1, then a fall at 0.2 (0.3 does not count)
    ok[1, :2, 0] = True                # left, phase 0: up to 0.2; phase ½: nothing
    res = _synthetic(ok)
    assert res.largest_survivable("walking").tolist() == [[0.3, 0.1], [0.2, 0.0]]
    assert res.worst_phase("walking").tolist() == [0.1, 0.0]
    assert res.phase_mean("walking") == pytest.approx([0.2, 0.1])
    assert res.survived_fraction("walking") == pytest.approx(7 / 12)
    summary = res.summary()["walking"]
    assert summary["survived_fraction"] == 0.5833 and summary["phase_mean_m_s"] == {"0": 0.2, "90": 0.1}


def test_reflex_comparison_figure(tmp_path):
    from morphwalk.batch.pushmap import reflex_comparison_figure

    ok = np.ones((2, 3, 2), dtype=bool)
    path = reflex_comparison_figure(_synthetic(~ok), _synthetic(ok), tmp_path / "cmp.png")
    assert path.stat().st_size > 10_000


def test_the_reflex_enlarges_the_walking_map():
    """Walking 0.15 m/s, pushed at a touch-down (phase 0) and half a step later, backward / right / forward /
    left by Δv 0.25 and 0.4 m/s: the paper's rule falls from the backward 0.4 and the rightward 0.25 at
    phase 0 (docs/pushmap.md); the stepping reflex survives every cell."""
    kwargs = {"gaits": ("walking",), "directions": 4, "phases": 2, "delta_v_m_s": [0.25, 0.4], "workers": 1}
    paper, reflex = (push_map(reflex=flag, **kwargs).survived["walking"] for flag in (False, True))
    back, right = 0, 1                                       # directions −180°, −90°
    assert not paper[back, 1, 0] and not paper[right, 0, 0]
    assert paper.sum() == paper.size - 2
    assert reflex.all()


# -- chunks: bounded memory, interruption and resumption ------------------------------------------

#: Standing and stepping in place, 3 directions, Δv 0.1 and 1.2 m/s, 2 phases: 3×2×1 + 3×2×2 = 18 robots.
CHUNKED = {"gaits": ("standing", "stepping"), "directions": 3, "delta_v_m_s": [0.1, 1.2], "phases": 2,
           "settle_s": 0.6, "after_s": 0.8, "workers": 1}


@functools.cache
def chunked_reference() -> PushMapResult:
    return push_map(**CHUNKED)                               # one chunk (2048 ≥ 18 robots), nothing on disk


def test_chunked_map_equals_the_one_chunk_map():
    """Chunks of 5 robots (4 chunks) give the same map as one chunk: robots are independent."""
    ref = chunked_reference()
    res = push_map(chunk_size=5, **CHUNKED)
    assert res.meta["chunks"] == 4 and ref.meta["chunks"] == 1
    assert res.meta["robots"] == ref.meta["robots"] == 18
    for g in CHUNKED["gaits"]:
        assert np.array_equal(res.survived[g], ref.survived[g])
    assert res.meta["robot_steps"] == ref.meta["robot_steps"]
    assert ref.survived["standing"][:, 0, 0].all() and not ref.survived["standing"][:, 1, 0].any()


def test_an_interrupted_map_resumes_to_the_uninterrupted_result(tmp_path):
    """Ctrl-C (a KeyboardInterrupt from the chunk callback) after chunk 2 keeps chunks 0–1 on disk; the same
    call again loads them, runs chunks 2–3 only, and gives the map of an uninterrupted run."""
    folder = tmp_path / "chunks"
    ran: list[int] = []

    def interrupt_after_chunk_1(k: int, n: int) -> None:
        ran.append(k)
        if k == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        push_map(chunk_size=5, chunk_dir=folder, on_chunk=interrupt_after_chunk_1, **CHUNKED)
    assert ran == [0, 1]
    assert sorted(p.name for p in folder.iterdir()) == ["chunk-000000.npz", "chunk-000001.npz", "grid.json"]
    res = push_map(chunk_size=5, chunk_dir=folder, **CHUNKED)
    assert res.meta["chunks_resumed"] == 2 and res.meta["chunks"] == 4
    ref = chunked_reference()
    for g in CHUNKED["gaits"]:
        assert np.array_equal(res.survived[g], ref.survived[g])
    assert res.meta["robot_steps"] == ref.meta["robot_steps"]
    again = push_map(chunk_size=5, chunk_dir=folder, **CHUNKED)          # all four on disk: nothing runs
    assert again.meta["chunks_resumed"] == 4 and again.wall_time_s == 0.0


def test_a_torn_chunk_is_run_again_and_another_grid_is_refused(tmp_path):
    """A chunk file that is not a whole chunk is ignored (run again); a folder of another grid is an error."""
    folder = tmp_path / "chunks"
    first = push_map(chunk_size=9, chunk_dir=folder, **CHUNKED)
    (folder / "chunk-000001.npz").write_bytes(b"PK\x03\x04 torn")
    res = push_map(chunk_size=9, chunk_dir=folder, **CHUNKED)
    assert res.meta["chunks_resumed"] == 1
    for g in CHUNKED["gaits"]:
        assert np.array_equal(res.survived[g], first.survived[g])
    with pytest.raises(mw.ParameterError, match="chunks of another push map"):
        push_map(chunk_size=9, chunk_dir=folder, **{**CHUNKED, "phases": 3})


def test_a_map_too_large_for_the_memory_is_refused_before_running(monkeypatch):
    """The estimate is checked before any robot runs: a ResourceError naming --chunk-size."""
    monkeypatch.setenv("MORPHWALK_MEMORY_LIMIT", "1000000")            # 1 MB available
    with pytest.raises(mw.ResourceError, match="--chunk-size"):
        push_map(chunk_size=4096, **{**CHUNKED, "directions": 400})


# -- the time-aware bound, several walking speeds, the JSON report ---------------------------------

def test_the_map_carries_the_time_aware_bound_of_its_own_phases():
    """The standing map's bound is the capturability bound of the standing state: 0 steps = the sole formula
    Δv₀ (0.41 forward at 0.1 s), more steps never less; it is saved and read back."""
    res = small_map()
    assert res.bound_steps == (0, 1, 2, 3, 4)
    b = res.time_aware_bound_m_s["standing"]
    assert b.shape == (5, 4, 1)
    assert b[0, :, 0] == pytest.approx(res.bound_zero_step_m_s, abs=0.003)
    assert np.all(np.diff(b, axis=0) >= -1e-9)
    assert res.time_aware_bound("standing").tolist() == b[4].tolist()
    with pytest.raises(mw.ParameterError, match="steps = 7 is not among"):
        res.time_aware_bound("standing", 7)


def test_saved_bounds_load_back_and_maps_saved_without_them_still_load(tmp_path):
    small_map().save(tmp_path / "new", figure=False)
    back = PushMapResult.load(tmp_path / "new")
    assert back.bound_steps == (0, 1, 2, 3, 4)
    assert np.array_equal(back.time_aware_bound_m_s["standing"], small_map().time_aware_bound_m_s["standing"])
    old = _synthetic(np.ones((2, 3, 2), dtype=bool))                 # as maps were saved before the bound
    old.save(tmp_path / "old")
    back = PushMapResult.load(tmp_path / "old")
    assert back.time_aware_bound_m_s == {} and back.bound_steps == ()
    assert "bound_m_s" not in back.report()["gaits"]["walking"]["directions"]["0"]
    with pytest.raises(mw.ParameterError, match="no time-aware bound"):
        back.time_aware_bound("walking")


def test_the_report_gives_every_phase_mean_bound_and_ratio():
    """report(): per gait and direction, the every-phase and mean Δv of largest_survivable, the bound per step
    count (its every-phase minimum) and survived/bound."""
    ok = np.zeros((2, 3, 2), dtype=bool)
    ok[0, :, 0] = True
    ok[0, :1, 1] = True
    ok[1, :2, :] = True
    res = _synthetic(ok)
    res.bound_steps = (0, 3)
    res.time_aware_bound_m_s = {"walking": np.array([[[0.1, 0.2], [0.2, 0.2]], [[0.5, 0.4], [0.4, 0.25]]])}
    rep = res.report()
    fwd, left = rep["gaits"]["walking"]["directions"]["0"], rep["gaits"]["walking"]["directions"]["90"]
    assert rep["grid"]["directions_deg"] == [0.0, 90.0] and rep["parameters"]["ratio_steps"] == 3
    assert fwd["every_phase_m_s"] == 0.1 and fwd["mean_m_s"] == pytest.approx(0.2)
    assert fwd["per_phase_m_s"] == [0.3, 0.1]
    assert fwd["bound_m_s"] == {"0": 0.1, "3": 0.4}
    assert fwd["ratio_every_phase"] == pytest.approx(0.25)              # 0.1 / 0.4
    assert fwd["ratio_worst_phase"] == pytest.approx(0.25)              # min(0.3/0.5, 0.1/0.4)
    assert left["ratio_worst_phase"] == pytest.approx(0.5)              # min(0.2/0.4, 0.2/0.25)
    assert rep["gaits"]["walking"]["title"] == "walking 0.15 m/s"


def test_several_walking_speeds_in_one_map():
    """speeds_m_s: one walking gait per speed, each the map of walking at that speed alone."""
    kwargs = {"directions": 2, "phases": 1, "delta_v_m_s": [0.2, 0.8], "workers": 1, "settle_s": 2.0,
              "after_s": 1.5, "bound_steps": (0, 1)}
    both = push_map(gaits=("walking",), speeds_m_s=(0.15, 0.3), **kwargs)
    assert both.gaits == ("walking-0.15", "walking-0.3")
    alone = push_map(gaits=("walking",), speed_m_s=0.3, **kwargs)
    assert np.array_equal(both.survived["walking-0.3"], alone.survived["walking"])
    assert both.time_aware_bound_m_s["walking-0.3"] == pytest.approx(alone.time_aware_bound_m_s["walking"])
    assert both.report()["gaits"]["walking-0.3"]["title"] == "walking 0.3 m/s"
    with pytest.raises(mw.ParameterError, match="must be walking speeds > 0"):
        push_map(gaits=("walking",), speeds_m_s=(0.0,))
    with pytest.raises(mw.ParameterError, match=r"written walking-0\.3"):
        push_map(gaits=("walking-fast",))


def test_pushmap_json_prints_one_object_on_stdout(tmp_path, capsys):
    """--json: stdout is the report (parsable), the summary lines go to stderr; --set reaches the parameters."""
    import json

    from morphwalk.batch.pushmap import main

    code = main(["--json", "--gaits", "standing", "--directions", "2", "--phases", "1", "--dv-step", "0.5",
                 "--bound-steps", "0,1", "--set", "simulation.reflex_swing_s=0.3", "--quiet", "--workers", "1",
                 "--figure", str(tmp_path / "map.png")])
    out, err = capsys.readouterr()
    assert code == 0
    rep = json.loads(out)
    assert list(rep["gaits"]) == ["standing"]
    assert rep["parameters"]["overrides"] == {"simulation.reflex_swing_s": 0.3}
    assert rep["parameters"]["min_swing_s"] == 0.3 and rep["parameters"]["bound_steps"] == [0, 1]
    assert set(rep["gaits"]["standing"]["directions"]["0"]["bound_m_s"]) == {"0", "1"}
    assert "survived in every direction" in err and "wrote" in err
    assert (tmp_path / "map.png").stat().st_size > 10_000
    with pytest.raises(mw.ParameterError, match="parameter keys only"):
        main(["--set", "duration_s=3"])


def test_pushmap_grid_reaches_dv_max_and_refuses_a_bad_one(tmp_path, capsys):
    """--dv-max sets the grid's largest Δv (the default stops at 1 m/s); a top below the step, or not
    finite, is refused by name before any run."""
    import json

    from morphwalk.batch.pushmap import main

    base = ["--json", "--gaits", "standing", "--directions", "2", "--phases", "1", "--dv-step", "0.6",
            "--bound-steps", "0", "--quiet", "--workers", "1", "--figure", str(tmp_path / "map.png")]
    assert main([*base, "--dv-max", "1.8"]) == 0
    assert json.loads(capsys.readouterr().out)["grid"]["delta_v_m_s"] == [0.6, 1.2, 1.8]
    for bad in ("0.5", "nan", "inf"):
        with pytest.raises(mw.ParameterError, match=rf"^--dv-max = {bad} must be finite and at least --dv-step"):
            main([*base, "--dv-max", bad])


def test_the_bound_can_drop_the_swing_floor():
    """bound_min_swing_s = 0: only the foot speed limits a swing, so the bound is never lower than with the
    0.25 s floor (and standing forward 1 step is then higher); a negative floor is refused before any run."""
    kwargs = {"gaits": ("standing",), "directions": 2, "delta_v_m_s": [0.1], "phases": 1, "settle_s": 1.5,
              "after_s": 0.5, "workers": 1, "bound_steps": (0, 1)}
    slow = mw.Parameters().with_overrides({"simulation.reflex_swing_s": 0.25})
    floor = push_map(parameters=slow, **kwargs)
    free = push_map(parameters=slow, bound_min_swing_s=0.0, **kwargs)
    assert free.meta["min_swing_s"] == 0.0 and floor.meta["min_swing_s"] == 0.25
    assert push_map(**kwargs).meta["min_swing_s"] == mw.Parameters().simulation.reflex_swing_s == 0.15
    assert np.all(free.time_aware_bound_m_s["standing"] >= floor.time_aware_bound_m_s["standing"] - 1e-9)
    assert free.time_aware_bound("standing", 1)[1, 0] > floor.time_aware_bound("standing", 1)[1, 0] + 0.05
    with pytest.raises(mw.ParameterError, match=r"bound_min_swing_s = -0\.1 must be >= 0"):
        push_map(bound_min_swing_s=-0.1, **kwargs)


def test_a_pushed_paper_swing_can_be_shorter_than_the_bounds_swing_floor():
    """Stepping in place, pushed by 0.75 m/s toward −105° at phase 2/8 (28 ms after a right lift-off): the ZMP
    phase jumps and the right foot lands 65 ms after its lift-off, far below simulation.reflex_swing_s (0.25 s),
    so that cell survives more than the 0.25 s bound allows (docs/pushmap.md, "The swing floor")."""
    from morphwalk.batch.pushmap import SETTLE_S, _reference_times
    from morphwalk.pushes import Push

    p = mw.Parameters()
    cmd = mw.Command(step=True)
    times, headings = _reference_times("stepping", cmd, p, np.arange(8) / 8, SETTLE_S)
    t = times[2]
    push = Push.from_velocity_change(t, 0.75, headings[2] + math.radians(-105), p.robot.mass_kg, 0.1)
    run = mw.Simulator(p, cmd, pushes=[push]).run(t + 1.0)
    lift = max(e.time_s for e in run.events if e.kind == "lift-off" and e.foot == "right" and e.time_s <= t)
    down = min(e.time_s for e in run.events if e.kind == "touch-down" and e.foot == "right" and e.time_s > t)
    assert t - lift == pytest.approx(0.028, abs=0.002)
    assert down - lift == pytest.approx(0.065, abs=0.003)
    assert down - lift < p.simulation.reflex_swing_s


def test_morphwalk_pushmap_json_through_the_main_cli(tmp_path, capsys):
    """``morphwalk pushmap --json --speeds 0.15,0.3``: one JSON object on stdout with a walking gait per speed;
    the data folder gets the map with its bound."""
    import json

    from morphwalk import cli

    data = tmp_path / "map"
    code = cli.main(["pushmap", "--json", "--gaits", "walking", "--speeds", "0.15,0.3", "--directions", "2",
                     "--phases", "1", "--dv-step", "0.5", "--bound-steps", "0,1", "--quiet", "--workers", "1",
                     "--data", str(data)])
    out = capsys.readouterr().out
    assert code == 0
    rep = json.loads(out)
    assert list(rep["gaits"]) == ["walking-0.15", "walking-0.3"]
    assert set(rep["gaits"]["walking-0.3"]["directions"]) == {"-180", "0"}
    back = PushMapResult.load(data)
    assert back.gaits == ("walking-0.15", "walking-0.3") and back.bound_steps == (0, 1)


def test_pushmap_table_compares_two_reports_cell_by_cell_and_logs_one_robot():
    """``scripts/pushmap_table.py --from NEW --against OLD``: cells up and down, worst cell, cells below
    70 % of the bound and mean every-phase ratio, before → after, and every changed cell."""
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "pushmap_table.py"
    spec = importlib.util.spec_from_file_location("pushmap_table", path)
    table = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(table)
    bound = np.array([[[0.5, 0.4], [0.4, 0.3]], [[0.5, 0.4], [0.4, 0.3]]])       # N = 0, 3; direction, phase
    before = np.zeros((2, 3, 2), dtype=bool)
    before[0, :1, :] = True                         # forward: 0.1 at both phases
    before[1, :2, :] = True                         # left: 0.2 at both phases
    after = before.copy()
    after[0, :3, 0] = True                          # forward, phase 0: 0.1 → 0.3
    after[1, 1, 1] = False                          # left, phase 1: 0.2 → 0.1
    reports = []
    for ok in (before, after):
        res = _synthetic(ok)
        res.bound_steps = (0, 3)
        res.time_aware_bound_m_s = {"walking": bound}
        reports.append(res.report())
    text = table.comparison(*reports)
    log = table.cell_log(0.15, 90.0, 0, 4, 0.2, every_s=0.5)          # pushed left, lightly: it walks on
    assert log.startswith("walking 0.15 m/s, pushed 0.2 m/s toward 90° at phase 0/4") and "no fall" in log
    assert "touch-down" in log and len(log.splitlines()) > 8
    assert log.splitlines()[1].split()[2] == "lift-off"     # from the lift-off of the foot swinging then
    downs = [line for line in log.splitlines() if "touch-down" in line]
    # ξ along each landed sole's outward axis: the walk settles again, and undisturbed ξ lands inboard of
    # the sole's centre (by about 3 cm), so the last touch-downs have it inboard
    outward = [float(line.split("ξ ")[-1].split(" m outward")[0]) for line in downs]
    assert all("ξ = (" in line for line in downs) and max(outward[-2:]) < -0.01
    replay = table.bound_replay(0.15, 90.0, 0, 4, 0.2).splitlines()     # the same robot in the bound's model
    assert replay[1] == "  the 4-step bound captures it: True"
    # its first step (the right foot, swinging at the push) lands with ξ in the support of the model: done
    assert len(replay) == 3 and replay[2].lstrip().startswith("right") and replay[2].endswith("in the model: True")
    # cells before: forward 0.1/0.5, 0.1/0.4, left 0.2/0.4, 0.2/0.3 (worst 20 %, all 4 below 70 %); the
    # every-phase ratios 0.1/0.4 and 0.2/0.3, mean 46 %. After: 0.3/0.5, 0.1/0.4, 0.2/0.4, 0.1/0.3 (worst
    # 25 %); every phase 0.1/0.4 and 0.1/0.3, mean 29 %
    assert "| walking 0.15 m/s | 1 | 1 | 20 → 25 % | 4 → 4 | 46 → 29 % |" in text
    assert "walking 0.15 m/s, 0°, phase 0: 0.10 → 0.30 m/s (bound 0.50)" in text
    assert "walking 0.15 m/s, 90°, phase 1: 0.20 → 0.10 m/s (bound 0.30)" in text

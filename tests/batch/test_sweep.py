"""Sweeps: a TOML file in, one row per run out; resumable; the same rows through a real Dask cluster."""

from __future__ import annotations

import csv
import importlib.util

import pytest

from morphwalk.batch.sweep import SweepError, load_sweep, run_sweep

SWEEP_TOML = """
name = "gains"
duration_s = 1.5
monitor_every = 5
scenario = "straight"

[grid]
"controller.q_w" = [1.2, 1.8]
"command.speed" = [0.1, 0.25]
"push.delta_v_m_s" = [0.0, 0.3]
"push.start_s" = [0.8]
"""


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "gains.toml"
    path.write_text(SWEEP_TOML, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def reference(sweep_file, tmp_path_factory):
    """The whole sweep in one go, in this machine's processes."""
    return run_sweep(sweep_file, tmp_path_factory.mktemp("ref") / "gains.csv", workers=2)


def test_grid_gives_one_row_per_combination(reference):
    """2 × 2 × 2 points → 8 rows, columns run_id, repeat, the swept keys, then the metrics."""
    rows = reference.rows
    assert len(rows) == 8 and reference.ran == 8
    assert list(rows[0])[:6] == ["run_id", "repeat", "controller.q_w", "command.speed", "push.delta_v_m_s",
                                 "push.start_s"]
    assert [r["run_id"] for r in rows] == [str(i) for i in range(8)]
    assert {(r["controller.q_w"], r["command.speed"], r["push.delta_v_m_s"]) for r in rows} == {
        (q, v, d) for q in ("1.2", "1.8") for v in ("0.1", "0.25") for d in ("0.0", "0.3")}
    assert all(r["fell"] == "False" and int(r["steps"]) >= 2 for r in rows)
    assert all(float(r["max_zmp_outside_support_m"]) < 1e-9 and r["feet_overlap_checks"] == "0" for r in rows)


def test_a_smaller_q_w_steps_more_slowly(reference):
    """The lateral period 2π/(ζ√q_w) shows in the table: q_w = 1.2 has the longer step period, in the
    unpushed rows and in the pushed rows walking at 0.1 m/s. (Walking at 0.25 m/s and pushed from behind
    by 0.3 m/s, the q_w = 1.2 robot takes a quick catch step, spec-notes §12 "a fresh push looks
    ahead": 4 steps in 1.5 s, a mean period of 0.26 s.)"""
    period = {q: [float(r["step_period_s"]) for r in reference.rows if r["controller.q_w"] == q
                  and (r["push.delta_v_m_s"] == "0.0" or r["command.speed"] == "0.1")] for q in ("1.2", "1.8")}
    assert len(period["1.2"]) == len(period["1.8"]) == 3
    assert min(period["1.2"]) > max(period["1.8"])
    catch = next(r for r in reference.rows if r["controller.q_w"] == "1.2" and r["command.speed"] == "0.25"
                 and r["push.delta_v_m_s"] == "0.3")
    assert catch["fell"] == "False" and int(catch["steps"]) == 4


def test_an_interrupted_sweep_resumes_where_it_stopped(sweep_file, reference, tmp_path):
    """Finished rows are kept (a torn last line dropped); only the missing runs run; same numbers."""
    out = tmp_path / "gains.csv"
    lines = reference.csv_path.read_text(encoding="utf-8").splitlines(keepends=True)
    out.write_text("".join(lines[:4]) + lines[4][:20], encoding="utf-8")     # 3 rows and a torn one
    resumed = run_sweep(sweep_file, out, workers=1)
    assert resumed.ran == 5
    assert resumed.rows == reference.rows
    again = run_sweep(sweep_file, out, workers=1)
    assert again.ran == 0 and again.rows == reference.rows


def test_random_sampling_is_seeded(tmp_path):
    table = {"duration_s": 0.5, "sampling": "random", "samples": 4, "seed": 3,
             "random": {"robot.mass_kg": [4.0, 8.0], "command.speed": {"choices": [0.1, 0.2]}}}
    a, b = load_sweep(table), load_sweep(table)
    assert a.points == b.points and len(a.points) == 4
    assert all(4.0 <= p["robot.mass_kg"] <= 8.0 and p["command.speed"] in (0.1, 0.2) for p in a.points)


@pytest.mark.parametrize(("table", "message"), [
    ({"grid": {"controller.qw": [1.0]}}, "sweep key 'controller.qw': unknown parameter; known in 'controller'"),
    ({"grid": {"speed": [1.0]}}, "sweep key 'speed': unknown group 'speed'"),
    ({"grid": {"controller.q_w": []}}, r"grid key 'controller.q_w' = \[\]: must be a non-empty list"),
    ({"sampling": "grid"}, r"sampling = 'grid' needs a non-empty \[grid\] table"),
    ({"grid": {"controller.q_w": [-1.0]}}, r"controller.q_w = -1 is out of range"),
    ({"grid": {"command.speed": [0.1]}, "durations": 3}, r"unknown sweep key\(s\) \['durations'\]"),
])
def test_bad_sweeps_say_what_is_wrong(table, message):
    with pytest.raises(SweepError, match=message):
        load_sweep(table)


def test_a_table_of_another_sweep_is_not_overwritten(sweep_file, tmp_path):
    out = tmp_path / "other.csv"
    out.write_text("a,b\n1,2\n", encoding="utf-8")
    with pytest.raises(SweepError, match="are not this sweep's"):
        run_sweep(sweep_file, out)


@pytest.mark.skipif(importlib.util.find_spec("distributed") is None, reason='needs pip install "dask[distributed]"')
def test_dask_cluster_gives_the_same_rows(sweep_file, reference, tmp_path):
    """A real LocalCluster (2 worker processes, 1 thread each, on 127.0.0.1) through scheduler=address."""
    from distributed import LocalCluster

    with LocalCluster(processes=True, n_workers=2, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        result = run_sweep(sweep_file, tmp_path / "gains.csv", scheduler=cluster.scheduler_address)
    assert result.ran == 8
    assert result.rows == reference.rows
    with open(result.csv_path, newline="", encoding="utf-8") as fh:
        assert len(list(csv.reader(fh))) == 9


def test_full_metrics_add_the_logged_figures(tmp_path):
    """full_metrics = true logs every step: distance and speed figures of SimulationResult.metrics."""
    table = {"duration_s": 1.0, "full_metrics": True, "monitor_every": 0, "grid": {"command.speed": [0.0, 0.2]}}
    result = run_sweep(table, tmp_path / "full.csv", workers=1)
    assert "distance_m" in result.rows[0] and "lateral_error_rms_m" in result.rows[0]
    assert float(result.rows[0]["distance_m"]) == pytest.approx(0.0, abs=1e-6)
    assert float(result.rows[1]["distance_m"]) > 0.0

"""``morphwalk run … --physics``: the physics outcome in the report, in summary.json and in the exit code."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from morphwalk import cli

pytest.importorskip("mujoco", reason="physics mode needs the [mujoco] extra")

PHYSICS_KEYS = {"robot", "fell", "fall_time_s", "fall_reason", "steps", "zmp_rms_m", "zmp_rms_excluding_impacts_m",
                "zmp_rms_excluding_planned_touch_downs_m", "impact_share", "com_rms_m", "real_time_factor",
                "max_speed_m_s"}


def _run(tmp_path: Path, capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, dict]:
    out = tmp_path / "run"
    code = cli.main(["run", *args, "--no-video", "--out", str(out)])
    text = capsys.readouterr().out
    return code, text, json.loads((out / "summary.json").read_text(encoding="utf-8"))


def test_physics_outcome_is_reported_and_in_the_summary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, text, summary = _run(tmp_path, capsys, "step-in-place", "--duration", "2", "--physics")
    physics = summary["physics"]
    assert set(physics) >= PHYSICS_KEYS
    assert physics["robot"] == "humanoid"
    assert physics["fell"] is False and physics["fall_time_s"] is None and physics["fall_reason"] is None
    assert physics["steps"] >= 3                        # one step every 0.418 s after the start
    assert 0.0 < physics["zmp_rms_excluding_impacts_m"] <= physics["zmp_rms_m"] < 0.05
    assert 0.0 < physics["com_rms_m"] < 0.01
    assert physics["real_time_factor"] > 0.0
    assert physics["max_speed_m_s"] == pytest.approx(0.2)
    assert code == 0
    lines = text.splitlines()
    physics_lines = [line for line in lines if "physics (humanoid)" in line]
    assert len(physics_lines) == 1, text
    assert "no fall" in physics_lines[0] and "ZMP" in physics_lines[0] and "real time" in physics_lines[0]


def test_a_fall_in_physics_exits_1(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                   monkeypatch: pytest.MonkeyPatch) -> None:
    # The point mass walks 0.3 m/s; the humanoid without its 0.2 m/s cap falls after about 2 s (docs/physics.md).
    import morphwalk.body as body

    real = body.run_physics

    def uncapped(*args, **kwargs):
        return real(*args, **kwargs, settings=body.PhysicsSettings(max_speed_m_s=None))

    monkeypatch.setattr(body, "run_physics", uncapped)
    scenario = tmp_path / "fast.toml"
    scenario.write_text('name = "fast"\nduration_s = 4.0\n[commands]\n'
                        'entries = [{ time_s = 0.0, speed = 0.3, curvature = 0.0 }]\n', encoding="utf-8")
    code, text, summary = _run(tmp_path, capsys, str(scenario), "--physics")
    assert summary["fell"] is False                     # the point-mass run walks
    physics = summary["physics"]
    assert physics["fell"] is True
    assert 0.5 < physics["fall_time_s"] < 4.0
    assert physics["fall_reason"]
    assert code == cli.EXIT_FELL
    assert summary["exit_code"] == cli.EXIT_FELL
    assert any("physics (humanoid)" in line and "FELL" in line for line in text.splitlines()), text


def test_run_with_a_robot_puts_its_outcome_in_the_summary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("mink", reason="robots need mink (extra [robots])")
    out = tmp_path / "run"
    code = cli.main(["run", "step-in-place", "--duration", "1.5", "--physics", "--robot", "humanoid", "--no-video",
                     "--json", "--out", str(out)])
    printed = json.loads(capsys.readouterr().out)
    physics = printed["physics"]
    assert set(physics) >= PHYSICS_KEYS
    assert physics["robot"] == "humanoid" and physics["fell"] is False and code == 0
    assert physics["steps"] >= 2
    assert json.loads((out / "summary.json").read_text(encoding="utf-8"))["physics"]["robot"] == "humanoid"
    assert (out / "physics" / "physics.csv").is_file()


def test_robot_needs_physics_or_body(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = cli.main(["run", "straight", "--robot", "op3", "--out", str(tmp_path / "x")])
    assert code == cli.EXIT_BAD_INPUT
    assert "--robot: op3: needs --physics or --body" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    code = cli.main(["run", "straight", "--physics", "--robot", "op4", "--out", str(tmp_path / "y")])
    assert code == cli.EXIT_BAD_INPUT
    assert "did you mean 'op3'" in capsys.readouterr().err
    assert not (tmp_path / "y").exists()


def test_robots_and_robot_show(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("mink", reason="robots need mink (extra [robots])")
    assert cli.main(["robots", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in rows] == ["humanoid", "op3", "t1"]
    assert all(r["description"] for r in rows)
    assert cli.main(["robot", "show", "humanoid", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["mass_kg"] == pytest.approx(6.0) and info["com_height_m"] == pytest.approx(0.26, abs=1e-5)
    assert info["controller"]["robot.sole_length_m"] == pytest.approx(0.1)
    assert len(info["leg_joints"]) == 12
    assert cli.main(["robot", "show", "humanoid"]) == 0
    text = capsys.readouterr().out
    assert "soles 100.0 x 72.0 mm" in text and "controller.com_height_m = 0.26" in text
    assert "stabiliser gains set by the robot file: lead_s = 0, dcm_gain = 0.25" in text
    assert cli.main(["robot", "show", "t1"]) == 0
    text = capsys.readouterr().out
    assert "stabiliser gains set by the robot file: lead_s = 0, dcm_gain = 0.25" in text
    assert "torso feedback gains set by the robot file: pitch_gain = 1.4, roll_gain = 1, rate_gain_s = 0.08" in text
    assert ("controller parameters set by the robot file: limits.max_acceleration_m_s2 = 0.2, controller.q_w = 1.7"
            in text)
    assert "limits.max_speed_m_s = 0.3" in text
    assert "a foot counts as loaded from 0.3 of the weight" in text
    assert cli.main(["robot", "show", "op3"]) == 0
    assert "torso feedback gains set by the robot file: none (the defaults)" in capsys.readouterr().out

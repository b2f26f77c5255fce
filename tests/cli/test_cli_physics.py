"""``morphwalk run … --physics``: the physics outcome in the report, in summary.json and in the exit code."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from morphwalk import cli

pytest.importorskip("mujoco", reason="physics mode needs the [mujoco] extra")

PHYSICS_KEYS = {"robot", "fell", "fall_time_s", "fall_reason", "steps", "zmp_rms_m", "zmp_rms_excluding_impacts_m",
                "com_rms_m", "real_time_factor", "max_speed_m_s"}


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

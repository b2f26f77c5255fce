"""Bad input: exit code 2, one line ``error: <file>: <key>: <reason>`` on stderr, and no run directory."""

from __future__ import annotations

from pathlib import Path

import pytest

from morphwalk import cli

MALFORMED = [
    # (file content, key, words in the reason)
    ("duration_s = 5\n[parameters.controller]\nq_ww = 1.0\n", "parameters.controller.q_ww",
     ["unknown key 'q_ww'", "did you mean 'q_w'?"]),
    ("duration_s = 'five'\n", "duration_s", ["must be a number"]),
    ("[parameters.controller]\nq_w = -1.0\n", "parameters.controller.q_w", ["-1 is out of range"]),
    ("[parameters.robot]\nmass_kg = 0\n", "parameters.robot.mass_kg", ["0 kg is out of range", "(0, 1000]"]),
    ('name = "x"\nduration_s = = 3\n', "line 2, column 14", ["invalid TOML"]),
    ("[commands]\nentries = [{time_s = 0, speed = 0.2, curvature = 12}]\n", "commands.entries[0].curvature",
     ["out of range"]),
    ("[[pushes]]\nstart_s = 1\n", "pushes[0]", ["exactly one of force_n"]),
    ("[outputs]\nvideo = 'yes'\n", "outputs.video", ["true or false"]),
]


def _assert_bad_input(code: int, err: str, file: str, key: str | None, words: list[str]) -> None:
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    prefix = f"error: {file}: {key}: " if key else f"error: {file}: "
    assert lines[0].startswith(prefix), lines[0]
    for word in words:
        assert word in lines[0]
    assert "Traceback" not in err


@pytest.mark.parametrize(("text", "key", "words"), MALFORMED, ids=[m[1] for m in MALFORMED])
def test_malformed_file_exits_2_without_a_run_directory(text: str, key: str, words: list[str], tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    """Each kind of mistake: exit 2, the file, key and reason on one line, nothing written."""
    monkeypatch.chdir(tmp_path)
    Path("bad.toml").write_text(text, encoding="utf-8")
    code = cli.main(["run", "bad.toml", "--no-video"])
    _assert_bad_input(code, capsys.readouterr().err, "bad.toml", key, words)
    code = cli.main(["run", "bad.toml", "--out", "out"])
    _assert_bad_input(code, capsys.readouterr().err, "bad.toml", key, words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_unknown_builtin(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """An unknown scenario name suggests the closest built-in."""
    monkeypatch.chdir(tmp_path)
    code = cli.main(["run", "strait"])
    _assert_bad_input(code, capsys.readouterr().err, "strait", None,
                      ["not a file nor a built-in scenario", "did you mean 'straight'?"])
    code = cli.main(["run", "nowhere/missing.toml"])
    _assert_bad_input(code, capsys.readouterr().err, "nowhere/missing.toml", None, ["no such scenario file"])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("args", "file", "key", "words"), [
    (["--set", "controller.q_w=-2"], "--set", "parameters.controller.q_w", ["out of range"]),
    (["--set", "controller.qw=2"], "--set", "parameters.controller.qw", ["did you mean 'q_w'?"]),
    (["--set", "robot=2"], "--set", "parameters.robot", ["must be a table"]),
    (["--set", "duration_s=soon"], "--set", "duration_s", ["must be a number"]),
    (["--set", "colour=red"], "--set", "colour", ["unknown key"]),
    (["--set", "q_w"], "--set", "q_w", ["expected key=value"]),
    (["--seed", "3", "--set", "commands.entries=[{time_s = 0, speed = 9.0, curvature = 9.0}]"], "--set",
     "commands.entries[0].curvature", ["out of range"]),
])
def test_bad_overrides(args: list[str], file: str, key: str, words: list[str], tmp_path: Path,
                       monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """A bad --set is reported against --set with the key it names."""
    monkeypatch.chdir(tmp_path)
    code = cli.main(["run", "straight", "--no-video", *args])
    _assert_bad_input(code, capsys.readouterr().err, file, key, words)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args", [["--duration", "-1"], ["--duration", "abc"], ["--seed", "-3"], ["--speedup", "0"],
                                  ["--bogus"]])
def test_bad_arguments_exit_2(args: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                              capsys: pytest.CaptureFixture[str]) -> None:
    """argparse refuses bad options with exit 2 and a usage line."""
    monkeypatch.chdir(tmp_path)
    assert cli.main(["run", "straight", *args]) == 2
    assert "usage:" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_no_command_prints_help(capsys: pytest.CaptureFixture[str]) -> None:
    """``morphwalk`` alone prints the help and exits 2."""
    assert cli.main([]) == 2
    assert "run" in capsys.readouterr().err


def test_show_and_plot_refuse_what_is_not_a_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """show and plot on a folder that is not a run directory: exit 2 with a one-line message."""
    empty = tmp_path / "empty"
    empty.mkdir()
    assert cli.main(["show", str(empty)]) == 2
    assert capsys.readouterr().err.strip() == f"error: {empty}: not a morphwalk run directory (no summary.json)"
    assert cli.main(["plot", str(tmp_path / "missing")]) == 2
    assert "no such run directory" in capsys.readouterr().err
    assert cli.main(["plot", str(empty)]) == 2
    assert "not a readable morphwalk run directory" in capsys.readouterr().err

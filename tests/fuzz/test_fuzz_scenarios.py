"""Fuzzing the scenario loader and ``morphwalk run`` with random and mutated TOML.

The inputs start from the built-in scenarios and are mutated: lines dropped or duplicated, keys
renamed, values replaced by other types or out-of-range numbers, garbage inserted, the file
truncated, or the bytes replaced outright. :func:`loads_scenario` / :func:`load_scenario` must give
a :class:`Scenario` or a :class:`ScenarioError`; ``morphwalk run`` (in-process) must exit with 0, 1
or 2, print no traceback, and leave no output directory behind when it refuses the input (2).
"""

from __future__ import annotations

import contextlib
import io
import math
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from morphwalk import ScenarioError
from morphwalk.cli import main
from morphwalk.scenarios.loader import Scenario, builtin_names, load_scenario, loads_scenario, read_source

BUILTINS: dict[str, str] = {name: read_source(name)[0] for name in builtin_names()}

#: TOML values put in place of a value: wrong types, out-of-range and special numbers, dates.
VALUES = ['"text"', '""', "true", "false", "0", "-1", "1", "-0.0", "1e-12", "1e9", "-1e9", "9223372036854775807",
          "-9223372036854775808", "1e400", "-1e400", "nan", "inf", "-inf", "[]", "{}", "[1, \"a\"]", "[0.1, 0.2]",
          "[[1, 2], [3]]", "{ a = 1 }", "{ time_s = 0.0, speed = 9.0 }", "1979-05-27", "07:32:00",
          "1979-05-27T07:32:00Z", "0.3", "-0.3", "3.0", "100", "0x10", "[{ time_s = 1.0 }]"]

GARBAGE = ["\x00", "\ufffd", "=", "[", "]]", "[[", "\"", "'''", "\\", "\n[parameters]\n", "\n[commands]\n",
           "a.b.c = 1\n", "duration_s = 1\n", "\n[[pushes]]\n", "#", "\t", "=\n=", "\u202e", "💥"]

#: A CLI run must stay short whatever the scenario says: a smaller control period is skipped.
MIN_CLI_DT_S = 5e-4

FUZZ = settings(max_examples=250, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
FUZZ_CLI = settings(FUZZ, max_examples=30)


def _replace_value(line: str, value: str) -> str:
    key, sep, _ = line.partition("=")
    return f"{key}= {value}" if sep else line


def _rename_key(line: str, suffix: str) -> str:
    key, sep, rest = line.partition("=")
    return f"{key.rstrip()}{suffix} ={rest}" if sep else line + suffix


@st.composite
def mutated_text(draw: st.DrawFn) -> str:
    """A built-in scenario with one to four mutations."""
    text = BUILTINS[draw(st.sampled_from(sorted(BUILTINS)))]
    for _ in range(draw(st.integers(1, 4))):
        lines = text.splitlines()
        i = draw(st.integers(0, max(0, len(lines) - 1)))
        op = draw(st.sampled_from(["drop", "rename", "value", "number", "truncate", "garbage", "duplicate",
                                   "header"]))
        if not lines:
            lines = [""]
        if op == "drop":
            del lines[i]
        elif op == "rename":
            lines[i] = _rename_key(lines[i], draw(st.sampled_from(["x", "_s", "S", ".a", " b", ""])))
        elif op == "value":
            lines[i] = _replace_value(lines[i], draw(st.sampled_from(VALUES)))
        elif op == "number":
            number = draw(st.one_of(st.floats(allow_nan=False, allow_infinity=False),
                                    st.integers(-(2 ** 63), 2 ** 63 - 1)))
            lines[i] = _replace_value(lines[i], repr(number))
        elif op == "truncate":
            cut = draw(st.integers(0, len(text)))
            text = text[:cut]
            continue
        elif op == "garbage":
            pos = draw(st.integers(0, len(text)))
            junk = draw(st.one_of(st.sampled_from(GARBAGE), st.text(max_size=6)))
            text = text[:pos] + junk + text[pos:]
            continue
        elif op == "duplicate":
            lines.insert(i, lines[i])
        else:
            lines.insert(i, draw(st.sampled_from(["[parameters.controller]", "[parameters.nope]", "[outputs]",
                                                  "[path]", "[[pushes]]", "[initial_pose]", "[pushes_random]",
                                                  "[commands]", "[seed]"])))
        text = "\n".join(lines) + "\n"
    return text


ANY_TEXT: st.SearchStrategy[str] = st.one_of(mutated_text(), st.text(max_size=200))


def loads_or_error(text: str) -> Scenario | ScenarioError:
    """The Scenario or the ScenarioError; any other exception propagates (and fails the test)."""
    try:
        return loads_scenario(text, file="fuzz.toml")
    except ScenarioError as exc:
        return exc


@FUZZ
@given(text=ANY_TEXT)
def test_loads_scenario_gives_a_scenario_or_a_scenario_error(text: str) -> None:
    """Mutated or random TOML text: a Scenario, or a ScenarioError with the file and a reason."""
    out = loads_or_error(text)
    event(type(out).__name__)
    if isinstance(out, ScenarioError):
        assert out.file == "fuzz.toml" and out.reason
        assert str(out).startswith("fuzz.toml")
        return
    assert isinstance(out, Scenario)
    assert math.isfinite(out.duration_s) and out.duration_s > 0
    again = loads_or_error(out.to_toml())   # the resolved scenario is itself a valid scenario
    assert isinstance(again, Scenario), again


@FUZZ
@given(data=st.one_of(mutated_text().map(lambda t: t.encode("utf-8")), st.binary(max_size=200),
                      st.tuples(mutated_text(), st.binary(min_size=1, max_size=8), st.integers(0, 10_000)).map(
                          lambda a: a[0].encode()[: a[2]] + a[1] + a[0].encode()[a[2]:])))
def test_load_scenario_from_bytes(data: bytes) -> None:
    """A file with any bytes (invalid UTF-8 included): a Scenario or a ScenarioError naming the file."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzz.toml"
        path.write_bytes(data)
        try:
            out = load_scenario(path)
        except ScenarioError as exc:
            assert exc.file is not None and "fuzz.toml" in exc.file
            return
        assert isinstance(out, Scenario)


def run_cli(text: str) -> tuple[int, str, list[str]]:
    """``morphwalk run FILE --out DIR --no-video --duration 0.5 --quiet`` in-process.

    Returns:
        The exit code, stderr + stdout, and what is left beside the scenario file afterwards.
    """
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "fuzz.toml"
        src.write_text(text, encoding="utf-8", errors="surrogatepass")
        out = Path(tmp) / "out"
        buf = io.StringIO()
        with contextlib.redirect_stderr(buf), contextlib.redirect_stdout(buf):
            code = main(["run", str(src), "--out", str(out), "--no-video", "--duration", "0.5", "--quiet"])
        left = sorted(p.name for p in Path(tmp).iterdir() if p.name != "fuzz.toml")
        return code, buf.getvalue(), left


@FUZZ_CLI
@given(text=mutated_text())
def test_cli_run_exit_codes_and_no_half_written_result(text: str) -> None:
    """Exit code 0, 1 or 2; no traceback; on 2 (bad input) nothing is written."""
    loaded = loads_or_error(text)
    if isinstance(loaded, Scenario):
        assume(loaded.parameters.simulation.dt_s >= MIN_CLI_DT_S)
    code, output, left = run_cli(text)
    event(f"exit {code}")
    assert code in (0, 1, 2), output
    assert "Traceback" not in output
    if code == 2:
        assert left == [], (left, output)
        assert "error" in output
    else:
        assert left == ["out"], left
        assert isinstance(loaded, Scenario), (code, output)


#: A TOML integer beyond the float range: valid TOML (tomllib reads it as a Python int).
HUGE = "1" + "0" * 400


def test_huge_integer_duration_is_a_scenario_error() -> None:
    """``duration_s = 10**400`` must be a ScenarioError on ``duration_s``."""
    with pytest.raises(ScenarioError, match="duration_s"):
        loads_scenario(f"duration_s = {HUGE}\n", file="fuzz.toml")


def test_huge_integer_parameter_is_a_scenario_error() -> None:
    """``[parameters.controller] com_height_m = 10**400`` must be a ScenarioError naming the key."""
    with pytest.raises(ScenarioError, match="com_height_m"):
        loads_scenario(f"[parameters.controller]\ncom_height_m = {HUGE}\n", file="fuzz.toml")


def test_cli_huge_integer_exits_2() -> None:
    """``morphwalk run`` on ``duration_s = 10**400`` must exit 2 and write nothing."""
    code, output, left = run_cli(f"duration_s = {HUGE}\n")
    assert code == 2 and left == [] and "Traceback" not in output

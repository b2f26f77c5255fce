"""outputs.log_rate_hz: validation, the decimation factor, and a run that logs at that rate."""

from __future__ import annotations

import pytest

import morphwalk as mw
from morphwalk.scenarios.loader import (
    FULL_RATE_LOG_MAX_DURATION_S,
    default_log_rate_hz,
    load_scenario,
    loads_scenario,
    log_decimation,
)


def test_default_keeps_every_step_up_to_an_hour_and_100_hz_beyond():
    assert default_log_rate_hz(10.0, 0.001) == 1000.0
    assert default_log_rate_hz(FULL_RATE_LOG_MAX_DURATION_S, 0.001) == 1000.0
    assert default_log_rate_hz(86_400.0, 0.001) == 100.0
    assert default_log_rate_hz(86_400.0, 0.02) == 50.0                  # never above the control rate
    assert loads_scenario("duration_s = 10\n").log_decimation == 1
    day = loads_scenario("duration_s = 86400\n")
    assert day.log_decimation == 10 and day.log_rate_hz == pytest.approx(100.0)


def test_decimation_rounds_to_the_nearest_whole_factor():
    assert log_decimation(100.0, 0.001) == 10
    assert log_decimation(300.0, 0.001) == 3                             # 3.33 → 3: logs at 333.3 Hz
    assert log_decimation(1000.0, 0.001) == 1
    sc = loads_scenario("[outputs]\nlog_rate_hz = 300.0\n")
    assert sc.log_decimation == 3 and sc.log_rate_hz == pytest.approx(1000 / 3)


@pytest.mark.parametrize(("text", "reason"), [
    ("[outputs]\nlog_rate_hz = 0\n", "outputs.log_rate_hz: 0 is out of range: must be > 0"),
    ("[outputs]\nlog_rate_hz = -5\n", "must be > 0"),
    ("[outputs]\nlog_rate_hz = 2000\n", "2000 Hz is out of range: must be <= the control rate 1/simulation.dt_s "
                                        "= 1000 Hz"),
    ("[outputs]\nlog_rate_hz = \"fast\"\n", "must be a number"),
    ("[outputs]\nlog_rate_hz = nan\n", "must be a finite number"),
    ("[outputs]\nlog_rate_hz = 100\n[parameters.simulation]\nlog_every = 4\n", "set only one of them"),
])
def test_bad_log_rates_name_the_key(text: str, reason: str):
    with pytest.raises(mw.ScenarioError, match=r"outputs\.log_rate_hz") as info:
        loads_scenario(text, file="x.toml")
    assert reason in str(info.value)


def test_a_run_logs_at_the_rate_and_the_resolved_scenario_keeps_it():
    """100 Hz for 2 s: 200 samples 10 ms apart, the same as the 1 kHz log sliced [::10]; the resolved
    scenario pins the rate, so it reproduces the same log."""
    sc = loads_scenario('duration_s = 2\n[commands]\nentries = [{time_s = 0, speed = 0.2}]\n'
                        '[outputs]\nlog_rate_hz = 100\n')
    res = sc.simulator().run(sc.duration_s)
    assert res.n == 200 and res.parameters.simulation.log_every == 10
    assert res.time_s[1] - res.time_s[0] == pytest.approx(0.01)
    full = loads_scenario('duration_s = 2\n[commands]\nentries = [{time_s = 0, speed = 0.2}]\n').simulator().run(2.0)
    assert (res.com_position_in_world == full.com_position_in_world[::10]).all()
    again = loads_scenario(sc.to_toml())
    assert again.outputs.log_rate_hz == pytest.approx(100.0) and again.log_decimation == 10
    assert "log_rate_hz = 100.0" in sc.to_toml()


def test_builtins_are_unchanged_at_1_khz():
    for name in ("straight", "sim-a", "figure-eight"):
        sc = load_scenario(name)
        assert sc.log_decimation == 1 and sc.run_parameters() is sc.parameters

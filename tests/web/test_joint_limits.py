"""The live view advertises the command filter's joint limits and reports when they cut a command.

``hello`` carries :meth:`CommandLimits.joint_limits`; a command whose yaw rate or lateral speed the
joint limits lower (below the per-field bound) gets one ``jointly-limited`` warning, whose applied
value is what :class:`CommandFilter` settles on. Driven by simulated time (a wall clock that stands still).
"""

from __future__ import annotations

import json
import math
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from live_helpers import ManualClock

from morphwalk.commands import Command, CommandFilter
from morphwalk.parameters import Parameters
from morphwalk.web.protocol import Limits, joint_limit_cuts, parse_message, settled_command
from morphwalk.web.server import LiveSession

P = Parameters()
LIMITS = Limits.from_parameters(P)


def session_at_rest(scenario: Any = None) -> LiveSession:
    session = LiveSession(scenario, clock=ManualClock())
    session.connect(1)
    return session


def send(session: LiveSession, message: dict[str, Any]) -> list[dict[str, Any]]:
    return session.handle(1, parse_message(json.dumps({"type": "command", **message}), session.limits))


def joint_warnings(replies: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [r for r in replies if r["type"] == "warning" and r["code"] == "jointly-limited"]


def filter_settles_on(command: Command, steps: int = 4000) -> tuple[float, float, float, float]:
    """Applied values of a fresh CommandFilter after ``steps`` control steps toward ``command`` (Δw = 0)."""
    flt = CommandFilter(P)
    applied = (0.0, 0.0, 0.0, 0.0)
    for _ in range(steps):
        applied = flt.update(command.speed, command.curvature, command.yaw_rate, command.lateral_speed, 0.0)
    return applied


def test_hello_carries_the_joint_limits() -> None:
    """hello.limits.joint_limits equals Parameters().limits.joint_limits(), and survives JSON."""
    session = session_at_rest()
    hello = session.hello(1)
    assert hello["limits"]["joint_limits"] == Parameters().limits.joint_limits()
    assert json.loads(json.dumps(hello))["limits"]["joint_limits"] == P.limits.joint_limits()
    ellipsoid = hello["limits"]["joint_limits"]["lateral_ellipsoid"]
    assert ellipsoid["max_lateral_speed_m_s"] == hello["limits"]["max_lateral_speed_m_s"]
    assert ellipsoid["max_speed_m_s"] == hello["limits"]["max_speed_m_s"]


def test_yaw_and_lateral_at_rest_are_jointly_limited() -> None:
    """Yaw 0.6 rad/s + lateral 0.1 m/s at rest: one warning, lateral lowered to 0.1 √(1 − (0.6/0.8)²),
    which is what the filter applies."""
    session = session_at_rest()
    replies = send(session, {"yaw_rate": 0.6, "lateral_speed": 0.1})
    [warning] = joint_warnings(replies)
    assert set(warning["fields"]) == {"lateral_speed"}          # the yaw rate is within |κv + yaw| <= 0.8
    assert warning["requested"] == {"lateral_speed": 0.1}
    assert warning["limits"] == {"lateral_speed": "lateral_ellipsoid"}
    lateral = warning["fields"]["lateral_speed"]
    assert lateral == pytest.approx(0.1 * math.sqrt(1.0 - (0.6 / 0.8) ** 2), rel=1e-12)   # 0.0661 m/s
    assert "lateral_speed = 0.1 lowered to 0.06614" in warning["message"]
    assert lateral == filter_settles_on(Command(yaw_rate=0.6, lateral_speed=0.1))[3]
    for _ in range(20):                                          # 2 s of simulated time in 60 Hz-like chunks
        session.advance(100)
    assert not session.simulator.fell
    assert session.simulator.applied[2] == 0.6
    assert session.simulator.applied[3] == lateral               # the live simulator applies exactly that


def test_a_repeated_command_is_warned_once() -> None:
    """The same command again gives no second warning; a changed one (still cut) gives a new one."""
    session = session_at_rest()
    assert len(joint_warnings(send(session, {"yaw_rate": 0.6, "lateral_speed": 0.1}))) == 1
    session.advance(50)
    assert joint_warnings(send(session, {"yaw_rate": 0.6, "lateral_speed": 0.1})) == []
    [again] = joint_warnings(send(session, {"yaw_rate": 0.6, "lateral_speed": 0.09}))
    assert again["requested"] == {"lateral_speed": 0.09}


@pytest.mark.parametrize("command", [{"yaw_rate": 0.3, "lateral_speed": 0.05}, {"lateral_speed": 0.1},
                                     {"speed": 0.1, "lateral_speed": 0.09}, {"speed": 0.2, "curvature": 2.0},
                                     # κv cut to 0.8 at 0.25 m/s (the heading-rate bound falls above 0.25 m/s)
                                     {"speed": 0.25, "curvature": 4.0, "yaw_rate": -0.6}])
def test_a_command_inside_the_joint_limits_gets_no_warning(command: dict[str, float]) -> None:
    """Inside the ellipsoid and the heading-rate bound nothing is lowered, so no warning (the filter agrees)."""
    session = session_at_rest()
    assert joint_warnings(send(session, command)) == []
    cmd = Command(**command)
    settled = filter_settles_on(cmd)
    assert settled[2] == pytest.approx(cmd.yaw_rate, abs=1e-12)
    assert settled[3] == pytest.approx(cmd.lateral_speed, abs=1e-12)


def test_the_heading_rate_limit_lowers_the_yaw_rate() -> None:
    """κv = 0.2 m/s × 3 1/m = 0.6 rad/s plus yaw 0.6: the yaw rate is lowered to 0.2 (|κv + yaw| <= 0.8)."""
    session = session_at_rest()
    [warning] = joint_warnings(send(session, {"speed": 0.2, "curvature": 3.0, "yaw_rate": 0.6}))
    assert set(warning["fields"]) == {"yaw_rate"}
    assert warning["fields"]["yaw_rate"] == pytest.approx(0.2, abs=1e-12)
    assert warning["limits"] == {"yaw_rate": "heading_rate"}
    assert warning["fields"]["yaw_rate"] == filter_settles_on(Command(speed=0.2, curvature=3.0, yaw_rate=0.6))[2]


def test_a_given_path_drops_yaw_and_lateral_so_nothing_is_jointly_limited() -> None:
    """With a scenario path only the speed is used: a given-path warning, no jointly-limited one."""
    session = session_at_rest("figure-eight")
    replies = send(session, {"speed": 0.1, "yaw_rate": 0.6, "lateral_speed": 0.1})
    assert [r["code"] for r in replies] == ["given-path"]


_speeds = st.floats(-LIMITS.max_speed_m_s, LIMITS.max_speed_m_s)
_curvatures = st.floats(-4.0, 4.0)
_yaws = st.floats(-LIMITS.max_yaw_rate_rad_s, LIMITS.max_yaw_rate_rad_s)
_laterals = st.floats(-LIMITS.max_lateral_speed_m_s, LIMITS.max_lateral_speed_m_s)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(_speeds, _curvatures, _yaws, _laterals)
def test_the_reported_values_are_what_the_filter_settles_on(speed: float, curvature: float, yaw: float,
                                                            lateral: float) -> None:
    """For any command within the per-field bounds the settled values equal the CommandFilter's, and a
    field is reported cut exactly when the filter applies less than was asked."""
    command = Command(speed=speed, curvature=curvature, yaw_rate=yaw, lateral_speed=lateral)
    settled = settled_command(command, P)
    applied = filter_settles_on(command)
    for mine, theirs in zip(settled, applied, strict=True):
        assert mine == pytest.approx(theirs, abs=1e-12)
    cuts = joint_limit_cuts(command, P)
    assert ("yaw_rate" in cuts) == (abs(yaw) - abs(applied[2]) > 1e-9)
    assert ("lateral_speed" in cuts) == (abs(lateral) - abs(applied[3]) > 1e-9)

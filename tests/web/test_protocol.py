"""Client message validation and state frames (no network, no aiohttp needed)."""

from __future__ import annotations

import itertools
import json
import math

import pytest

from morphwalk.commands import Command
from morphwalk.parameters import Parameters
from morphwalk.simulator import Simulator
from morphwalk.web.protocol import (
    MAX_MESSAGE_BYTES,
    PUSH_DIRECTIONS_RAD,
    Limits,
    ProtocolError,
    dumps,
    parse_message,
    path_ahead,
    state_frame,
)

LIMITS = Limits.from_parameters(Parameters())


def _code(text: str | bytes) -> str:
    with pytest.raises(ProtocolError) as info:
        parse_message(text, LIMITS)
    return info.value.code


def test_command_message_becomes_a_command() -> None:
    """A well-formed command gives the Command with the same targets and nothing clamped."""
    msg = parse_message('{"type": "command", "speed": 0.2, "curvature": -1.5, "step": true}', LIMITS)
    assert msg.kind == "command"
    assert msg.command == Command(speed=0.2, curvature=-1.5, step=True)
    assert msg.clamped == {}
    assert msg.warning() is None


def test_missing_fields_default_to_zero() -> None:
    """Fields left out of a command are zero (absolute targets, not increments)."""
    msg = parse_message('{"type": "command", "speed": 0.1}', LIMITS)
    assert msg.command == Command(speed=0.1)


def test_huge_values_are_clamped_to_the_limits() -> None:
    """Values beyond the limits are clamped, and the warning names each field with both values."""
    text = json.dumps({"type": "command", "speed": 1e6, "curvature": -1e300, "yaw_rate": 99, "lateral_speed": -5})
    msg = parse_message(text, LIMITS)
    assert msg.command is not None
    assert msg.command.speed == LIMITS.max_speed_m_s == Parameters().limits.max_speed_m_s
    assert msg.command.curvature == -LIMITS.max_curvature_1_m
    assert msg.command.yaw_rate == LIMITS.max_yaw_rate_rad_s
    assert msg.command.lateral_speed == -LIMITS.max_lateral_speed_m_s
    warning = msg.warning()
    assert warning is not None and warning["code"] == "clamped"
    assert f"speed = 1e+06 clamped to {LIMITS.max_speed_m_s:g}" in warning["message"]
    assert set(warning["fields"]) == {"speed", "curvature", "yaw_rate", "lateral_speed"}


def test_overflowing_numbers_are_clamped_not_crashed() -> None:
    """1e400 parses as infinity and a 400-digit integer overflows a float: both clamp to the bound."""
    msg = parse_message('{"type": "command", "speed": 1e400}', LIMITS)
    assert msg.command is not None and msg.command.speed == LIMITS.max_speed_m_s
    msg = parse_message('{"type": "command", "speed": -' + "9" * 400 + "}", LIMITS)
    assert msg.command is not None and msg.command.speed == -LIMITS.max_speed_m_s


def test_negative_zero_is_normalised() -> None:
    """-0.0 becomes 0.0, so a recorded schedule never carries a signed zero."""
    msg = parse_message('{"type": "command", "speed": -0.0, "curvature": -0.0}', LIMITS)
    assert msg.command is not None
    assert math.copysign(1.0, msg.command.speed) == 1.0
    assert math.copysign(1.0, msg.command.curvature) == 1.0


@pytest.mark.parametrize(("text", "code"), [
    ("not json", "bad-json"),
    ("{", "bad-json"),
    ("", "bad-json"),
    ("[1, 2]", "not-an-object"),
    ("42", "not-an-object"),
    ("null", "not-an-object"),
    ('{"speed": 0.1}', "unknown-type"),
    ('{"type": "fly"}', "unknown-type"),
    ('{"type": 7}', "unknown-type"),
    ('{"type": "command", "sped": 0.1}', "unknown-field"),
    ('{"type": "stop", "now": true}', "unknown-field"),
    ('{"type": "command", "speed": "fast"}', "bad-type"),
    ('{"type": "command", "speed": true}', "bad-type"),
    ('{"type": "command", "speed": [0.1]}', "bad-type"),
    ('{"type": "command", "speed": null}', "bad-type"),
    ('{"type": "command", "step": "yes"}', "bad-type"),
    ('{"type": "command", "speed": NaN}', "not-finite"),
    ('{"type": "command", "speed": Infinity}', "not-finite"),
    ('{"type": "command", "curvature": -Infinity}', "not-finite"),
    ('{"type": "push", "direction": "up"}', "bad-value"),
    ('{"type": "push", "direction_rad": 1e400}', "not-finite"),
    ('{"type": "push", "direction": "left", "direction_rad": 1.0}', "bad-value"),
    ('{"type": "push", "frame": "moon"}', "bad-value"),
    ('{"type": "push", "delta_v_m_s": -1}', "bad-value"),
    ('{"type": "ping", "id": {"a": 1}}', "bad-type"),
    ('{"type": "ping", "id": true}', "bad-type"),
])
def test_malformed_messages_are_rejected_with_a_code(text: str, code: str) -> None:
    """Each kind of malformed message is refused with its own error code."""
    assert _code(text) == code


def test_deep_nesting_is_rejected_not_a_crash() -> None:
    """A deeply nested array (recursion in the JSON parser) is a bad-json error."""
    assert _code("[" * 2000 + "]" * 2000) == "bad-json"


def test_oversized_and_binary_messages_are_rejected() -> None:
    """Text over the size limit and binary payloads are refused before any parsing."""
    big = json.dumps({"type": "ping", "id": "x" * MAX_MESSAGE_BYTES})
    assert _code(big) == "too-large"
    assert _code(b'{"type": "stop"}') == "binary"


def test_error_messages_say_what_is_wrong() -> None:
    """Messages name the field, the value and what is accepted."""
    with pytest.raises(ProtocolError, match=r"unknown field\(s\) in 'command': sped; known: speed, curvature"):
        parse_message('{"type": "command", "sped": 0.1}', LIMITS)
    with pytest.raises(ProtocolError, match="speed must be a number, got str 'fast'"):
        parse_message('{"type": "command", "speed": "fast"}', LIMITS)
    with pytest.raises(ProtocolError, match="unknown message type 'fly'; known: command, stop, push"):
        parse_message('{"type": "fly"}', LIMITS)
    err = ProtocolError("bad-json", "not valid JSON")
    assert err.to_message() == {"type": "error", "code": "bad-json", "message": "not valid JSON"}


def test_push_messages() -> None:
    """Named directions map to robot-frame angles; defaults and clamps apply to Δv and duration."""
    for name, angle in PUSH_DIRECTIONS_RAD.items():
        msg = parse_message(json.dumps({"type": "push", "direction": name}), LIMITS)
        assert msg.push is not None
        assert msg.push.direction_rad == angle
        assert msg.push.frame == "robot"
        assert msg.push.delta_v_m_s == LIMITS.default_push_delta_v_m_s
    msg = parse_message('{"type": "push", "direction_rad": 7.0, "frame": "world", "delta_v_m_s": 9, '
                        '"duration_s": 100}', LIMITS)
    assert msg.push is not None
    assert msg.push.direction_rad == pytest.approx(7.0 - 2 * math.pi)
    assert msg.push.delta_v_m_s == LIMITS.max_push_delta_v_m_s
    assert msg.push.duration_s == LIMITS.push_duration_range_s[1]
    assert set(msg.clamped) == {"delta_v_m_s", "duration_s"}


def test_simple_messages() -> None:
    """stop is a stop command; ping echoes its id; control messages carry nothing."""
    assert parse_message('{"type": "stop"}', LIMITS).command == Command.stop()
    assert parse_message('{"type": "ping", "id": 7}', LIMITS).ping_id == 7
    assert parse_message('{"type": "ping"}', LIMITS).ping_id is None
    assert parse_message('{"type": "take_control"}', LIMITS).kind == "take_control"
    assert parse_message('{"type": "reset"}', LIMITS).kind == "reset"


def test_state_frame_is_json_and_describes_the_robot() -> None:
    """A state frame of a walking robot holds finite numbers only and serialises as strict JSON."""
    sim = Simulator(commands=Command(speed=0.2, curvature=1.0))
    for _ in range(3000):
        sim.step()
    frame = state_frame(sim, steps=5)
    text = dumps(frame)
    back = json.loads(text)
    assert back["type"] == "state"
    assert back["mode"] == "walking"
    assert back["steps"] == 5
    assert back["time_s"] == pytest.approx(3.0)
    assert len(back["feet"]["left"]["sole"]) == 4
    assert len(back["support_polygon"]) >= 3
    assert back["commanded"]["speed"] == 0.2
    assert back["applied"]["speed"] == pytest.approx(0.2)
    assert back["heading_rad"] > 0.3                       # it turned left
    assert len(back["footprints"]) > 4
    assert len(text) < 8000


@pytest.mark.parametrize(("speed", "horizon_s", "length"), [(0.2, 1.0, 0.3), (0.25, 2.0, 0.5)])
def test_path_ahead_follows_the_applied_command(speed: float, horizon_s: float, length: float) -> None:
    """The path ahead spans max(v·horizon, 0.3 m) along the applied curvature (here a left circle)."""
    sim = Simulator(commands=Command(speed=speed, curvature=1.0))
    for _ in range(4000):
        sim.step()
    assert not sim.fell
    pts = path_ahead(sim, horizon_s=horizon_s)
    arc = sum(math.dist(a, b) for a, b in itertools.pairwise(pts))
    assert arc == pytest.approx(length, rel=0.02)
    (x0, y0), (x1, y1) = pts[0], pts[-1]
    h0 = sim.path.heading
    turn = math.remainder(math.atan2(y1 - y0, x1 - x0) - h0, 2 * math.pi)
    assert turn == pytest.approx(0.5 * length * sim.applied[1], rel=0.1)   # a chord turns by half the arc's angle

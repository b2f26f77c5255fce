"""``errors.require_in_ranges``: the one range check of the gain records."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest

from morphwalk.errors import ParameterError, require_in_ranges


@dataclass(frozen=True)
class _Gains:
    gain: object = 1.0
    period_s: object = 0.5


RANGES = (("gain", 0.0, 2.0), ("period_s", 0.1, 1.0))


def test_values_on_and_inside_the_closed_range_pass() -> None:
    for gain, period in ((0.0, 0.1), (2.0, 1.0), (1, 0.5)):
        require_in_ranges(_Gains(gain, period), "mine", RANGES)


@pytest.mark.parametrize(("gains", "message"), [
    (_Gains(gain=-0.5), "mine.gain = -0.5 is out of range: must be in [0, 2]"),
    (_Gains(period_s=2.0), "mine.period_s = 2.0 is out of range: must be in [0.1, 1]"),
    (_Gains(gain=math.nan), "mine.gain = nan is out of range"),
    (_Gains(gain=True), "mine.gain = True is out of range"),
    (_Gains(gain="1"), "mine.gain = '1' is out of range"),
    (_Gains(gain=None), "mine.gain = None is out of range"),
])
def test_a_bad_value_names_the_field_its_value_and_the_range(gains: _Gains, message: str) -> None:
    with pytest.raises(ParameterError) as info:
        require_in_ranges(gains, "mine", RANGES)
    assert str(info.value).startswith(message)


def test_no_section_prefix_and_optional_fields() -> None:
    with pytest.raises(ParameterError, match=r"^gain = 3\.0 is out of range"):
        require_in_ranges(_Gains(gain=3.0), "", RANGES)
    require_in_ranges(_Gains(gain=None), "", RANGES, optional=("gain",))
    with pytest.raises(ParameterError, match=r"^period_s = None"):
        require_in_ranges(_Gains(period_s=None), "", RANGES, optional=("gain",))

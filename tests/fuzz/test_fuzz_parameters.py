"""Fuzzing the parameters: any value in any field gives a valid Parameters or a named MorphwalkError.

Values include NaN, ±inf, negative and huge numbers, whole numbers where floats are expected and
the other way round, booleans, strings, None, lists and tables. A set of values that validates
must also run: a short walk ends normally or with a detected fall, never with another exception.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from morphwalk import Command, MorphwalkError, Parameters, Simulator
from morphwalk.parameters import _SECTIONS

#: Every dotted parameter name with its field metadata.
FIELDS: dict[str, dict[str, Any]] = {
    f"{section}.{f.name}": {"default": f.default, **f.metadata}
    for section, cls in _SECTIONS.items() for f in dataclasses.fields(cls)
}

#: A short run must not take long, whatever dt is: at most this many control steps.
MAX_RUN_STEPS = 3000

FUZZ = settings(max_examples=300, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])


def _near_range(name: str) -> st.SearchStrategy[Any]:
    """Numbers around and inside the field's valid range (so that many sets validate)."""
    meta = FIELDS[name]
    default = meta["default"]
    if isinstance(default, bool):
        return st.booleans()
    lo, hi = meta.get("lo", -math.inf), meta.get("hi", math.inf)
    lo_f = lo if math.isfinite(lo) else -1e3
    hi_f = hi if math.isfinite(hi) else 1e3
    span = max(hi_f - lo_f, 1e-6)
    edges = st.sampled_from([lo_f, hi_f, default, lo_f - 1e-12, hi_f + 1e-12, 0.5 * (lo_f + hi_f)])
    inside = st.floats(lo_f - 0.1 * span, hi_f + 0.1 * span, allow_nan=False)
    if isinstance(default, int):
        return st.one_of(st.integers(int(lo_f) - 2, min(int(hi_f) + 2, 10_000)), edges, inside)
    return st.one_of(edges, inside, st.floats(0.5 * default, 2.0 * default) if default > 0 else edges)


ANY_VALUE: st.SearchStrategy[Any] = st.one_of(
    st.floats(),                                   # includes nan, ±inf, negative zero, huge
    st.integers(-(10 ** 30), 10 ** 30),
    st.sampled_from([math.nan, math.inf, -math.inf, -1.0, 0.0, -0.0, 1e308, -1e308, 5e-324]),
    st.booleans(), st.none(), st.text(max_size=5),
    st.lists(st.floats(allow_nan=False), max_size=2), st.dictionaries(st.text(max_size=2), st.integers(), max_size=1),
    st.complex_numbers(max_magnitude=10),
)


@st.composite
def overrides(draw: st.DrawFn) -> dict[str, Any]:
    """One to four fields, each with a near-range or an arbitrary value."""
    names = draw(st.lists(st.sampled_from(sorted(FIELDS)), min_size=1, max_size=4, unique=True))
    return {n: draw(st.one_of(_near_range(n), ANY_VALUE) if draw(st.booleans()) else _near_range(n))
            for n in names}


def build(values: dict[str, Any]) -> Parameters | MorphwalkError:
    """Parameters with the overrides, or the MorphwalkError raised (any other exception propagates)."""
    try:
        return Parameters().with_overrides(values)
    except MorphwalkError as exc:
        return exc


def short_run(p: Parameters) -> None:
    """A walk of up to 1 s (at most :data:`MAX_RUN_STEPS` steps): it ends normally or with a fall."""
    duration = min(1.0, MAX_RUN_STEPS * p.simulation.dt_s)
    curvature = min(1.0, 0.5 * p.max_curvature_1_m)      # a command the geometry accepts (margins up to 0.99)
    result = Simulator(p, Command(speed=0.2, curvature=curvature)).run(duration, log=True)
    assert not result.interrupted
    assert result.fell or result.simulated_s == pytest.approx(duration, abs=2 * p.simulation.dt_s)
    if result.fell:
        assert result.fall_reason


@settings(FUZZ, max_examples=600)
@given(values=overrides())
def test_any_values_validate_or_name_the_field(values: dict[str, Any]) -> None:
    """Valid → Parameters holding the values (and a run); invalid → a MorphwalkError naming a field."""
    out = build(values)
    event(type(out).__name__)
    if isinstance(out, MorphwalkError):
        message = str(out)
        assert any(name in message for name in values), (values, message)
        return
    assert isinstance(out, Parameters)
    for name, value in values.items():
        section, _, key = name.partition(".")
        got = getattr(getattr(out, section), key)
        assert got == value and type(got) is type(FIELDS[name]["default"])
        assert isinstance(got, bool) or math.isfinite(got)
    short_run(out)


@FUZZ
@given(section=st.sampled_from(sorted(_SECTIONS)), key=st.sampled_from(sorted({n.split(".")[1] for n in FIELDS})),
       value=ANY_VALUE)
def test_section_constructors_reject_with_the_name(section: str, key: str, value: Any) -> None:
    """The section dataclasses themselves: a bad value raises a MorphwalkError naming ``section.key``."""
    cls = _SECTIONS[section]
    known = {f.name for f in dataclasses.fields(cls)}
    if key not in known:
        with pytest.raises(TypeError):   # an unknown keyword of a dataclass: Python's own error
            cls(**{key: value})
        with pytest.raises(MorphwalkError, match=f"{section}.{key}"):
            Parameters.from_dict({section: {key: value}})
        return
    try:
        cls(**{key: value})
    except MorphwalkError as exc:
        assert f"{section}." in str(exc)
        if "sole_width" not in key and "step_width" not in key and "foot_distance" not in key:
            assert f"{section}.{key}" in str(exc), str(exc)


#: An int beyond the float range (Python ints are unbounded; ``float(10**400)`` overflows).
HUGE_INT = 10 ** 400


@pytest.mark.parametrize("name", ["controller.com_height_m", "simulation.log_every"])
def test_int_beyond_float_range_is_a_parameter_error(name: str) -> None:
    """``name = 10**400`` must be a ParameterError naming the field."""
    with pytest.raises(MorphwalkError, match=name):
        Parameters().with_overrides({name: HUGE_INT})


_NAMES = st.sampled_from(sorted(_SECTIONS)) | st.sampled_from(sorted({n.split(".")[1] for n in FIELDS}))
STRUCTURES: st.SearchStrategy[Any] = st.recursive(
    ANY_VALUE | _NAMES,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(_NAMES | st.text(max_size=3), inner, max_size=3),
    max_leaves=8)


@FUZZ
@given(data=STRUCTURES)
def test_from_dict_on_garbage(data: Any) -> None:
    """``Parameters.from_dict`` on arbitrary nested structures: a Parameters or a MorphwalkError."""
    try:
        p = Parameters.from_dict(data)
    except MorphwalkError as exc:
        assert str(exc)
        return
    assert isinstance(p, Parameters)
    assert Parameters.from_dict(p.to_dict()) == p

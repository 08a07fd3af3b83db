"""Property tests of the validation layer (issue 12), with ``hypothesis``.

The property is the definition the README states for every boundary: an input either
works, giving finite values of the declared type, or raises the project's
:class:`~simulator._validation.ValidationError` with the parameter named. No input may
be silently converted (a ``str`` read as a number, ``"no"`` read as ``True``, ``2.9``
truncated to ``2``) and no other exception may escape.
"""

from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from simulator._validation import (
    ValidationError,
    check_bool,
    check_choice,
    check_int,
    check_range,
)
from simulator.params import (
    BearingParams,
    CombustionParams,
    ContactParams,
    ControlParams,
    EngineParams,
    FrictionParams,
    ModelOptions,
    OperatingPoint,
    SimulationParams,
    SolverParams,
    SurfaceParams,
    WearParams,
    from_mapping,
)

FAST = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

#: Anything a user might pass where a number belongs.
ANY_VALUE = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**12), max_value=10**12),
    st.booleans(),
    st.none(),
    st.text(max_size=6),
    st.just("0.03"),
    st.just("no"),
    st.lists(st.integers(0, 5), max_size=3),
    st.builds(np.float64, st.floats(-1e3, 1e3)),
    st.builds(np.int64, st.integers(-1000, 1000)),
    st.builds(np.bool_, st.booleans()),
)


def _is_real(v) -> bool:
    """The definition: a real number is a non-bool numbers.Real (numpy scalars included)."""
    return isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_)


@FAST
@given(value=ANY_VALUE, lo=st.floats(-1e6, 1e6), width=st.floats(0, 1e6))
def test_check_range_accepts_exactly_the_finite_reals_in_range(value, lo, width):
    """check_range returns float(value) iff value is a finite real in [lo, hi]; otherwise
    ValidationError naming the parameter and printing the range."""
    hi = lo + width
    ok = _is_real(value) and math.isfinite(float(value)) and lo <= float(value) <= hi
    if ok:
        out = check_range("p_name", value, lo, hi)
        assert type(out) is float and out == float(value)
    else:
        with pytest.raises(ValidationError, match=r"p_name.*\[") as ex:
            check_range("p_name", value, lo, hi)
        # the error is both kinds callers catch
        assert isinstance(ex.value, ValueError) and isinstance(ex.value, TypeError)


@FAST
@given(value=ANY_VALUE)
def test_check_int_never_truncates(value):
    """check_int accepts integers and integral floats only: int(value) == value exactly."""
    integral = _is_real(value) and math.isfinite(float(value)) and float(value) == math.floor(value)
    if integral and -(10**6) <= value <= 10**6:
        out = check_int("n_name", value, -(10**6), 10**6)
        assert type(out) is int and out == value
    else:
        with pytest.raises(ValidationError, match="n_name"):
            check_int("n_name", value, -(10**6), 10**6)


@FAST
@given(value=ANY_VALUE)
def test_check_bool_refuses_everything_but_bools(value):
    """A flag is a bool: no truthiness ("no" is not True, 1 is not True)."""
    if isinstance(value, bool | np.bool_):
        assert check_bool("flag", value) is bool(value)
    else:
        with pytest.raises(ValidationError, match="flag"):
            check_bool("flag", value)


def test_check_choice_matches_type_as_well_as_value():
    """True == 1 and "1" != 1 in Python; a choice must match in kind too."""
    assert check_choice("c", 2, {1, 2}) == 2
    assert check_choice("p", 720.0, {360.0, 720.0}) == 720.0
    for bad in (True, "2", [2], None):
        with pytest.raises(ValidationError, match="c="):
            check_choice("c", bad, {1, 2})


# --- parameter dataclasses ----------------------------------------------------------

DATACLASSES = (
    BearingParams,
    EngineParams,
    CombustionParams,
    FrictionParams,
    ControlParams,
    ContactParams,
    SolverParams,
    SurfaceParams,
    WearParams,
    ModelOptions,
)
FIELDS = [(cls, f.name) for cls in DATACLASSES for f in dataclasses.fields(cls)]


def _default(cls, name):
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    return f.default


def _values_for(default):
    """Values around the default (scaled, perturbed, integral or not) and anything else."""
    if isinstance(default, bool):
        return st.one_of(st.booleans(), ANY_VALUE)
    if isinstance(default, str):
        return st.one_of(
            st.sampled_from(
                [
                    "paper",
                    "mixed",
                    "long",
                    "short",
                    "finite",
                    "reynolds",
                    "coupled",
                    "mobility",
                    "x",
                ]
            ),
            ANY_VALUE,
        )
    if isinstance(default, tuple):
        return st.one_of(
            st.permutations([1, 2, 3, 4]).map(tuple),
            st.lists(st.one_of(st.integers(0, 5), st.floats(0, 5)), max_size=5),
            ANY_VALUE,
        )
    return st.one_of(
        st.floats(-3, 3).map(lambda k, d=default: d * 10**k),
        st.floats(0.5, 1.5).map(lambda k, d=default: d * k),
        st.just(-default if default else -1.0),
        ANY_VALUE,
    )


@FAST
@given(data=st.data())
def test_every_dataclass_field_works_or_is_refused_by_name(data):
    """Each field of each parameter dataclass: the instance stores a value of the field's
    declared kind (finite float, int, bool, str, tuple of ints), or ValidationError names
    the field (a joint check names both parameters)."""
    cls, name = data.draw(st.sampled_from(FIELDS))
    default = _default(cls, name)
    value = data.draw(_values_for(default))
    try:
        obj = cls(**{name: value})
    except ValidationError as exc:
        assert name in str(exc)
        return
    stored = getattr(obj, name)
    if isinstance(default, bool):
        assert type(stored) is bool and stored == value
    elif isinstance(default, int):
        assert type(stored) is int and stored == value
    elif isinstance(default, float):
        assert _is_real(stored) and math.isfinite(stored) and stored == value
    elif isinstance(default, str):
        assert type(stored) is str and stored == value
    else:
        assert tuple(stored) == tuple(value) and all(type(c) is int for c in stored)
        assert sorted(stored) == [1, 2, 3, 4]


@FAST
@given(speed=ANY_VALUE | st.floats(400, 7000), load=ANY_VALUE | st.floats(-10, 250))
def test_operating_point_is_two_real_numbers_in_the_box(speed, load):
    """OperatingPoint("3000", 110) was built and failed deep inside (issue 12)."""
    try:
        op = OperatingPoint(speed, load)
    except ValidationError as exc:
        assert ("speed_rpm" in str(exc)) or ("load_nm" in str(exc))
        return
    assert type(op.speed_rpm) is float and 500 <= op.speed_rpm <= 6000
    assert type(op.load_nm) is float and 0 <= op.load_nm <= 200


def test_the_issue_examples_are_refused_by_name():
    """The four type manglings the issue lists, each refused with its field named."""
    cases = [
        (lambda: BearingParams(viscosity="0.03"), "viscosity"),
        (lambda: ModelOptions(half_factor="no"), "half_factor"),
        (lambda: EngineParams(firing_order=(1, 3, 4, 2.9)), "firing_order"),
        (lambda: SolverParams(warmup_cycles=1.5), "warmup_cycles"),
        (lambda: OperatingPoint("3000", 110), "speed_rpm"),
        (lambda: SimulationParams(name=3), "name"),
    ]
    for make, name in cases:
        with pytest.raises(ValidationError, match=name):
            make()


def test_mappings_from_json_keep_working():
    """JSON turns tuples into lists and may write 2.0 for 2: both are the same value."""
    p = from_mapping(EngineParams, {"firing_order": [1, 3, 4, 2], "monitored_cylinder": 2.0})
    assert p.firing_order == (1, 3, 4, 2) and type(p.monitored_cylinder) is int
    s = SolverParams(max_steps=1e6)
    assert s.max_steps == 1_000_000 and type(s.max_steps) is int

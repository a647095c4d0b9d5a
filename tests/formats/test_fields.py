"""exgrasp.formats.fields: the public field validators; every error is one line naming file, field, value."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.formats.fields import (
    MISSING,
    Ctx,
    as_number,
    as_object,
    as_string,
    as_unit_normal,
    as_vector,
    bounded,
    check_keys,
    is_number,
    norms,
    short,
)
from exgrasp.tol import LIMITS

CTX = Ctx("f.json").at("contacts").at(2).at("normal")


def test_ctx_paths_and_odd_keys():
    assert CTX.where == "f.json: contacts[2].normal"
    assert Ctx("f.json").where == "f.json"
    assert Ctx("f.json").at(0).where == "f.json: [0]"
    odd = Ctx("f.json").at("contacts").at("a b\nc")
    assert odd.where == 'f.json: contacts["a b\\nc"]'  # JSON notation, still one line
    assert "\n" not in odd.where
    long_key = Ctx("f").at("x" * 100).where  # over 60 characters: JSON, cut to 40
    assert long_key == 'f: ["' + "x" * 36 + '...]'


def test_fail_error_and_warn_name_the_field():
    assert str(CTX.fail("3 finite numbers", [1, "a"])) == (
        'f.json: contacts[2].normal: expected 3 finite numbers, got [1, "a"]')
    assert isinstance(CTX.error("odd"), InputError)
    assert str(CTX.error("odd")) == "f.json: contacts[2].normal: odd"
    with pytest.warns(ExgraspWarning, match=r"^f.json: contacts\[2\].normal: hm$"):
        CTX.warn("hm")


def test_short():
    assert short(MISSING) == "nothing (the field is missing)"
    assert short("a\nb") == '"a\\nb"'
    assert short(float("nan")) == "NaN" and short(float("inf")) == "Infinity"
    assert short({1, 2}) in ("{1, 2}", "{2, 1}")  # not JSON: repr
    text = short(list(range(100)), limit=20)
    assert len(text) == 20 and text.endswith("...")
    assert short({"a": [1, 2]}) == '{"a": [1, 2]}'


@pytest.mark.parametrize(("value", "kwargs", "message"), [
    (True, {}, "expected a finite number of magnitude <= 1e+12, got true"),
    ("1", {}, 'expected a finite number of magnitude <= 1e+12, got "1"'),
    (float("nan"), {}, "got NaN"),
    (2e12, {}, "got 2000000000000.0"),
    (0, {"minimum": 0, "exclusive": True}, "expected a finite number > 0, got 0"),
    (-1, {"minimum": 0}, "expected a finite number >= 0, got -1"),
    (1.5, {"integer": True}, "expected an integer of magnitude <= 1e+12, got 1.5"),
    (11, {"integer": True, "minimum": 1, "maximum": 10}, "expected an integer >= 1 and <= 10"),
    (10, {"maximum": 10, "exclusive_max": True}, "expected a finite number < 10, got 10"),
])
def test_as_number_refuses(value, kwargs, message):
    with pytest.raises(InputError) as info:
        as_number(CTX, value, **kwargs)
    assert str(info.value).startswith("f.json: contacts[2].normal: ")
    assert message in str(info.value) and "\n" not in str(info.value)


@given(st.floats(-LIMITS.magnitude, LIMITS.magnitude, allow_nan=False) | st.integers(-10**12, 10**12))
def test_as_number_accepts_every_finite_number_within_the_limit(x):
    got = as_number(CTX, x)
    assert isinstance(got, float) and got == float(x)
    assert is_number(x) and bounded(x)


def test_as_number_integers_and_huge_ints():
    assert as_number(CTX, 3.0, integer=True) == 3 and isinstance(as_number(CTX, 3, integer=True),
                                                                 int)
    assert not bounded(10**400) and not bounded(True)  # compared exactly, never via float
    with pytest.raises(InputError, match="magnitude <= 1e"):
        as_number(CTX, 10**400)


def test_as_vector_object_string():
    assert_allclose(as_vector(CTX, [1, 2.5, -3]), [1.0, 2.5, -3.0], rtol=0, atol=0)
    assert as_vector(CTX, [1, 2], n=2).dtype == np.float64
    for bad in ([1, 2], [1, 2, None], (1, 2, 3), [1, 2, True], [1, 2, 1e13], "abc"):
        with pytest.raises(InputError, match=r"^f.json: contacts\[2\].normal: expected 3 finite"):
            as_vector(CTX, bad)
    assert as_object(CTX, {"a": 1}) == {"a": 1}
    with pytest.raises(InputError, match="expected a JSON object, got \\[\\]"):
        as_object(CTX, [])
    assert as_string(CTX, "x") == "x"
    with pytest.raises(InputError, match="expected a string of at most 3 characters"):
        as_string(CTX, "abcd", limit=3)
    with pytest.raises(InputError, match="got 5"):
        as_string(CTX, 5)


def test_check_keys_names_the_unknown_key_and_the_allowed_ones():
    check_keys(Ctx("g.json"), {"a": 1, "b": 2}, {"a", "b", "c"})
    with pytest.raises(InputError) as info:
        check_keys(Ctx("g.json").at("model"), {"a": 1, "zz": 2}, {"b", "a"})
    assert str(info.value) == 'g.json: model.zz: unknown field "zz"; expected one of a, b'


@given(st.lists(st.floats(-1e300, 1e300, allow_nan=False, allow_infinity=False), min_size=3,
                max_size=3), st.integers(-300, 300))
def test_norms_without_underflow_or_overflow(v, exponent):
    with np.errstate(over="ignore", under="ignore"):
        x = np.array(v) * 10.0**exponent
    if not np.isfinite(x).all():
        x = np.array(v)
    expected = math.hypot(*x)  # exact-rounded reference, no overflow
    assert_allclose(norms(x[None])[0], expected, rtol=1e-14, atol=1e-300)  # atol: subnormals


def test_as_unit_normal():
    assert_allclose(as_unit_normal(CTX, [0, 0, 1]), [0, 0, 1], rtol=0, atol=0)
    with pytest.warns(ExgraspWarning, match=r"normal has length 2; normalised to unit length"):
        assert_allclose(as_unit_normal(CTX, [0, 2, 0]), [0, 1, 0], rtol=0, atol=0)
    with pytest.raises(InputError, match=r"expected a nonzero normal vector, got \[0, 0, 0\]"):
        as_unit_normal(CTX, [0, 0, 0])
    import warnings

    with warnings.catch_warnings():  # within TOL.unit_normal: silently normalised
        warnings.simplefilter("error")
        n = as_unit_normal(CTX, [0.577, 0.577, 0.577])
    assert_allclose(np.linalg.norm(n), 1.0, rtol=1e-15)

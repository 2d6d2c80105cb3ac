"""The safe expression parser: what it refuses, and exact values and derivatives."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robopt.errors import InputError
from robopt.paths import ExpressionPath, compile_expression
from robopt.paths.expression import MAX_DEPTH, MAX_LENGTH

REFUSED = {
    "__import__('os')": "calling '__import__'",
    "u.__class__": "attribute access",
    "9**9**9": "exponent",
    "2**1000": "exponent",
    "u**-101": "exponent",
    "(lambda: 1)()": "lambda",
    "'a'": "strings",
    "[1][0]": "subscripts",
    "[u for u in x]": "comprehensions",
    "os": "the name 'os'",
    "np.sin(u)": "attribute access",
    "eval('1')": "calling 'eval'",
    "sin(u, 2)": "sin\\(\\) with 2 arguments",
    "hypot(u)": "hypot\\(\\) with 1 arguments",
    "u if u else 1": "conditional",
    "u < 1": "comparisons",
    "u % 2": "the operator Mod",
    "u // 2": "the operator FloorDiv",
    "1j * u": "constant 1j",
    "True + u": "constant True",
    "1e999": "non-finite",
    "u +": "valid expression",
    "": "non-empty",
    "u" + "+u" * 300: f"at most {MAX_LENGTH} characters",
    "-" * (MAX_DEPTH + 1) + "u": "nesting deeper",
}


@pytest.mark.parametrize("text", sorted(REFUSED))
def test_refused(text):
    with pytest.raises(InputError, match=REFUSED[text]) as info:
        compile_expression(text, field="x", source="demo.toml")
    assert info.value.field == "x" and info.value.source == "demo.toml"
    assert "allowed" in str(info.value) or "at most" in str(info.value) or "non-empty" in str(info.value) \
        or "valid expression" in str(info.value)


def test_non_string_refused():
    with pytest.raises(InputError, match="expression string"):
        compile_expression(3.0, field="x")


def test_non_finite_over_range_refused():
    with pytest.raises(InputError, match="finite values"):
        compile_expression("log(u - 0.5)", field="y", check_range=(0.0, 1.0))
    with pytest.raises(InputError, match="finite values"):
        compile_expression("(10**100)**100 * u", check_range=(0.0, 1.0))  # overflows to inf
    compile_expression("log(u - 0.5)", check_range=(0.6, 1.0))  # fine on this range


def test_constants_and_broadcasting():
    f = compile_expression("2*pi + e")
    assert f.constant == pytest.approx(2 * math.pi + math.e)
    v, d, dd = f.jet(np.linspace(0, 1, 4))
    np.testing.assert_allclose(v, 2 * math.pi + math.e)
    assert d.shape == dd.shape == (4,) and not d.any() and not dd.any()


# Each case: expression, value f(t), f'(t), f''(t) written out by hand.
CASES = [
    ("sin(2*u)", lambda t: np.sin(2 * t), lambda t: 2 * np.cos(2 * t), lambda t: -4 * np.sin(2 * t)),
    ("u**3 - 2*u", lambda t: t**3 - 2 * t, lambda t: 3 * t**2 - 2, lambda t: 6 * t),
    ("exp(-u)/u", lambda t: np.exp(-t) / t, lambda t: -np.exp(-t) * (t + 1) / t**2,
     lambda t: np.exp(-t) * (t**2 + 2 * t + 2) / t**3),
    ("2**u", lambda t: 2**t, lambda t: np.log(2) * 2**t, lambda t: np.log(2) ** 2 * 2**t),
    ("sqrt(1 + u**2)", lambda t: np.sqrt(1 + t**2), lambda t: t / np.sqrt(1 + t**2),
     lambda t: (1 + t**2) ** -1.5),
    ("atan2(u, 1 - u)", lambda t: np.arctan2(t, 1 - t), lambda t: 1 / (t**2 + (1 - t) ** 2),
     lambda t: -(4 * t - 2) / (t**2 + (1 - t) ** 2) ** 2),
    ("hypot(u, 2)", lambda t: np.hypot(t, 2), lambda t: t / np.hypot(t, 2), lambda t: 4 / np.hypot(t, 2) ** 3),
    ("log10(u)", lambda t: np.log10(t), lambda t: 1 / (t * np.log(10)), lambda t: -1 / (t**2 * np.log(10))),
    ("tan(u) + atan(u)", lambda t: np.tan(t) + np.arctan(t), lambda t: 1 / np.cos(t) ** 2 + 1 / (1 + t**2),
     lambda t: 2 * np.tan(t) / np.cos(t) ** 2 - 2 * t / (1 + t**2) ** 2),
    ("asin(u/2) + acos(u/3)", lambda t: np.arcsin(t / 2) + np.arccos(t / 3),
     lambda t: 1 / np.sqrt(4 - t**2) - 1 / np.sqrt(9 - t**2),
     lambda t: t / (4 - t**2) ** 1.5 - t / (9 - t**2) ** 1.5),
    ("tanh(u)*cosh(u) - sinh(u)", lambda t: 0 * t, lambda t: 0 * t, lambda t: 0 * t),
    ("max(u, 0.5) + min(u, 0.5, 0.7)", lambda t: np.maximum(t, .5) + np.minimum(t, .5),
     lambda t: 1.0 + 0 * t, lambda t: 0 * t),
    ("abs(u - 0.5)", lambda t: np.abs(t - .5), lambda t: np.sign(t - .5), lambda t: 0 * t),
    ("-u**0.5", lambda t: -np.sqrt(t), lambda t: -0.5 / np.sqrt(t), lambda t: 0.25 * t**-1.5),
]


@pytest.mark.parametrize("text, f, f1, f2", CASES, ids=[c[0] for c in CASES])
def test_values_and_exact_derivatives(text, f, f1, f2):
    t = np.array([0.1, 0.3, 0.45, 0.55, 0.9, 1.3])
    v, d, dd = compile_expression(text).jet(t)
    np.testing.assert_allclose(v, f(t), rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(d, f1(t), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(dd, f2(t), rtol=1e-12, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(a=st.floats(-3, 3), b=st.floats(-3, 3), c=st.floats(0.5, 3), t=st.floats(0.05, 2.0))
def test_derivatives_match_finite_differences(a, b, c, t):
    f = compile_expression(f"{a!r}*sin({c!r}*u) + {b!r}*u**2*exp(-u) + log({c!r} + u)")
    # central differences, h = 1e-4, with |f'''| <= 81 and |f''''| <= 250 here:
    # truncation h^2 |f'''| / 6 < 2e-7 for the first difference, and
    # h^2 |f''''| / 12 + 4 eps |f| / h^2 < 2e-6 for the second
    h = 1e-4
    v = f(np.array([t - h, t, t + h]))
    _, d, dd = f.jet(np.array([t]))
    assert d[0] == pytest.approx((v[2] - v[0]) / (2 * h), abs=1e-6)
    assert dd[0] == pytest.approx((v[2] - 2 * v[1] + v[0]) / h**2, abs=1e-5)


def test_expression_path_maps_range_onto_unit_parameter():
    # The thesis ellipse written as expressions over u in [0, 2 pi].
    path = ExpressionPath("2.65 + 0.85*cos(u)", "0.7*sin(u)", (0.0, 2 * math.pi))
    assert path.closed
    u = np.linspace(0, 1, 9)
    phi = 2 * math.pi * u
    np.testing.assert_allclose(path.point(u), np.column_stack((2.65 + 0.85 * np.cos(phi), 0.7 * np.sin(phi))),
                               atol=1e-15)
    np.testing.assert_allclose(path.derivative(u, 1),
                               2 * math.pi * np.column_stack((-0.85 * np.sin(phi), 0.7 * np.cos(phi))), atol=1e-14)
    np.testing.assert_allclose(path.derivative(u, 2),
                               -(2 * math.pi) ** 2 * np.column_stack((0.85 * np.cos(phi), 0.7 * np.sin(phi))),
                               atol=1e-13)


def test_expression_path_closed_must_hold():
    with pytest.raises(InputError, match="closed"):
        ExpressionPath("u", "u**2", closed=True)
    with pytest.raises(InputError, match="u_range"):
        ExpressionPath("u", "u", (1.0, 1.0))

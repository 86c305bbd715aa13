"""Objective expressions: one definition, evaluated on numpy arrays and CasADi symbols alike."""

import casadi as ca
import numpy as np
import pytest

from exoopt.optimize.core.expression import ExpressionError, parse_expression

NAMES = ("a0x", "a0y", "a1", "a2", "a3")


def test_numpy_and_casadi_agree():
    rng = np.random.default_rng(3)
    e = parse_expression("a1 + 2*a2 - sqrt(abs(a3)) + cos(a0x/57.3)**2 / (1 + a0y)", NAMES)
    assert e.names == ("a1", "a2", "a3", "a0x", "a0y")
    X = rng.uniform(0, 90, (20, 5))
    num = e.numpy({n: X[:, i] for i, n in enumerate(NAMES)})
    s = ca.SX.sym("x", 5)
    f = ca.Function("f", [s], [e.casadi({n: s[i] for i, n in enumerate(NAMES)})])
    sym = np.array([float(f(x)) for x in X])
    np.testing.assert_allclose(num, sym, rtol=1e-12)


def test_hand_value():
    e = parse_expression("a1 + a2", NAMES)
    assert e.numpy({"a1": 30.0, "a2": 45.5}) == 75.5


@pytest.mark.parametrize("text", ["", "a1 +", "a1 and a2", "a1.real", "open('x')", "'s'", "a1 if a2 else a3", "b1"])
def test_rejected(text):
    with pytest.raises(ExpressionError):
        parse_expression(text, NAMES)


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("1/0", "'1 / 0' divides by zero"),
        ("a1 + 9**9**9", "'9 ** 9 ** 9' overflows"),
        ("a1 * (2.0 ** 2000)", "'2.0 ** 2000' overflows"),
        ("a1 + sqrt(-1)", "'sqrt(-1)' is not a number"),
        ("a1 + (1 - 1) ** -1", "divides by zero"),
        ("a1 * 10**400", "overflows"),
        ("a1 + 1e308 * 10", "'1e+308 * 10' overflows"),
    ],
)
def test_a_constant_part_that_overflows_or_divides_by_zero_is_refused_when_read(text, needle):
    with pytest.raises(ExpressionError, match="constant part") as e:
        parse_expression(text, NAMES)
    assert needle in str(e.value) and text in str(e.value) and "\n" not in str(e.value)


def test_constants_that_are_numbers_stay():
    e = parse_expression("a1 * 2**3 - 1/4", NAMES)
    assert e.numpy({"a1": np.array([1.0, 2.0])}).tolist() == [7.75, 15.75]


@pytest.mark.parametrize(
    "text",
    [" + ".join(["a1"] * 20_000), "(" * 300 + "a1" + ")" * 300, "-" * 20_000 + "a1", "a1" + "**a1" * 20_000],
)
def test_huge_or_deep_expressions_are_one_line_not_a_traceback(text):
    with pytest.raises(ExpressionError) as e:
        parse_expression(text, NAMES)
    msg = str(e.value)
    assert "\n" not in msg and len(msg) < 300 and ("too long" in msg or "too deeply nested" in msg)


def test_a_long_sum_that_fits_is_evaluated():
    e = parse_expression(" + ".join(["a1"] * 90) + " - a2", NAMES)
    assert e.numpy({"a1": 2.0, "a2": 5.0}) == 175.0


def test_non_finite_values_at_designs_are_returned_without_warnings():
    import warnings

    e = parse_expression("a1 ** 1000 + sqrt(a2)", NAMES)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        v = e.numpy({"a1": np.array([2.0, 63.8, 1.0]), "a2": np.array([1.0, 1.0, -1.0])})
    assert v[0] == 2.0**1000 + 1 and v[1] == np.inf and np.isnan(v[2])

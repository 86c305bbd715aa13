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


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "expression '' is empty"),
        ("   ", "expression '   ' is empty"),
        (None, "expression None is empty"),
        ("a1 +", "expression 'a1 +' is not valid arithmetic"),
        ("'s'", "expression \"'s'\": 's' is not a number"),
        ("a1 + True", "expression 'a1 + True': True is not a number"),
        ("b1", "expression 'b1': unknown variable 'b1' (known: a0x, a0y, a1, a2, a3)"),
        ("a1 & a2", "expression 'a1 & a2': operator BitAnd is not allowed"),
        ("not a1", "expression 'not a1': UnaryOp is not allowed"),
        ("a1.real", "expression 'a1.real': Attribute is not allowed"),
        ("exp(a1)", "expression 'exp(a1)': only sin, cos, sqrt, abs may be called"),
        ("sqrt(a1, a2)", "expression 'sqrt(a1, a2)': sqrt takes one argument"),
        # the constant part named is the innermost that fails, inside a call too
        ("a1 + sqrt(1/0)", "expression 'a1 + sqrt(1/0)': the constant part '1 / 0' divides by zero"),
        # an infinite literal, and an integer too large for a double
        ("a1 + 1e999", "expression 'a1 + 1e999': the constant part '1e309' overflows"),
        pytest.param(
            "a1 + 1" + "0" * 400,
            "expression 'a1 + 1" + "0" * 400 + "': the constant part '1" + "0" * 39 + "...' overflows",
            id="a1 + 1e400 as an integer",
        ),
    ],
)
def test_every_refusal_has_its_exact_message(text, message):
    with pytest.raises(ExpressionError) as e:
        parse_expression(text, NAMES)
    assert str(e.value) == message


def test_long_texts_and_parts_are_shortened_beyond_60_characters():
    # the expression: shown whole up to 60 characters, else its first 40 and its length
    text60, text61 = "a1 + " * 11 + "a2 + ", "a1 + " * 11 + "a2 +  "
    with pytest.raises(ExpressionError) as e:
        parse_expression(text60, NAMES)
    assert str(e.value) == f"expression {text60!r} is not valid arithmetic"
    with pytest.raises(ExpressionError) as e:
        parse_expression(text61, NAMES)
    assert str(e.value) == f"expression {text61[:40] + '... (61 characters)'!r} is not valid arithmetic"
    # the constant part likewise: whole up to 60 characters, else its first 40 and "..."
    part60 = "(11 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1) / 0"
    part61 = "(111 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1) / 0"
    assert (len(part60), len(part61)) == (60, 61)
    for part, shown in ((part60, part60), (part61, part61[:40] + "...")):
        with pytest.raises(ExpressionError) as e:
            parse_expression(f"a1 + {part}", NAMES)
        assert str(e.value) == f"expression 'a1 + {part}': the constant part {shown!r} divides by zero"


@pytest.mark.parametrize(
    ("fits", "too_deep"),
    [
        (" + ".join(["a1"] * 201), " + ".join(["a1"] * 202)),  # left operands: 200 and 201 deep
        ("a1" + "**a1" * 200, "a1" + "**a1" * 201),  # right operands
        ("-" * 200 + "a1", "-" * 201 + "a1"),  # unary operands
        ("-" * 150 + "sqrt(" * 50 + "a1" + ")" * 50, "-" * 150 + "sqrt(" * 51 + "a1" + ")" * 51),  # arguments
    ],
)
def test_nesting_is_counted_up_to_max_depth_for_every_kind_of_operand(fits, too_deep):
    import sys

    from exoopt.optimize.core.expression import MAX_DEPTH

    assert MAX_DEPTH == 200
    # room for the frames a call wrapper adds per level (scripts/mutation.py runs this under mutmut's)
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10_000))
    try:
        assert parse_expression(fits, NAMES).names == ("a1",)
        with pytest.raises(ExpressionError, match="too deeply nested"):
            parse_expression(too_deep, NAMES)
    finally:
        sys.setrecursionlimit(limit)


def test_unary_operators_and_functions_by_hand():
    vals = {"a1": 4.0, "a2": -2.5}
    assert parse_expression("+a1", NAMES).numpy(vals) == 4.0
    assert parse_expression("-sqrt(a1)", NAMES).numpy(vals) == -2.0
    assert parse_expression("-abs(a2) + cos(0) * sin(0)", NAMES).numpy(vals) == -2.5
    s = ca.SX.sym("a1")
    f = ca.Function("f", [s], [parse_expression("+a1 - sqrt(a1)", NAMES).casadi({"a1": s})])
    assert float(f(9.0)) == 6.0


def test_python_numbers_at_designs_overflow_to_inf_not_an_exception():
    # the constants are numpy doubles, so plain floats at a design overflow or divide as numpy does
    assert parse_expression("a1 ** 1000", NAMES).numpy({"a1": 63.8}) == np.inf
    assert parse_expression("a1 / (a2 - 2)", NAMES).numpy({"a1": 1.0, "a2": 2.0}) == np.inf

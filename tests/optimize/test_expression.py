"""Objective expressions: one definition, evaluated on numpy arrays and CasADi symbols alike."""

import casadi as ca
import numpy as np
import pytest

from exoopt.optimize.expression import ExpressionError, parse_expression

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

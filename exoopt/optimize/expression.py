"""Objective expressions over design-variable names, e.g. ``"a1 + a2"``.

An expression is parsed once into a small syntax tree (numbers, variable names,
``+ - * / **``, unary minus and the functions listed in `FUNCTIONS`) and
evaluated on numpy arrays (a whole population at once) or on CasADi symbols
(for IPOPT) through `exoopt.ops`, so that the objective is written once.
Variables take the value they have in the problem file's units (degrees for
angles, mm for lengths).
"""

from __future__ import annotations

import ast
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from exoopt.ops import CASADI, NUMPY, Ops

#: Functions an expression may call, by name -> the `exoopt.ops.Ops` attribute.
FUNCTIONS = {"sin": "sin", "cos": "cos", "sqrt": "sqrt", "abs": "fabs"}

_BINARY: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}


class ExpressionError(ValueError):
    """An expression that is not arithmetic over the known variable names."""


@dataclass(frozen=True)
class Expression:
    """A parsed arithmetic expression.

    Attributes
    ----------
    text : str
        The source text.
    names : tuple of str
        Variable names it uses, in first-appearance order.
    """

    text: str
    names: tuple[str, ...]
    _tree: ast.expr

    def evaluate(self, values: Mapping[str, Any], ops: Ops = NUMPY) -> Any:
        """Value of the expression for ``values`` (name -> number, array or symbol)."""
        return _eval(self._tree, values, ops)

    def numpy(self, values: Mapping[str, Any]) -> Any:
        return self.evaluate(values, NUMPY)

    def casadi(self, values: Mapping[str, Any]) -> Any:
        return self.evaluate(values, CASADI)


def parse_expression(text: str, allowed: tuple[str, ...] | list[str]) -> Expression:
    """Parse ``text``; raises `ExpressionError` naming what is not allowed.

    Parameters
    ----------
    text : str
        Arithmetic over names in ``allowed``, numbers, ``+ - * / **``, parentheses and
        ``sin cos sqrt abs`` (arguments of sin and cos in radians).
    allowed : sequence of str
        The variable names the expression may use.
    """
    if not isinstance(text, str) or not text.strip():
        raise ExpressionError(f"expression {text!r} is empty")
    try:
        tree = ast.parse(text.strip(), mode="eval").body
    except SyntaxError:
        raise ExpressionError(f"expression {text!r} is not valid arithmetic") from None
    names: list[str] = []

    def check(node: ast.AST) -> None:
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, int | float):
                raise ExpressionError(f"expression {text!r}: {node.value!r} is not a number")
        elif isinstance(node, ast.Name):
            if node.id not in allowed:
                raise ExpressionError(
                    f"expression {text!r}: unknown variable {node.id!r} (known: {', '.join(allowed)})"
                )
            if node.id not in names:
                names.append(node.id)
        elif isinstance(node, ast.BinOp):
            if type(node.op) not in _BINARY:
                raise ExpressionError(f"expression {text!r}: operator {type(node.op).__name__} is not allowed")
            check(node.left)
            check(node.right)
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
            check(node.operand)
        elif isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS or node.keywords:
                raise ExpressionError(f"expression {text!r}: only {', '.join(FUNCTIONS)} may be called")
            if len(node.args) != 1:
                raise ExpressionError(f"expression {text!r}: {node.func.id} takes one argument")
            check(node.args[0])
        else:
            raise ExpressionError(f"expression {text!r}: {type(node).__name__} is not allowed")

    check(tree)
    return Expression(text.strip(), tuple(names), tree)


def _eval(node: ast.expr, values: Mapping[str, Any], ops: Ops) -> Any:
    if isinstance(node, ast.Constant):
        return float(node.value)  # type: ignore[arg-type]
    if isinstance(node, ast.Name):
        return values[node.id]
    if isinstance(node, ast.BinOp):
        return _BINARY[type(node.op)](_eval(node.left, values, ops), _eval(node.right, values, ops))
    if isinstance(node, ast.UnaryOp):
        v = _eval(node.operand, values, ops)
        return -v if isinstance(node.op, ast.USub) else v
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        return getattr(ops, FUNCTIONS[node.func.id])(_eval(node.args[0], values, ops))
    raise ExpressionError(f"cannot evaluate {ast.dump(node)}")  # unreachable after parse_expression

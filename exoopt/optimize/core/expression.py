"""Objective expressions over design-variable names, e.g. ``"a1 + a2"``.

An expression is parsed once into a small syntax tree (numbers, variable names,
``+ - * / **``, unary minus and the functions listed in `FUNCTIONS`) and
evaluated on numpy arrays (a whole population at once) or on CasADi symbols
(for IPOPT) through `exoopt.ops`, so that the objective is written once.
Variables take the value they have in the problem file's units (degrees for
angles, mm for lengths).

An expression is checked when it is read: a constant part (one without variables) that
overflows, divides by zero or is not a number (``1/0``, ``9**9**9``, ``sqrt(-1)``) is
refused, and so is an expression nested deeper than `MAX_DEPTH` operators (a sum of
thousands of terms). At designs, the numpy value may still be non-finite (``a1 ** 1000``,
``sqrt(-a1)``): it is returned as such, without warnings, for the problem to refuse or rank
as infeasible.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from exoopt.ops import CASADI, NUMPY, Ops

#: Deepest nesting of operators an expression may have (a sum of ``n`` terms nests ``n - 1``).
MAX_DEPTH = 200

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
        """The value on numpy arrays; non-finite where it overflows or is undefined (no warnings)."""
        with np.errstate(all="ignore"):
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
    shown = text if len(text) <= 60 else text[:40] + f"... ({len(text):,} characters)"
    too_big = ExpressionError(
        f"expression {shown!r} is too long or too deeply nested to read (at most {MAX_DEPTH} nested operators)"
    )
    try:
        tree = ast.parse(text.strip(), mode="eval").body
    except (RecursionError, MemoryError):
        raise too_big from None
    except SyntaxError as exc:
        if "too many nested" in str(exc):
            raise too_big from None
        raise ExpressionError(f"expression {shown!r} is not valid arithmetic") from None
    names: list[str] = []

    def check(node: ast.AST, depth: int = 0) -> None:
        if depth > MAX_DEPTH:
            raise too_big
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
            check(node.left, depth + 1)
            check(node.right, depth + 1)
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
            check(node.operand, depth + 1)
        elif isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS or node.keywords:
                raise ExpressionError(f"expression {text!r}: only {', '.join(FUNCTIONS)} may be called")
            if len(node.args) != 1:
                raise ExpressionError(f"expression {text!r}: {node.func.id} takes one argument")
            check(node.args[0], depth + 1)
        else:
            raise ExpressionError(f"expression {text!r}: {type(node).__name__} is not allowed")

    try:
        check(tree)
    except RecursionError:
        raise too_big from None
    _check_constants(tree, text)
    return Expression(text.strip(), tuple(names), tree)


def _variables_in(node: ast.AST) -> bool:
    """Whether ``node`` uses a variable (a function's name is not one)."""
    if isinstance(node, ast.Name):
        return True
    if isinstance(node, ast.Call):
        return any(_variables_in(a) for a in node.args)
    return any(_variables_in(c) for c in ast.iter_child_nodes(node))


def _check_constants(tree: ast.expr, text: str) -> None:
    """Refuse a constant part of ``tree`` that overflows, divides by zero or is not a number."""

    def fail(node: ast.AST, what: str) -> ExpressionError:
        part = ast.unparse(node)
        part = part if len(part) <= 60 else part[:40] + "..."
        return ExpressionError(f"expression {text!r}: the constant part {part!r} {what}")

    def value(node: ast.expr) -> None:
        try:
            with np.errstate(all="raise"):
                v = float(np.float64(_eval(node, {}, NUMPY)))
        except (FloatingPointError, ZeroDivisionError) as exc:
            msg = str(exc)
            if "divide" in msg or isinstance(exc, ZeroDivisionError):
                raise fail(node, "divides by zero") from None
            if "overflow" in msg:
                raise fail(node, "overflows") from None
            raise fail(node, "is not a number") from None
        except OverflowError:
            raise fail(node, "overflows") from None
        if math.isnan(v):
            raise fail(node, "is not a number")
        if math.isinf(v):
            raise fail(node, "overflows")

    def visit(node: ast.expr) -> None:
        # innermost first, so that the part named is the one that fails
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.expr) and not (isinstance(node, ast.Call) and child is node.func):
                visit(child)
        if not _variables_in(node):
            value(node)

    visit(tree)


def _eval(node: ast.expr, values: Mapping[str, Any], ops: Ops) -> Any:
    if isinstance(node, ast.Constant):
        return np.float64(node.value) if ops is NUMPY else float(node.value)  # type: ignore[arg-type]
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

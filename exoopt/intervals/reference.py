"""A rigorous reference enclosure on one box, in Arb's ball arithmetic (python-flint).

Each operation's exact range over its argument intervals is bounded by Arb at
`PRECISION` bits from its values at the arguments' end points (and at the extrema the
interval holds), so the result is the natural interval extension in exact arithmetic up
to a relative ``2**-PRECISION``; it is rounded outward to doubles only at the end. It
follows the same conventions as the numpy kernels (domain clipping, ``[-inf, inf]`` for
a divisor holding 0, ``[-pi, pi]`` for ``atan2`` over the origin or the branch cut,
``{0, 1}`` for logic) but shares no code with them.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Bits of Arb's working precision.
PRECISION = 256

_NAN = None  # an undefined interval


def _flint() -> Any:
    try:
        import flint
    except ImportError as e:  # pragma: no cover - exercised only without the extra
        raise ImportError("the reference enclosure needs python-flint: pip install 'exoopt[certify]'") from e
    return flint


class _Ctx:
    """Arb helpers at the working precision (``lo``, ``hi`` are exact arbs or +-inf)."""

    def __init__(self, flint: Any) -> None:
        self.arb = flint.arb
        self.inf = math.inf  # infinite bounds stay Python floats (Arb's infinities are balls)
        self.pi = flint.arb.pi()

    def num(self, x: float) -> Any:
        return x if math.isinf(x) else self.arb(x)

    def hull(self, balls: list[Any]) -> tuple[Any, Any] | None:
        if any(b.is_nan() for b in balls):
            return _NAN
        lo = balls[0].lower()
        hi = balls[0].upper()
        for b in balls[1:]:
            lo = lo.min(b.lower())
            hi = hi.max(b.upper())
        return lo, hi

    def hits(self, lo: Any, hi: Any, phase: Any, period: Any) -> bool:
        """Whether ``phase + k period`` lies in ``[lo, hi]`` for some integer ``k``."""
        k = ((lo - phase) / period).ceil()
        if not k.is_exact():  # (lo - phase) / period is within 2**-PRECISION of an integer
            return True
        return not bool(phase + k * period > hi)  # the first such point past lo, unless surely past hi


def _flt_down(x: Any) -> float:
    if isinstance(x, float):
        return x
    f = float(x.mid())
    if math.isinf(f):
        f = math.copysign(np.finfo(float).max, f)
    while math.isfinite(f) and bool(x.__class__(f) > x):
        f = math.nextafter(f, -math.inf)
    return f


def _flt_up(x: Any) -> float:
    if isinstance(x, float):
        return x
    f = float(x.mid())
    if math.isinf(f):
        f = math.copysign(np.finfo(float).max, f)
    while math.isfinite(f) and bool(type(x)(f) < x):
        f = math.nextafter(f, math.inf)
    return f


Iv = tuple[Any, Any] | None
Array = NDArray[np.float64]


def _unbounded(a: Iv) -> bool:
    return a is not None and any(isinstance(v, float) for v in a)


def _global_range(c: _Ctx, op: int) -> Iv:
    """The enclosure when an argument has an infinite bound: the operation's whole range."""
    if op in (ca.OP_SIN, ca.OP_COS):
        return c.arb(-1), c.arb(1)
    if op in _LOGIC:
        return c.arb(0), c.arb(1)
    return -math.inf, math.inf


_LOGIC = (ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_NOT, ca.OP_AND, ca.OP_OR)


def _unary(c: _Ctx, op: int, a: Iv) -> Iv:
    if a is None:
        return None
    if _unbounded(a):
        return _global_range(c, op)
    lo, hi = a
    z = c.arb(0)
    if op == ca.OP_NEG:
        return -hi, -lo
    if op == ca.OP_TWICE:
        return 2 * lo, 2 * hi
    if op == ca.OP_FABS:
        m = (-lo).max(hi)
        return (lo if lo >= 0 else -hi if hi <= 0 else z), m
    if op == ca.OP_SQ:
        m = (-lo).max(hi)
        n = lo if lo >= 0 else -hi if hi <= 0 else z
        return c.hull([n * n, m * m])
    if op == ca.OP_SIGN:
        return c.arb(lo.sgn()) if lo != 0 else z, c.arb(hi.sgn()) if hi != 0 else z
    if op == ca.OP_INV:
        return _binary(c, ca.OP_DIV, (c.arb(1), c.arb(1)), a)
    if op in (ca.OP_SQRT, ca.OP_LOG):
        if hi < 0:
            return None
        lo = lo.max(z)
        if op == ca.OP_SQRT:
            return lo.sqrt().lower(), hi.sqrt().upper()
        return (-c.inf if lo == 0 else lo.log().lower()), (-c.inf if hi == 0 else hi.log().upper())
    if op == ca.OP_EXP:  # monotone functions: each bound from one end point
        return lo.exp().lower(), hi.exp().upper()
    if op in (ca.OP_ASIN, ca.OP_ACOS):
        if hi < -1 or lo > 1:
            return None
        lo, hi = lo.max(c.arb(-1)), hi.min(c.arb(1))
        if op == ca.OP_ASIN:
            return lo.asin().lower(), hi.asin().upper()
        return hi.acos().lower(), lo.acos().upper()
    if op == ca.OP_ATAN:
        return lo.atan().lower(), hi.atan().upper()
    if op in (ca.OP_SIN, ca.OP_COS):
        f = (lambda v: v.sin()) if op == ca.OP_SIN else (lambda v: v.cos())
        r = c.hull([f(lo), f(hi)])
        assert r is not None
        top, bot = (c.pi / 2, -c.pi / 2) if op == ca.OP_SIN else (z, c.pi)
        rlo = c.arb(-1) if c.hits(lo, hi, bot, 2 * c.pi) else r[0].max(c.arb(-1))
        rhi = c.arb(1) if c.hits(lo, hi, top, 2 * c.pi) else r[1].min(c.arb(1))
        return rlo, rhi
    if op == ca.OP_TAN:
        if c.hits(lo, hi, c.pi / 2, c.pi):
            return -c.inf, c.inf
        return lo.tan().lower(), hi.tan().upper()
    if op == ca.OP_NOT:
        return _logic(c, lo == 0 and hi == 0, lo > 0 or hi < 0)
    raise NotImplementedError(f"no reference form of {op}")


def _select(pos: tuple[Iv, Iv], neg: tuple[Iv, Iv]) -> Iv:
    """``if_else(c, a, b)`` (SX's ``if_else_zero(c, a) + if_else_zero(not c, b)``): ``a`` where ``c``
    is certainly true, ``b`` where certainly false, else the hull of the two."""
    cond, a = pos
    _, b = neg
    if cond is None:
        return None
    if cond[0] >= 1:  # comparisons give exact 0 and 1
        return a
    if cond[1] <= 0:
        return b
    if a is None or b is None:
        return None
    return a[0].min(b[0]), a[1].max(b[1])


def _logic(c: _Ctx, true: bool, false: bool) -> Iv:
    return c.arb(1 if true else 0), c.arb(0 if false else 1)


def _binary(c: _Ctx, op: int, a: Iv, b: Iv) -> Iv:
    if op == ca.OP_IF_ELSE_ZERO:
        if a is not None and a[0] == 0 and a[1] == 0:
            return c.arb(0), c.arb(0)
        if a is None or b is None:
            return None
        if _unbounded(a) or _unbounded(b):
            return _global_range(c, op)
        t = a[0] > 0 or a[1] < 0
        return b if t else (b[0].min(c.arb(0)), b[1].max(c.arb(0)))
    if a is None or b is None:
        return None
    if _unbounded(a) or _unbounded(b):
        return _global_range(c, op)
    (al, ah), (bl, bh) = a, b
    if op == ca.OP_ADD:
        return c.hull([al + bl, ah + bh])
    if op == ca.OP_SUB:
        return c.hull([al - bh, ah - bl])
    if op == ca.OP_MUL:
        return c.hull([_mul(c, x, y) for x in (al, ah) for y in (bl, bh)])
    if op == ca.OP_DIV:
        if bl <= 0 <= bh:
            return -c.inf, c.inf
        return c.hull([x / y for x in (al, ah) for y in (bl, bh)])
    if op == ca.OP_FMIN:
        return al.min(bl), ah.min(bh)
    if op == ca.OP_FMAX:
        return al.max(bl), ah.max(bh)
    if op == ca.OP_HYPOT:
        ma = _unary(c, ca.OP_FABS, a)
        mb = _unary(c, ca.OP_FABS, b)
        assert ma is not None and mb is not None
        return c.hull([(ma[0] ** 2 + mb[0] ** 2).sqrt(), (ma[1] ** 2 + mb[1] ** 2).sqrt()])
    if op in (ca.OP_POW, ca.OP_CONSTPOW):
        return _pow(c, a, b)
    if op == ca.OP_ATAN2:
        if bl <= 0 and al <= 0 <= ah and not (al == ah and bl == bh):
            return -c.pi, c.pi
        return c.hull([c.arb.atan2(y, x) for y in (al, ah) for x in (bl, bh)])
    if op == ca.OP_LT:
        return _logic(c, ah < bl, al >= bh)
    if op == ca.OP_LE:
        return _logic(c, ah <= bl, al > bh)
    point_eq = al == ah and bl == bh and al == bl
    apart = ah < bl or bh < al
    if op == ca.OP_EQ:
        return _logic(c, point_eq, apart)
    if op == ca.OP_NE:
        return _logic(c, apart, point_eq)
    ta, za = al > 0 or ah < 0, al == 0 and ah == 0
    tb, zb = bl > 0 or bh < 0, bl == 0 and bh == 0
    if op == ca.OP_AND:
        return _logic(c, ta and tb, za or zb)
    if op == ca.OP_OR:
        return _logic(c, ta or tb, za and zb)
    raise NotImplementedError(f"no reference form of {op}")


def _mul(c: _Ctx, x: Any, y: Any) -> Any:
    return c.arb(0) if x == 0 or y == 0 else x * y


def _pow(c: _Ctx, a: tuple[Any, Any], b: tuple[Any, Any]) -> Iv:
    (al, ah), (bl, bh) = a, b
    if bl == bh and bl.is_finite() and bl.is_integer():
        n = int(bl.unique_fmpz())
        if n == 0:
            return c.arb(1), c.arb(1)
        zero_in = al <= 0 <= ah
        if n < 0 and zero_in:
            if n % 2:
                return -c.inf, c.inf
            m = (-al).max(ah)
            return (c.inf if m == 0 else (m**n).lower()), c.inf
        vals = [al**n, ah**n]
        if n % 2 == 0 and zero_in:
            vals.append(c.arb(0))
        return c.hull(vals)
    parts = []
    if ah >= 0:  # x >= 0: between the corners' values
        xl = al.max(c.arb(0))
        vals, pole = [], False
        for x in (xl, ah):
            for y in (bl, bh):
                if x == 0:  # 0**y: 0 for y > 0, 1 for y = 0, +inf for y < 0
                    pole |= bool(y < 0)
                    vals.append(c.arb(0) if y > 0 else c.arb(1))
                else:
                    vals.append((y * x.log()).exp())
        r = c.hull(vals)
        assert r is not None
        parts.append((r[0], c.inf) if pole else r)
    nl, nh = bl.ceil(), bh.floor()
    if al < 0 and nl <= nh:  # x < 0: defined at the integers n of [bl, bh], |x**n| <= M
        ml, mh = (-ah).max(c.arb(0)), -al
        big = []
        for m in (ml, mh):
            for n in (int(nl.unique_fmpz()), int(nh.unique_fmpz())):
                if m == 0 and n < 0:
                    return -c.inf, c.inf
                big.append(m**n)
        r = c.hull(big)
        assert r is not None
        parts.append((-r[1], r[1]))
    if not parts:
        return None
    lo, hi = parts[0]
    for pl, ph in parts[1:]:
        lo = lo.min(pl)
        hi = ph if isinstance(ph, float) else hi if isinstance(hi, float) else hi.max(ph)
    return lo, hi


def reference_enclosure(f: ca.Function, lo: ArrayLike, hi: ArrayLike) -> tuple[Array, Array]:
    """Rigorous enclosure of ``f`` over one box, in Arb at `PRECISION` bits.

    Parameters
    ----------
    f : casadi.Function
        As for [`IntervalFunction`][exoopt.intervals.IntervalFunction].
    lo, hi : array_like, shape (n_in,)
        The box.

    Returns
    -------
    lo, hi : ndarray, shape (n_out,)
        Doubles rounded outward from Arb's bounds; NaN where undefined.

    Raises
    ------
    ImportError
        Without python-flint (``pip install 'exoopt[certify]'``).
    """
    from exoopt.intervals.evaluator import OPCODE_NAMES, _tape, as_sx_function

    flint = _flint()
    f = as_sx_function(f)
    t = _tape(f)
    L = np.asarray(lo, float).ravel()
    H = np.asarray(hi, float).ravel()
    old = flint.ctx.prec
    flint.ctx.prec = PRECISION
    try:
        c = _Ctx(flint)
        w: list[Iv] = [None] * t.n_work
        out: list[Iv] = [(c.arb(0), c.arb(0))] * t.n_out
        selects = dict(t.selects)
        saved: dict[int, tuple[Iv, Iv]] = {}
        for k, (op, i, o, const) in enumerate(t.ops):
            if k in t.kept:
                saved[k] = (w[i[0]], w[i[1]])
            if k in selects:
                w[o[0]] = _select(saved[selects[k][0]], saved[selects[k][1]])
            elif op == ca.OP_INPUT:
                col = t.in_offset[i[0]] + i[1]
                w[o[0]] = None if math.isnan(L[col] + H[col]) else (c.num(L[col]), c.num(H[col]))
            elif op == ca.OP_OUTPUT:
                out[t.out_column[o[0]][o[1]]] = w[i[0]]
            elif op == ca.OP_CONST:
                w[o[0]] = None if math.isnan(const) else (c.num(const), c.num(const))
            elif len(i) == 1:
                w[o[0]] = _unary(c, op, w[i[0]])
            elif len(i) == 2:
                w[o[0]] = _binary(c, op, w[i[0]], w[i[1]])
            else:  # pragma: no cover - _tape admits only the opcodes above
                raise NotImplementedError(OPCODE_NAMES.get(op, str(op)))
        rl = np.array([np.nan if v is None else _flt_down(v[0]) for v in out])
        rh = np.array([np.nan if v is None else _flt_up(v[1]) for v in out])
    finally:
        flint.ctx.prec = old
    return rl, rh

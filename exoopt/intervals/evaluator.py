"""Interval evaluation of a CasADi SX algorithm over many boxes, and the mean-value form."""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from exoopt.intervals import _kernels as K  # noqa: N812

Array = NDArray[np.float64]

#: Opcode names by number, read from the installed CasADi.
OPCODE_NAMES: dict[int, str] = {int(getattr(ca, n)): n for n in dir(ca) if n.startswith("OP_")}

_UNARY: dict[int, Callable[..., K.Pair]] = {
    ca.OP_NEG: K.neg,
    ca.OP_TWICE: K.twice,
    ca.OP_SQ: K.sq,
    ca.OP_SQRT: K.sqrt,
    ca.OP_INV: K.inv,
    ca.OP_FABS: K.fabs,
    ca.OP_SIGN: K.sign,
    ca.OP_EXP: K.exp,
    ca.OP_LOG: K.log,
    ca.OP_SIN: K.sin,
    ca.OP_COS: K.cos,
    ca.OP_TAN: K.tan,
    ca.OP_ASIN: K.asin,
    ca.OP_ACOS: K.acos,
    ca.OP_ATAN: K.atan,
    ca.OP_NOT: K.logic_not,
}
_BINARY: dict[int, Callable[..., K.Pair]] = {
    ca.OP_ADD: K.add,
    ca.OP_SUB: K.sub,
    ca.OP_MUL: K.mul,
    ca.OP_DIV: K.div,
    ca.OP_POW: K.power,
    ca.OP_CONSTPOW: K.power,
    ca.OP_FMIN: K.fmin,
    ca.OP_FMAX: K.fmax,
    ca.OP_HYPOT: K.hypot,
    ca.OP_ATAN2: K.atan2,
    ca.OP_LT: K.lt,
    ca.OP_LE: K.le,
    ca.OP_EQ: K.eq,
    ca.OP_NE: K.ne,
    ca.OP_AND: K.logic_and,
    ca.OP_OR: K.logic_or,
    ca.OP_IF_ELSE_ZERO: K.if_else_zero,
}
_STRUCTURAL = (ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST)

#: Names of the opcodes the evaluators support.
SUPPORTED_OPCODES: tuple[str, ...] = tuple(OPCODE_NAMES[op] for op in (*_STRUCTURAL, *_UNARY, *_BINARY))


def as_sx_function(f: ca.Function) -> ca.Function:
    """``f`` itself when it is an SX function, else ``f.expand()`` (an MX function's SX form)."""
    if not isinstance(f, ca.Function):
        raise TypeError(f"expected a casadi.Function, got {type(f).__name__}")
    return f if f.is_a("SXFunction") else f.expand()


def opcode_counts(f: ca.Function) -> dict[str, int]:
    """How often each opcode occurs in the SX algorithm of ``f`` (name -> count, most first)."""
    f = as_sx_function(f)
    c = Counter(OPCODE_NAMES.get(f.instruction_id(k), str(f.instruction_id(k))) for k in range(f.n_instructions()))
    return dict(c.most_common())


@dataclass(frozen=True)
class _Tape:
    ops: tuple[tuple[int, tuple[int, ...], tuple[int, ...], float], ...]
    n_work: int
    in_offset: tuple[int, ...]  # first column of each input in the concatenated inputs
    out_column: tuple[tuple[int, ...], ...]  # per output, the dense column of each nonzero
    n_in: int
    n_out: int
    # if_else(c, a, b), which SX writes if_else_zero(c, a) + if_else_zero(!c, b): the indices of
    # the two if_else_zero instructions whose arguments are kept, and per such sum the pair
    # (positive one, negative one)
    kept: frozenset[int] = frozenset()
    selects: tuple[tuple[int, tuple[int, int]], ...] = ()


def _selects(ops: list[tuple[int, tuple[int, ...], tuple[int, ...], float]]) -> dict[int, tuple[int, int]]:
    """The sums ``if_else_zero(c, a) + if_else_zero(not c, b)`` of an SX algorithm, by instruction.

    Work registers are reused, so each instruction's arguments are traced to the instruction
    that last wrote them.
    """
    last: dict[int, int] = {}
    args: dict[int, tuple[int, ...]] = {}
    for k, (op, i, o, _) in enumerate(ops):
        if op not in _STRUCTURAL:
            args[k] = tuple(last.get(r, -1) for r in i)
        if op != ca.OP_OUTPUT:
            for r in o:
                last[r] = k
    found = {}
    for k, (op, _, _, _) in enumerate(ops):
        if op != ca.OP_ADD:
            continue
        p, q = args[k]
        if p < 0 or q < 0 or ops[p][0] != ca.OP_IF_ELSE_ZERO or ops[q][0] != ca.OP_IF_ELSE_ZERO:
            continue
        cp, cq = args[p][0], args[q][0]
        if cq >= 0 and ops[cq][0] == ca.OP_NOT and args[cq][0] == cp:
            found[k] = (p, q)
        elif cp >= 0 and ops[cp][0] == ca.OP_NOT and args[cp][0] == cq:
            found[k] = (q, p)
    return found


def _tape(f: ca.Function) -> _Tape:
    ops = []
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        if op not in _STRUCTURAL and op not in _UNARY and op not in _BINARY:
            name = OPCODE_NAMES.get(op, f"opcode {op}")
            raise NotImplementedError(f"interval form of {name} is not implemented (in {f.name()})")
        const = float(f.instruction_constant(k)) if op == ca.OP_CONST else 0.0
        ops.append((op, tuple(f.instruction_input(k)), tuple(f.instruction_output(k)), const))
    in_offset = tuple(int(v) for v in np.cumsum([0] + [f.nnz_in(i) for i in range(f.n_in())]))
    out_column, start = [], 0
    for i in range(f.n_out()):
        sp = f.sparsity_out(i)
        rows, cols = sp.get_triplet()
        out_column.append(tuple(start + r + c * sp.size1() for r, c in zip(rows, cols, strict=True)))
        start += sp.numel()
    sel = _selects(ops)
    kept = frozenset(k for pair in sel.values() for k in pair)
    return _Tape(tuple(ops), f.sz_w(), in_offset, tuple(out_column), in_offset[-1], start, kept, tuple(sel.items()))


class IntervalFunction:
    """The natural interval extension of a CasADi function, evaluated over many boxes at once.

    Parameters
    ----------
    f : casadi.Function
        Any SX function (an MX function is expanded first). Its inputs are concatenated
        (the nonzeros of each, in order: all entries of a dense input) into ``n_in``
        columns; its outputs, dense and column-major, into ``n_out`` columns, structural
        zeros giving ``[0, 0]``.

    Raises
    ------
    NotImplementedError
        Naming the first opcode of ``f`` without an interval form.

    Notes
    -----
    Each operation of the algorithm is replaced by its interval kernel; the result of
    every rounding operation is widened outward by at least one ulp (at or beyond
    ``np.nextafter``), by `LIBM_ULPS` for the C library's transcendental functions, so the
    enclosure never loses a point to rounding. NaN bounds (an argument wholly outside a
    domain) propagate; the enclosure holds wherever every intermediate is defined.
    """

    def __init__(self, f: ca.Function) -> None:
        self.function = as_sx_function(f)
        self._tape = _tape(self.function)
        self.n_in = self._tape.n_in
        self.n_out = self._tape.n_out

    def __call__(self, lo: ArrayLike, hi: ArrayLike) -> tuple[Array, Array]:
        """Enclosures of the outputs over boxes ``[lo, hi]``.

        Parameters
        ----------
        lo, hi : array_like, shape (n_boxes, n_in) or (n_in,)
            Lower and upper bounds of each box (``lo <= hi``), in the units of ``f``'s inputs.

        Returns
        -------
        lo, hi : ndarray, shape (n_boxes, n_out) or (n_out,)
            Bounds enclosing every value of each output over each box; NaN where an
            operation's argument lies wholly outside its domain.
        """
        L = np.asarray(lo, float)
        H = np.asarray(hi, float)
        single = L.ndim == 1
        L, H = np.atleast_2d(L), np.atleast_2d(H)
        t = self._tape
        if L.shape != H.shape or L.ndim != 2 or L.shape[1] != t.n_in:
            raise ValueError(f"box bounds have shapes {L.shape} and {H.shape}, expected (n_boxes, {t.n_in})")
        if np.any(L > H):
            raise ValueError("box bounds must have lo <= hi")
        n = L.shape[0]
        Lt, Ht = np.ascontiguousarray(L.T), np.ascontiguousarray(H.T)
        # an input column the same in every box (a design, say) is one value that numpy broadcasts:
        # everything computed from such columns and constants alone is computed once, not n times
        same = np.all(Lt == Lt[:, :1], axis=1) & np.all(Ht == Ht[:, :1], axis=1)
        cols_lo = [Lt[j, :1] if same[j] else Lt[j] for j in range(t.n_in)]
        cols_hi = [Ht[j, :1] if same[j] else Ht[j] for j in range(t.n_in)]
        wl: list[Array] = [np.empty(0)] * t.n_work
        wh: list[Array] = [np.empty(0)] * t.n_work
        out_lo = np.zeros((t.n_out, n))
        out_hi = np.zeros((t.n_out, n))
        selects = dict(t.selects)
        saved: dict[int, tuple[Array, Array, Array, Array]] = {}
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            for k, (op, i, o, const) in enumerate(t.ops):
                if k in t.kept:  # an if_else_zero of an if_else: its condition and argument, for the sum
                    saved[k] = (wl[i[0]], wh[i[0]], wl[i[1]], wh[i[1]])
                if k in selects:
                    wl[o[0]], wh[o[0]] = _select(saved[selects[k][0]], saved[selects[k][1]])
                elif op == ca.OP_INPUT:
                    col = t.in_offset[i[0]] + i[1]
                    wl[o[0]], wh[o[0]] = cols_lo[col], cols_hi[col]
                elif op == ca.OP_OUTPUT:
                    col = t.out_column[o[0]][o[1]]
                    out_lo[col], out_hi[col] = wl[i[0]], wh[i[0]]
                elif op == ca.OP_CONST:
                    wl[o[0]] = wh[o[0]] = np.full(1, const)
                elif op in _UNARY:
                    wl[o[0]], wh[o[0]] = _UNARY[op](wl[i[0]], wh[i[0]])
                else:
                    wl[o[0]], wh[o[0]] = _BINARY[op](wl[i[0]], wh[i[0]], wl[i[1]], wh[i[1]])
        rl, rh = out_lo.T, out_hi.T
        return (rl[0], rh[0]) if single else (rl, rh)


def _select(pos: tuple[Array, Array, Array, Array], neg: tuple[Array, Array, Array, Array]) -> tuple[Array, Array]:
    """``if_else(c, a, b)``: ``a`` where ``c`` is certainly true, ``b`` where certainly false, and
    the hull of both where it is uncertain (the value is one of the two at every point)."""
    cl, ch, al, ah = pos
    _, _, bl, bh = neg
    true, false = cl >= 1.0, ch <= 0.0
    lo = np.where(true, al, np.where(false, bl, np.minimum(al, bl)))
    hi = np.where(true, ah, np.where(false, bh, np.maximum(ah, bh)))
    return lo, hi


def concatenated_inputs(f: ca.Function) -> tuple[ca.SX, list[ca.SX], ca.SX]:
    """Symbols ``x`` (all inputs of ``f`` concatenated), the per-input pieces, and ``f``'s
    outputs as one dense column of ``x``."""
    f = as_sx_function(f)
    if not all(f.sparsity_in(i).is_dense() for i in range(f.n_in())):
        raise ValueError(f"{f.name()} has a sparse input: the mean-value form needs dense inputs")
    parts = [ca.SX.sym(f"x{i}", f.sparsity_in(i)) for i in range(f.n_in())]
    x = ca.vertcat(*[ca.vec(p) for p in parts])
    y = ca.vertcat(*[ca.densify(ca.vec(v)) for v in f.call(parts)])
    return x, parts, y


class MeanValueForm:
    """``f(m) + J(box) (box - m)`` with ``m`` the box's midpoint, intersected with the natural form.

    Parameters
    ----------
    f : casadi.Function
        As for [`IntervalFunction`][exoopt.intervals.IntervalFunction]. The Jacobian of
        its outputs with respect to its concatenated inputs is built once
        (``casadi.jacobian``) and enclosed by the same interval evaluator; ``f(m)`` is
        enclosed by it on the point box ``[m, m]``, so the form is rigorous too.

    Notes
    -----
    The form rests on the mean-value theorem, so ``f`` must be continuous on the box
    (kinks such as ``fmin``, ``fabs`` are fine: CasADi's derivative is then a valid
    derivative almost everywhere); a jump of ``if_else`` or ``sign`` is not seen by the
    Jacobian. exoopt's margins are continuous. Inputs must be dense.
    """

    def __init__(self, f: ca.Function) -> None:
        x, _, y = concatenated_inputs(f)
        self.natural = IntervalFunction(ca.Function("f_cat", [x], [y]))
        self.jacobian = IntervalFunction(ca.Function("jac_cat", [x], [ca.densify(ca.jacobian(y, x))]))
        self.n_in = self.natural.n_in
        self.n_out = self.natural.n_out

    def __call__(self, lo: ArrayLike, hi: ArrayLike, intersect: bool = True) -> tuple[Array, Array]:
        """Enclosures of the outputs over boxes ``[lo, hi]`` (shapes as for `IntervalFunction`).

        With ``intersect=False`` the bare mean-value form (no intersection with the
        natural form).
        """
        L = np.atleast_2d(np.asarray(lo, float))
        H = np.atleast_2d(np.asarray(hi, float))
        single = np.ndim(lo) == 1
        m = 0.5 * L + 0.5 * H  # any point of the box does; this one stays inside it
        m = np.minimum(np.maximum(m, L), H)
        fl, fh = self.natural(m, m)
        jl, jh = self.jacobian(L, H)
        n = L.shape[0]
        jl = jl.reshape(n, self.n_in, self.n_out).transpose(0, 2, 1)  # jacobian is column-major
        jh = jh.reshape(n, self.n_in, self.n_out).transpose(0, 2, 1)
        dl, dh = K.sub(L, H, m, m)  # box - m, outward
        pl, ph = K.mul(jl, jh, dl[:, None, :], dh[:, None, :])
        sl, sh = _interval_sum(pl, ph)
        lo_, hi_ = K.add(fl, fh, sl, sh)
        if intersect:  # NaN (f undefined at the midpoint) falls back to the natural form
            nl, nh = self.natural(L, H)
            lo_ = np.where(np.isnan(lo_), nl, np.maximum(lo_, nl))
            hi_ = np.where(np.isnan(hi_), nh, np.minimum(hi_, nh))
        return (lo_[0], hi_[0]) if single else (lo_, hi_)


def _interval_sum(pl: Array, ph: Array) -> tuple[Array, Array]:
    """Outward-rounded sum over the last axis."""
    sl, sh = pl[..., 0], ph[..., 0]
    for j in range(1, pl.shape[-1]):
        sl, sh = K.add(sl, sh, pl[..., j], ph[..., j])
    return sl, sh


def enclose(f: ca.Function, lo: ArrayLike, hi: ArrayLike, form: str = "natural") -> tuple[Array, Array]:
    """One-call enclosure of ``f`` over boxes ``[lo, hi]`` (``form``: ``"natural"`` or ``"mean-value"``)."""
    forms: dict[str, Any] = {"natural": IntervalFunction, "mean-value": MeanValueForm}
    if form not in forms:
        raise ValueError(f"form {form!r} is not 'natural' or 'mean-value'")
    return forms[form](f)(lo, hi)  # type: ignore[no-any-return]

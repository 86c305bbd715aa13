"""Interval forms of CasADi functions (exoopt.intervals): enclosure, tightness, hard cases.

Per opcode and for compositions, Hypothesis draws boxes (edges on domain boundaries,
boxes holding zero, very wide boxes, point boxes) and checks that the numpy enclosure
(a) holds the function at dense samples and the corners of the box, (b) contains the
rigorous Arb reference and is at most a few ulps wider, and (c) on point boxes is
within a few ulps of CasADi's own value.
"""

from __future__ import annotations

import importlib.util

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from exoopt.intervals import (
    LIBM_ULPS,
    SUPPORTED_OPCODES,
    IntervalFunction,
    MeanValueForm,
    enclose,
    opcode_counts,
    reference_enclosure,
)
from exoopt.intervals import _kernels as kernels

needs_flint = pytest.mark.skipif(
    importlib.util.find_spec("flint") is None,
    reason="python-flint (the certify extra) is not installed: no rigorous reference to compare with",
)

X, Y = ca.SX.sym("x"), ca.SX.sym("y")
PI = np.pi
#: opcode -> (expression of x (and y), which inputs are logic-like)
UNARY = {
    "OP_NEG": -X,
    "OP_TWICE": 2 * X,
    "OP_SQ": X**2,
    "OP_SQRT": ca.sqrt(X),
    "OP_INV": 1 / X,
    "OP_FABS": ca.fabs(X),
    "OP_SIGN": ca.sign(X),
    "OP_EXP": ca.exp(X),
    "OP_LOG": ca.log(X),
    "OP_SIN": ca.sin(X),
    "OP_COS": ca.cos(X),
    "OP_TAN": ca.tan(X),
    "OP_ASIN": ca.asin(X),
    "OP_ACOS": ca.acos(X),
    "OP_ATAN": ca.atan(X),
    "OP_NOT": ca.logic_not(X),
    "OP_CONSTPOW": X**2.5,
}
BINARY = {
    "OP_ADD": X + Y,
    "OP_SUB": X - Y,
    "OP_MUL": X * Y,
    "OP_DIV": X / Y,
    "OP_POW": X**Y,
    "OP_FMIN": ca.fmin(X, Y),
    "OP_FMAX": ca.fmax(X, Y),
    "OP_HYPOT": ca.hypot(X, Y),
    "OP_ATAN2": ca.atan2(X, Y),
    "OP_LT": X < Y,
    "OP_LE": X <= Y,
    "OP_EQ": X == Y,
    "OP_NE": X != Y,
    "OP_AND": ca.logic_and(X, Y),
    "OP_OR": ca.logic_or(X, Y),
    "OP_IF_ELSE_ZERO": ca.if_else(X, Y, 0),
}
SPECIAL = [0.0, 1.0, -1.0, 0.5, -0.5, 2.0, -2.0, PI / 2, -PI / 2, PI, -PI, 2 * PI, 3.0, 1e-300, -1e-300]


def _function(expr: ca.SX) -> ca.Function:
    return ca.Function("f", [X, Y], [expr])


def _bound():
    return st.one_of(
        st.sampled_from(SPECIAL),
        st.floats(-4.0, 4.0),
        st.floats(-1e4, 1e4),
        st.integers(-4, 4).map(float),
    )


@st.composite
def boxes(draw, n: int = 2):
    """``(lo, hi)`` of shape (n,): edges anywhere, on specials, or a point."""
    lo, hi = [], []
    for _ in range(n):
        a, b = draw(_bound()), draw(_bound())
        if draw(st.integers(0, 5)) == 0:
            b = a  # a point box
        lo.append(min(a, b) + 0.0)  # no negative zeros: CasADi and Arb would read them differently
        hi.append(max(a, b) + 0.0)
    return np.array(lo), np.array(hi)


def _samples(lo: np.ndarray, hi: np.ndarray, rng: np.random.Generator, n: int = 400) -> np.ndarray:
    """Dense samples of a box, its corners and its edges' mid-points; shape (m, len(lo))."""
    d = len(lo)
    corners = np.array(np.meshgrid(*[[lo[i], hi[i]] for i in range(d)], indexing="ij")).reshape(d, -1).T
    u = rng.random((n, d))
    grid = np.linspace(0.0, 1.0, 33)
    lines = np.array(np.meshgrid(*[grid] * d, indexing="ij")).reshape(d, -1).T if d <= 2 else u[:0]
    t = np.vstack([u, lines])
    return np.vstack([corners, np.clip(lo + t * (hi - lo), lo, hi)])


def _values(f: ca.Function, pts: np.ndarray) -> np.ndarray:
    """CasADi's numeric values at points (m, n_in); shape (m, n_out)."""
    sizes = [f.nnz_in(i) for i in range(f.n_in())]
    args = np.split(pts.T, np.cumsum(sizes)[:-1])
    with np.errstate(all="ignore"):
        out = f.map(pts.shape[0])(*args)
    return np.array(out).reshape(f.size1_out(0), -1).T


def _ulps(v: np.ndarray, k: float) -> np.ndarray:
    return k * np.spacing(np.abs(np.where(np.isfinite(v), v, 0.0))) + 1e-300


def _check_encloses(lo, hi, vals):
    """Every finite sample value inside its output's bounds (NaN bounds: all samples NaN)."""
    ok = np.isnan(vals) | ((vals >= lo) & (vals <= hi))
    undefined = np.isnan(lo) | np.isnan(hi)
    assert np.all(ok | undefined), f"samples outside [{lo}, {hi}]: {vals[~(ok | undefined)][:5]}"
    assert np.all(np.isnan(vals[:, np.all(undefined, axis=0)])), "a NaN enclosure over defined values"


def _check_against_reference(f, lo, hi, nl, nh, tight_ulps: float, tight_abs: float = 0.0, slack_ulps: float = 0.0):
    rl, rh = reference_enclosure(f, lo, hi)
    both = np.isfinite(rl) & np.isfinite(rh)
    assert np.all(np.isnan(nl) == np.isnan(rl)), (nl, rl)
    # Arb's own bounds are sharp to 2**-256 relative; rounded outward to doubles they are the
    # tightest double enclosure, so the numpy one must contain them exactly; compositions may
    # meet a bound that is a double Arb cannot resolve (exp(exp(-743)) = 1 + 5e-323)
    slack_l, slack_h = _ulps(rl[both], slack_ulps), _ulps(rh[both], slack_ulps)
    assert np.all(nl[both] <= rl[both] + slack_l) and np.all(nh[both] >= rh[both] - slack_h), (
        f"numpy {nl, nh} misses Arb's {rl, rh}"
    )
    fin = both & np.isfinite(nl) & np.isfinite(nh)
    assert np.all(nl[fin] >= rl[fin] - _ulps(rl[fin], tight_ulps) - tight_abs), f"numpy {nl} far below Arb's {rl}"
    assert np.all(nh[fin] <= rh[fin] + _ulps(rh[fin], tight_ulps) + tight_abs), f"numpy {nh} far above Arb's {rh}"


TIGHT = 4 * LIBM_ULPS + 4  # the libm widening plus its own rounding, in ulps of the bound


def _check_op(expr, lo, hi, seed):
    f = _function(expr)
    nl, nh = IntervalFunction(f)(lo, hi)
    _check_encloses(nl, nh, _values(f, _samples(lo, hi, np.random.default_rng(seed))))
    if importlib.util.find_spec("flint") is not None:
        _check_against_reference(f, lo, hi, nl, nh, TIGHT)
    if np.all(lo == hi):  # (c) a point box: within a few ulps of CasADi's value
        v = _values(f, lo[None, :])[0]
        fin = np.isfinite(v)
        assert np.all(nh[fin] - nl[fin] <= 2 * _ulps(v[fin], TIGHT)), (nl, nh, v)


@pytest.mark.parametrize("name", sorted(UNARY))
@settings(max_examples=60)
@given(box=boxes(), seed=st.integers(0, 2**31))
def test_unary_opcode_encloses(name, box, seed):
    assert name in opcode_counts(_function(UNARY[name])), f"{name} not in the test's expression"
    _check_op(UNARY[name], *box, seed)


@pytest.mark.parametrize("name", sorted(BINARY))
@settings(max_examples=60)
@given(box=boxes(), seed=st.integers(0, 2**31))
def test_binary_opcode_encloses(name, box, seed):
    assert name in opcode_counts(_function(BINARY[name])), f"{name} not in the test's expression"
    _check_op(BINARY[name], *box, seed)


@settings(max_examples=40)
@given(box=boxes(), seed=st.integers(0, 2**31), n=st.sampled_from([-3.0, -2.0, 0.0, 3.0, 4.0, 0.5, -1.5]))
def test_integer_and_real_powers_enclose(box, seed, n):
    """``x**y`` at a point exponent: integers (even, odd, negative) over any sign of x."""
    lo, hi = box
    lo[1] = hi[1] = n
    _check_op(X**Y, lo, hi, seed)


def test_every_opcode_of_the_margins_is_supported_and_tested(default_samples):
    from exoopt.exo.evaluate import RomModel
    from exoopt.human.rom import HumerusTorsoModel, joint_limit_margins
    from exoopt.ops import CASADI

    f = RomModel(default_samples, eps=0.1, clearance_deg=2.0).margins_function()
    e = ca.SX.sym("e", 3)
    funcs = [
        f,
        ca.Function("limits", [e], [ca.vertcat(*joint_limit_margins(e[0], e[1], e[2], ops=CASADI))]),
        ca.Function("torso", [e], [HumerusTorsoModel().margin(e, CASADI)]),
        MeanValueForm(f).jacobian.function,
    ]
    tested = set(UNARY) | set(BINARY) | {"OP_INPUT", "OP_OUTPUT", "OP_CONST"}
    assert tested == set(SUPPORTED_OPCODES)
    for g in funcs:
        assert set(opcode_counts(g)) <= set(SUPPORTED_OPCODES), g.name()


def test_unsupported_opcode_is_named():
    with pytest.raises(NotImplementedError, match="OP_FLOOR"):
        IntervalFunction(_function(ca.floor(X)))


# --- compositions ----------------------------------------------------------------------

_LEAVES = st.sampled_from([X, Y, ca.SX(0.5), ca.SX(-2.0)])
_UNARY_F = [ca.sin, ca.cos, ca.exp, ca.atan, ca.fabs, ca.sqrt, lambda a: a**2, lambda a: -a]
_BINARY_F = [lambda a, b: a + b, lambda a, b: a - b, lambda a, b: a * b, lambda a, b: a / b, ca.fmin, ca.fmax]
_BINARY_F += [ca.atan2, lambda a, b: ca.if_else(a < b, a, b * b)]
expressions = st.recursive(
    _LEAVES,
    lambda sub: st.one_of(
        st.tuples(st.sampled_from(_UNARY_F), sub).map(lambda t: t[0](t[1])),
        st.tuples(st.sampled_from(_BINARY_F), sub, sub).map(lambda t: t[0](t[1], t[2])),
    ),
    max_leaves=6,
)


_JUMPS = {"OP_ATAN2", "OP_IF_ELSE_ZERO", "OP_LT"}  # where a few ulps of width can become a jump


@settings(max_examples=50)
@given(expr=expressions, box=boxes(), seed=st.integers(0, 2**31))
def test_random_expressions_enclose(expr, box, seed):
    f = _function(expr)
    lo, hi = box
    F = IntervalFunction(f)
    nl, nh = F(lo, hi)
    pts = _samples(lo, hi, np.random.default_rng(seed), 200)
    # CasADi's fmin and fmax drop a NaN argument: enclosure is promised where every
    # intermediate is defined, i.e. where the point enclosure is not NaN
    defined = ~np.isnan(F(pts, pts)[0][:, 0])
    if defined.any():
        _check_encloses(nl, nh, _values(f, pts[defined]))
    if importlib.util.find_spec("flint") is not None:
        # compositions round at every step: the width grows by a few ulps per operation,
        # times the condition (exp(x - y), cancellation), and without bound at a jump
        tight = np.inf if _JUMPS & set(opcode_counts(f)) else 1e7
        _check_against_reference(f, lo, hi, nl, nh, tight, 1e-9 * (1 + np.max(np.abs(np.r_[lo, hi]))), 2)
    ml, mh = MeanValueForm(f)(lo, hi)
    assert np.all((ml >= nl) | np.isnan(nl)) and np.all((mh <= nh) | np.isnan(nh))


def _margin_boxes(n: int, width_deg: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Boxes around real samples: the reference design and random rotations, each
    coordinate +- width/2 (radians)."""
    from exoopt.exo.design import REFERENCE_DESIGN_DEG
    from exoopt.rotations import matrix_from_quaternion
    from exoopt.sampling import random_rotations

    rng = np.random.default_rng(seed)
    R = matrix_from_quaternion(random_rotations(n, seed=seed))
    d = np.radians(REFERENCE_DESIGN_DEG) + rng.normal(0.0, 0.2, (n, 5))
    x = np.hstack([d, R[:, :, 0], R[:, :, 2]])
    w = np.radians(width_deg) * rng.random((n, 1)) / 2
    return x - w, x + w


@pytest.fixture(scope="module")
def margins_function():
    from exoopt.exo.evaluate import RomModel
    from exoopt.exo.samples import SampleSet

    return RomModel(SampleSet.default(), eps=0.1, clearance_deg=2.0).margins_function()


def test_margins_function_enclosed_on_small_boxes(margins_function):
    f = margins_function
    L, H = _margin_boxes(24, 2.0, seed=7)
    nat, mv = IntervalFunction(f), MeanValueForm(f)
    nl, nh = nat(L, H)
    ml, mh = mv(L, H)
    bl, bh = mv(L, H, intersect=False)
    rng = np.random.default_rng(11)
    for b in range(len(L)):
        corners = np.where(rng.random((64, 11)) < 0.5, L[b], H[b])
        inner = np.clip(L[b] + rng.random((300, 11)) * (H[b] - L[b]), L[b], H[b])
        vals = _values(f, np.vstack([corners, inner]))
        _check_encloses(nl[b], nh[b], vals)
        _check_encloses(ml[b], mh[b], vals)
        fin = np.isfinite(bl[b]) & np.isfinite(bh[b])
        assert np.all((vals[:, fin] >= bl[b, fin]) & (vals[:, fin] <= bh[b, fin]))
    assert np.all(ml >= nl) and np.all(mh <= nh)


@needs_flint
def test_margins_function_against_reference(margins_function):
    f = margins_function
    L, H = _margin_boxes(3, 1.0, seed=3)
    nl, nh = IntervalFunction(f)(L, H)
    for b in range(len(L)):
        _check_against_reference(f, L[b], H[b], nl[b], nh[b], 1e6)  # containment; widths agree to ~1e-10


def test_margins_function_point_boxes_match_casadi(margins_function):
    f = margins_function
    L, _ = _margin_boxes(200, 0.0, seed=5)
    nl, nh = IntervalFunction(f)(L, L)
    v = _values(f, L)
    assert np.all((v >= nl) & (v <= nh))
    # a few hundred ulps typically (about 400 rounding operations); up to ~1e-9 where sqrt
    # meets an argument near 0 and turns its ulps into their square root
    assert np.median((nh - nl) / np.spacing(np.abs(v))) < 1000
    assert np.max(nh - nl) < 1e-8


# --- hard cases, by hand -----------------------------------------------------------------


def _one(expr, lo, hi):
    got = IntervalFunction(_function(expr))(np.array(lo, float), np.array(hi, float))
    return float(got[0][0]), float(got[1][0])


def _close(got, want, ulps=TIGHT):
    (gl, gh), (wl, wh) = got, want
    for g, w, side in ((gl, wl, -1), (gh, wh, 1)):
        if np.isnan(w) or np.isinf(w):
            assert g == w or (np.isnan(g) and np.isnan(w)), (got, want)
        else:
            assert side * (g - w) >= 0 and abs(g - w) <= _ulps(np.array(w), ulps), (got, want)


@pytest.mark.parametrize(
    ("expr", "lo", "hi", "want"),
    [
        (X / Y, [1, -1], [2, 1], (-np.inf, np.inf)),  # divisor holding 0
        (X / Y, [1, 0], [2, 1], (-np.inf, np.inf)),  # divisor touching 0
        (1 / X, [2, 0], [4, 0], (0.25, 0.5)),
        (ca.sqrt(X), [-1, 0], [4, 0], (0.0, 2.0)),  # clipped to [0, inf)
        (ca.sqrt(X), [-2, 0], [-1, 0], (np.nan, np.nan)),  # wholly outside
        (ca.log(X), [-1, 0], [1, 0], (-np.inf, 0.0)),
        (ca.asin(X), [0.5, 0], [2, 0], (np.arcsin(0.5), PI / 2)),
        (ca.acos(X), [-3, 0], [0, 0], (PI / 2, PI)),
        (ca.acos(X), [1.5, 0], [2, 0], (np.nan, np.nan)),
        (X**2, [-2, 0], [1, 0], (0.0, 4.0)),  # even power over 0
        (X**Y, [-2, 4], [1, 4], (0.0, 16.0)),
        (X**Y, [-3, 3], [-2, 3], (-27.0, -8.0)),
        (X**Y, [-1, -2], [2, -2], (0.25, np.inf)),
        (ca.sin(X), [0, 0], [2 * PI, 0], (-1.0, 1.0)),
        (ca.sin(X), [0.1, 0], [3, 0], (np.sin(0.1), 1.0)),
        (ca.sin(X), [-1e20, 0], [1e20, 0], (-1.0, 1.0)),
        (ca.cos(X), [1, 0], [2, 0], (np.cos(2), np.cos(1))),
        (ca.cos(X), [-0.5, 0], [0.5, 0], (np.cos(0.5), 1.0)),
        (ca.cos(X), [3, 0], [3.5, 0], (-1.0, np.cos(3.5))),
        (ca.tan(X), [1, 0], [2, 0], (-np.inf, np.inf)),  # over the pole at pi/2
        (ca.atan2(X, Y), [-1, -1], [1, 1], (-PI, PI)),  # box holding the origin
        (ca.atan2(X, Y), [-1, -2], [1, -1], (-PI, PI)),  # across the branch cut
        (ca.atan2(X, Y), [1, 1], [2, 2], (np.arctan2(1, 2), np.arctan2(2, 1))),
        (ca.atan2(X, Y), [1, -2], [2, -1], (np.arctan2(2, -1), np.arctan2(1, -2))),
        (X < Y, [0, 2], [1, 3], (1.0, 1.0)),
        (X < Y, [0, 1], [2, 3], (0.0, 1.0)),
        (X <= Y, [2, 1], [3, 2], (0.0, 1.0)),  # 2 <= 2 at a point
        (X <= Y, [2.5, 1], [3, 2], (0.0, 0.0)),
        (X == Y, [1, 1], [1, 1], (1.0, 1.0)),
        (ca.logic_not(X), [-1, 0], [1, 0], (0.0, 1.0)),
        (ca.logic_and(X, Y), [1, 0], [2, 0], (0.0, 0.0)),
        (ca.if_else(X, Y, 0), [0, 2], [1, 3], (0.0, 3.0)),
        (ca.if_else(X, Y, 0), [1, 2], [1, 3], (2.0, 3.0)),
        (ca.if_else(X, Y, 0), [0, 2], [0, 3], (0.0, 0.0)),
        (X * Y, [0, -np.inf], [0, np.inf], (0.0, 0.0)),  # 0 times any real
    ],
)
def test_hard_cases(expr, lo, hi, want):
    _close(_one(expr, lo, hi), want)


def test_outward_step_is_at_least_nextafter():
    rng = np.random.default_rng(0)
    powers = 2.0 ** np.arange(-1074, 1000, 7)
    x = np.concatenate([rng.normal(size=1000) * 10.0 ** rng.integers(-300, 300, 1000), powers])
    x = np.concatenate([x, -x, [0.0, 5e-324, -5e-324, np.finfo(float).max / 2]])
    lo, hi = kernels._out(x, x)
    assert np.all(lo <= np.nextafter(x, -np.inf)) and np.all(hi >= np.nextafter(x, np.inf))
    assert np.all((lo >= np.nextafter(np.nextafter(x, -np.inf), -np.inf)) | ~np.isfinite(x))
    lo, hi = kernels._out_libm(x, x)
    step = x.copy()
    for _ in range(LIBM_ULPS):
        step = np.nextafter(step, -np.inf)
    assert np.all(lo <= step)


def test_shapes_and_errors():
    f = ca.Function("f", [ca.SX.sym("a", 2), ca.SX.sym("b")], [ca.SX.sym("a", 2)[0] * 0 + 1, ca.DM.zeros(2, 1)])
    F = IntervalFunction(f)
    assert (F.n_in, F.n_out) == (3, 3)
    lo, hi = F(np.zeros(3), np.ones(3))
    assert lo.shape == (3,) and np.all(lo[1:] == 0) and np.all(hi[1:] == 0)
    lo, hi = F(np.zeros((4, 3)), np.ones((4, 3)))
    assert lo.shape == (4, 3)
    with pytest.raises(ValueError, match="lo <= hi"):
        F(np.ones(3), np.zeros(3))
    with pytest.raises(ValueError, match="expected"):
        F(np.zeros(2), np.ones(2))
    with pytest.raises(ValueError, match="form"):
        enclose(f, np.zeros(3), np.ones(3), form="taylor")


def test_mx_function_expanded_and_sparse_jacobian():
    x = ca.MX.sym("x", 2)
    f = ca.Function("g", [x], [ca.vertcat(ca.sin(x[0]) * x[1], x[1])])
    lo, hi = enclose(f, [0.0, 1.0], [0.5, 2.0])
    assert -1e-300 < lo[0] <= 0.0 and hi[0] >= np.sin(0.5) * 2 and lo[1] <= 1.0 and hi[1] >= 2.0
    J = MeanValueForm(f).jacobian
    jl, jh = J([0.0, 1.0], [0.5, 2.0])
    assert jl.shape == (4,) and jl[1] == 0.0 and jh[1] == 0.0  # d(out1)/d(x0): a structural zero


@needs_flint
def test_the_c_library_is_within_libm_ulps_of_exact():
    """The widening of transcendental results assumes numpy's functions err by less than
    `LIBM_ULPS` ulps on this platform (glibc: about half an ulp); measured against Arb."""
    import flint

    arb = flint.arb
    rng = np.random.default_rng(0)
    cases = {
        "sin": (np.sin, arb.sin, (-10.0, 10.0)),
        "cos": (np.cos, arb.cos, (-10.0, 10.0)),
        "tan": (np.tan, arb.tan, (-1.5, 1.5)),
        "exp": (np.exp, arb.exp, (-700.0, 700.0)),
        "log": (np.log, arb.log, (1e-3, 1e3)),
        "arcsin": (np.arcsin, arb.asin, (-1.0, 1.0)),
        "arccos": (np.arccos, arb.acos, (-1.0, 1.0)),
        "arctan": (np.arctan, arb.atan, (-50.0, 50.0)),
    }
    old = flint.ctx.prec
    flint.ctx.prec = 128
    try:
        for name, (f_np, f_arb, (a, b)) in cases.items():
            x = rng.uniform(a, b, 500)
            y = f_np(x)
            err = [abs(float((arb(float(v)) - f_arb(arb(float(u)))).mid())) for u, v in zip(x, y, strict=True)]
            assert np.max(np.array(err) / np.spacing(np.abs(y))) < LIBM_ULPS, name
        binary = {
            "arctan2": (np.arctan2, arb.atan2, (-5.0, 5.0)),
            "hypot": (np.hypot, lambda p, q: (p * p + q * q).sqrt(), (-5.0, 5.0)),
            "power": (np.power, lambda p, q: (q * p.log()).exp(), (0.01, 5.0)),
        }
        for name, (f_np, f_arb, (a, b)) in binary.items():
            u, w = rng.uniform(a, b, (2, 500))
            y = f_np(u, w)
            err = [
                abs(float((arb(float(v)) - f_arb(arb(float(p)), arb(float(q)))).mid()))
                for p, q, v in zip(u, w, y, strict=True)
            ]
            assert np.max(np.array(err) / np.spacing(np.abs(y))) < LIBM_ULPS, name
    finally:
        flint.ctx.prec = old


def test_if_else_is_the_hull_of_its_branches_not_of_their_sum():
    # SX writes if_else(c, a, b) as if_else_zero(c, a) + if_else_zero(not c, b); both evaluators
    # read that sum as a selection: where c is uncertain the value is a or b, so the hull of the two
    x = ca.SX.sym("x", 3)
    f = ca.Function("f", [x], [ca.if_else(ca.fmin(x[0], x[1]) >= 0, 2 + ca.sin(x[2]), 2 + ca.cos(x[2]))])
    F = IntervalFunction(f)
    lo, hi = F(np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 0.1]))
    assert lo[0] == pytest.approx(2.0) and hi[0] == pytest.approx(3.0)  # the sum's hull would be [0, 5.1]
    rl, rh = reference_enclosure(f, [-1.0, -1.0, 0.0], [1.0, 1.0, 0.1])
    assert lo[0] <= rl[0] <= 2.0 and 3.0 <= rh[0] <= hi[0]  # numpy encloses Arb, which is tight
    assert rl[0] == pytest.approx(2.0) and rh[0] == pytest.approx(3.0)
    # certain conditions take one branch
    lo, hi = F(np.array([1.0, 1.0, 0.0]), np.array([2.0, 2.0, 0.1]))
    assert lo[0] == pytest.approx(2.0) and hi[0] == pytest.approx(2 + np.sin(0.1))
    lo, hi = F(np.array([-2.0, -2.0, 0.0]), np.array([-1.0, -1.0, 0.1]))
    assert lo[0] == pytest.approx(2 + np.cos(0.1)) and hi[0] == pytest.approx(3.0)
    # a plain sum of two if_else_zero with unrelated conditions is not a selection
    g = ca.Function("g", [x], [ca.if_else(x[0] >= 0, x[2], 0) + ca.if_else(x[1] >= 0, x[2], 0)])
    assert IntervalFunction(g)._tape.selects == ()

"""Box's complex method, as modified in Deb (1998), with lexicographic objectives.

Source: K. Deb, *Optimization for Engineering Design: Algorithms and Examples*,
Prentice-Hall of India, New Delhi, 1998, "complex search method" (after M. J. Box,
"A new method of constrained optimization and a comparison with other methods",
*The Computer Journal* 8, 1965). Mustafa et al. optimises its cable
layouts with this "modified complex search".

The algorithm, minimising ``f`` over the box ``lower <= x <= upper`` and an
optional feasibility test:

1. ``P`` points (default ``2 N`` for ``N`` variables) are drawn uniformly in the
   box; a point that fails the feasibility test is moved halfway towards the
   centroid of the feasible points found so far until it passes.
2. Each iteration the worst point ``x_R`` is reflected through the centroid
   ``c`` of the others: ``x_m = c + alpha (c - x_R)``, clipped to the bounds.
3. While ``x_m`` is infeasible or would still be the worst point of the
   complex (not lexicographically better than the worst of the other ``P - 1``
   points), it is retracted halfway towards ``c``, at most ``max_retractions`` times; if it is
   still the worst it is moved halfway towards the best point (Deb's rule), again
   at most ``max_retractions`` times; failing that, the worst point is replaced by
   a copy of the best, which shrinks the complex.
4. Stop when the spread of the points, per variable relative to the width of the
   bounds, is at most ``x_tol`` (``"converged-x"``), when every objective key
   spreads by at most ``f_tol`` over the points (``"converged-f"``), or after
   ``max_iter`` iterations (``"max-iter"``).

Objectives are *keys to minimise*: ``f`` maps a ``(k, N)`` array to ``(k,)``
floats or ``(k, p)`` arrays compared lexicographically (the first column
decides, the second only between equal first columns, ...). Mustafa et al. maximises
WMI and uses GSCI only between equal WMI: minimise ``(-wmi, -gsci)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from exoopt.optimize.core.codec import checkpoint_type

Array = NDArray[np.float64]
Objective = Callable[[Array], ArrayLike]
Feasibility = Callable[[Array], ArrayLike]

STATUSES = ("converged-x", "converged-f", "max-iter", "callback")


@checkpoint_type
@dataclass(frozen=True)
class ComplexIteration:
    """One iteration's record: first objective key of the best point and mean over the complex."""

    iteration: int
    f_best: float
    f_mean: float
    n_evaluations: int


@checkpoint_type
@dataclass
class ComplexResult:
    """Outcome of `complex_search()`.

    Attributes
    ----------
    x_best : ndarray, shape (N,)
        Best point found (lexicographically smallest keys).
    f_best : ndarray, shape (p,)
        Its objective keys.
    n_evaluations : int
        Points passed to ``f`` (initial complex, reflections, retractions).
    n_iterations : int
        Reflection steps carried out.
    history : list of ComplexIteration
        Entry 0 describes the initial complex, entry i the complex after iteration i.
    status : str
        ``"converged-x"``, ``"converged-f"``, ``"max-iter"`` or ``"callback"``.
    points : ndarray, shape (P, N)
        The final complex.
    keys : ndarray, shape (P, p)
        Its objective keys.
    x_initial_best, f_initial_best : ndarray, shapes (N,) and (p,)
        Best point of the initial complex and its keys (the search never returns worse).
    """

    x_best: Array
    f_best: Array
    n_evaluations: int
    n_iterations: int
    history: list[ComplexIteration] = field(default_factory=list)
    status: str = "max-iter"
    points: Array = field(default_factory=lambda: np.zeros((0, 0)))
    keys: Array = field(default_factory=lambda: np.zeros((0, 0)))
    x_initial_best: Array = field(default_factory=lambda: np.zeros(0))
    f_initial_best: Array = field(default_factory=lambda: np.zeros(0))


def lex_less(a: Array, b: Array) -> bool:
    """True when key vector ``a`` is lexicographically smaller than ``b`` (both ``(p,)``)."""
    for u, v in zip(a, b, strict=True):
        if u < v:
            return True
        if u > v:
            return False
    return False


def lex_order(keys: Array) -> NDArray[np.intp]:
    """Indices sorting ``(k, p)`` keys lexicographically, best first; ties keep index order."""
    keys = np.asarray(keys, float)
    return np.lexsort(tuple(keys[:, c] for c in range(keys.shape[1] - 1, -1, -1)))


class _Evaluator:
    """Wraps ``f`` and ``feasible``: shapes, finiteness and the evaluation count."""

    def __init__(self, f: Objective, feasible: Feasibility | None, n_var: int):
        self.f, self.feasible_fn, self.n_var = f, feasible, n_var
        self.count = 0
        self.p: int | None = None

    def keys(self, x: Array) -> Array:
        x = np.atleast_2d(x)
        out = np.asarray(self.f(x.copy()), float)
        if out.ndim == 1:
            out = out[:, None]
        if out.ndim != 2 or out.shape[0] != x.shape[0]:
            raise ValueError(f"objective returned shape {out.shape} for {x.shape[0]} points; expected (k,) or (k, p)")
        if self.p is None:
            self.p = out.shape[1]
        elif out.shape[1] != self.p:
            raise ValueError(f"objective returned {out.shape[1]} keys, earlier {self.p}")
        self.count += x.shape[0]
        # NaN keys rank as worst
        return np.where(np.isnan(out), np.inf, out)

    def feasible(self, x: Array) -> NDArray[np.bool_]:
        x = np.atleast_2d(x)
        if self.feasible_fn is None:
            return np.ones(x.shape[0], bool)
        ok = np.asarray(self.feasible_fn(x.copy()), bool).reshape(-1)
        if ok.shape[0] != x.shape[0]:
            raise ValueError(f"feasibility returned {ok.shape[0]} values for {x.shape[0]} points")
        return ok


def complex_search(
    f: Objective,
    lower: ArrayLike,
    upper: ArrayLike,
    *,
    seed: int | np.random.Generator,
    n_points: int | None = None,
    alpha: float = 1.3,
    feasible: Feasibility | None = None,
    max_iter: int = 500,
    x_tol: float = 1e-4,
    f_tol: float = 1e-10,
    max_retractions: int = 10,
    batch: int | None = None,
    callback: Callable[[int, Array, Array], bool | None] | None = None,
    initial: ArrayLike | None = None,
) -> ComplexResult:
    """Minimise ``f`` within bounds by the modified complex search (Deb 1998).

    Parameters
    ----------
    f : callable
        ``f(x)`` with ``x`` of shape ``(k, N)`` returns keys to minimise, ``(k,)`` or
        ``(k, p)`` (compared lexicographically). NaN ranks as worst.
    lower, upper : array_like, shape (N,)
        Bounds (``lower < upper``), in the variables' own units.
    seed : int or numpy.random.Generator
        Source of the initial complex; the search is deterministic for a seed.
    n_points : int, optional
        Size ``P`` of the complex, at least ``N + 1``; default ``2 N``.
    alpha : float
        Reflection factor (> 1 expands beyond the centroid), default 1.3.
    feasible : callable, optional
        ``feasible(x)`` ``(k, N) -> (k,)`` bool; the bounds are always enforced. The
        feasible set should be reachable from the centroid of feasible points (e.g. convex).
    max_iter : int
        Largest number of reflection steps.
    x_tol : float
        Stop when ``max_i (max_p x_pi - min_p x_pi) / (upper_i - lower_i) <= x_tol``.
    f_tol : float
        Stop when every key column spreads by at most ``f_tol`` over the complex.
    max_retractions : int
        Bound on the halvings towards the centroid and then towards the best point.
    batch : int, optional
        Evaluate up to ``batch`` successive retraction candidates in one call to ``f``
        (speculatively: the result is the same as sequential evaluation, with more
        evaluations, fewer calls). Default: one candidate per call.
    callback : callable, optional
        ``callback(iteration, points (P, N), keys (P, p))`` after each iteration; a true
        return value stops the search with status ``"callback"``.
    initial : array_like, shape (k, N), optional
        Warm starts: the first ``min(k, P)`` points of the initial complex (clipped to the
        bounds; one that fails the feasibility test is left out), the rest drawn as in step 1.

    Returns
    -------
    ComplexResult

    Notes
    -----
    A candidate is accepted when it is feasible and lexicographically better than the
    worst of the other ``P - 1`` points (so it does not stay the worst); this is Box's
    rule and implies Deb's ``f(x_m) < f(x_R)``.
    """
    lo = np.atleast_1d(np.asarray(lower, float))
    hi = np.atleast_1d(np.asarray(upper, float))
    if lo.ndim != 1 or lo.shape != hi.shape:
        raise ValueError(f"bounds must be two vectors of one length, got shapes {lo.shape} and {hi.shape}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi > lo)):
        raise ValueError("bounds must be finite with lower < upper in every variable")
    n_var = lo.size
    P = 2 * n_var if n_points is None else int(n_points)
    if P < n_var + 1:
        raise ValueError(f"a complex needs at least N + 1 = {n_var + 1} points, got {P}")
    if not alpha > 0:
        raise ValueError(f"reflection factor alpha={alpha} must be positive")
    if max_iter < 0 or max_retractions < 0:
        raise ValueError("max_iter and max_retractions must be non-negative")
    if batch is not None and batch < 1:
        raise ValueError(f"batch={batch} must be at least 1")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    ev = _Evaluator(f, feasible, n_var)
    width = hi - lo

    # Step 1: initial complex of feasible points.
    pts = np.empty((P, n_var))
    n_ok = 0
    if initial is not None:
        X0 = np.clip(np.asarray(initial, float).reshape(-1, n_var)[:P], lo, hi)
        if X0.size and not np.all(np.isfinite(X0)):
            raise ValueError("initial points must be finite")
        X0 = X0[ev.feasible(X0)] if len(X0) else X0
        pts[: len(X0)] = X0
        n_ok = len(X0)
    draws = 0
    while n_ok < P:
        x = lo + rng.random(n_var) * width
        draws += 1
        if draws > 1000 * P:
            raise RuntimeError(f"only {n_ok} of {P} feasible points found in {1000 * P} random draws")
        if not ev.feasible(x)[0]:
            if n_ok == 0:
                continue
            c = pts[:n_ok].mean(axis=0)
            for _ in range(60):
                x = x + 0.5 * (c - x)
                if ev.feasible(x)[0]:
                    break
            else:
                continue
        pts[n_ok] = x
        n_ok += 1
    keys = ev.keys(pts)

    def record(it: int) -> ComplexIteration:
        b = lex_order(keys)[0]
        return ComplexIteration(it, float(keys[b, 0]), float(np.mean(keys[:, 0])), ev.count)

    history = [record(0)]
    b0 = lex_order(keys)[0]
    x_initial_best, f_initial_best = pts[b0].copy(), keys[b0].copy()

    def converged() -> str | None:
        if np.max((pts.max(axis=0) - pts.min(axis=0)) / width) <= x_tol:
            return "converged-x"
        if np.all(keys.max(axis=0) - keys.min(axis=0) <= f_tol):
            return "converged-f"
        return None

    status = converged() or "max-iter"
    it = 0
    while status == "max-iter" and it < max_iter:
        it += 1
        order = lex_order(keys)
        w, b = order[-1], order[0]
        threshold = keys[order[-2]]  # the worst of the others: a new point must beat it
        others = np.delete(pts, w, axis=0)
        c = others.mean(axis=0)
        x_new = np.clip(c + alpha * (c - pts[w]), lo, hi)

        # candidates: the reflection, its retractions halfway towards the centroid,
        # then halvings from the last of those towards the best point (Deb's rule)
        chain = [x_new]
        for target in (c, pts[b]):
            for _ in range(max_retractions):
                chain.append(chain[-1] + 0.5 * (target - chain[-1]))
        size = 1 if batch is None else batch
        accepted: tuple[Array, Array] | None = None
        for start in range(0, len(chain), size):
            block = np.array(chain[start : start + size])
            ok = ev.feasible(block)
            ks = np.full((block.shape[0], keys.shape[1]), np.inf)
            if np.any(ok):
                ks[ok] = ev.keys(block[ok])  # only feasible candidates are evaluated
            good = [i for i in range(block.shape[0]) if ok[i] and lex_less(ks[i], threshold)]
            if good:
                accepted = (block[good[0]], ks[good[0]])
                break
        if accepted is None:
            accepted = (pts[b].copy(), keys[b].copy())
        pts[w], keys[w] = accepted
        history.append(record(it))
        if callback is not None and callback(it, pts.copy(), keys.copy()):
            status = "callback"
            break
        status = converged() or "max-iter"

    b = lex_order(keys)[0]
    return ComplexResult(
        x_best=pts[b].copy(),
        f_best=keys[b].copy(),
        n_evaluations=ev.count,
        n_iterations=it,
        history=history,
        status=status,
        points=pts.copy(),
        keys=keys.copy(),
        x_initial_best=x_initial_best,
        f_initial_best=f_initial_best,
    )

"""Force closure and minimal cable tensions as convex programs (cvxpy + clarabel).

Each program is posed once with cvxpy ``Parameter`` objects and re-solved per
pose with clarabel. They are the reference for the fast exact batch methods in
`exoopt.cable.kernels`, which the workspace and the optimisers use.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass
class TensionResult:
    """Minimal tensions of one pose: ``feasible`` and ``T`` (N, NaN when infeasible).

    ``resolved`` is False when no solve settled the question (the solver stopped on a status
    other than optimal or infeasible every time it was tried): ``feasible`` is then False but
    the pose is *not* known to be infeasible, and ``status`` reads ``"unresolved: <status>"``.
    """

    feasible: bool
    T: Array
    status: str
    resolved: bool = True

    @property
    def total(self) -> float:
        return float(np.sum(self.T)) if self.feasible else float("nan")


class ForceClosureLP:
    """Force closure as an LP: ``rank A = 3`` and some ``T >= 1`` with ``A T = 0``.

    (``T >= 1`` instead of ``T > 0``: the cone is scale-invariant.)
    """

    def __init__(self, m: int):
        self.A = cp.Parameter((3, m))
        self.T = cp.Variable(m)
        self.problem = cp.Problem(cp.Minimize(0), [self.A @ self.T == 0, self.T >= 1])

    def __call__(self, A: Array) -> bool:
        A = np.asarray(A, float)
        if np.linalg.matrix_rank(A, tol=1e-9 * max(np.abs(A).max(), 1e-300)) < 3:
            return False
        scale = np.abs(A).max()
        self.A.value = A / scale
        self.problem.solve(solver=cp.CLARABEL)
        return self.problem.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)


class MinimalTensions:
    """Minimal tensions ``min sum T`` (norm 1, LP) or ``min |T|_2`` (norm 2, QP) subject to
    ``A T + w = 0`` and ``t_min <= T <= t_max``; posed once, solved per pose by clarabel."""

    def __init__(self, m: int, norm: int = 1):
        if norm not in (1, 2):
            raise ValueError(f"norm {norm} must be 1 or 2")
        self.m, self.norm = m, norm
        self.A = cp.Parameter((3, m))
        self.w = cp.Parameter(3)
        self.lo = cp.Parameter(m)
        self.hi = cp.Parameter(m)
        self.T = cp.Variable(m)
        obj = cp.sum(self.T) if norm == 1 else cp.sum_squares(self.T)
        cons = [self.A @ self.T + self.w == 0, self.T >= self.lo, self.T <= self.hi]
        self.problem = cp.Problem(cp.Minimize(obj), cons)

    #: Clarabel settings of the retries after a solve that settled nothing (more iterations,
    #: then also looser tolerances); the exact method is the last resort.
    RETRIES: tuple[dict[str, float], ...] = (
        {"max_iter": 2000},
        {"max_iter": 5000, "tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7, "tol_feas": 1e-7},
    )

    def solve_once(self, A: Array, w: Array, t_min: float, t_max: float, **settings: float) -> TensionResult:
        """One clarabel solve with ``settings``; ``resolved`` False on any status but optimal or infeasible."""
        self.A.value = np.asarray(A, float)
        self.w.value = np.asarray(w, float)
        self.lo.value = np.full(self.m, float(t_min))
        self.hi.value = np.full(self.m, float(t_max))
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # "solution may be inaccurate": the status says it
                self.problem.solve(solver=cp.CLARABEL, **settings)
        except cp.error.SolverError as exc:
            return TensionResult(False, np.full(self.m, np.nan), f"solver error: {exc}", resolved=False)
        st = str(self.problem.status)
        if st in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and self.T.value is not None:
            return TensionResult(True, np.clip(np.asarray(self.T.value, float), t_min, t_max), st)
        return TensionResult(False, np.full(self.m, np.nan), st, resolved=st == cp.INFEASIBLE)

    def __call__(self, A: Array, w: Array, t_min: float, t_max: float) -> TensionResult:
        """The minimal tensions of one pose; a solve that settles nothing is retried.

        A status other than optimal or infeasible (``user_limit``, ``infeasible_inaccurate``,
        a solver error) is retried with the settings of `RETRIES`, then by the exact
        enumeration (`exoopt.cable.kernels.min_tensions.min_tensions_batch()`, up to
        `MAX_RETRY_ENUMERATED` cables); if none settles it, the result is unresolved
        (``resolved`` False, ``status`` ``"unresolved: <first status>"``), never infeasible.
        """
        if t_min > t_max:
            raise ValueError(f"t_min={t_min:g} N exceeds t_max={t_max:g} N")
        first = self.solve_once(A, w, t_min, t_max)
        if first.resolved:
            return first
        for settings in self.RETRIES:
            r = self.solve_once(A, w, t_min, t_max, **settings)
            if r.resolved:
                return r
        exact = _exact_one(A, w, t_min, t_max, self.norm)
        if exact is not None:
            return exact
        return TensionResult(False, np.full(self.m, np.nan), f"unresolved: {first.status}", resolved=False)


#: Largest cable count for which an unresolved clarabel solve falls back to exact enumeration.
MAX_RETRY_ENUMERATED = 14


def _exact_one(A: Array, w: Array, t_min: float, t_max: float, norm: int) -> TensionResult | None:
    """The exact method's answer for one pose (None beyond `MAX_RETRY_ENUMERATED` cables)."""
    from exoopt.cable.kernels.min_tensions import min_tensions_batch, tension_faces

    m = np.shape(A)[-1]
    if m > MAX_RETRY_ENUMERATED:
        return None
    feas, T = min_tensions_batch(
        np.ascontiguousarray(np.asarray(A, float)[None]),
        np.ascontiguousarray(np.asarray(w, float)[None]),
        float(t_min),
        float(t_max),
        tension_faces(m, norm),
        norm,
    )
    return TensionResult(bool(feas[0]), T[0], "optimal (exact method)" if feas[0] else "infeasible (exact method)")


#: Largest cable count `minimal_tensions()` solves by exact enumeration.
MAX_ENUMERATED_CABLES = 10


@dataclass(frozen=True)
class MinimalTensionsResult:
    """Minimal tensions of ``n`` poses, as [`minimal_tensions()`][exoopt.cable.tensions.minimal_tensions] returns them.

    Attributes
    ----------
    feasible : ndarray of bool, shape (n,)
        Tensions within the bounds hold the pose's moment (False for an unresolved pose).
    tensions : ndarray of float, shape (n, m)
        The minimal tensions (N); NaN where not feasible.
    status : ndarray of str, shape (n,)
        Each pose's status (Python strings, object dtype): ``"optimal"``, ``"infeasible"``, or
        ``"unresolved: <solver status>"`` for a pose no solve settled (``feasible`` False
        there, but not known to be infeasible; see `count_unresolved()`).
    """

    feasible: NDArray[np.bool_]
    tensions: Array
    status: NDArray[np.object_]


def minimal_tensions(
    A: Array, w: Array, t_min: float, t_max: float, norm: int = 1, method: str = "auto"
) -> MinimalTensionsResult:
    """Minimal tensions for many poses: ``min sum T`` (norm 1) or ``min |T|_2`` (norm 2) subject
    to ``A T + w = 0`` and ``t_min <= T <= t_max``.

    Parameters
    ----------
    A : ndarray, shape (n, 3, m)
        Structure matrices (m).
    w : ndarray, shape (n, 3)
        External moments (N m).
    t_min, t_max : float
        Tension bounds (N).
    norm : {1, 2}
        Minimise the sum (1, LP) or the Euclidean norm (2, QP) of the tensions.
    method : {"auto", "fast", "clarabel"}
        ``"fast"`` (exact enumeration, `exoopt.cable.kernels.min_tensions.min_tensions_batch()`),
        ``"clarabel"`` (one cvxpy solve per pose, retried when it settles nothing: see
        `MinimalTensions`) or ``"auto"`` (fast up to `MAX_ENUMERATED_CABLES` cables, whose
        enumeration grows as ``C(m,3) 2^(m-3)``).

    Returns
    -------
    MinimalTensionsResult
        ``feasible`` ``(n,)``, ``tensions`` ``(n, m)`` in N (NaN where not feasible) and
        ``status`` ``(n,)``: ``"optimal"``, ``"infeasible"`` or ``"unresolved: <solver status>"``.
    """
    from exoopt.cable.kernels.min_tensions import min_tensions_batch, tension_faces

    if t_min > t_max:
        raise ValueError(f"t_min={t_min:g} N exceeds t_max={t_max:g} N")
    if norm not in (1, 2):
        raise ValueError(f"norm {norm} must be 1 or 2")
    A = np.ascontiguousarray(np.asarray(A, float))
    w = np.ascontiguousarray(np.asarray(w, float))
    m = A.shape[-1]
    if method == "auto":
        method = "fast" if m <= MAX_ENUMERATED_CABLES else "clarabel"
    if method == "fast":
        feas, T = min_tensions_batch(A, w, float(t_min), float(t_max), tension_faces(m, norm), norm)
        return MinimalTensionsResult(feas, T, np.where(feas, "optimal", "infeasible").astype(object))
    if method != "clarabel":
        raise ValueError(f"method {method!r} must be auto, fast or clarabel")
    prob = MinimalTensions(m, norm)
    sols = [prob(A[i], w[i], t_min, t_max) for i in range(A.shape[0])]
    feas = np.array([s.feasible for s in sols], bool)
    T = np.array([s.T for s in sols]).reshape(A.shape[0], m)
    st = np.array(
        [("optimal" if s.feasible else "infeasible") if s.resolved else s.status for s in sols],
        dtype=object,
    )
    return MinimalTensionsResult(feas, T, st)


def count_unresolved(status: Any) -> int:
    """How many of the statuses ``(n,)`` (the ``status`` of a `MinimalTensionsResult`) are
    unresolved (no solve settled the pose: not feasible, but not known to be infeasible)."""
    return sum(1 for s in np.asarray(status, dtype=object).ravel() if str(s).startswith("unresolved"))


def peak_tensions(A: Array, w: Array, t_min: float) -> tuple[Array, Array]:
    """The smallest largest tension that holds each pose's moment with every tension ``>= t_min``.

    ``min tau  s.t.  A T + w = 0,  t_min <= T <= tau`` per pose, exactly, by the vertex
    enumeration of `exoopt.cable.kernels.peak.peak_tension_batch()`. A pose is wrench-feasible
    under ``t_min <= T <= t_max`` exactly when its peak is at most ``t_max``.

    Parameters
    ----------
    A : ndarray, shape (n, 3, m)
        Structure matrices (m).
    w : ndarray, shape (n, 3)
        External moments (N m).
    t_min : float
        Lower tension bound (N).

    Returns
    -------
    peak : ndarray, shape (n,)
        N; +inf where no tensions ``>= t_min`` hold the moment.
    T : ndarray, shape (n, m)
        The min-max tensions (N; NaN where infeasible).
    """
    from exoopt.cable.kernels.peak import peak_faces, peak_tension_batch

    A = np.ascontiguousarray(np.asarray(A, float))
    w = np.ascontiguousarray(np.asarray(w, float))
    return peak_tension_batch(A, w, float(t_min), peak_faces(A.shape[-1]))  # type: ignore[no-any-return]


class PeakTensionLP:
    """``min tau s.t. A T + w = 0, t_min <= T <= tau`` posed once in cvxpy, solved per pose by clarabel
    (the reference for `peak_tensions()`)."""

    def __init__(self, m: int):
        self.m = m
        self.A = cp.Parameter((3, m))
        self.w = cp.Parameter(3)
        self.lo = cp.Parameter()
        self.T = cp.Variable(m)
        self.tau = cp.Variable()
        cons = [self.A @ self.T + self.w == 0, self.T >= self.lo, self.T <= self.tau]
        self.problem = cp.Problem(cp.Minimize(self.tau), cons)

    def __call__(self, A: Array, w: Array, t_min: float) -> tuple[float, Array]:
        """``(peak N, T (m,) N)`` of one pose; ``(inf, NaN)`` when infeasible."""
        self.A.value = np.asarray(A, float)
        self.w.value = np.asarray(w, float)
        self.lo.value = float(t_min)
        try:
            self.problem.solve(solver=cp.CLARABEL)
        except cp.error.SolverError:
            return float("inf"), np.full(self.m, np.nan)
        if self.problem.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and self.T.value is not None:
            return float(np.asarray(self.tau.value)), np.asarray(self.T.value, float)
        return float("inf"), np.full(self.m, np.nan)

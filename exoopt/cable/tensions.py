"""Force closure and minimal cable tensions as convex programs (cvxpy + clarabel).

Each program is posed once with cvxpy ``Parameter`` objects and re-solved per
pose with clarabel. They are the reference for the fast exact batch methods in
`exoopt.cable.kernels`, which the workspace and the optimisers use.
"""

from __future__ import annotations

from dataclasses import dataclass

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass
class TensionResult:
    """Minimal tensions of one pose: ``feasible`` and ``T`` (N, NaN when infeasible)."""

    feasible: bool
    T: Array
    status: str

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

    def __call__(self, A: Array, w: Array, t_min: float, t_max: float) -> TensionResult:
        if t_min > t_max:
            raise ValueError(f"t_min={t_min:g} N exceeds t_max={t_max:g} N")
        self.A.value = np.asarray(A, float)
        self.w.value = np.asarray(w, float)
        self.lo.value = np.full(self.m, float(t_min))
        self.hi.value = np.full(self.m, float(t_max))
        try:
            self.problem.solve(solver=cp.CLARABEL)
        except cp.error.SolverError as exc:
            return TensionResult(False, np.full(self.m, np.nan), f"solver error: {exc}")
        st = self.problem.status
        if st in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and self.T.value is not None:
            return TensionResult(True, np.clip(np.asarray(self.T.value, float), t_min, t_max), st)
        return TensionResult(False, np.full(self.m, np.nan), st)


#: Largest cable count `minimal_tensions()` solves by exact enumeration.
MAX_ENUMERATED_CABLES = 10


def minimal_tensions(
    A: Array, w: Array, t_min: float, t_max: float, norm: int = 1, method: str = "auto"
) -> tuple[NDArray[np.bool_], Array]:
    """Minimal tensions for many poses: ``A`` ``(n, 3, m)``, ``w`` ``(n, 3)``.

    ``method``: ``"fast"`` (exact enumeration, `exoopt.cable.kernels.min_tensions_batch()`),
    ``"clarabel"`` (one cvxpy solve per pose) or ``"auto"`` (fast up to
    `MAX_ENUMERATED_CABLES` cables, whose enumeration grows as ``C(m,3) 2^(m-3)``).

    Returns ``feasible`` ``(n,)`` and ``T`` ``(n, m)`` in N (NaN where infeasible).
    """
    from exoopt.cable.kernels import min_tensions_batch, tension_faces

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
        return min_tensions_batch(A, w, float(t_min), float(t_max), tension_faces(m, norm), norm)
    if method != "clarabel":
        raise ValueError(f"method {method!r} must be auto, fast or clarabel")
    prob = MinimalTensions(m, norm)
    sols = [prob(A[i], w[i], t_min, t_max) for i in range(A.shape[0])]
    return np.array([s.feasible for s in sols], bool), np.array([s.T for s in sols]).reshape(A.shape[0], m)


def peak_tensions(A: Array, w: Array, t_min: float) -> tuple[Array, Array]:
    """The smallest largest tension that holds each pose's moment with every tension ``>= t_min``.

    ``min tau  s.t.  A T + w = 0,  t_min <= T <= tau`` per pose, exactly, by the vertex
    enumeration of `exoopt.cable.kernels.peak_tension_batch()`. A pose is wrench-feasible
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
    from exoopt.cable.kernels import peak_faces, peak_tension_batch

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

"""Stiffness-optimal cable tensions by semidefinite programming (docs/cable-stiffness.md).

The full rotational stiffness of the cable mechanism at tensions ``T`` (N) is

``K(T) = k' A diag(1/L) A^T - sum_i T_i da_i/dw = K0 + sum_i T_i G_i``

(`exoopt.cable.statics.stiffness_matrix()` plus
`exoopt.cable.statics.geometric_stiffness()`), affine in ``T``. The tensions that make
the mechanism stiffest in its weakest direction solve the SDP

``max t  s.t.  sym(K(T)) >= t I,  A T + w = 0,  t_min <= T <= t_max``.

`MaxStiffnessSDP` poses it once in cvxpy with Parameters (DPP, so re-solves skip the
canonicalisation) and solves it per pose with clarabel; `max_stiffness_tensions()` runs
the fast exact batch method `exoopt.cable.kernels.stiffness.max_stiffness_batch()` (the
``m - 3``-dimensional null space of ``A`` parametrises the tensions, leaving a tiny SDP over
a polytope, solved by a barrier method with a certified duality gap), handing the rare poses
it cannot treat (a flat tension polytope, a rank-deficient ``A``) to clarabel.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

from exoopt.cable.layout import CableLayout
from exoopt.cable.statics import cable_rotation_derivatives, stiffness_matrix, structure_matrix

Array = NDArray[np.float64]

#: Tension objectives of ``exoopt tensions --objective``.
OBJECTIVES = ("min-sum", "min-norm", "max-stiffness")
#: Largest cable count solved by the fast batch method under ``method="auto"``.
MAX_FAST_CABLES = 10
#: Relative tolerance of the fast method's certified optimum.
FAST_RTOL = 1e-8


def stiffness_terms(R: Array, layout: CableLayout, k_prime: float) -> tuple[Array, Array]:
    """The affine form ``K(T) = K0 + sum_i T_i G_i`` of the full stiffness.

    Parameters
    ----------
    R : ndarray, shape (..., 3, 3)
        Humerus orientations in the base frame.
    layout : CableLayout
    k_prime : float
        Cables' axial stiffness k' (N per unit strain).

    Returns
    -------
    K0 : ndarray, shape (..., 3, 3)
        Eq. (3)'s ``k' A diag(1/L) A^T`` in N m/rad.
    G : ndarray, shape (..., m, 3, 3)
        ``G_i = -da_i/dw`` in m/rad (N m/rad per N of tension; not symmetric).
    """
    A, L = structure_matrix(R, layout)
    return stiffness_matrix(A, L, k_prime), -cable_rotation_derivatives(R, layout)


def full_stiffness(K0: Array, G: Array, T: Array) -> Array:
    """``K(T) = K0 + sum_i T_i G_i``: ``K0`` ``(..., 3, 3)``, ``G`` ``(..., m, 3, 3)``, ``T`` ``(..., m)`` N."""
    return np.asarray(K0 + np.einsum("...m,...mij->...ij", np.asarray(T, float), G))


def symmetric_part(K: Array) -> Array:
    """``sym(K) = (K + K^T) / 2`` over the last two axes."""
    K = np.asarray(K, float)
    return 0.5 * (K + np.swapaxes(K, -1, -2))


def lambda_min_sci(K: Array) -> tuple[Array, Array]:
    """Smallest eigenvalue of ``sym(K)`` (N m/rad) and its condition index, each ``(...)``.

    The condition index is ``max(lambda_min, 0) / lambda_max`` (0 when ``lambda_max <= 0``);
    for eq. (3)'s symmetric positive semidefinite matrix it is the SCI.
    """
    ev = np.linalg.eigvalsh(symmetric_part(K))
    top = np.where(ev[..., -1] > 0, ev[..., -1], 1.0)
    return np.asarray(ev[..., 0], float), np.where(ev[..., -1] > 0, np.clip(ev[..., 0], 0.0, None) / top, 0.0)


@dataclass
class StiffnessResult:
    """Stiffness-optimal tensions of one pose.

    ``feasible``; ``T`` (N, NaN when infeasible); ``lambda_min`` (N m/rad, NaN when
    infeasible) at ``T``; the solver ``status``; ``dual`` the dual matrix ``Z`` of the LMI
    (trace 1 at the optimum; None when infeasible).
    """

    feasible: bool
    T: Array
    lambda_min: float
    status: str
    dual: Array | None = None


#: Clarabel settings of the retries of a convex solve that settled nothing.
RETRY_SETTINGS: tuple[dict[str, float], ...] = (
    {"max_iter": 2000},
    {"max_iter": 5000, "tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7, "tol_feas": 1e-7},
)


class MaxStiffnessSDP:
    """``max t s.t. sym(K0 + sum T_i G_i) >= t I, A T + w = 0, t_min <= T <= t_max`` (cvxpy + clarabel).

    Posed once with Parameters (``K0`` 3x3 symmetric, the symmetric parts of the ``G_i``
    stacked as a ``9 x m`` matrix, ``A``, ``w`` and the bounds); the problem is DPP, so a
    re-solve only updates the numbers.
    """

    def __init__(self, m: int):
        self.m = m
        self.K0 = cp.Parameter((3, 3), symmetric=True)
        self.G = cp.Parameter((9, m))
        self.A = cp.Parameter((3, m))
        self.w = cp.Parameter(3)
        self.lo = cp.Parameter(m)
        self.hi = cp.Parameter(m)
        self.T = cp.Variable(m)
        self.t = cp.Variable()
        self.S = cp.Variable((3, 3), symmetric=True)
        K = self.K0 + cp.reshape(self.G @ self.T, (3, 3), order="F")
        self.lmi = self.S >> 0
        cons = [
            self.S == K - self.t * np.eye(3),
            self.lmi,
            self.A @ self.T + self.w == 0,
            self.T >= self.lo,
            self.T <= self.hi,
        ]
        self.problem = cp.Problem(cp.Maximize(self.t), cons)

    def __call__(self, K0: Array, G: Array, A: Array, w: Array, t_min: float, t_max: float) -> StiffnessResult:
        """Solve one pose: ``K0`` (3, 3), ``G`` (m, 3, 3) (symmetrised here), ``A`` (3, m), ``w`` (3,), bounds N."""
        if t_min > t_max:
            raise ValueError(f"t_min={t_min:g} N exceeds t_max={t_max:g} N")
        if not np.isfinite(t_max):
            raise ValueError(f"max-stiffness tensions need a finite t_max (got {t_max:g} N)")
        Gs = symmetric_part(np.asarray(G, float))
        self.K0.value = symmetric_part(np.asarray(K0, float))
        self.G.value = Gs.transpose(0, 2, 1).reshape(self.m, 9).T  # column-major vec of each G_i
        self.A.value = np.asarray(A, float)
        self.w.value = np.asarray(w, float)
        self.lo.value = np.full(self.m, float(t_min))
        self.hi.value = np.full(self.m, float(t_max))
        nan = np.full(self.m, np.nan)
        first = ""
        # a solve that settles nothing (user_limit, infeasible_inaccurate, a solver error) is
        # retried with more iterations, then looser tolerances; if none settles it the pose is
        # unresolved ("unresolved: <first status>"), not infeasible
        for settings in ({}, *RETRY_SETTINGS):
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # "solution may be inaccurate": the status says it
                    self.problem.solve(solver=cp.CLARABEL, **settings)
                st = str(self.problem.status)
            except cp.error.SolverError as exc:
                st = f"solver error: {exc}"
            first = first or st
            if st in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and self.T.value is not None:
                T = np.clip(np.asarray(self.T.value, float), t_min, t_max)
                lam, _ = lambda_min_sci(full_stiffness(self.K0.value, Gs, T))
                return StiffnessResult(True, T, float(lam), st, np.asarray(self.lmi.dual_value, float))
            if st == cp.INFEASIBLE:
                return StiffnessResult(False, nan, float("nan"), st)
        return StiffnessResult(False, nan, float("nan"), f"unresolved: {first}")


@dataclass
class StiffnessBatch:
    """Stiffness-optimal tensions of ``n`` poses.

    Attributes
    ----------
    feasible : (n,) bool
        Tensions within the bounds hold the load.
    T : (n, m) float
        Tensions (N); NaN where infeasible.
    lambda_min : (n,) float
        Smallest eigenvalue of ``sym K(T)`` at ``T`` (N m/rad); NaN where infeasible.
    upper_bound : (n,) float
        Certified upper bound on the optimal ``lambda_min`` (inf where not certified: an
        infeasible pose, a clarabel solve, or one decided by a threshold from above).
    n_clarabel : int
        Poses the fast method handed to clarabel.
    status : (n,) object
        ``"optimal"``, ``"infeasible"`` or, for a clarabel solve no retry settled,
        ``"unresolved: <solver status>"`` (``feasible`` False there, but not known to be infeasible).
    """

    feasible: NDArray[np.bool_]
    T: Array
    lambda_min: Array
    upper_bound: Array
    n_clarabel: int = 0
    status: Any = None


def max_stiffness_tensions(
    A: Array,
    w: Array,
    K0: Array,
    G: Array,
    t_min: float,
    t_max: float,
    method: str = "auto",
    threshold: float | None = None,
) -> StiffnessBatch:
    """Stiffness-optimal tensions for many poses.

    Parameters
    ----------
    A : ndarray, shape (n, 3, m)
        Structure matrices (m).
    w : ndarray, shape (n, 3)
        External moments (N m).
    K0, G : ndarray, shapes (n, 3, 3) and (n, m, 3, 3)
        `stiffness_terms()`.
    t_min, t_max : float
        Tension bounds (N); ``t_max`` must be finite.
    method : str
        ``"fast"`` (`exoopt.cable.kernels.stiffness.max_stiffness_batch()`, clarabel for the
        poses it hands back), ``"clarabel"`` (`MaxStiffnessSDP` per pose) or
        ``"auto"`` (fast up to `MAX_FAST_CABLES` cables).
    threshold : float, optional
        Only decide whether the optimal ``lambda_min`` reaches ``threshold`` (N m/rad): the
        fast method stops as soon as a feasible ``T`` with ``lambda_min >= threshold`` is
        found or the optimum is certified below it. ``T`` and ``lambda_min`` are then those
        of the point reached, not the optimum, and ``lambda_min >= threshold`` answers the
        question exactly. Ignored by ``"clarabel"``.

    Returns
    -------
    StiffnessBatch
    """
    from exoopt.cable.kernels.min_tensions import tension_faces
    from exoopt.cable.kernels.stiffness import SDP_FALLBACK, max_stiffness_batch

    if t_min > t_max:
        raise ValueError(f"t_min={t_min:g} N exceeds t_max={t_max:g} N")
    if not np.isfinite(t_max):
        raise ValueError(f"max-stiffness tensions need a finite t_max (got {t_max:g} N)")
    A = np.ascontiguousarray(np.asarray(A, float))
    w = np.ascontiguousarray(np.asarray(w, float))
    K0 = np.ascontiguousarray(symmetric_part(K0))
    Gs = np.ascontiguousarray(symmetric_part(G))
    n, m = A.shape[0], A.shape[-1]
    if method == "auto":
        method = "fast" if 4 <= m <= MAX_FAST_CABLES else "clarabel"
    if method not in ("fast", "clarabel"):
        raise ValueError(f"method {method!r} must be auto, fast or clarabel")
    if method == "fast" and m < 4:
        raise ValueError(f"the fast method needs at least 4 cables (got {m})")
    if method == "fast":
        thr = -np.inf if threshold is None else float(threshold)
        status, T, lam, ub = max_stiffness_batch(
            A, w, K0, Gs, float(t_min), float(t_max), tension_faces(m, 1), FAST_RTOL, thr, 400
        )
        feas = status != 0
        redo = np.flatnonzero(status == SDP_FALLBACK)
    else:
        feas = np.zeros(n, bool)
        T, lam, ub = np.full((n, m), np.nan), np.full(n, np.nan), np.full(n, np.inf)
        redo = np.arange(n)
    status = np.where(feas, "optimal", "infeasible").astype(object)
    if redo.size:
        sdp = MaxStiffnessSDP(m)
        for i in redo:
            r = sdp(K0[i], Gs[i], A[i], w[i], t_min, t_max)
            feas[i], T[i], lam[i], ub[i] = r.feasible, r.T, r.lambda_min, np.inf
            status[i] = r.status if r.status.startswith("unresolved") else ("optimal" if r.feasible else "infeasible")
    return StiffnessBatch(feas, T, lam, ub, int(redo.size) if method == "fast" else 0, status)


def pose_tensions(
    R: Array,
    layout: CableLayout,
    w: Array,
    t_min: float,
    t_max: float,
    objective: str = "min-sum",
    k_prime: float = 1e4,
    method: str = "auto",
    status: bool = False,
) -> Any:
    """Tensions of one objective at orientations ``R`` and the stiffness they give.

    Parameters
    ----------
    R : ndarray, shape (n, 3, 3)
    layout : CableLayout
    w : ndarray, shape (n, 3)
        External moments (N m).
    t_min, t_max : float
        Tension bounds (N).
    objective : str
        One of `OBJECTIVES`: ``min-sum`` (LP), ``min-norm`` (QP) or ``max-stiffness`` (SDP).
    k_prime : float
        Cables' axial stiffness k' (N).
    method : str
        ``auto``, ``fast`` or ``clarabel`` ([`minimal_tensions()`][exoopt.cable.tensions.minimal_tensions],
        `max_stiffness_tensions()`).

    status : bool
        Also return each pose's status (``optimal``, ``infeasible`` or, for a convex solve
        that settled nothing after its retries, ``unresolved: <solver status>``).

    Returns
    -------
    feasible : (n,) bool
    T : (n, m) N, NaN where infeasible
    lambda_min : (n,) N m/rad, smallest eigenvalue of ``sym K(T)``; NaN where infeasible
    sci : (n,) its condition index; NaN where infeasible
    status : (n,) str, with ``status=True``
    """
    from exoopt.cable.tensions import minimal_tensions

    if objective not in OBJECTIVES:
        raise ValueError(f"objective {objective!r} must be one of {', '.join(OBJECTIVES)}")
    if not (np.isfinite(k_prime) and k_prime > 0):
        raise ValueError(f"k_prime {k_prime:g} N must be positive")
    R = np.asarray(R, float)
    A, _ = structure_matrix(R, layout)
    K0, G = stiffness_terms(R, layout, k_prime)
    if objective == "max-stiffness":
        res = max_stiffness_tensions(A, w, K0, G, t_min, t_max, method)
        feas, T, st = res.feasible, res.T, res.status
    else:
        mt = minimal_tensions(A, w, t_min, t_max, 1 if objective == "min-sum" else 2, method)
        feas, T, st = mt.feasible, mt.tensions, mt.status
    lam, sci = np.full(len(R), np.nan), np.full(len(R), np.nan)
    if np.any(feas):
        lam[feas], sci[feas] = lambda_min_sci(full_stiffness(K0[feas], G[feas], T[feas]))
    if status:
        return feas, T, lam, sci, st
    return feas, T, lam, sci


def stiffness_feasible(
    R: Array,
    layout: CableLayout,
    w: Array,
    t_min: float,
    t_max: float,
    k_prime: float,
    min_stiffness: float,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Where some tensions within ``[t_min, t_max]`` hold ``w`` with ``lambda_min(sym K(T)) >= min_stiffness``.

    Parameters
    ----------
    R : ndarray, shape (n, 3, 3)
        Orientations.
    layout : CableLayout
        The attachment points and cables.
    w : ndarray, shape (n, 3)
        External moments (N m).
    t_min, t_max : float
        Tension bounds (N).
    k_prime : float
        Axial stiffness of the cables (N).
    min_stiffness : float
        The smallest eigenvalue of ``sym K(T)`` required (N m/rad).

    Returns
    -------
    stiff : ndarray of bool, shape (n,)
        Stiffness-feasible poses.
    wrench : ndarray of bool, shape (n,)
        Wrench-feasible poses (some tensions within the bounds hold ``w``).
    """
    if not (np.isfinite(k_prime) and k_prime > 0):
        raise ValueError(f"k_prime {k_prime:g} N must be positive")
    if not np.isfinite(min_stiffness):
        raise ValueError(f"min_stiffness {min_stiffness} must be finite")
    R = np.asarray(R, float)
    A, _ = structure_matrix(R, layout)
    K0, G = stiffness_terms(R, layout, k_prime)
    res = max_stiffness_tensions(A, w, K0, G, t_min, t_max, threshold=min_stiffness)
    stiff = res.feasible & (np.nan_to_num(res.lambda_min, nan=-np.inf) >= min_stiffness)
    return stiff, res.feasible

"""Exact stiffness-optimal tensions (the SDP of `exoopt.cable.stiffness`) in batch (numba).

``max t  s.t.  sym(K(T)) >= t I,  A T + w = 0,  lo <= T <= hi`` with
``K(T) = K0 + sum_i T_i G_i``. The tensions are ``T = T_p + N z`` (``N`` an orthonormal
basis of the null space of ``A``, ``T_p`` the mean of the feasible vertices of the tension
polytope, strictly inside it unless the polytope is flat), leaving an SDP in ``(z, t)``
with one 3x3 LMI and 2m linear inequalities, solved by a primal barrier (path-following)
method with Newton centring; the duality gap bound of the barrier certifies the optimum.
Tested against clarabel and a dual certificate.

- `max_stiffness_batch()`: the optimal tensions of many poses, with a status per pose
  (``SDP_*``);
- `_max_stiffness_pose()`: the barrier method for one pose, with its pieces
  `_barrier_value()`, `_chol3_logdet()` and `_solve_spd()`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from exoopt.cable.kernels.common import _sym_eig_min_max
from exoopt.cable.kernels.min_tensions import _solve_face

#: Status codes of `max_stiffness_batch()`.
SDP_INFEASIBLE, SDP_OPTIMAL, SDP_FALLBACK, SDP_ABOVE, SDP_BELOW = 0, 1, 2, 3, 4


@numba.njit(cache=True, error_model="numpy")
def _chol3_logdet(F, Linv):
    """Cholesky of a symmetric 3x3 ``F``; returns log det (or NaN if not positive definite)
    and writes ``F^-1`` into ``Linv``."""
    a00 = F[0, 0]
    if not a00 > 0.0:
        return np.nan
    l00 = math.sqrt(a00)
    l10 = F[1, 0] / l00
    l20 = F[2, 0] / l00
    a11 = F[1, 1] - l10 * l10
    if not a11 > 0.0:
        return np.nan
    l11 = math.sqrt(a11)
    l21 = (F[2, 1] - l20 * l10) / l11
    a22 = F[2, 2] - l20 * l20 - l21 * l21
    if not a22 > 0.0:
        return np.nan
    l22 = math.sqrt(a22)
    # inverse of the lower factor
    i00 = 1.0 / l00
    i11 = 1.0 / l11
    i22 = 1.0 / l22
    i10 = -l10 * i00 * i11
    i21 = -l21 * i11 * i22
    i20 = -(l20 * i00 + l21 * i10) * i22
    # F^-1 = Li^T Li
    Linv[0, 0] = i00 * i00 + i10 * i10 + i20 * i20
    Linv[0, 1] = i10 * i11 + i20 * i21
    Linv[0, 2] = i20 * i22
    Linv[1, 1] = i11 * i11 + i21 * i21
    Linv[1, 2] = i21 * i22
    Linv[2, 2] = i22 * i22
    Linv[1, 0] = Linv[0, 1]
    Linv[2, 0] = Linv[0, 2]
    Linv[2, 1] = Linv[1, 2]
    return 2.0 * (math.log(l00) + math.log(l11) + math.log(l22))


@numba.njit(cache=True, error_model="numpy")
def _solve_spd(H, g, out):
    """Solve ``H out = g`` for a small symmetric positive definite ``H`` (Cholesky of the
    Jacobi-scaled matrix); False if not SPD."""
    n = H.shape[0]
    dg = np.empty(n)
    for j in range(n):
        if not H[j, j] > 0.0:
            return False
        dg[j] = 1.0 / math.sqrt(H[j, j])
    Lc = np.zeros((n, n))
    for j in range(n):
        s = H[j, j] * dg[j] * dg[j]
        for k in range(j):
            s -= Lc[j, k] * Lc[j, k]
        if not s > 0.0:
            return False
        Lc[j, j] = math.sqrt(s)
        for i in range(j + 1, n):
            s = H[i, j] * dg[i] * dg[j]
            for k in range(j):
                s -= Lc[i, k] * Lc[j, k]
            Lc[i, j] = s / Lc[j, j]
    y = np.empty(n)
    for i in range(n):
        s = g[i] * dg[i]
        for k in range(i):
            s -= Lc[i, k] * y[k]
        y[i] = s / Lc[i, i]
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= Lc[k, i] * out[k]
        out[i] = s / Lc[i, i]
    for i in range(n):
        out[i] *= dg[i]
    return True


@numba.njit(cache=True, error_model="numpy")
def _barrier_value(x, C, Hz, Nn, h, F, Finv, s):
    """Barrier ``-sum log s - log det F`` at ``x = (z, t)``; NaN outside the domain.
    Fills ``F`` (the LMI matrix), ``Finv`` and the slacks ``s``. (The objective term
    ``-tau t`` is kept apart so that differences of the centring objective stay accurate.)"""
    d = Nn.shape[1]
    m = Nn.shape[0]
    t = x[d]
    val = 0.0
    for k in range(m):
        nz = 0.0
        for j in range(d):
            nz += Nn[k, j] * x[j]
        s[k] = h[k] - nz
        s[m + k] = h[m + k] + nz
        if not (s[k] > 0.0 and s[m + k] > 0.0):
            return np.nan
        val -= math.log(s[k]) + math.log(s[m + k])
    for a in range(3):
        for b in range(3):
            v = C[a, b]
            for j in range(d):
                v += x[j] * Hz[j, a, b]
            F[a, b] = v
        F[a, a] -= t
    ld = _chol3_logdet(F, Finv)
    if ld != ld:
        return np.nan
    return val - ld


@numba.njit(cache=True, error_model="numpy")
def _max_stiffness_pose(C, Hz, Nn, h, rtol, threshold, max_newton, x):
    """Barrier method for one pose; ``x`` holds ``(z, t)`` on entry (strictly feasible) and exit.

    Returns ``(status, upper_bound)``: `SDP_OPTIMAL` with the certified bound on the
    optimum, `SDP_ABOVE` / `SDP_BELOW` when ``threshold`` is decided first, or
    `SDP_FALLBACK` when the iteration limit is hit.
    """
    d = Nn.shape[1]
    m = Nn.shape[0]
    nv = d + 1
    nu = 2.0 * m + 3.0
    F = np.empty((3, 3))
    Finv = np.empty((3, 3))
    s = np.empty(2 * m)
    F2 = np.empty((3, 3))
    Finv2 = np.empty((3, 3))
    s2 = np.empty(2 * m)
    g = np.empty(nv)
    Hs = np.empty((nv, nv))
    dx = np.empty(nv)
    xt = np.empty(nv)
    FM = np.empty((nv, 3, 3))  # F^-1 M_j
    # scale: spread of the LMI matrix's eigenvalues at the start
    lo0, hi0 = _sym_eig_min_max(C[0, 0], C[0, 1], C[0, 2], C[1, 1], C[1, 2], C[2, 2])
    scale = max(abs(lo0), abs(hi0), 1e-300)
    tau = nu / scale
    newton = 0
    while True:
        # centre at tau
        phi = _barrier_value(x, C, Hz, Nn, h, F, Finv, s)
        lam2 = 0.0
        while True:
            if newton >= max_newton:
                return SDP_FALLBACK, np.inf
            newton += 1
            # gradient and Hessian
            for a in range(nv):
                g[a] = 0.0
                for b in range(nv):
                    Hs[a, b] = 0.0
            for k in range(m):
                for pos in range(2):
                    sk = s[k] if pos == 0 else s[m + k]
                    sign = 1.0 if pos == 0 else -1.0
                    for a in range(d):
                        ga = sign * Nn[k, a] / sk
                        g[a] += ga
                        for b in range(a + 1):
                            Hs[a, b] += ga * sign * Nn[k, b] / sk
            for j in range(nv):
                for a in range(3):
                    for b in range(3):
                        v = 0.0
                        for c in range(3):
                            mcb = Hz[j, c, b] if j < d else (-1.0 if c == b else 0.0)
                            v += Finv[a, c] * mcb
                        FM[j, a, b] = v
                tr = FM[j, 0, 0] + FM[j, 1, 1] + FM[j, 2, 2]
                g[j] -= tr
            g[d] -= tau
            for a in range(nv):
                for b in range(a + 1):
                    v = 0.0
                    for p in range(3):
                        for q in range(3):
                            v += FM[a, p, q] * FM[b, q, p]
                    Hs[a, b] += v
                    Hs[b, a] = Hs[a, b]
            for a in range(nv):
                xt[a] = -g[a]
            if not _solve_spd(Hs, xt, dx):
                return SDP_FALLBACK, np.inf
            lam2 = 0.0
            for a in range(nv):
                lam2 -= g[a] * dx[a]
            if lam2 < 1e-7:
                break
            # damped Newton with backtracking (Armijo)
            alpha = 1.0
            while True:
                for a in range(nv):
                    xt[a] = x[a] + alpha * dx[a]
                phi2 = _barrier_value(xt, C, Hz, Nn, h, F2, Finv2, s2)
                if phi2 == phi2 and (phi2 - phi) - tau * (xt[d] - x[d]) <= -0.25 * alpha * lam2:
                    break
                alpha *= 0.5
                if alpha < 1e-10:
                    break
            if alpha < 1e-10:
                break
            for a in range(nv):
                x[a] = xt[a]
            phi = phi2
            for a in range(3):
                for b in range(3):
                    F[a, b] = F2[a, b]
                    Finv[a, b] = Finv2[a, b]
            for k in range(2 * m):
                s[k] = s2[k]
            if threshold > -np.inf and x[d] >= threshold:
                return SDP_ABOVE, np.inf
        beta = math.sqrt(max(lam2, 0.0))
        beta = min(beta, 0.5)
        gap = (nu + (beta + math.sqrt(nu)) * beta / (1.0 - beta)) / tau
        ub = x[d] + gap
        if ub < threshold:
            return SDP_BELOW, ub
        if gap <= rtol * max(abs(x[d]), 1e-12 * scale):
            return SDP_OPTIMAL, ub
        tau *= 8.0


@numba.njit(cache=True, error_model="numpy")
def max_stiffness_batch(A, w, K0, G, lo, hi, vertices, rtol, threshold, max_newton):
    """Stiffness-optimal tensions for many poses (exact; see the module docstring).

    Parameters
    ----------
    A : ndarray, shape (n, 3, m)
        Structure matrices (m).
    w : ndarray, shape (n, 3)
        External moments (N m).
    K0 : ndarray, shape (n, 3, 3)
        Symmetric ``k' A diag(1/L) A^T`` (N m/rad).
    G : ndarray, shape (n, m, 3, 3)
        Symmetric parts of the per-tension stiffness terms (m/rad), so that
        ``sym K(T) = K0 + sum_i T_i G_i``.
    lo, hi : float
        Tension bounds (N), ``hi`` finite.
    vertices : ndarray of int
        The vertex codes ``tension_faces(m, 1)``.
    rtol : float
        Relative tolerance of the certified optimum.
    threshold : float
        Stop as soon as the optimum is known to be above or below it (``-inf``: solve to ``rtol``).
    max_newton : int
        Newton steps allowed per pose before the pose is handed back.

    Returns
    -------
    status : ndarray of int8, shape (n,)
        One of ``SDP_*``.
    T : ndarray, shape (n, m)
        Tensions (N; NaN unless the status is optimal, above or below).
    lam : ndarray, shape (n,)
        Smallest eigenvalue of ``sym K(T)`` at ``T``.
    ub : ndarray, shape (n,)
        Certified upper bound on the optimal ``t`` (inf when not certified).
    """
    n = A.shape[0]
    m = A.shape[2]
    d = m - 3
    status = np.zeros(n, np.int8)
    T = np.full((n, m), np.nan)
    lam = np.full(n, np.nan)
    ub = np.full(n, np.inf)
    cand = np.empty(m)
    Tp = np.empty(m)
    h = np.empty(2 * m)
    C = np.empty((3, 3))
    Hz = np.empty((d, 3, 3))
    Nn = np.empty((m, d))
    x = np.empty(d + 1)
    tolf = 1e-9  # relative to each vertex's tensions (`min_tensions._solve_face`)
    for t in range(n):
        nfeas = 0
        for i in range(m):
            Tp[i] = 0.0
        for f in range(vertices.shape[0]):
            obj = _solve_face(A[t], w[t], vertices[f], lo, hi, 1, cand, tolf)
            if obj < np.inf:
                nfeas += 1
                for i in range(m):
                    Tp[i] += cand[i]
        if nfeas == 0:
            status[t] = SDP_INFEASIBLE
            continue
        slack = np.inf
        for i in range(m):
            Tp[i] /= nfeas
            slack = min(slack, Tp[i] - lo, hi - Tp[i])
        if not slack > 1e-9 * max(hi - lo, 1e-300):
            status[t] = SDP_FALLBACK
            continue
        _u, sv, Vt = np.linalg.svd(np.ascontiguousarray(A[t]))
        if not sv[2] > 1e-12 * sv[0]:
            status[t] = SDP_FALLBACK
            continue
        for i in range(m):
            for j in range(d):
                Nn[i, j] = Vt[3 + j, i]
            h[i] = hi - Tp[i]
            h[m + i] = Tp[i] - lo
        for a in range(3):
            for b in range(3):
                v = K0[t, a, b]
                for i in range(m):
                    v += Tp[i] * G[t, i, a, b]
                C[a, b] = v
                for j in range(d):
                    v = 0.0
                    for i in range(m):
                        v += Nn[i, j] * G[t, i, a, b]
                    Hz[j, a, b] = v
        e0, e1 = _sym_eig_min_max(C[0, 0], C[0, 1], C[0, 2], C[1, 1], C[1, 2], C[2, 2])
        for j in range(d):
            x[j] = 0.0
        x[d] = e0 - 0.1 * max(abs(e0), abs(e1), 1e-300)
        st, bound = _max_stiffness_pose(C, Hz, Nn, h, rtol, threshold, max_newton, x)
        status[t] = st
        if st == SDP_FALLBACK:
            continue
        ub[t] = bound
        for i in range(m):
            v = Tp[i]
            for j in range(d):
                v += Nn[i, j] * x[j]
            T[t, i] = v
        s00, s01, s02 = K0[t, 0, 0], K0[t, 0, 1], K0[t, 0, 2]
        s11, s12, s22 = K0[t, 1, 1], K0[t, 1, 2], K0[t, 2, 2]
        for i in range(m):
            s00 += T[t, i] * G[t, i, 0, 0]
            s01 += T[t, i] * G[t, i, 0, 1]
            s02 += T[t, i] * G[t, i, 0, 2]
            s11 += T[t, i] * G[t, i, 1, 1]
            s12 += T[t, i] * G[t, i, 1, 2]
            s22 += T[t, i] * G[t, i, 2, 2]
        lam[t], _ = _sym_eig_min_max(s00, s01, s02, s11, s12, s22)
    return status, T, lam, ub

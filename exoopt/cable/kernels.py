"""Fast exact batch methods for the cable mechanism (numba).

- `fc_sci_batch()`: force closure by the strict induced-vector test and the
  stiffness condition index of eq. (3), per pose, from tilt-and-torsion angles.
- `min_tensions_batch()`: exact minimal tensions. The feasible set
  ``{A T = -w, t_min <= T <= t_max}`` is a polytope in at most ``m - 3``
  dimensions. For ``sum T`` (LP) the optimum is a vertex: 3 basic tensions solve
  a 3x3 system, the others sit at a bound; all ``C(m,3) 2^(m-3)`` vertices are
  enumerated. For ``|T|_2`` (QP) the optimum lies in the relative interior of a
  face (some tensions at bounds, the free ones the least-norm solution of the
  remaining equations); all faces with at least three free tensions are
  enumerated. Both are tested against clarabel.
- `max_stiffness_batch()`: exact stiffness-optimal tensions (the SDP of
  `exoopt.cable.stiffness`) over the null space of ``A``, by a barrier method with a
  certified duality gap; tested against clarabel and a dual certificate.
"""

from __future__ import annotations

import itertools
import math

import numba
import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@numba.njit(cache=True, error_model="numpy")
def _sym_eig_min_max(s00, s01, s02, s11, s12, s22):
    """Smallest and largest eigenvalue of a symmetric 3x3 matrix (closed form)."""
    p1 = s01 * s01 + s02 * s02 + s12 * s12
    q = (s00 + s11 + s22) / 3.0
    if p1 <= 1e-30 * (s00 * s00 + s11 * s11 + s22 * s22 + 1e-300):
        lo = min(s00, min(s11, s22))
        hi = max(s00, max(s11, s22))
        return lo, hi
    p2 = (s00 - q) ** 2 + (s11 - q) ** 2 + (s22 - q) ** 2 + 2.0 * p1
    p = math.sqrt(p2 / 6.0)
    b00, b11, b22 = (s00 - q) / p, (s11 - q) / p, (s22 - q) / p
    b01, b02, b12 = s01 / p, s02 / p, s12 / p
    r = 0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02))
    r = min(1.0, max(-1.0, r))
    phi = math.acos(r) / 3.0
    e1 = q + 2.0 * p * math.cos(phi)
    e3 = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
    return e3, e1


@numba.njit(cache=True, error_model="numpy", inline="always")
def _tilt_torsion_matrix(phi, theta, sigma):
    """The entries of ``R = Rz(phi) Ry(theta) Rz(sigma - phi)`` (tilt-and-torsion, rad), row by row.

    The one fast form of [`tilt_torsion_matrix`][exoopt.cable.pose.tilt_torsion_matrix],
    shared by every kernel here (tested against it).
    """
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    ps = sigma - phi
    cp, sp = math.cos(ps), math.sin(ps)
    return (
        cf * ct * cp - sf * sp,
        -cf * ct * sp - sf * cp,
        cf * st,
        sf * ct * cp + cf * sp,
        -sf * ct * sp + cf * cp,
        sf * st,
        -st * cp,
        st * sp,
        ct,
    )


@numba.njit(cache=True, error_model="numpy")
def _pose_columns(phi, theta, sigma, P, B, A, L):
    """Fill ``A`` (3, m; metres) and ``L`` (m; mm) for one tilt-and-torsion pose."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = _tilt_torsion_matrix(phi, theta, sigma)
    m = P.shape[0]
    for i in range(m):
        px = m00 * P[i, 0] + m01 * P[i, 1] + m02 * P[i, 2]
        py = m10 * P[i, 0] + m11 * P[i, 1] + m12 * P[i, 2]
        pz = m20 * P[i, 0] + m21 * P[i, 1] + m22 * P[i, 2]
        dx, dy, dz = B[i, 0] - px, B[i, 1] - py, B[i, 2] - pz
        li = math.sqrt(dx * dx + dy * dy + dz * dz)
        L[i] = li
        lx, ly, lz = dx / li, dy / li, dz / li
        px *= 1e-3
        py *= 1e-3
        pz *= 1e-3
        A[0, i] = py * lz - pz * ly
        A[1, i] = pz * lx - px * lz
        A[2, i] = px * ly - py * lx


@numba.njit(cache=True, error_model="numpy")
def _closure(A, tol):
    m = A.shape[1]
    scale = 0.0
    for i in range(m):
        scale = max(scale, math.sqrt(A[0, i] ** 2 + A[1, i] ** 2 + A[2, i] ** 2))
    s2 = tol * scale * scale
    s3 = tol * scale * scale * scale
    rank3 = False
    for i in range(m):
        for j in range(i + 1, m):
            cx = A[1, i] * A[2, j] - A[2, i] * A[1, j]
            cy = A[2, i] * A[0, j] - A[0, i] * A[2, j]
            cz = A[0, i] * A[1, j] - A[1, i] * A[0, j]
            if math.sqrt(cx * cx + cy * cy + cz * cz) <= s2:
                continue
            pos = False
            neg = False
            for k in range(m):
                if k == i or k == j:
                    continue
                b = cx * A[0, k] + cy * A[1, k] + cz * A[2, k]
                if b > s3:
                    pos = True
                elif b < -s3:
                    neg = True
            if pos or neg:
                rank3 = True
            if not (pos and neg):
                return False
    return rank3


@numba.njit(cache=True, error_model="numpy")
def fc_sci_batch(phi, theta, sigma, P, B, tol=1e-12):
    """Force closure (bool) and SCI of eq. (3) for poses given in radians.

    ``P`` and ``B`` are the ``(m, 3)`` platform and base points (mm) of each cable.
    """
    n = phi.shape[0]
    m = P.shape[0]
    fc = np.zeros(n, np.bool_)
    sci = np.zeros(n)
    A = np.empty((3, m))
    L = np.empty(m)
    for t in range(n):
        _pose_columns(phi[t], theta[t], sigma[t], P, B, A, L)
        fc[t] = _closure(A, tol)
        s00 = s01 = s02 = s11 = s12 = s22 = 0.0
        for i in range(m):
            w = 1.0 / (L[i] * 1e-3)
            a0, a1, a2 = A[0, i], A[1, i], A[2, i]
            s00 += w * a0 * a0
            s01 += w * a0 * a1
            s02 += w * a0 * a2
            s11 += w * a1 * a1
            s12 += w * a1 * a2
            s22 += w * a2 * a2
        lo, hi = _sym_eig_min_max(s00, s01, s02, s11, s12, s22)
        sci[t] = max(lo, 0.0) / hi if hi > 0.0 else 0.0
    return fc, sci


def face_table(m: int, min_free: int = 3) -> NDArray[np.int8]:
    """All faces of the tension box as codes per cable: 0 free, 1 at t_min, 2 at t_max;
    shape ``(faces, m)``, with at least ``min_free`` free tensions."""
    rows = [c for c in itertools.product((0, 1, 2), repeat=m) if c.count(0) >= min_free]
    return np.array(rows, np.int8).reshape(-1, m)


@numba.njit(cache=True, error_model="numpy")
def _solve_face(A, w, code, lo, hi, norm, out, tolf):
    """Tensions on one face; returns objective or +inf when infeasible/degenerate."""
    m = A.shape[1]
    # right-hand side r = -w - A_fixed T_fixed
    r0, r1, r2 = -w[0], -w[1], -w[2]
    nfree = 0
    for i in range(m):
        if code[i] == 0:
            nfree += 1
        else:
            v = lo if code[i] == 1 else hi
            out[i] = v
            r0 -= A[0, i] * v
            r1 -= A[1, i] * v
            r2 -= A[2, i] * v
    # M = A_F A_F^T (3x3), y = M^-1 r, T_F = A_F^T y (least-norm; exact when nfree == 3)
    g00 = g01 = g02 = g11 = g12 = g22 = 0.0
    for i in range(m):
        if code[i] == 0:
            a0, a1, a2 = A[0, i], A[1, i], A[2, i]
            g00 += a0 * a0
            g01 += a0 * a1
            g02 += a0 * a2
            g11 += a1 * a1
            g12 += a1 * a2
            g22 += a2 * a2
    c00 = g11 * g22 - g12 * g12
    c01 = g02 * g12 - g01 * g22
    c02 = g01 * g12 - g02 * g11
    det = g00 * c00 + g01 * c01 + g02 * c02
    tr = g00 + g11 + g22
    if not abs(det) > 1e-14 * tr * tr * tr:
        return np.inf
    c11 = g00 * g22 - g02 * g02
    c12 = g01 * g02 - g00 * g12
    c22 = g00 * g11 - g01 * g01
    y0 = (c00 * r0 + c01 * r1 + c02 * r2) / det
    y1 = (c01 * r0 + c11 * r1 + c12 * r2) / det
    y2 = (c02 * r0 + c12 * r1 + c22 * r2) / det
    obj = 0.0
    for i in range(m):
        if code[i] == 0:
            t = A[0, i] * y0 + A[1, i] * y1 + A[2, i] * y2
            if t < lo - tolf or t > hi + tolf:
                return np.inf
            out[i] = min(max(t, lo), hi)
        obj += out[i] if norm == 1 else out[i] * out[i]
    return obj


@numba.njit(cache=True, error_model="numpy")
def min_tensions_batch(A, w, lo, hi, faces, norm):
    """Exact minimal tensions for many poses.

    Parameters
    ----------
    A : ndarray, shape (n, 3, m)
        Structure matrices (m).
    w : ndarray, shape (n, 3)
        External moments (N m).
    lo, hi : float
        Tension bounds (N).
    faces : ndarray of int
        `face_table()` (vertices only, i.e. exactly three free tensions, suffice for ``norm == 1``).
    norm : {1, 2}
        Minimise the sum (1) or the Euclidean norm (2) of the tensions.

    Returns
    -------
    feasible : ndarray of bool, shape (n,)
        Whether tensions within the bounds balance the moment.
    T : ndarray, shape (n, m)
        Tensions (N, NaN where infeasible).
    """
    n = A.shape[0]
    m = A.shape[2]
    T = np.full((n, m), np.nan)
    feas = np.zeros(n, np.bool_)
    cand = np.empty(m)
    tolf = 1e-9 * max(abs(hi), abs(lo), 1.0)
    for t in range(n):
        best = np.inf
        for f in range(faces.shape[0]):
            obj = _solve_face(A[t], w[t], faces[f], lo, hi, norm, cand, tolf)
            if obj < best:
                best = obj
                for i in range(m):
                    T[t, i] = cand[i]
        feas[t] = best < np.inf
    return feas, T


def tension_faces(m: int, norm: int) -> NDArray[np.int8]:
    """The faces to enumerate: vertices for the LP, every face with >= 3 free tensions for the QP."""
    table = face_table(m)
    if norm == 1:
        table = table[np.count_nonzero(table == 0, axis=1) == 3]
    return table


# ---------------------------------------------------------------- stiffness-optimal tensions
#
# ``max t  s.t.  sym(K(T)) >= t I,  A T + w = 0,  lo <= T <= hi`` with
# ``K(T) = K0 + sum_i T_i G_i``. The tensions are ``T = T_p + N z`` (``N`` an orthonormal
# basis of the null space of ``A``, ``T_p`` the mean of the feasible vertices of the tension
# polytope, strictly inside it unless the polytope is flat), leaving an SDP in ``(z, t)``
# with one 3x3 LMI and 2m linear inequalities, solved by a primal barrier (path-following)
# method with Newton centring; the duality gap bound of the barrier certifies the optimum.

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
    """Stiffness-optimal tensions for many poses (exact; see the section comment above).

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
    tolf = 1e-9 * max(abs(hi), abs(lo), 1.0)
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


# ---------------------------------------------------------------- peak (min-max) tensions
#
# ``min tau  s.t.  A T + w = 0,  lo <= T_i <= tau``: the smallest largest cable tension that
# holds the moment ``w`` with every tension at least ``lo``. The polyhedron in ``(T, tau)``
# is pointed, so the optimum is a vertex: 3 equations and ``m + 1`` unknowns leave ``m - 2``
# active bounds, at least one of them ``T_i = tau`` (``tau`` appears in no other). Each
# vertex has two free tensions, some at ``lo`` and the rest (at least one) at ``tau``, and
# solves the 3 x 3 system ``[a_f1, a_f2, sum_hi a_i] (T_f1, T_f2, tau) = -w - lo sum_lo a_i``;
# all ``C(m, 2) (2^(m-2) - 1)`` of them are enumerated. A pose is wrench-feasible under
# ``lo <= T <= hi`` exactly when its peak is at most ``hi``.


def peak_faces(m: int) -> NDArray[np.int8]:
    """Vertex codes of the min-max tension LP, ``(faces, m)``: 0 free (exactly two), 1 at
    the lower bound, 2 at the peak (at least one)."""
    rows = [c for c in itertools.product((0, 1, 2), repeat=m) if c.count(0) == 2 and 2 in c]
    return np.array(rows, np.int8).reshape(-1, m)


@numba.njit(cache=True, error_model="numpy")
def _face_triples(faces):
    """``(f0, f1, mask)`` of each vertex code: the two free cables and the bit mask of those at the peak."""
    k = faces.shape[0]
    f0 = np.empty(k, np.int64)
    f1 = np.empty(k, np.int64)
    mask = np.empty(k, np.int64)
    for f in range(k):
        a = -1
        b = -1
        mk = 0
        for i in range(faces.shape[1]):
            if faces[f, i] == 0:
                if a < 0:
                    a = i
                else:
                    b = i
            elif faces[f, i] == 2:
                mk |= 1 << i
        f0[f], f1[f], mask[f] = a, b, mk
    return f0, f1, mask


@numba.njit(cache=True, error_model="numpy")
def _subset_sums(A, sums):
    """``sums[mask]`` = the sum of the columns of ``A`` in ``mask`` (``(2^m, 3)``)."""
    sums[0, 0] = sums[0, 1] = sums[0, 2] = 0.0
    for mk in range(1, sums.shape[0]):
        low = mk & -mk
        i = 0
        while (1 << i) != low:
            i += 1
        prev = mk ^ low
        sums[mk, 0] = sums[prev, 0] + A[0, i]
        sums[mk, 1] = sums[prev, 1] + A[1, i]
        sums[mk, 2] = sums[prev, 2] + A[2, i]


@numba.njit(cache=True, error_model="numpy")
def _peak_pose(A, w, lo, f0s, f1s, masks, sums, T, tolf):
    """Min-max tensions of one pose (``T`` gets them); returns the peak, +inf if infeasible.

    Vertex by vertex: the free cables ``a = a_f0``, ``b = a_f1``, the peak cables' sum
    ``h = sums[mask]`` and ``r = -w - lo (sum of the others)``; Cramer's rule on ``[a b h]``
    gives ``tau`` first (the cofactors of ``h``), so a vertex not below the best so far costs
    one determinant.
    """
    m = A.shape[1]
    _subset_sums(A, sums)
    full = (1 << m) - 1
    s0, s1, s2 = sums[full, 0], sums[full, 1], sums[full, 2]
    best = np.inf
    bf = -1
    bt0 = bt1 = 0.0
    for f in range(f0s.shape[0]):
        i0, i1, mk = f0s[f], f1s[f], masks[f]
        a0, a1, a2 = A[0, i0], A[1, i0], A[2, i0]
        b0, b1, b2 = A[0, i1], A[1, i1], A[2, i1]
        h0, h1, h2 = sums[mk, 0], sums[mk, 1], sums[mk, 2]
        r0 = -w[0] - lo * (s0 - a0 - b0 - h0)
        r1 = -w[1] - lo * (s1 - a1 - b1 - h1)
        r2 = -w[2] - lo * (s2 - a2 - b2 - h2)
        x0 = a1 * b2 - a2 * b1
        x1 = a2 * b0 - a0 * b2
        x2 = a0 * b1 - a1 * b0
        det = x0 * h0 + x1 * h1 + x2 * h2
        scale2 = (a0 * a0 + a1 * a1 + a2 * a2) * (b0 * b0 + b1 * b1 + b2 * b2) * (h0 * h0 + h1 * h1 + h2 * h2)
        if not det * det > 1e-24 * scale2:
            continue
        tau = (x0 * r0 + x1 * r1 + x2 * r2) / det
        tol = tolf * max(1.0, abs(tau))
        if tau < lo - tol or tau >= best:
            continue
        t0 = (r0 * (b1 * h2 - b2 * h1) + r1 * (b2 * h0 - b0 * h2) + r2 * (b0 * h1 - b1 * h0)) / det
        t1 = (a0 * (r1 * h2 - r2 * h1) + a1 * (r2 * h0 - r0 * h2) + a2 * (r0 * h1 - r1 * h0)) / det
        if t0 < lo - tol or t1 < lo - tol or t0 > tau + tol or t1 > tau + tol:
            continue
        best, bf, bt0, bt1 = tau, f, t0, t1
    if bf < 0:
        for i in range(m):
            T[i] = np.nan
        return np.inf
    tau = max(best, lo)
    mk = masks[bf]
    for i in range(m):
        T[i] = tau if (mk >> i) & 1 else lo
    T[f0s[bf]] = min(max(bt0, lo), tau)
    T[f1s[bf]] = min(max(bt1, lo), tau)
    return tau


@numba.njit(cache=True, error_model="numpy")
def peak_tension_batch(A, w, lo, faces):
    """Exact min-max tensions for many poses.

    Parameters
    ----------
    A : (n, 3, m) structure matrices (m); w : (n, 3) external moments (N m);
    lo : lower tension bound (N); faces : `peak_faces()`.

    Returns
    -------
    peak : (n,) the smallest achievable largest tension (N); +inf where no tensions
    ``>= lo`` hold the moment. T : (n, m) the tensions of the optimal vertex (N, NaN where
    infeasible).
    """
    n = A.shape[0]
    m = A.shape[2]
    f0s, f1s, masks = _face_triples(faces)
    sums = np.empty((1 << m, 3))
    peak = np.full(n, np.inf)
    T = np.full((n, m), np.nan)
    for t in range(n):
        peak[t] = _peak_pose(A[t], w[t], lo, f0s, f1s, masks, sums, T[t], 1e-9)
    return peak, T


@numba.njit(cache=True, error_model="numpy")
def _peak_design(phi, theta, sigma, P, B, w, lo, f0s, f1s, masks, out, start, stop):
    m = P.shape[0]
    A = np.empty((3, m))
    L = np.empty(m)
    T = np.empty(m)
    sums = np.empty((1 << m, 3))
    for t in range(start, stop):
        _pose_columns(phi[t], theta[t], sigma[t], P, B, A, L)
        out[t] = _peak_pose(A, w[t], lo, f0s, f1s, masks, sums, T, 1e-9)


@numba.njit(cache=True, error_model="numpy")
def _peak_designs_serial(phi, theta, sigma, P, B, w, lo, faces):
    f0s, f1s, masks = _face_triples(faces)
    n = phi.shape[0]
    out = np.empty((P.shape[0], n))
    for d in range(P.shape[0]):
        _peak_design(phi, theta, sigma, P[d], B[d], w, lo, f0s, f1s, masks, out[d], 0, n)
    return out


#: Poses per work item of the threaded kernel.
PEAK_CHUNK = 256


@numba.njit(cache=True, parallel=True, error_model="numpy")
def _peak_designs_parallel(phi, theta, sigma, P, B, w, lo, faces):
    f0s, f1s, masks = _face_triples(faces)
    n = phi.shape[0]
    k = P.shape[0]
    chunks = (n + PEAK_CHUNK - 1) // PEAK_CHUNK
    out = np.empty((k, n))
    for job in numba.prange(k * chunks):
        d = job // chunks
        c = job % chunks
        _peak_design(
            phi, theta, sigma, P[d], B[d], w, lo, f0s, f1s, masks, out[d], c * PEAK_CHUNK, min(n, (c + 1) * PEAK_CHUNK)
        )
    return out


#: Pose-design pairs below which `peak_tension_designs()` runs in one
#: thread (threads cost more to wake than a small batch takes).
PEAK_PARALLEL_PAIRS = 4000


def peak_tension_designs(phi, theta, sigma, P, B, w, lo, faces):
    """Peak tensions of ``k`` designs at ``n`` poses: ``(k, n)`` N (+inf where infeasible).

    ``phi, theta, sigma`` ``(n,)`` rad; ``P``, ``B`` ``(k, m, 3)`` platform and base points
    of each design's cables (mm); ``w`` ``(n, 3)`` N m; ``lo`` N. Work items of
    `PEAK_CHUNK` poses of one design run in parallel threads when there are at least
    `PEAK_PARALLEL_PAIRS` pose-design pairs.
    """
    if P.shape[0] * phi.shape[0] >= PEAK_PARALLEL_PAIRS:
        return _peak_designs_parallel(phi, theta, sigma, P, B, w, lo, faces)
    return _peak_designs_serial(phi, theta, sigma, P, B, w, lo, faces)


# ---------------------------------------------------------------- interference margins


@numba.njit(cache=True, error_model="numpy")
def _clamp01(x):
    return min(max(x, 0.0), 1.0)


@numba.njit(cache=True, error_model="numpy")
def _segment_distance(p0x, p0y, p0z, p1x, p1y, p1z, q0x, q0y, q0z, q1x, q1y, q1z):
    """Scalar form of [`exoopt.cable.interference.segment_distance()`][exoopt.cable.interference.segment_distance]
    (same branches and
    tolerances; tested against it)."""
    d1x, d1y, d1z = p1x - p0x, p1y - p0y, p1z - p0z
    d2x, d2y, d2z = q1x - q0x, q1y - q0y, q1z - q0z
    rx, ry, rz = p0x - q0x, p0y - q0y, p0z - q0z
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    c = d1x * rx + d1y * ry + d1z * rz
    b = d1x * d2x + d1y * d2y + d1z * d2z
    scale = a + e + rx * rx + ry * ry + rz * rz
    pt_a = a <= 1e-24 * scale
    pt_e = e <= 1e-24 * scale
    if pt_a and pt_e:
        s = 0.0
        t = 0.0
    elif pt_a:
        s = 0.0
        t = _clamp01(f / e)
    elif pt_e:
        t = 0.0
        s = _clamp01(-c / a)
    elif a * e - b * b <= 1e-12 * a * e:
        # (nearly) parallel: the best of the four end point-to-segment pairs, in the same order
        best = -1.0
        s = 0.0
        t = 0.0
        for k in range(4):
            if k == 0:
                si, ti = 0.0, _clamp01(f / e)
            elif k == 1:
                si, ti = 1.0, _clamp01((f + b) / e)
            elif k == 2:
                si, ti = _clamp01(-c / a), 0.0
            else:
                si, ti = _clamp01((b - c) / a), 1.0
            gx = rx + si * d1x - ti * d2x
            gy = ry + si * d1y - ti * d2y
            gz = rz + si * d1z - ti * d2z
            g = gx * gx + gy * gy + gz * gz
            if best < 0.0 or g < best:
                best, s, t = g, si, ti
    else:
        s = _clamp01((b * f - c * e) / (a * e - b * b))
        t = (b * s + f) / e
        if t < 0.0:
            t = 0.0
            s = _clamp01(-c / a)
        elif t > 1.0:
            t = 1.0
            s = _clamp01((b - c) / a)
    dx = rx + s * d1x - t * d2x
    dy = ry + s * d1y - t * d2y
    dz = rz + s * d1z - t * d2z
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@numba.njit(cache=True, error_model="numpy")
def interference_batch(phi, theta, sigma, P, B, pairs, humerus_length, humerus_radius, clearance):
    """Smallest cable-arm and cable-cable margin (mm) per pose (radians in, ``(n,)`` each).

    ``P``, ``B``: ``(m, 3)`` platform and base points (mm) of each cable; ``pairs``:
    ``(k, 2)`` int64 indices of the cables sharing no attachment point. The margins are
    those of [`exoopt.cable.interference.pose_margins()`][exoopt.cable.interference.pose_margins] (tested against it);
    the
    cable-cable minimum is ``+inf`` when ``k = 0``. Returns ``(arm (n,), cable (n,))``.
    """
    n = phi.shape[0]
    m = P.shape[0]
    arm = np.empty(n)
    cab = np.empty(n)
    W = np.empty((m, 3))
    for t in range(n):
        m00, m01, m02, m10, m11, m12, m20, m21, m22 = _tilt_torsion_matrix(phi[t], theta[t], sigma[t])
        for i in range(m):
            W[i, 0] = m00 * P[i, 0] + m01 * P[i, 1] + m02 * P[i, 2]
            W[i, 1] = m10 * P[i, 0] + m11 * P[i, 1] + m12 * P[i, 2]
            W[i, 2] = m20 * P[i, 0] + m21 * P[i, 1] + m22 * P[i, 2]
        hx, hy, hz = humerus_length * m02, humerus_length * m12, humerus_length * m22
        lo = np.inf
        for i in range(m):
            d = _segment_distance(B[i, 0], B[i, 1], B[i, 2], W[i, 0], W[i, 1], W[i, 2], 0.0, 0.0, 0.0, hx, hy, hz)
            lo = min(lo, d)
        arm[t] = lo - humerus_radius
        lo = np.inf
        for k in range(pairs.shape[0]):
            i, j = pairs[k, 0], pairs[k, 1]
            d = _segment_distance(
                B[i, 0],
                B[i, 1],
                B[i, 2],
                W[i, 0],
                W[i, 1],
                W[i, 2],
                B[j, 0],
                B[j, 1],
                B[j, 2],
                W[j, 0],
                W[j, 1],
                W[j, 2],
            )
            lo = min(lo, d)
        cab[t] = lo - clearance
    return arm, cab

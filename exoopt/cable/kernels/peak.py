"""Exact peak (min-max) tensions by vertex enumeration, one design or many (numba).

``min tau  s.t.  A T + w = 0,  lo <= T_i <= tau``: the smallest largest cable tension that
holds the moment ``w`` with every tension at least ``lo``. The polyhedron in ``(T, tau)``
is pointed, so the optimum is a vertex: 3 equations and ``m + 1`` unknowns leave ``m - 2``
active bounds, at least one of them ``T_i = tau`` (``tau`` appears in no other). Each
vertex has two free tensions, some at ``lo`` and the rest (at least one) at ``tau``, and
solves the 3 x 3 system ``[a_f1, a_f2, sum_hi a_i] (T_f1, T_f2, tau) = -w - lo sum_lo a_i``;
all ``C(m, 2) (2^(m-2) - 1)`` of them are enumerated. A pose is wrench-feasible under
``lo <= T <= hi`` exactly when its peak is at most ``hi``.

- `peak_faces()`: the vertex codes;
- `peak_tension_batch()`: the peak tensions of many poses from their structure matrices;
- `peak_tension_designs()`: those of many designs at many poses from tilt-and-torsion
  angles, in threads (`PEAK_CHUNK`, `PEAK_PARALLEL_PAIRS`) for a large batch.
"""

from __future__ import annotations

import itertools

import numba
import numpy as np
from numpy.typing import NDArray

from exoopt.cable.kernels.common import _pose_columns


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

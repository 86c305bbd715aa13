"""Exact minimal tensions by enumerating the faces of the tension box (numba).

The feasible set ``{A T = -w, t_min <= T <= t_max}`` is a polytope in at most ``m - 3``
dimensions. For ``sum T`` (LP) the optimum is a vertex: 3 basic tensions solve a 3x3
system, the others sit at a bound; all ``C(m,3) 2^(m-3)`` vertices are enumerated. For
``|T|_2`` (QP) the optimum lies in the relative interior of a face (some tensions at bounds,
the free ones the least-norm solution of the remaining equations); all faces with at least
three free tensions are enumerated. Both are tested against clarabel.

- `face_table()`, `tension_faces()`: the face codes to enumerate;
- `min_tensions_batch()`: the minimal tensions of many poses;
- `_solve_face()`: the tensions on one face (also the vertices of the stiffness-optimal
  tensions, `exoopt.cable.kernels.stiffness`).
"""

from __future__ import annotations

import itertools

import numba
import numpy as np
from numpy.typing import NDArray


def face_table(m: int, min_free: int = 3) -> NDArray[np.int8]:
    """All faces of the tension box as codes per cable: 0 free, 1 at t_min, 2 at t_max;
    shape ``(faces, m)``, with at least ``min_free`` free tensions."""
    rows = [c for c in itertools.product((0, 1, 2), repeat=m) if c.count(0) >= min_free]
    return np.array(rows, np.int8).reshape(-1, m)


@numba.njit(cache=True, error_model="numpy")
def _solve_face(A, w, code, lo, hi, norm, out, tolf):
    """Tensions on one face; returns objective or +inf when infeasible/degenerate.

    ``tolf`` is relative: a free tension may pass a bound by ``tolf`` times the largest of 1,
    ``|t_min|``, the face's fixed tensions and the free tension itself (the size of its rounding
    error), so that an upper bound that is huge or infinite and not on the face widens nothing.
    """
    m = A.shape[1]
    # right-hand side r = -w - A_fixed T_fixed
    r0, r1, r2 = -w[0], -w[1], -w[2]
    nfree = 0
    scale = max(abs(lo), 1.0)
    for i in range(m):
        if code[i] == 0:
            nfree += 1
        else:
            if code[i] == 2 and not hi < np.inf:
                return np.inf  # no tension sits at an infinite upper bound
            v = lo if code[i] == 1 else hi
            scale = max(scale, abs(v))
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
            tol = tolf * max(scale, abs(t))
            if t < lo - tol or t > hi + tol:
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
    tolf = 1e-9  # relative to each face's tensions (`_solve_face`)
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

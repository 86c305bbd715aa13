"""Fast exact batch methods for the cable mechanism (numba).

- :func:`fc_sci_batch`: force closure by the strict induced-vector test and the
  stiffness condition index of eq. (3), per pose, from tilt-and-torsion angles.
- :func:`min_tensions_batch`: exact minimal tensions. The feasible set
  ``{A T = -w, t_min <= T <= t_max}`` is a polytope in at most ``m - 3``
  dimensions. For ``sum T`` (LP) the optimum is a vertex: 3 basic tensions solve
  a 3x3 system, the others sit at a bound; all ``C(m,3) 2^(m-3)`` vertices are
  enumerated. For ``|T|_2`` (QP) the optimum lies in the relative interior of a
  face (some tensions at bounds, the free ones the least-norm solution of the
  remaining equations); all faces with at least three free tensions are
  enumerated. Both are tested against clarabel.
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


@numba.njit(cache=True, error_model="numpy")
def _pose_columns(phi, theta, sigma, P, B, A, L):
    """Fill ``A`` (3, m; metres) and ``L`` (m; mm) for one tilt-and-torsion pose."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    ps = sigma - phi
    cp, sp = math.cos(ps), math.sin(ps)
    # R = Rz(phi) Ry(theta) Rz(sigma - phi)
    m00 = cf * ct * cp - sf * sp
    m01 = -cf * ct * sp - sf * cp
    m02 = cf * st
    m10 = sf * ct * cp + cf * sp
    m11 = -sf * ct * sp + cf * cp
    m12 = sf * st
    m20 = -st * cp
    m21 = st * sp
    m22 = ct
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
    A : (n, 3, m) structure matrices (m); w : (n, 3) external moments (N m).
    lo, hi : tension bounds (N). faces : :func:`face_table` (vertices only, i.e.
    exactly three free tensions, suffice for ``norm == 1``). norm : 1 or 2.

    Returns
    -------
    feasible : (n,) bool; T : (n, m) tensions (N, NaN where infeasible).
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

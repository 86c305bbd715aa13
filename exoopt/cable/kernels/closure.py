"""Force closure and the stiffness condition index of eq. (3), in batch (numba).

`fc_sci_batch()` takes tilt-and-torsion angles and a layout's cable points and gives, per
pose, force closure by the strict induced-vector test (`_closure()`: every pair of columns
of ``A`` spanning a plane has other columns strictly on both sides of it, and ``A`` has rank
3) and the SCI, the ratio of the smallest to the largest eigenvalue of
``A diag(1/L) A^T``. Tested against the numpy forms of `exoopt.cable.statics`
(``induced_vector_closure``, ``stiffness_condition_index``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from exoopt.cable.kernels.common import _pose_columns, _sym_eig_min_max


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

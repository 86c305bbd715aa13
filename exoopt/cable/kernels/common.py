"""Numba helpers shared by several kernel families: the pose and the 3x3 eigenvalues.

- `_tilt_torsion_matrix()`: the entries of the tilt-and-torsion rotation, the one fast form
  of [`tilt_torsion_matrix`][exoopt.cable.pose.tilt_torsion_matrix] (force closure, peak
  tensions and interference use it);
- `_pose_columns()`: the structure matrix ``A`` (3, m; metres) and the cable lengths (mm)
  of one pose (force closure and peak tensions);
- `_sym_eig_min_max()`: the smallest and largest eigenvalue of a symmetric 3x3 matrix in
  closed form (the SCI and the stiffness-optimal tensions).
"""

from __future__ import annotations

import math

import numba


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
    shared by the kernels that start from angles (tested against it).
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

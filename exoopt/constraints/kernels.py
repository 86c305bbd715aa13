"""Fast counting kernel for seed 000's built-in checks (numba).

This is a second form of the definitions in :mod:`exoopt.constraints.exo`, not a
second definition: each test below is the sign of the corresponding symbolic
margin rewritten without inverse trigonometry, and ``tests/constraints`` checks
that both forms classify random samples and designs identically.

- reach, ``|a1-a2| < acos c < min(a1+a2, 2 pi-a1-a2)``  <=>  ``cos(a1+a2) < c < cos|a1-a2|``;
- arm clearance, ``angle(p, e) >= r``  <=>  ``p . e <= cos r``;
- torso clearance: inside the arc's lune ``|p . n| >= sin r``, else
  ``max(p . a, p . b) <= cos r``; mid-points are unnormalised with the
  constant norms ``|z0+z1| = sqrt(2+2cos a1)``, ``|z1+z2| = sqrt(2+2cos a2)``;
- singularity, ``sigma_min(J) > eps``  <=>  ``J^T J - eps^2 I`` positive
  definite, by Sylvester's criterion on its leading minors.

Sample codes: 0 reached, 1 unreachable, 2 colliding, 3 singular.
"""

from __future__ import annotations

import functools
import math

import numba
import numpy as np
from numpy.typing import NDArray

from exoopt.exo.collision import CollisionModel
from exoopt.spherical import arc_frame

#: Length of the per-design parameter vector built by :func:`design_vector`.
N_PARAMS = 34
REACHED, UNREACHABLE, COLLIDING, SINGULAR = 0, 1, 2, 3


@functools.lru_cache(maxsize=64)
def _model_template(mode: int, eps: float, collision: CollisionModel) -> NDArray[np.float64]:
    """The design-independent slots of the kernel's constant vector."""
    v = np.zeros(N_PARAMS)
    v[9] = -1.0 if mode == 1 else 1.0
    v[12] = 1.0 - eps * eps
    if collision.enabled:
        v[14] = 1.0
        v[15] = math.cos(collision.arm_radius)
        v[16] = math.sin(collision.torso_radius)
        v[17] = math.cos(collision.torso_radius)
        n, ta, tb = arc_frame(collision.torso_a, collision.torso_b)
        v[18:21] = collision.torso_a
        v[21:24] = collision.torso_b
        v[24:27] = n
        v[27:30] = ta
        v[30:33] = tb
    v.setflags(write=False)
    return v


@numba.njit(cache=True)
def _fill_designs(D, template):
    """Per-design slots of the constant vectors (see :func:`design_vectors`)."""
    m = D.shape[0]
    V = np.empty((m, N_PARAMS))
    e = template[12]
    for j in range(m):
        a0x, a0y, a1, a2, a3 = D[j, 0], D[j, 1], D[j, 2], D[j, 3], D[j, 4]
        V[j, :] = template
        V[j, 0] = math.sin(a0y)
        V[j, 1] = -math.sin(a0x) * math.cos(a0y)
        V[j, 2] = math.cos(a0x) * math.cos(a0y)
        V[j, 3] = math.cos(a3)
        V[j, 4] = math.sin(a3)
        V[j, 5] = math.cos(a1 + a2)
        V[j, 6] = math.cos(abs(a1 - a2))
        V[j, 7] = math.cos(a1)
        V[j, 8] = math.cos(a2)
        V[j, 10] = 1.0 / math.sqrt(2.0 + 2.0 * math.cos(a1))
        V[j, 11] = 1.0 / math.sqrt(2.0 + 2.0 * math.cos(a2))
        # design-constant leading minors of J^T J - eps^2 I
        V[j, 13] = 1.0 if (e > 0.0 and e * e - V[j, 7] ** 2 > 0.0) else 0.0
        V[j, 33] = float(_torso_hits(V[j, 0], V[j, 1], V[j, 2], V[j])) if template[14] != 0.0 else 0.0
    return V


def design_vectors(
    designs_rad: NDArray[np.float64], mode: int, eps: float, collision: CollisionModel
) -> NDArray[np.float64]:
    """Precomputed per-design constants for the kernel, shape ``(m, N_PARAMS)``.

    ``designs_rad`` is ``(m, 5)``: ``a0x, a0y, a1, a2, a3`` in radians. Slots: 0-2 z0;
    3-4 cos/sin a3; 5-6 the reach cosines; 7-8 cos a1, cos a2; 9 the mode's sign of z1;
    10-11 inverse mid-point norms; 12 ``1 - eps^2``; 13 design-constant Sylvester minors;
    14 collision on; 15 cos(arm radius); 16-17 sin/cos(torso radius); 18-32 the torso arc's
    ends, normal and wedge normals; 33 z0 inside the torso band.
    """
    D = np.ascontiguousarray(np.atleast_2d(np.asarray(designs_rad, float)))
    return _fill_designs(D, _model_template(int(mode), float(eps), collision))


def design_vector(
    design_rad: NDArray[np.float64], mode: int, eps: float, collision: CollisionModel
) -> NDArray[np.float64]:
    """Precomputed constants of one design for the kernel, shape ``(N_PARAMS,)``."""
    return design_vectors(np.asarray(design_rad, float)[None, :], mode, eps, collision)[0]


@numba.njit(cache=True, error_model="numpy", inline="always")
def _torso_hits(px, py, pz, v):
    """1 when unit-direction ``p`` lies within the torso band, else 0."""
    pta = px * v[27] + py * v[28] + pz * v[29]
    ptb = px * v[30] + py * v[31] + pz * v[32]
    dn = abs(px * v[24] + py * v[25] + pz * v[26])
    pa = px * v[18] + py * v[19] + pz * v[20]
    pb = px * v[21] + py * v[22] + pz * v[23]
    pm = pa if pa > pb else pb
    inside = (pta >= 0.0) & (ptb >= 0.0)
    return np.int64(dn < v[16]) if inside else np.int64(pm > v[17])


@numba.njit(cache=True, error_model="numpy", inline="always")
def _sample_flags(v, x1, y1, w1, x3, y3, w3):
    """``(reachable, colliding, singular)`` as 0/1 for one sample; branch-free so that the
    loops over samples vectorise. ``colliding`` and ``singular`` are meaningful only
    where ``reachable``."""
    z0x, z0y, z0z = v[0], v[1], v[2]
    z2x = v[3] * x1 + v[4] * x3
    z2y = v[3] * y1 + v[4] * y3
    z2z = v[3] * w1 + v[4] * w3
    c = z0x * z2x + z0y * z2y + z0z * z2z
    reach = np.int64(c > v[5]) * np.int64(c < v[6])
    p, q = v[7], v[8]
    inv = 1.0 / max(1.0 - c * c, 1e-300)
    a = (p - c * q) * inv
    b = (q - c * p) * inv
    k = v[9] * math.sqrt(max(1.0 - a * a - b * b - 2.0 * a * b * c, 0.0) * inv)
    wx = z0y * z2z - z0z * z2y
    wy = z0z * z2x - z0x * z2z
    wz = z0x * z2y - z0y * z2x
    z1x = a * z0x + b * z2x + k * wx
    z1y = a * z0y + b * z2y + k * wy
    z1z = a * z0z + b * z2z + k * wz
    m1x, m1y, m1z = (z0x + z1x) * v[10], (z0y + z1y) * v[10], (z0z + z1z) * v[10]
    m2x, m2y, m2z = (z1x + z2x) * v[11], (z1y + z2y) * v[11], (z1z + z2z) * v[11]
    # arm: largest cosine to the elbow direction e = -col3
    d0 = -(z0x * x3 + z0y * y3 + z0z * w3)
    d1 = -(z1x * x3 + z1y * y3 + z1z * w3)
    d2 = -(z2x * x3 + z2y * y3 + z2z * w3)
    d3 = -(m1x * x3 + m1y * y3 + m1z * w3)
    d4 = -(m2x * x3 + m2y * y3 + m2z * w3)
    dmax = max(max(max(d0, d1), max(d2, d3)), d4)
    arm = np.int64(dmax > v[15])
    torso = (
        np.int64(v[33] != 0.0)
        + _torso_hits(z1x, z1y, z1z, v)
        + _torso_hits(z2x, z2y, z2z, v)
        + _torso_hits(m1x, m1y, m1z, v)
        + _torso_hits(m2x, m2y, m2z, v)
    )
    coll = np.int64(v[14] != 0.0) * np.int64(arm + torso > 0)
    e = v[12]
    det = e * e * e + 2.0 * p * q * c - e * (p * p + q * q + c * c)
    sing = 1 - np.int64(v[13] != 0.0) * np.int64(det > 0.0)
    return reach, coll, sing


@numba.njit(cache=True, inline="always")
def _as_tuple(v):
    """The design vector as a tuple, so that its constants stay in registers in the sample loop."""
    return (
        v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11], v[12], v[13], v[14], v[15],
        v[16], v[17], v[18], v[19], v[20], v[21], v[22], v[23], v[24], v[25], v[26], v[27], v[28], v[29], v[30],
        v[31], v[32], v[33],
    )  # fmt: skip


@numba.njit(cache=True, error_model="numpy")
def count_design(v, cols):
    """Exclusive counts ``[reached, unreachable, colliding, singular]`` of one design.

    ``cols`` is ``(6, n)``: rows ``x1, y1, w1, x3, y3, w3`` of ``R_H``'s columns 1 and 3.
    """
    n = cols.shape[1]
    t = _as_tuple(v)
    nu = 0
    nc = 0
    ns = 0
    for i in range(n):
        r, c, s = _sample_flags(t, cols[0, i], cols[1, i], cols[2, i], cols[3, i], cols[4, i], cols[5, i])
        nu += 1 - r
        nc += r * c
        ns += r * (1 - c) * s
    out = np.empty(4, np.int64)
    out[0] = n - nu - nc - ns
    out[1] = nu
    out[2] = nc
    out[3] = ns
    return out


@numba.njit(cache=True, error_model="numpy")
def classify_design(v, cols):
    """Per-sample codes (0 reached, 1 unreachable, 2 colliding, 3 singular), shape ``(n,)``."""
    n = cols.shape[1]
    out = np.empty(n, np.int8)
    t = _as_tuple(v)
    for i in range(n):
        r, c, s = _sample_flags(t, cols[0, i], cols[1, i], cols[2, i], cols[3, i], cols[4, i], cols[5, i])
        out[i] = (1 - r) * UNREACHABLE + r * (c * COLLIDING + (1 - c) * s * SINGULAR)
    return out


@numba.njit(cache=True, parallel=True)
def count_designs(V, cols):
    """Counts for many designs: ``V`` is ``(m, N_PARAMS)``; returns ``(m, 4)``."""
    m = V.shape[0]
    out = np.zeros((m, 4), np.int64)
    for j in numba.prange(m):
        out[j] = count_design(V[j], cols)
    return out

"""Cable-arm and cable-cable interference margins in batch (numba).

`interference_batch()` gives, per tilt-and-torsion pose, the smallest distance from a cable
to the humerus segment less its radius and the smallest distance between two cables sharing
no attachment point less the clearance (mm), by the scalar segment distance
`_segment_distance()`: the fast form of `exoopt.cable.interference`, tested against it.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from exoopt.cable.kernels.common import _tilt_torsion_matrix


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

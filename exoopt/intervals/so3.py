"""SO(3) in the rotation vector: the chart, its Haar measure and enclosures of ``R(v)`` over boxes.

A rotation ``R`` is ``exp([v]x)`` for a rotation vector ``v`` with ``|v| <= pi`` (angle ``|v|``
about ``v / |v|``): Rodrigues' formula ``R = I + A [v]x + B [v]x^2`` with
``A = sin(t) / t`` and ``B = (1 - cos t) / t^2``, ``t = |v|``. The ball ``|v| <= pi`` covers
SO(3) once (only antipodal points of its surface, a set of measure zero, name the same
rotation), and the normalised Haar measure has the density

    rho(v) = (1 - cos |v|) / (4 pi^2 |v|^2)

on it, which integrates to 1 (``(1/pi) int_0^pi (1 - cos t) dt``). Uniformly random rotations
therefore have rotation vectors of density ``rho``; a box's share of SO(3) is the integral of
``rho`` over the part of the box inside the ball ([`haar_volume`][exoopt.intervals.so3.haar_volume]).

Over a box of rotation vectors, ``A`` and ``B`` are enclosed exactly (both decrease in ``t`` on
``[0, pi]``, [`sinc_terms`][exoopt.intervals.so3.sinc_terms]) and passed to
[`rotation_columns`][exoopt.intervals.so3.rotation_columns]'s expressions as two more inputs:
the interval forms then never divide by a ``t`` that may be 0.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

#: Gauss-Legendre nodes and weights on [-1, 1] used by `haar_volume`: 3 points inside the ball
#: (exact for polynomials of degree 5 in each coordinate), 8 on a box that meets the sphere |v| = pi.
_GAUSS = {n: np.polynomial.legendre.leggauss(n) for n in (3, 8)}


def haar_density(t: ArrayLike) -> Array:
    """Density ``(1 - cos t) / (4 pi^2 t^2)`` of the normalised Haar measure at ``|v| = t`` (rad).

    Uses ``2 sin^2(t/2)`` for ``1 - cos t`` (no cancellation near 0) and its series near
    ``t = 0`` (the limit there is ``1 / (8 pi^2)``).
    """
    return _sinc_ab(np.abs(np.asarray(t, float)))[1] / (4.0 * np.pi**2)


def norm_range(lo: ArrayLike, hi: ArrayLike) -> tuple[Array, Array]:
    """Smallest and largest ``|v|`` over boxes ``[lo, hi]`` (shape ``(n, 3)``), shape ``(n,)`` each.

    Rounded outward: the smallest is rounded down and the largest up by a few ulps.
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    near = np.where((lo <= 0.0) & (hi >= 0.0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
    far = np.maximum(np.abs(lo), np.abs(hi))
    tmin = np.sqrt(np.sum(near * near, axis=-1)) * (1.0 - 4e-16)
    tmax = np.sqrt(np.sum(far * far, axis=-1)) * (1.0 + 4e-16)
    return tmin, tmax


def sinc_terms(tmin: ArrayLike, tmax: ArrayLike) -> tuple[Array, Array, Array, Array]:
    """Enclosures ``(A_lo, A_hi, B_lo, B_hi)`` of ``A = sin t / t`` and ``B = (1 - cos t)/t^2``
    for ``t`` in ``[tmin, min(tmax, pi)]``.

    Both decrease on ``[0, pi]``, from ``1`` and ``1/2`` at ``t = 0`` to ``0`` and ``2/pi^2`` at
    ``pi``, so their ranges are their values at the two ends; the ends are rounded outward by
    ``1e-15`` (absolute, over values of at most 1). The part of a box beyond ``|v| = pi`` holds
    no rotation of the chart and is left out.
    """
    a = np.clip(np.asarray(tmin, float), 0.0, np.pi)
    b = np.clip(np.asarray(tmax, float), 0.0, np.pi)

    A, B = _sinc_ab(a)
    A2, B2 = _sinc_ab(b)
    pad = 1e-15
    return A2 - pad, A + pad, B2 - pad, B + pad


#: Below this ``t`` (rad), ``A`` and ``B`` come from their series (``t^2`` would lose precision
#: or underflow); the first omitted terms, ``t^4 / 120`` and ``t^4 / 720``, are below 1e-18 there.
_SERIES_BELOW = 1e-4


def _sinc_ab(t: Array) -> tuple[Array, Array]:
    """``A = sin t / t`` and ``B = 2 sin^2(t/2) / t^2`` (``= (1 - cos t)/t^2``) of ``t >= 0``."""
    t = np.asarray(t, float)
    small = t < _SERIES_BELOW
    s = np.where(small, 1.0, t)
    t2 = t * t
    A = np.where(small, 1.0 - t2 / 6.0, np.sin(s) / s)
    B = np.where(small, 0.5 - t2 / 24.0, 2.0 * np.sin(s / 2.0) ** 2 / (s * s))
    return A, B


def rotation_columns(v: ca.SX, ab: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """The three columns of ``R = I + A [v]x + B [v]x^2`` as CasADi expressions.

    Parameters
    ----------
    v : casadi.SX, 3x1
        The rotation vector (rad).
    ab : casadi.SX, 2x1
        ``A`` and ``B`` of `sinc_terms` (inputs of their own, so that an interval form
        never divides by ``|v|``).

    Returns
    -------
    col1, col2, col3 : casadi.SX, 3x1
    """
    cols = []
    for e in np.eye(3):
        e_ = ca.DM(e)
        ve = ca.cross(v, e_)
        cols.append(e_ + ab[0] * ve + ab[1] * ca.cross(v, ve))
    return cols[0], cols[1], cols[2]


def rotation_matrices(v: ArrayLike) -> Array:
    """``R(v)`` of rotation vectors ``v`` (shape ``(n, 3)``, rad), shape ``(n, 3, 3)``."""
    v = np.asarray(v, float).reshape(-1, 3)
    A, B = _sinc_ab(np.linalg.norm(v, axis=1))
    K = np.zeros((len(v), 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
    return np.eye(3) + A[:, None, None] * K + B[:, None, None] * (K @ K)


def rotation_vectors(R: ArrayLike) -> Array:
    """Rotation vectors (shape ``(n, 3)``, ``|v| <= pi``) of rotations ``R`` (``(n, 3, 3)``)."""
    from scipy.spatial.transform import Rotation

    return np.asarray(Rotation.from_matrix(np.asarray(R, float).reshape(-1, 3, 3)).as_rotvec(), float)


def haar_volume(lo: ArrayLike, hi: ArrayLike) -> Array:
    """Share of SO(3) (normalised Haar measure) of the rotations with ``v`` in each box.

    Parameters
    ----------
    lo, hi : array_like, shape (n, 3)
        Boxes of rotation vectors (rad); the part of a box beyond ``|v| = pi`` counts nothing.

    Returns
    -------
    ndarray, shape (n,)
        The integral of `haar_density` over ``box & {|v| <= pi}``; the boxes of a paving of the
        ball sum to 1.

    Notes
    -----
    Gauss-Legendre quadrature: in ``v1, v2`` over the box and in ``v3`` over the box's chord
    through the ball at each node, with 3 points per coordinate for a box inside the ball and 8
    for one that meets the sphere. On boxes of a few degrees the relative error is below
    ``1e-12`` inside the ball; a box meeting the sphere (where the chord's length has a square
    root's kink) is within about ``1e-4`` of its volume, and such boxes hold a small share of a
    paving (``tests/intervals/test_so3.py`` measures both).
    """
    lo = np.atleast_2d(np.asarray(lo, float))
    hi = np.atleast_2d(np.asarray(hi, float))
    if lo.shape != hi.shape or lo.shape[-1] != 3:
        raise ValueError(f"boxes must be lo, hi of shape (n, 3), not {lo.shape} and {hi.shape}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise ValueError("a box of rotation vectors has a non-finite bound")
    if np.any(hi < lo):
        raise ValueError("a box of rotation vectors has hi < lo")
    out = np.zeros(len(lo))
    tmin, tmax = norm_range(lo, hi)
    inside = tmax <= np.pi
    meets = ~inside & (tmin < np.pi)
    for mask, n in ((inside, 3), (meets, 8)):
        if mask.any():
            out[mask] = _gauss_volume(lo[mask], hi[mask], n)
    return out


def _gauss_volume(lo: Array, hi: Array, n: int) -> Array:
    x, w = _GAUSS[n]
    c, h = (lo + hi) / 2.0, (hi - lo) / 2.0
    v1 = c[:, 0, None] + h[:, 0, None] * x  # (m, n)
    v2 = c[:, 1, None] + h[:, 1, None] * x
    r2 = v1[:, :, None] ** 2 + v2[:, None, :] ** 2  # (m, n, n)
    s = np.sqrt(np.maximum(np.pi**2 - r2, 0.0))
    a = np.maximum(lo[:, 2, None, None], -s)
    b = np.minimum(hi[:, 2, None, None], s)
    length = np.maximum(b - a, 0.0)
    v3 = (a + b)[..., None] / 2.0 + (length / 2.0)[..., None] * x  # (m, n, n, n)
    t = np.sqrt(r2[..., None] + v3**2)
    inner = (haar_density(t) * w).sum(axis=-1) * length / 2.0  # (m, n, n)
    return np.einsum("mij,i,j->m", inner, w, w) * h[:, 0] * h[:, 1]

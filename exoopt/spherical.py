"""Geometry on the unit sphere about the shoulder centre (one definition, any back-end)."""

from __future__ import annotations

from typing import Any

import numpy as np

from exoopt.ops import NUMPY, Ops


def arc_frame(a: Any, b: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit normal ``n`` of the great circle through unit vectors ``a``, ``b`` and the
    two wedge normals ``n x a`` and ``b x n`` bounding the minor arc from ``a`` to ``b``."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    n = np.cross(a, b)
    nn = np.linalg.norm(n)
    if nn < 1e-12:
        raise ValueError("arc end points coincide or are antipodal")
    n = n / nn
    return n, np.cross(n, a), np.cross(b, n)


def arc_distance(p: Any, a: Any, b: Any, ops: Ops = NUMPY) -> Any:
    """Angular distance (rad) from unit vectors ``p`` to the minor great-circle arc ``a``-``b``.

    Parameters
    ----------
    p : ndarray, shape (3, ...), or a 3x1 CasADi column
        Unit vectors.
    a, b : array_like, shape (3,)
        Fixed, distinct, non-antipodal unit vectors (the arc's ends).

    Notes
    -----
    When ``p`` lies in the lune bounded by the great semicircles through the arc's
    ends, its nearest arc point is its projection on the great circle and the
    distance is ``asin |p . n|``; otherwise it is the angle to the nearer end.
    """
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    n, ta, tb = arc_frame(a, b)
    va, vb, vn, vta, vtb = (
        ops.vec(*map(float, v)) if ops.name == "casadi" else v.reshape((3,) + (1,) * (np.ndim(p) - 1))
        for v in (a, b, n, ta, tb)
    )
    inside = ops.minimum(ops.dot(p, vta), ops.dot(p, vtb)) >= 0.0
    d_plane = ops.asin(ops.fabs(ops.dot(p, vn)))
    d_end = ops.acos(ops.maximum(ops.dot(p, va), ops.dot(p, vb)))
    return ops.where(inside, d_plane, d_end)


def angle_between(u: Any, v: Any, ops: Ops = NUMPY) -> Any:
    """Angle (rad) between unit vectors ``u`` and ``v`` (shape ``(3, ...)`` or ``3x1``)."""
    return ops.acos(ops.dot(u, v))


def normalized(u: Any, ops: Ops = NUMPY) -> Any:
    """``u / |u|`` for vectors of shape ``(3, ...)`` or ``3x1``."""
    return u / ops.sqrt(ops.dot(u, u))

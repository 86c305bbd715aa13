"""Rotation primitives (active rotations, radians, scalar-first quaternions).

A rotation matrix ``R_AB`` maps coordinates in frame B to frame A. Quaternions
are ``(w, x, y, z)`` and ``q`` and ``-q`` denote the same rotation. Batched
functions take arrays with a trailing axis of length 4 (quaternions) or
trailing ``(3, 3)`` (matrices).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def rot_x(angle: ArrayLike) -> Array:
    """Rotation about x by ``angle`` (rad). Shape ``(..., 3, 3)``."""
    a = np.asarray(angle, float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def rot_y(angle: ArrayLike) -> Array:
    """Rotation about y by ``angle`` (rad). Shape ``(..., 3, 3)``."""
    a = np.asarray(angle, float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def rot_z(angle: ArrayLike) -> Array:
    """Rotation about z by ``angle`` (rad). Shape ``(..., 3, 3)``."""
    a = np.asarray(angle, float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def normalize_quaternions(q: ArrayLike) -> tuple[Array, NDArray[np.bool_]]:
    """Normalise quaternions to unit length.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Scalar-first quaternions, not all zero.

    Returns
    -------
    unit : ndarray, shape (..., 4)
        Unit quaternions.
    changed : ndarray of bool, shape (...)
        True where the input norm differed from 1 by more than 1e-9.
    """
    q = np.asarray(q, float)
    if not np.all(np.isfinite(q)):
        raise ValueError("quaternion with a NaN or infinite component")
    big = np.max(np.abs(q), axis=-1, keepdims=True)
    if np.any(big == 0.0):
        raise ValueError("zero quaternion")
    scaled = q / big  # no overflow or underflow in the norm
    n = np.linalg.norm(scaled, axis=-1) * big[..., 0]
    return scaled / np.linalg.norm(scaled, axis=-1, keepdims=True), np.abs(n - 1.0) > 1e-9


def matrix_from_quaternion(q: ArrayLike) -> Array:
    """Rotation matrices from unit quaternions ``(w, x, y, z)``; shape ``(..., 3, 3)``."""
    q = np.asarray(q, float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def quaternion_from_matrix(R: ArrayLike) -> Array:
    """Unit quaternions ``(w, x, y, z)`` with ``w >= 0`` from rotation matrices ``(..., 3, 3)``."""
    R = np.asarray(R, float)
    K = np.empty((*R.shape[:-2], 4, 4))
    # Bar-Itzhack: the quaternion is the dominant eigenvector of this symmetric matrix.
    K[..., 0, 0] = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]
    K[..., 1, 1] = R[..., 0, 0] - R[..., 1, 1] - R[..., 2, 2]
    K[..., 2, 2] = -R[..., 0, 0] + R[..., 1, 1] - R[..., 2, 2]
    K[..., 3, 3] = -R[..., 0, 0] - R[..., 1, 1] + R[..., 2, 2]
    K[..., 0, 1] = K[..., 1, 0] = R[..., 2, 1] - R[..., 1, 2]
    K[..., 0, 2] = K[..., 2, 0] = R[..., 0, 2] - R[..., 2, 0]
    K[..., 0, 3] = K[..., 3, 0] = R[..., 1, 0] - R[..., 0, 1]
    K[..., 1, 2] = K[..., 2, 1] = R[..., 1, 0] + R[..., 0, 1]
    K[..., 1, 3] = K[..., 3, 1] = R[..., 0, 2] + R[..., 2, 0]
    K[..., 2, 3] = K[..., 3, 2] = R[..., 2, 1] + R[..., 1, 2]
    _, vecs = np.linalg.eigh(K / 3.0)
    q = vecs[..., :, -1]
    return canonical_quaternions(q)


def canonical_quaternions(q: ArrayLike) -> Array:
    """Representatives with ``w >= 0`` of the rotations ``q`` (shape ``(..., 4)``)."""
    q = np.array(q, float)
    return np.where(q[..., :1] < 0.0, -q, q)


def quaternion_product(a: ArrayLike, b: ArrayLike) -> Array:
    """Hamilton product ``a b`` of quaternions ``(w, x, y, z)`` (broadcast over leading axes).

    The rotation of ``a b`` is the rotation of ``b`` followed by that of ``a``:
    ``matrix_from_quaternion(a b) == matrix_from_quaternion(a) @ matrix_from_quaternion(b)``.
    """
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    w1, x1, y1, z1 = np.moveaxis(a, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=-1,
    )


def rotation_angle_between(q1: ArrayLike, q2: ArrayLike) -> Array:
    """Angle (rad) of the rotation taking ``q1`` to ``q2``: ``2 acos |q1 . q2|``."""
    d = np.abs(np.sum(np.asarray(q1, float) * np.asarray(q2, float), axis=-1))
    return 2.0 * np.arccos(np.clip(d, 0.0, 1.0))

"""Tilt-and-torsion orientations of Mustafa et al.: ``R = Rz(phi) Ry(theta) Rz(-phi) Rz(sigma)`` (radians)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from exoopt.rotations import rot_y, rot_z

Array = NDArray[np.float64]


def tilt_torsion_matrix(phi: ArrayLike, theta: ArrayLike, sigma: ArrayLike) -> Array:
    """Rotation matrices ``(..., 3, 3)`` from tilt azimuth ``phi``, tilt ``theta`` and torsion ``sigma`` (rad)."""
    phi = np.asarray(phi, float)
    return rot_z(phi) @ rot_y(theta) @ rot_z(np.asarray(sigma, float) - phi)


def tilt_torsion_angles(R: ArrayLike) -> tuple[Array, Array, Array]:
    """Inverse of [`tilt_torsion_matrix()`][exoopt.cable.pose.tilt_torsion_matrix]: ``(phi, theta, sigma)`` in radians.

    ``theta`` in ``[0, pi]``; ``phi`` and ``sigma`` in ``(-pi, pi]``. At ``theta = 0``
    ``phi`` is undefined and returned as 0.
    """
    R = np.asarray(R, float)
    z = R[..., :, 2]
    theta = np.arccos(np.clip(z[..., 2], -1.0, 1.0))
    phi = np.where(np.hypot(z[..., 0], z[..., 1]) > 1e-12, np.arctan2(z[..., 1], z[..., 0]), 0.0)
    # R Rz(phi - sigma) ... : Rz(-phi) R = Ry(theta) Rz(sigma - phi)
    M = np.swapaxes(rot_z(phi), -1, -2) @ R
    psi = np.arctan2(M[..., 1, 0], M[..., 1, 1])  # sigma - phi
    sigma = np.arctan2(np.sin(psi + phi), np.cos(psi + phi))
    return phi, theta, sigma

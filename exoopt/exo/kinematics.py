"""Kinematics of the 3R spherical exoskeleton (Carmichael & Liu eqs. (2)-(4), (7)).

``G_R0 = Rx(a0x) Ry(a0y)`` (eq. 2), ``i-1_R_i = Rz(theta_i) Rx(a_i)`` (eq. 3),
and link 3 is fixed to the humerus: ``G_R3 = R_H C`` with the constant
[`CLOSING`][exoopt.exo.CLOSING] ``C``, the cyclic permutation for which joint 3's axis is
``z2 = R_H (cos a3, 0, sin a3)`` (eq. 4) for every ``a3``. Radians throughout.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from exoopt.exo.design import Design
from exoopt.rotations import rot_x, rot_y, rot_z

Array = NDArray[np.float64]

#: ``C`` in ``G_R3 = R_H C``: maps ``(0, sin a3, cos a3)`` (z2 in frame 3) to ``(cos a3, 0, sin a3)``.
CLOSING = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def base_rotation(design: Design) -> Array:
    """``G_R0 = Rx(a0x) Ry(a0y)`` (eq. 2), shape (3, 3)."""
    return rot_x(design.a0x) @ rot_y(design.a0y)


def link_rotation(theta: ArrayLike, alpha: float) -> Array:
    """``i-1_R_i = Rz(theta) Rx(alpha)`` (eq. 3), shape ``(..., 3, 3)``."""
    return rot_z(theta) @ rot_x(alpha)


def forward_kinematics(design: Design, theta: ArrayLike) -> Array:
    """Humerus orientation ``R_H`` reached with joint angles ``theta``.

    Parameters
    ----------
    theta : array_like, shape (..., 3)
        Joint angles ``theta1, theta2, theta3`` (rad).

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    th = np.asarray(theta, float)
    g_r3 = (
        base_rotation(design)
        @ link_rotation(th[..., 0], design.a1)
        @ link_rotation(th[..., 1], design.a2)
        @ link_rotation(th[..., 2], design.a3)
    )
    return g_r3 @ CLOSING.T


def joint_axes(design: Design, theta: ArrayLike) -> tuple[Array, Array, Array]:
    """Joint axes ``z0, z1, z2`` in the torso frame, each ``(..., 3)``."""
    th = np.asarray(theta, float)
    r0 = base_rotation(design)
    r01 = r0 @ link_rotation(th[..., 0], design.a1)
    r02 = r01 @ link_rotation(th[..., 1], design.a2)
    z0 = np.broadcast_to(r0[:, 2], r01.shape[:-1])
    return z0, r01[..., :, 2], r02[..., :, 2]


def jacobian(design: Design, theta: ArrayLike) -> Array:
    """Eq. (7): ``J = [z0 z1 z2]`` mapping joint rates to angular velocity, ``(..., 3, 3)``."""
    z0, z1, z2 = joint_axes(design, theta)
    return np.stack([z0, z1, z2], axis=-1)


def inverse_kinematics(design: Design, R_H: ArrayLike, mode: int) -> tuple[Array, NDArray[np.bool_]]:
    """Closed-form joint angles reaching humerus orientations ``R_H``.

    Parameters
    ----------
    R_H : array_like, shape (..., 3, 3)
    mode : {1, 2}
        Mode 1 takes ``theta2`` in ``(0, pi)``, mode 2 in ``(-pi, 0)``.

    Returns
    -------
    theta : ndarray, shape (..., 3)
        ``theta1, theta2, theta3`` in ``(-pi, pi]`` (rad); meaningless where not reachable.
    reachable : ndarray of bool, shape (...)
        Eq. (5): ``|a1 - a2| < acos(z0 . z2) < min(a1 + a2, 2 pi - a1 - a2)`` (the
        second upper bound matters only when ``a1 + a2 > pi``; see
        `exoopt.exo.margins.reach_margin()`).
    """
    if mode not in (1, 2):
        raise ValueError(f"mode {mode} must be 1 or 2")
    R = np.asarray(R_H, float)
    r0 = base_rotation(design)
    a1, a2, a3 = design.a1, design.a2, design.a3
    z0 = r0[:, 2]
    z2 = R @ np.array([np.cos(a3), 0.0, np.sin(a3)])
    c = np.clip(z2 @ z0, -1.0, 1.0)
    ang = np.arccos(c)
    reachable = (abs(a1 - a2) < ang) & (ang < min(a1 + a2, 2.0 * np.pi - a1 - a2))
    cos_t2 = np.clip((np.cos(a1) * np.cos(a2) - c) / (np.sin(a1) * np.sin(a2)), -1.0, 1.0)
    t2 = np.arccos(cos_t2) * (1.0 if mode == 1 else -1.0)
    # z2 in frame 0 is Rz(t1) Rx(a1) w, with w = z2 in frame 1
    w = np.stack([np.sin(t2) * np.sin(a2), -np.cos(t2) * np.sin(a2), np.full_like(t2, np.cos(a2))], -1)
    u = w @ rot_x(a1).T
    v = z2 @ r0  # r0.T @ z2
    t1 = np.arctan2(v[..., 1], v[..., 0]) - np.arctan2(u[..., 1], u[..., 0])
    t1 = np.arctan2(np.sin(t1), np.cos(t1))
    r02 = r0 @ link_rotation(t1, a1) @ link_rotation(t2, a2)
    m = np.swapaxes(r02, -1, -2) @ R @ CLOSING
    t3 = np.arctan2(m[..., 1, 0], m[..., 0, 0])
    return np.stack([t1, t2, t3], -1), reachable

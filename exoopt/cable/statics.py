"""Statics of the cable-driven spherical mechanism (Mustafa et al. eqs. (2)-(4)), one definition each.

`cable_column()` is the single definition of a cable's moment arm and length; the
numerical batch form ([`structure_matrix()`][exoopt.cable.statics.structure_matrix]), the symbolic CasADi form
(`structure_matrix_function()`) are evaluations of it, and the numba kernels in
`exoopt.cable.kernels` are tested against it.

Cable i runs from platform point ``p_i = R P_i`` to base point ``B_i``; its unit
vector is ``l_i = (B_i - p_i) / L_i`` and its column of the structure matrix is
``a_i = p_i x l_i`` (moment about the shoulder per unit tension, in m when the
points are given in mm and converted). Equilibrium: ``A T + w = 0`` for an
external moment ``w``. Vectorised over poses: ``R`` is ``(..., 3, 3)``.
"""

from __future__ import annotations

from itertools import combinations
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from exoopt.cable.layout import AffineFamily, CableLayout
from exoopt.ops import CASADI, NUMPY, Ops

Array = NDArray[np.float64]
MM = 1e-3  # metres per millimetre


def cable_column(p: Any, b: Any, ops: Ops = NUMPY) -> tuple[Any, Any]:
    """The one definition of a cable's column of the structure matrix and its length.

    Parameters
    ----------
    p : ndarray, shape (3, ...), or a 3x1 CasADi symbol
        Platform attachment point in the base frame (mm).
    b : ndarray, shape (3, ...), or a 3x1 CasADi symbol
        Base attachment point (mm), same shapes (broadcasting).
    ops : Ops
        The numpy or CasADi operations.

    Returns
    -------
    a : ndarray, shape (3, ...), or a 3x1 CasADi expression
        ``p x l`` with ``l = (b - p)/|b - p|``, in m (N m per N of tension).
    L : ndarray, shape (...), or a CasADi expression
        ``|b - p|`` in mm.
    """
    d = b - p
    L = ops.sqrt(ops.dot(d, d))
    return ops.cross(p * MM, d / L), L


def structure_matrix(R: Array, layout: CableLayout) -> tuple[Array, Array]:
    """Structure matrices and cable lengths (numerical, vectorised over poses).

    Parameters
    ----------
    R : ndarray, shape (..., 3, 3)
        Humerus orientations in the base frame.

    Returns
    -------
    A : ndarray, shape (..., 3, m)
        Columns ``a_i = p_i x l_i`` in metres (N m per N of tension).
    L : ndarray, shape (..., m)
        Cable lengths in mm.
    """
    R = np.asarray(R, float)
    P = layout.cable_platform_points()  # (m, 3)
    B = layout.cable_base_points()
    p = np.moveaxis(np.einsum("...ij,mj->...mi", R, P), -1, 0)  # (3, ..., m)
    b = B.T.reshape((3,) + (1,) * (p.ndim - 2) + (B.shape[0],))
    a, L = cable_column(p, b, NUMPY)
    return np.moveaxis(a, 0, -2), L


def tilt_torsion_sx(phi: Any, theta: Any, sigma: Any) -> Any:
    """``R = Rz(phi) Ry(theta) Rz(sigma - phi)`` as a CasADi 3 x 3 expression (rad)."""

    def rz(t: Any) -> Any:
        return ca.vertcat(
            ca.horzcat(ca.cos(t), -ca.sin(t), 0), ca.horzcat(ca.sin(t), ca.cos(t), 0), ca.horzcat(0, 0, 1)
        )

    ry = ca.vertcat(
        ca.horzcat(ca.cos(theta), 0, ca.sin(theta)), ca.horzcat(0, 1, 0), ca.horzcat(-ca.sin(theta), 0, ca.cos(theta))
    )
    return rz(phi) @ ry @ rz(sigma - phi)


def structure_matrix_function(layout: CableLayout | AffineFamily) -> ca.Function:
    """CasADi function of `cable_column()`: ``(phi, theta, sigma) -> (A[3 x m], L[m])``.

    For an `AffineFamily` the design is an input too:
    ``(design[4], phi, theta, sigma) -> (A, L)`` with ``design = (r1, r2, d1, d2)`` in mm, so
    that the structure matrix can be differentiated with respect to the design (the cable NLP
    of `exoopt.optimize.cable.nlp`). Angles in rad, ``A`` in m, ``L`` in mm.
    """
    phi, theta, sigma = ca.SX.sym("phi"), ca.SX.sym("theta"), ca.SX.sym("sigma")
    R = tilt_torsion_sx(phi, theta, sigma)
    if isinstance(layout, AffineFamily):
        design = ca.SX.sym("design", 4)
        plat, base = layout.points(design)
        inputs, names = [design, phi, theta, sigma], ["design", "phi", "theta", "sigma"]
    else:
        plat = [ca.DM(P) for P in layout.cable_platform_points()]
        base = [ca.DM(B) for B in layout.cable_base_points()]
        inputs, names = [phi, theta, sigma], ["phi", "theta", "sigma"]
    cols, lens = [], []
    for P, B in zip(plat, base, strict=True):
        a, L = cable_column(R @ P, B, CASADI)
        cols.append(a)
        lens.append(L)
    return ca.Function("structure_matrix", inputs, [ca.horzcat(*cols), ca.vertcat(*lens)], names, ["A", "L"])


def stiffness_terms_function(family: AffineFamily, k_prime: float) -> ca.Function:
    """CasADi ``(design[4], phi, theta, sigma) -> (K0[3x3], G[3 x 3m])`` of the full stiffness.

    ``K(T) = K0 + sum_i T_i G_i`` as in `exoopt.cable.stiffness.stiffness_terms()`:
    ``K0 = k' A diag(1/L) A^T`` (eq. (3), N m/rad, ``L`` in m) and ``G_i = -da_i/dw`` (m/rad),
    the columns' derivatives under a small platform rotation ``w``, obtained here by
    differentiating `cable_column()` at ``p_i = (I + [w]x) R P_i`` (the same definition as
    the structure matrix, not a second formula). ``G`` stacks the ``G_i`` side by side.
    """
    phi, theta, sigma = ca.SX.sym("phi"), ca.SX.sym("theta"), ca.SX.sym("sigma")
    design = ca.SX.sym("design", 4)
    wv = ca.SX.sym("w", 3)
    R = tilt_torsion_sx(phi, theta, sigma)
    wx = ca.vertcat(ca.horzcat(0, -wv[2], wv[1]), ca.horzcat(wv[2], 0, -wv[0]), ca.horzcat(-wv[1], wv[0], 0))
    plat, base = family.points(design)
    K0 = ca.SX.zeros(3, 3)
    Gs = []
    for P, B in zip(plat, base, strict=True):
        a, L = cable_column((ca.SX.eye(3) + wx) @ (R @ P), B, CASADI)
        a0 = ca.substitute(a, wv, ca.SX.zeros(3))
        L0 = ca.substitute(L, wv, ca.SX.zeros(3))
        K0 = K0 + k_prime * (a0 @ a0.T) / (L0 * MM)
        Gs.append(-ca.substitute(ca.jacobian(a, wv), wv, ca.SX.zeros(3)))
    return ca.Function(
        "stiffness_terms",
        [design, phi, theta, sigma],
        [K0, ca.horzcat(*Gs)],
        ["design", "phi", "theta", "sigma"],
        ["K0", "G"],
    )


def induced_vector_closure(A: Array, tol: float = 1e-12) -> NDArray[np.bool_]:
    """Force closure by the induced-vector test (Mustafa et al.), strict form.

    ``rank A = 3`` and, for every pair ``(i, j)`` with ``a_i x a_j != 0``, the other
    columns lie strictly on both sides of the plane of ``a_i, a_j``:
    ``(a_i x a_j) . a_k`` takes a positive and a negative value. Pairs whose cross
    product vanishes (parallel columns) are skipped. ``tol`` is relative to the
    column norms. ``A``: ``(..., 3, m)``; returns ``(...)``.
    """
    A = np.asarray(A, float)
    m = A.shape[-1]
    scale = np.max(np.linalg.norm(A, axis=-2), axis=-1)  # (...)
    s3 = scale**3
    ok = np.ones(A.shape[:-2], bool)
    rank3 = np.zeros(A.shape[:-2], bool)
    for i, j in combinations(range(m), 2):
        c = np.cross(A[..., :, i], A[..., :, j])
        cn = np.linalg.norm(c, axis=-1)
        nonpar = cn > tol * scale**2
        others = [k for k in range(m) if k not in (i, j)]
        b = np.einsum("...i,...ik->...k", c, A[..., :, others])
        pos = np.any(b > tol * s3[..., None], axis=-1)
        neg = np.any(b < -tol * s3[..., None], axis=-1)
        rank3 |= nonpar & np.any(np.abs(b) > tol * s3[..., None], axis=-1)
        ok &= ~nonpar | (pos & neg)
    return ok & rank3


def stiffness_matrix(A: Array, L: Array, k_prime: float = 1.0) -> Array:
    """Eq. (3): ``S = k' A diag(1/L) A^T``, ``(..., 3, 3)`` in N m per rad.

    ``A`` in m, ``L`` in mm (converted to m), ``k'`` the cables' axial stiffness
    (N per unit strain, i.e. E times cross-section area). SCI does not depend on ``k'``.
    """
    return k_prime * np.einsum("...im,...m,...jm->...ij", A, 1.0 / (np.asarray(L, float) * MM), A)


def cable_rotation_derivatives(R: Array, layout: CableLayout) -> Array:
    """Derivatives ``da_i/dw`` of the structure-matrix columns under a small platform rotation.

    For a small rotation ``w`` (rad, base frame) of the platform, ``p_i -> p_i + w x p_i``:
    ``da_i/dw = [l_i]x [p_i]x + [p_i]x (I - l_i l_i^T) [p_i]x / L_i``.

    Parameters
    ----------
    R : ndarray, shape (..., 3, 3)
        Humerus orientations in the base frame.
    layout : CableLayout

    Returns
    -------
    ndarray, shape (..., m, 3, 3)
        ``da_i/dw`` in m per rad.
    """
    R = np.asarray(R, float)
    P = layout.cable_platform_points()
    B = layout.cable_base_points()
    p = np.einsum("...ij,mj->...mi", R, P) * MM
    d = B * MM - p
    L = np.linalg.norm(d, axis=-1)
    ell = d / L[..., None]
    px = _skew(p)
    lx = _skew(ell)
    proj = np.eye(3) - ell[..., :, None] * ell[..., None, :]
    return np.asarray(lx @ px + px @ proj @ px / L[..., None, None])


def geometric_stiffness(R: Array, layout: CableLayout, T: Array) -> Array:
    """Tension-induced stiffness term that eq. (3) drops, ``(..., 3, 3)`` in N m per rad.

    With ``da_i/dw`` of `cable_rotation_derivatives()`, the full stiffness is
    ``K = A diag(k_i) A^T - sum_i T_i da_i/dw``, ``k_i = k'/L_i``. ``T`` is ``(..., m)`` in N.
    """
    dadw = cable_rotation_derivatives(R, layout)
    return -np.einsum("...m,...mij->...ij", np.asarray(T, float), dadw)


def _skew(v: Array) -> Array:
    z = np.zeros(v.shape[:-1])
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    return np.stack([np.stack([z, -w, y], -1), np.stack([w, z, -x], -1), np.stack([-y, x, z], -1)], -2)


def stiffness_condition_index(S: Array) -> Array:
    """SCI = sigma_min(S) / sigma_max(S) (``(...)``); 0 for a zero matrix."""
    s = np.linalg.svd(np.asarray(S, float), compute_uv=False)
    return np.where(s[..., 0] > 0, s[..., -1] / np.where(s[..., 0] > 0, s[..., 0], 1.0), 0.0)


def arm_moment(R: Array, mass_kg: float, com_mm: float, g: float = 9.81) -> Array:
    """Moment (N m, base frame) of the arm's weight about the shoulder, ``(..., 3)``.

    The centre of mass lies ``com_mm`` along the humerus axis z' (shoulder to elbow);
    gravity acts along -y of the base frame.
    """
    r = np.asarray(R, float)[..., :, 2] * com_mm * MM
    F = np.array([0.0, -mass_kg * g, 0.0])
    return np.cross(r, F)

"""Carmichael & Liu's three per-sample checks, each written once (docs/constraints.md).

Every margin is a function of the design, one humerus orientation ``R_H``
(through its first and third columns), the IK mode and the model parameters,
and is evaluated on numpy arrays or CasADi symbols through `exoopt.ops`.

Geometry (radians). With ``c = z0 . z2`` the middle axis is
``z1 = a z0 + b z2 + s k (z0 x z2)``, where ``a``, ``b`` solve
``z0 . z1 = cos a1`` and ``z1 . z2 = cos a2``, ``k = sqrt((1 - a^2 - b^2 - 2abc)/(1 - c^2))``
and ``s = -1`` in mode 1 (``theta2`` in (0, pi)) and ``+1`` in mode 2, because
``z1 . (z0 x z2) = -sin a1 sin a2 sin theta2``. ``J = [z0 z1 z2]`` has the
Gram matrix ``J^T J`` with unit diagonal and off-diagonals ``cos a1``,
``cos a2``, ``c``, so ``sigma_min(J)`` depends on ``c`` alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from exoopt.constraints.core import Constraint, ConstraintSet
from exoopt.exo.collision import CollisionModel
from exoopt.ops import CASADI, NUMPY, Ops
from exoopt.spherical import angle_between, arc_distance, normalized

#: Collision check points in order: joint axes and link mid-points.
CHECK_POINTS = ("z0", "z1", "z2", "m01", "m12")


@dataclass
class ExoGeometry:
    """Per-sample geometry of one design (vectors ``(3, ...)`` numpy or ``3x1`` CasADi).

    ``eps`` is the singularity threshold on ``sigma_min(J)`` (unitless) and
    ``clearance`` (rad) the angle every collision margin must keep beyond the
    arm and torso radii.
    """

    a1: Any
    a2: Any
    z0: Any
    z1: Any
    z2: Any
    m01: Any
    m12: Any
    elbow: Any
    c: Any
    eps: float
    collision: CollisionModel
    clearance: float = 0.0

    def point(self, name: str) -> Any:
        return getattr(self, name)


def exo_geometry(
    design: Any,
    col1: Any,
    col3: Any,
    mode: int,
    eps: float,
    collision: CollisionModel,
    ops: Ops = NUMPY,
    clearance: float = 0.0,
    interval_form: int = 0,
    c: Any = None,
) -> ExoGeometry:
    """Geometry of design ``design`` at humerus orientations with columns ``col1``, ``col3``.

    Parameters
    ----------
    design : sequence of 5
        ``a0x, a0y, a1, a2, a3`` (rad), numbers or symbols.
    col1, col3 : ndarray, shape (3, n), or 3x1 CasADi symbols
        First and third columns of ``R_H`` (torso frame).
    mode : {1, 2}
        The inverse-kinematics solution (Carmichael & Liu's IK mode).
    eps : float
        Singularity threshold on ``sigma_min(J)``.
    collision : CollisionModel
    ops : Ops
        ``NUMPY`` or ``CASADI``.
    clearance : float
        Extra angle (rad) added to both collision radii, >= 0.
    interval_form : {0, 1, 2}
        0: the definition above. 1 and 2: ``z1 = cos a1 z0 + sin a1 (cos t e1 + sin t e2)`` with
        ``(e1, e2, z0)`` the base frame ``Rx(a0x) Ry(a0y)``, ``t = psi + s beta``, ``psi`` the
        azimuth of ``z2`` about ``z0`` (``atan2``, its cut at ``psi = pi`` in form 1 and at 0 in
        form 2) and ``cos beta = (cos a2 - cos a1 c)/(sin a1 sqrt(1 - c^2))``; the link
        mid-points divided by their constant norms ``sqrt(2 + 2 cos a1)``, ``sqrt(2 + 2 cos a2)``.
        Wherever the design reaches the orientation these are the same vectors
        (``tests/exo/test_margins.py`` holds them to 1e-9), and interval arithmetic encloses
        them far more tightly (`exoopt.exo.certify` intersects forms 1 and 2); beyond reach only
        the reach margin, which both forms share, is meaningful.
    c : optional
        ``z0 . z2`` clipped to ``[-1, 1]``, when the caller has it (an interval form given an
        enclosure of it computed on its own); computed here when None.
    """
    if mode not in (1, 2):
        raise ValueError(f"mode {mode} must be 1 or 2")
    a0x, a0y, a1, a2, a3 = (design[i] for i in range(5))
    z0 = ops.vec(ops.sin(a0y), -ops.sin(a0x) * ops.cos(a0y), ops.cos(a0x) * ops.cos(a0y))
    if ops.name == "numpy":
        z0 = np.asarray(z0).reshape((3,) + (1,) * (np.ndim(col1) - 1)) * np.ones_like(col1)
    z2 = ops.cos(a3) * col1 + ops.sin(a3) * col3
    elbow = -col3
    if c is None:
        c = ops.minimum(ops.maximum(ops.dot(z0, z2), -1.0), 1.0)
    c1, c2 = ops.cos(a1), ops.cos(a2)
    one_m_c2 = ops.maximum(1.0 - c * c, 1e-300)
    s = -1.0 if mode == 1 else 1.0
    if interval_form:
        # the same vector from two angles, each of which interval arithmetic encloses tightly:
        # z1 = cos a1 z0 + sin a1 (cos t e1 + sin t e2), t = psi + s beta, where (e1, e2, z0) is the
        # design's base frame Rx(a0x) Ry(a0y), psi the azimuth of z2 about z0 in it (atan2, whose cut
        # form 2 moves to psi = 0 by turning the frame half a turn) and beta the spherical triangle's
        # angle at z0: cos beta = (cos a2 - cos a1 c) / (sin a1 sqrt(1 - c^2))
        s1 = ops.sin(a1)
        turn = -1.0 if interval_form == 2 else 1.0
        e1 = ops.vec(ops.cos(a0y), ops.sin(a0x) * ops.sin(a0y), -ops.cos(a0x) * ops.sin(a0y))
        e2 = ops.vec(0.0 * a0x, ops.cos(a0x), ops.sin(a0x))
        if ops.name == "numpy":
            e1 = np.asarray(e1).reshape((3,) + (1,) * (np.ndim(col1) - 1)) * np.ones_like(col1)
            e2 = np.asarray(e2).reshape((3,) + (1,) * (np.ndim(col1) - 1)) * np.ones_like(col1)
        e1, e2 = turn * e1, turn * e2
        psi = ops.atan2(ops.dot(z2, e2), ops.dot(z2, e1))
        cos_beta = (c2 - c1 * c) / (s1 * ops.sqrt(one_m_c2))
        t = psi + s * ops.acos(cos_beta)
        z1 = c1 * z0 + s1 * (ops.cos(t) * e1 + ops.sin(t) * e2)
        m01 = (z0 + z1) / ops.sqrt(2.0 + 2.0 * c1)  # |z0 + z1| = sqrt(2 + 2 cos a1), as the kernels use
        m12 = (z1 + z2) / ops.sqrt(2.0 + 2.0 * c2)
    else:
        a = (c1 - c * c2) / one_m_c2
        b = (c2 - c * c1) / one_m_c2
        k = ops.sqrt(ops.maximum(1.0 - a * a - b * b - 2.0 * a * b * c, 0.0) / one_m_c2)
        z1 = a * z0 + b * z2 + (s * k) * ops.cross(z0, z2)
        m01, m12 = normalized(z0 + z1, ops), normalized(z1 + z2, ops)
    return ExoGeometry(
        a1=a1,
        a2=a2,
        z0=z0,
        z1=z1,
        z2=z2,
        m01=m01,
        m12=m12,
        elbow=elbow,
        c=c,
        eps=eps,
        collision=collision,
        clearance=clearance,
    )


def reach_margin(g: ExoGeometry, ops: Ops) -> Any:
    """Eq. (5): ``min(acos(c) - |a1 - a2|, min(a1 + a2, 2 pi - a1 - a2) - acos(c))`` (rad); reachable when > 0.

    ``z0 . z2 = cos a1 cos a2 - sin a1 sin a2 cos theta2`` spans
    ``[cos(a1 + a2), cos(a1 - a2)]``, so the largest reachable angle is
    ``a1 + a2`` only while ``a1 + a2 <= pi``; beyond, it is ``2 pi - a1 - a2``.
    Eq. (5) as printed omits this second bound; the two agree on every design
    with ``a1 + a2 <= 180 deg`` (all published designs).
    """
    ang = ops.acos(g.c)
    s = g.a1 + g.a2
    return ops.minimum(ang - ops.fabs(g.a1 - g.a2), ops.minimum(s, 2.0 * np.pi - s) - ang)


def sigma_min_from_gram(p: Any, q: Any, r: Any, ops: Ops = NUMPY) -> Any:
    """Smallest singular value of a matrix of unit columns whose Gram matrix has
    off-diagonals ``p, q, r``.

    ``J^T J = I + M`` with ``M`` zero on the diagonal; the eigenvalues of ``M`` solve
    ``mu^3 - P mu - Q = 0`` with ``P = p^2 + q^2 + r^2`` and ``Q = 2 p q r``; the
    smallest is ``-2 sqrt(P/3) cos(acos(x)/3 - pi/3)`` with ``x = (3Q/2P) sqrt(3/P)``.
    """
    P = p * p + q * q + r * r
    Pm = ops.maximum(P, 1e-300)
    x = ops.minimum(ops.maximum(1.5 * (2.0 * p * q * r) / Pm * ops.sqrt(3.0 / Pm), -1.0), 1.0)
    mu = -2.0 * ops.sqrt(P / 3.0) * ops.cos(ops.acos(x) / 3.0 - np.pi / 3.0)
    return ops.sqrt(ops.maximum(1.0 + mu, 0.0))


def singularity_margin(g: ExoGeometry, ops: Ops) -> Any:
    """Eq. (8): ``sigma_min(J) - eps``; nonsingular when > 0."""
    return sigma_min_from_gram(ops.cos(g.a1), ops.cos(g.a2), g.c, ops) - g.eps


def _arm_margin(point: str):
    def margin(g: ExoGeometry, ops: Ops) -> Any:
        return angle_between(g.point(point), g.elbow, ops) - g.collision.radii(g.clearance)[0]

    margin.__doc__ = f"Angle (rad) from {point} to the elbow direction, less the arm radius and clearance."
    return margin


def _torso_margin(point: str):
    def margin(g: ExoGeometry, ops: Ops) -> Any:
        m = g.collision
        return arc_distance(g.point(point), m.torso_a, m.torso_b, ops) - m.radii(g.clearance)[1]

    margin.__doc__ = f"Angular distance (rad) from {point} to the torso arc, less the torso radius and clearance."
    return margin


#: The built-in constraints, each one object so that a set can be matched against them.
REACH = Constraint("reach", "reach", reach_margin, "rad", strict=True, description="eq. (5)")
ARM_CLEARANCE = tuple(
    Constraint(f"arm_clearance_{p}", "collision", _arm_margin(p), "rad", description="eq. (6), upper arm")
    for p in CHECK_POINTS
)
TORSO_CLEARANCE = tuple(
    Constraint(f"torso_clearance_{p}", "collision", _torso_margin(p), "rad", description="eq. (6), torso")
    for p in CHECK_POINTS
)
SINGULARITY = Constraint("singularity", "singularity", singularity_margin, "1", strict=True, description="eq. (8)")

#: Per built-in group, the constraints the counting kernel has a form for; it uses its form
#: of a group only when a set holds all of them.
KERNEL_GROUPS: dict[str, tuple[Constraint, ...]] = {
    "reach": (REACH,),
    "collision": ARM_CLEARANCE + TORSO_CLEARANCE,
    "singularity": (SINGULARITY,),
}


def default_constraints(collision: bool = True) -> ConstraintSet:
    """Carmichael & Liu's checks in the order of exclusive counting: reach, collision, singularity."""
    return ConstraintSet([REACH, *(ARM_CLEARANCE + TORSO_CLEARANCE if collision else ()), SINGULARITY])


def margins_function(
    mode: int,
    eps: float,
    collision: CollisionModel = CollisionModel(),
    constraints: ConstraintSet | None = None,
    clearance: float = 0.0,
    interval_form: int = 0,
    c_input: bool = False,
) -> ca.Function:
    """CasADi function ``(design[5], col1[3], col3[3]) -> margins[m]`` of the symbolic definitions.

    The outputs follow ``constraints.names``; design angles and ``clearance`` in radians,
    ``col1``, ``col3`` the first and third columns of ``R_H``; ``interval_form`` builds the
    geometry's interval form (`exo_geometry`); ``c_input`` makes ``c = z0 . z2`` (clipped) a
    fourth input instead of computing it.
    """
    cs = constraints if constraints is not None else default_constraints(collision.enabled)
    d = ca.SX.sym("design", 5)
    c1 = ca.SX.sym("col1", 3)
    c3 = ca.SX.sym("col3", 3)
    if c_input:
        cz = ca.SX.sym("c")
        geo = exo_geometry(d, c1, c3, mode, eps, collision, CASADI, clearance, interval_form, cz)
        out = ca.vertcat(*[c.evaluate(geo, CASADI) for c in cs])
        return ca.Function("exo_margins", [d, c1, c3, cz], [out], ["design", "col1", "col3", "c"], ["margins"])
    geo = exo_geometry(d, c1, c3, mode, eps, collision, CASADI, clearance, interval_form)
    out = ca.vertcat(*[c.evaluate(geo, CASADI) for c in cs])
    return ca.Function("exo_margins", [d, c1, c3], [out], ["design", "col1", "col3"], ["margins"])

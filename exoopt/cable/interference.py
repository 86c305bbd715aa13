"""Cable interference: cable-arm and cable-cable margins per pose (docs/cable-model.md).

A cable is the straight segment from its base point ``B_i`` (base frame, mm) to its
platform point ``R p_i``. The wearer's upper arm is a capsule: the humerus axis from the
shoulder centre to ``humerus_length`` along ``z'`` (``R e_z``), of radius
``humerus_radius``. Two margins, one definition each (the `exoopt.ops` pattern, so
numpy and CasADi share them):

- **cable-arm**: ``dist(cable_i, humerus axis) - humerus_radius`` (mm), per cable;
- **cable-cable**: ``dist(cable_i, cable_j) - cable_clearance`` (mm), per pair of cables
  that share no attachment point (pairs that share one meet there by construction).

A pose is *interference-free* when every margin is ``>= 0``.

Forms
-----
- [`segment_distance`][exoopt.cable.interference.segment_distance] /
  [`closest_parameters`][exoopt.cable.interference.closest_parameters]: the exact
  smallest distance between two segments (clamped closest points, parallel and
  degenerate segments included), on ``NUMPY`` or ``CASADI``;
- [`pose_margins`][exoopt.cable.interference.pose_margins]: every margin at many poses
  (numpy), the reference of the fast batch kernel
  `exoopt.cable.kernels.interference.interference_batch` (numba, per-pose minima);
- [`separation_constraints`][exoopt.cable.interference.separation_constraints] and
  [`interference_constraints`][exoopt.cable.interference.interference_constraints]: the
  smooth form for IPOPT. The closest-point parameters ``s, t`` of the exact distance are
  piecewise (clamped) functions of the geometry, so a constraint on them is not smooth;
  instead each margin gets bounded NLP variables ``(n, c)`` -- the direction between the
  closest points, ``n = (a* - b*) / |a* - b*|``, and the offset of a separating plane --
  with the smooth constraints ``n . a_k - c >= gap`` (both ends of one segment),
  ``c - n . b_k >= 0`` (both ends of the other) and ``n . n <= 1``. For convex sets such a
  plane exists exactly when ``dist >= gap``: the feasible set is the same as that of
  ``margin >= 0``, and the largest feasible ``gap`` is the exact distance (tested against
  [`segment_distance`][exoopt.cable.interference.segment_distance] by solving that NLP).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from exoopt.ops import CASADI, NUMPY, Ops

Array = NDArray[np.float64]

#: Defaults (mm): the humerus capsule and the clearance between cables.
HUMERUS_LENGTH_MM = 300.0
HUMERUS_RADIUS_MM = 40.0
CABLE_CLEARANCE_MM = 5.0

#: Squared lengths (relative) below which a segment counts as a point, and ``a e - b^2``
#: (relative to ``a e``) below which two segments count as parallel.
_EPS_POINT = 1e-24
_EPS_PARALLEL = 1e-12


@dataclass(frozen=True)
class Interference:
    """The geometry interference is checked against (mm).

    Attributes
    ----------
    humerus_length : float
        Length of the humerus axis segment from the shoulder centre along ``z'`` (mm, > 0).
    humerus_radius : float
        Radius of the arm's capsule around that axis (mm, >= 0).
    cable_clearance : float
        Smallest distance allowed between two cables that share no attachment point (mm, >= 0).
    """

    humerus_length: float = HUMERUS_LENGTH_MM
    humerus_radius: float = HUMERUS_RADIUS_MM
    cable_clearance: float = CABLE_CLEARANCE_MM

    def __post_init__(self) -> None:
        for name in ("humerus_length", "humerus_radius", "cable_clearance"):
            v = float(getattr(self, name))
            if not math.isfinite(v):
                raise ValueError(f"{name} = {v} mm is not finite")
            if v < 0 or (name == "humerus_length" and v == 0):
                raise ValueError(f"{name} = {v:g} mm must be {'positive' if name == 'humerus_length' else '>= 0'}")
            if v > 1e4:
                raise ValueError(f"{name} = {v:g} mm is above 10,000 mm (a shoulder device is not that large)")
            object.__setattr__(self, name, v)

    def to_json(self) -> dict[str, float]:
        """The geometry as reported in results: ``humerus_length_mm``, ``humerus_radius_mm``,
        ``cable_clearance_mm`` (mm)."""
        return {
            "humerus_length_mm": self.humerus_length,
            "humerus_radius_mm": self.humerus_radius,
            "cable_clearance_mm": self.cable_clearance,
        }


# ---------------------------------------------------------------- exact segment distance


def closest_parameters(p0: Any, p1: Any, q0: Any, q1: Any, ops: Ops = NUMPY) -> tuple[Any, Any]:
    """Parameters ``(s, t)`` in ``[0, 1]`` of the closest points ``p0 + s (p1 - p0)`` and
    ``q0 + t (q1 - q0)`` of two segments (the clamped minimiser; Ericson, *Real-Time
    Collision Detection*, 2005, sec. 5.1.9).

    Parameters
    ----------
    p0, p1, q0, q1 : array (3, ...) or CasADi 3x1
        End points (any length unit).
    ops : Ops
        ``NUMPY`` (vectorised over the trailing axes) or ``CASADI``.

    Returns
    -------
    s, t : array (...) or CasADi scalars
        A segment of (nearly) zero length gets parameter 0; for (nearly) parallel segments the
        closest pair with an end point (a minimiser, not unique when exactly parallel).
    """
    d1 = p1 - p0
    d2 = q1 - q0
    r = p0 - q0
    a = ops.dot(d1, d1)
    e = ops.dot(d2, d2)
    f = ops.dot(d2, r)
    c = ops.dot(d1, r)
    b = ops.dot(d1, d2)
    scale = a + e + ops.dot(r, r)
    pt_a = a <= _EPS_POINT * scale
    pt_e = e <= _EPS_POINT * scale
    a_s = ops.where(pt_a, 1.0, a)
    e_s = ops.where(pt_e, 1.0, e)
    denom = a * e - b * b
    par = denom <= _EPS_PARALLEL * a_s * e_s
    denom_s = ops.where(par, 1.0, denom)

    def clamp(x: Any) -> Any:
        return ops.minimum(ops.maximum(x, 0.0), 1.0)

    # general case: s from the unconstrained minimiser, t follows, re-clamp
    s_gen = ops.where(par, 0.0, clamp((b * f - c * e) / denom_s))
    t_raw = (b * s_gen + f) / e_s
    s_gen = ops.where(t_raw < 0.0, clamp(-c / a_s), ops.where(t_raw > 1.0, clamp((b - c) / a_s), s_gen))
    t_gen = clamp(t_raw)
    # (nearly) parallel: a closest pair has an end point of one segment, so the best of the four
    # end point-to-segment pairs (p0 or p1 against Q, q0 or q1 against P) is exact
    ends = [
        (0.0, clamp(f / e_s)),
        (1.0, clamp((f + b) / e_s)),
        (clamp(-c / a_s), 0.0),
        (clamp((b - c) / a_s), 1.0),
    ]

    def gap2(si: Any, ti: Any) -> Any:
        g = r + si * d1 - ti * d2
        return ops.dot(g, g)

    s_par, t_par = ends[0]
    best = gap2(s_par, t_par)
    for si, ti in ends[1:]:
        gi = gap2(si, ti)
        closer = gi < best
        s_par, t_par = ops.where(closer, si, s_par), ops.where(closer, ti, t_par)
        best = ops.where(closer, gi, best)
    s_gen = ops.where(par, s_par, s_gen)
    t_gen = ops.where(par, t_par, t_gen)
    # one segment a point
    s = ops.where(pt_a, 0.0, ops.where(pt_e, clamp(-c / a_s), s_gen))
    t = ops.where(pt_a, ops.where(pt_e, 0.0, clamp(f / e_s)), ops.where(pt_e, 0.0, t_gen))
    return s, t


def segment_distance(p0: Any, p1: Any, q0: Any, q1: Any, ops: Ops = NUMPY) -> Any:
    """Smallest distance between the segments ``[p0, p1]`` and ``[q0, q1]`` (exact).

    Shapes as in [`closest_parameters`][exoopt.cable.interference.closest_parameters];
    the result has the points' unit.
    """
    s, t = closest_parameters(p0, p1, q0, q1, ops)
    d = (p0 + s * (p1 - p0)) - (q0 + t * (q1 - q0))
    return ops.sqrt(ops.dot(d, d))


# ---------------------------------------------------------------- margins of a layout


def disjoint_pairs(cables: Sequence[tuple[int, int]]) -> tuple[tuple[int, int], ...]:
    """Pairs ``(i, j)``, ``i < j``, of cables (indices into ``cables``) that share neither
    their base point nor their platform point."""
    out = []
    for i in range(len(cables)):
        for j in range(i + 1, len(cables)):
            if cables[i][0] != cables[j][0] and cables[i][1] != cables[j][1]:
                out.append((i, j))
    return tuple(out)


def cable_margins(
    R: Any,
    base: Sequence[Any],
    platform: Sequence[Any],
    cables: Sequence[tuple[int, int]],
    geometry: Interference = Interference(),
    ops: Ops = CASADI,
) -> tuple[list[Any], list[Any]]:
    """Every margin (mm) at one pose, on either back-end (the one definition).

    Parameters
    ----------
    R : 3x3 (CasADi expression or numpy array)
        Orientation of the humerus frame.
    base, platform : sequences of 3x1 (CasADi) or (3,) arrays
        Base points (base frame) and platform points (humerus frame), mm; may be
        expressions of design variables.
    cables : sequence of (int, int)
        ``(base index, platform index)`` of each cable.

    Returns
    -------
    arm : list of m expressions
        ``dist(cable_i, humerus axis) - humerus_radius``.
    cable : list of expressions
        ``dist(cable_i, cable_j) - cable_clearance``, one per pair of
        [`disjoint_pairs()`][exoopt.cable.interference.disjoint_pairs].
    """
    if ops.name == "numpy":
        R = np.asarray(R, float)
        base = [np.asarray(v, float).reshape(3) for v in base]
        platform = [np.asarray(v, float).reshape(3) for v in platform]
    o = 0.0 * base[0]
    tip = geometry.humerus_length * R[:, 2]
    ends = [(base[i], R @ platform[j]) for i, j in cables]
    arm = [segment_distance(b, p, o, tip, ops) - geometry.humerus_radius for b, p in ends]
    cab = [segment_distance(*ends[i], *ends[j], ops) - geometry.cable_clearance for i, j in disjoint_pairs(cables)]
    return arm, cab


def pose_margins(R: ArrayLike, layout: Any, geometry: Interference = Interference()) -> tuple[Array, Array]:
    """Every margin (mm) at many poses, vectorised (numpy).

    Parameters
    ----------
    R : array (n, 3, 3)
        Orientations.
    layout : CableLayout
    geometry : Interference

    Returns
    -------
    arm : array (n, m)
        Cable-arm margins.
    cable : array (n, k)
        Cable-cable margins of the ``k`` disjoint pairs, in the order of
        [`disjoint_pairs`][exoopt.cable.interference.disjoint_pairs].
    """
    R = np.asarray(R, float).reshape(-1, 3, 3)
    n = R.shape[0]
    B = layout.cable_base_points()  # (m, 3)
    P = np.einsum("nab,mb->nma", R, layout.cable_platform_points())  # (n, m, 3)
    Bv = np.broadcast_to(B.T[:, None, :], (3, n, layout.m))
    Pv = np.moveaxis(P, 2, 0)
    o = np.zeros((3, n, 1))
    tip = geometry.humerus_length * np.moveaxis(R[:, :, 2], 1, 0)[:, :, None]
    arm = segment_distance(Bv, Pv, o, tip) - geometry.humerus_radius
    pairs = disjoint_pairs(layout.cables)
    if not pairs:
        return arm, np.zeros((n, 0))
    i, j = (np.array(v, int) for v in zip(*pairs, strict=True))
    cab = segment_distance(Bv[:, :, i], Pv[:, :, i], Bv[:, :, j], Pv[:, :, j]) - geometry.cable_clearance
    return arm, cab


def margins_batch(
    phi: ArrayLike, theta: ArrayLike, sigma: ArrayLike, layout: Any, geometry: Interference = Interference()
) -> tuple[Array, Array]:
    """Smallest cable-arm and cable-cable margin (mm) per pose from tilt-and-torsion angles
    (radians, each ``(n,)``), by the fast kernel
    `interference_batch`; the cable-cable
    margin is ``+inf`` for a layout where every two cables share a point."""
    from exoopt.cable.kernels.interference import interference_batch

    pairs = np.array(disjoint_pairs(layout.cables), np.int64).reshape(-1, 2)
    return interference_batch(  # type: ignore[no-any-return]
        np.ascontiguousarray(phi, dtype=float),
        np.ascontiguousarray(theta, dtype=float),
        np.ascontiguousarray(sigma, dtype=float),
        np.ascontiguousarray(layout.cable_platform_points()),
        np.ascontiguousarray(layout.cable_base_points()),
        pairs,
        geometry.humerus_length,
        geometry.humerus_radius,
        geometry.cable_clearance,
    )


# ---------------------------------------------------------------- smooth form for IPOPT


def separation_constraints(p0: Any, p1: Any, q0: Any, q1: Any, n: Any, c: Any, gap: Any) -> list[Any]:
    """Smooth constraints, each ``>= 0``, that hold for some ``(n, c)`` exactly when
    ``segment_distance(p0, p1, q0, q1) >= gap`` (``gap >= 0``).

    ``n`` (3x1) and ``c`` (scalar) are NLP variables: a separating plane ``n . x = c`` with
    ``|n| <= 1``, both ends of ``[p0, p1]`` at least ``gap`` on its positive side, both ends
    of ``[q0, q1]`` on the other. Then every point of one segment is at least
    ``gap / |n| >= gap`` from every point of the other; conversely the closest points
    ``a*, b*`` give ``n = (a* - b*) / |a* - b*|``, ``c = n . b*`` (start values:
    [`separation_start`][exoopt.cable.interference.separation_start]).

    Returns
    -------
    list of 5 CasADi (or numpy) expressions
        ``n.p0 - c - gap``, ``n.p1 - c - gap``, ``c - n.q0``, ``c - n.q1``, ``1 - n.n``.
    """
    ops = NUMPY if isinstance(n, np.ndarray) else CASADI
    return [
        ops.dot(n, p0) - c - gap,
        ops.dot(n, p1) - c - gap,
        c - ops.dot(n, q0),
        c - ops.dot(n, q1),
        1.0 - ops.dot(n, n),
    ]


def separation_start(p0: ArrayLike, p1: ArrayLike, q0: ArrayLike, q1: ArrayLike) -> tuple[Array, float]:
    """Start values ``(n (3,), c)`` of [`separation_constraints`][exoopt.cable.interference.separation_constraints]
    from the exact closest points (numpy, points ``(3,)``); ``n`` is any unit vector when the
    segments touch."""
    p0, p1, q0, q1 = (np.asarray(v, float).reshape(3) for v in (p0, p1, q0, q1))
    s, t = closest_parameters(p0, p1, q0, q1)
    a = p0 + float(s) * (p1 - p0)
    b = q0 + float(t) * (q1 - q0)
    d = a - b
    dn = float(np.linalg.norm(d))
    n = d / dn if dn > 0 else np.array([0.0, 0.0, 1.0])
    return n, float(n @ b)


@dataclass
class InterferenceConstraints:
    """The smooth interference constraints of one pose (CasADi), for an NLP.

    Attributes
    ----------
    x : CasADi column
        The separating-plane variables ``(n, c)`` of every margin, stacked (4 per margin).
    lbx, ubx : array
        Their bounds: ``n`` in ``[-1, 1]^3``, ``c`` in ``[-c_bound, c_bound]``.
    g : CasADi column
        Constraints, every one ``>= 0`` (``lbg = 0``, ``ubg = +inf``), 5 per margin.
    labels : list of str
        ``"arm i"`` or ``"cables i,j"`` (1-based cable numbers) of each margin.
    """

    x: Any
    lbx: Array
    ubx: Array
    g: Any
    labels: list[str]

    @property
    def n_margins(self) -> int:
        return len(self.labels)

    def start(self, R: ArrayLike, layout: Any, geometry: Interference = Interference()) -> Array:
        """Start values of ``x`` (from the exact closest points) for a numeric pose and layout."""
        R = np.asarray(R, float)
        B, P = layout.cable_base_points(), layout.cable_platform_points() @ R.T
        tip = geometry.humerus_length * R[:, 2]
        out = []
        for label in self.labels:
            kind, idx = label.split()
            if kind == "arm":
                i = int(idx) - 1
                nv, c = separation_start(B[i], P[i], np.zeros(3), tip)
            else:
                i, j = (int(v) - 1 for v in idx.split(","))
                nv, c = separation_start(B[i], P[i], B[j], P[j])
            out.extend([*nv, c])
        return np.clip(np.array(out, float), self.lbx, self.ubx)


def interference_constraints(
    R: Any,
    base: Sequence[Any],
    platform: Sequence[Any],
    cables: Sequence[tuple[int, int]],
    geometry: Interference = Interference(),
    c_bound: float = 1e4,
    prefix: str = "sep",
) -> InterferenceConstraints:
    """Smooth CasADi constraints that every margin of one pose is ``>= 0``.

    The public entry point for NLPs (e.g. a hard-margin design problem with tensions as
    variables): for each cable the separation of the cable from the humerus axis by
    ``humerus_radius``, for each pair of [`disjoint_pairs`][exoopt.cable.interference.disjoint_pairs]
    the separation by ``cable_clearance``, each by
    [`separation_constraints`][exoopt.cable.interference.separation_constraints] with its own
    variables ``(n, c)``.

    Parameters
    ----------
    R : CasADi 3x3 or numpy (3, 3)
        Orientation (may be symbolic).
    base, platform : sequences of CasADi 3x1 (or numpy (3,))
        Base points and platform points (mm), e.g. expressions of ``r1, r2, d1, d2``.
    cables : sequence of (int, int)
    geometry : Interference
    c_bound : float
        Bound on the plane offsets ``|c|`` (mm); it must exceed the points' distance from
        the shoulder centre.
    prefix : str
        Name prefix of the new symbols (``MX``).

    Returns
    -------
    InterferenceConstraints
    """
    import casadi as ca

    def col(v: Any) -> Any:
        return ca.DM(np.asarray(v, float).reshape(3, 1)) if isinstance(v, np.ndarray | list | tuple) else v

    Rs = ca.DM(np.asarray(R, float)) if isinstance(R, np.ndarray) else R
    bs = [col(v) for v in base]
    ps = [col(v) for v in platform]
    o = ca.DM.zeros(3, 1)
    tip = geometry.humerus_length * Rs[:, 2]
    ends = [(bs[i], ca.mtimes(Rs, ps[j])) for i, j in cables]
    xs: list[Any] = []
    gs: list[Any] = []
    labels: list[str] = []
    segs = [(e, (o, tip), geometry.humerus_radius, f"arm {k + 1}") for k, e in enumerate(ends)]
    segs += [(ends[i], ends[j], geometry.cable_clearance, f"cables {i + 1},{j + 1}") for i, j in disjoint_pairs(cables)]
    for (a0, a1), (b0, b1), gap, label in segs:
        v = ca.MX.sym(f"{prefix}_{len(labels)}", 4)
        xs.append(v)
        gs.extend(separation_constraints(a0, a1, b0, b1, v[0:3], v[3], gap))
        labels.append(label)
    k = len(labels)
    lbx = np.tile([-1.0, -1.0, -1.0, -c_bound], k)
    ubx = np.tile([1.0, 1.0, 1.0, c_bound], k)
    return InterferenceConstraints(ca.vertcat(*xs), lbx, ubx, ca.vertcat(*gs), labels)

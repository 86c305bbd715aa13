"""Certified range of motion: every rotation of a cell of SO(3) reached, or none, by interval analysis.

A design's ROM (Carmichael & Liu, eq. 10) is the share of the human-feasible rotations (inside
the task) that the exoskeleton reaches: reach (eq. 5), collision-free with the clearance
(eq. 6) and ``sigma_min > eps`` (eq. 8). Sampling estimates that share; this module bounds it.
SO(3) is paved in the rotation vector ``v`` of ``R_H`` (torso frame, ``|v| <= pi``, volumes in
the Haar measure, `exoopt.intervals.so3`), and each cell is classed from interval enclosures of
the very CasADi functions the optimiser uses — the model's constraint set
([`RomModel.margins_function`][exoopt.exo.RomModel.margins_function]), eq. (1)'s limits for both
appendix IK solutions, the humerus-torso check and the task's region — composed with Rodrigues'
formula for ``R(v)``:

- ``reached``: every rotation of the cell is human-feasible, in the task, and passes every
  margin (each margin's lower bound above 0);
- ``unreached``: every rotation is human-feasible and in the task, and some margin's upper bound
  is below 0 (so none is reached);
- ``not_human``: no rotation of the cell is human-feasible and in the task;
- ``undecided``: anything else.

Bounds are certain where only ``>`` and ``<`` against 0 decide: a cell on which a margin reaches
0 is never classed by that margin. With a design tolerance the design angles are intervals too,
and a class holds for every design in the box.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from exoopt.exo.evaluate import RomModel
from exoopt.exo.margins import exo_geometry
from exoopt.exo.tasks import FULL, DirectionRegion, RecordedRegion, Region
from exoopt.human.rom import HumerusTorsoModel, ShoulderLimits, human_feasibility, joint_limit_margins
from exoopt.intervals import IntervalFunction, MeanValueForm
from exoopt.intervals.paving import NO, UNKNOWN, YES, Bounds, Paving, pave
from exoopt.intervals.so3 import haar_volume, norm_range, rotation_columns, rotation_matrices, sinc_terms
from exoopt.ops import CASADI
from exoopt.rotations import matrix_from_quaternion

Array = NDArray[np.float64]

#: Cell classes in the order of `exoopt.intervals.paving`'s GOOD, BAD, OUTSIDE, OPEN.
STATUS_NAMES = ("reached", "unreached", "not_human", "undecided")


def _certain(lo: Array, hi: Array) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Per box: every margin certainly positive; some margin certainly negative (NaN: neither)."""
    with np.errstate(invalid="ignore"):
        return np.all(lo > 0.0, axis=1), np.any(hi < 0.0, axis=1)


def _tri(yes: NDArray[np.bool_], no: NDArray[np.bool_]) -> NDArray[np.int8]:
    out = np.full(yes.shape, UNKNOWN, np.int8)
    out[yes] = YES
    out[no & ~yes] = NO
    return out


class RotationVectorChart:
    """SO(3) as the ball ``|v| <= pi`` of rotation vectors (`exoopt.intervals.so3`), the Haar
    measure's density ``(1 - cos|v|)/(4 pi^2 |v|^2)``; cells may reach beyond the ball, whose
    part outside counts nothing. Auxiliary inputs: Rodrigues' ``A``, ``B``."""

    name = "rotation-vector"
    coordinates = ("v1", "v2", "v3")

    def root(self) -> tuple[Array, Array]:
        return np.full((1, 3), -np.pi), np.full((1, 3), np.pi)

    def volume(self, lo: Array, hi: Array) -> Array:
        return haar_volume(lo, hi)

    def columns(self, x: Any, aux: Any) -> tuple[Any, Any, Any]:
        return rotation_columns(x, aux)

    def aux_bounds(self, lo: Array, hi: Array) -> tuple[Array, Array]:
        alo, ahi, blo, bhi = sinc_terms(*norm_range(lo, hi))
        return np.stack([alo, blo], 1), np.stack([ahi, bhi], 1)

    def humerus_angles(self, x: Any, aux: Any, c1: Any, c2: Any, c3: Any) -> tuple[tuple[Any, Any, Any], ...]:
        return _angles_from_matrix(c1, c2, c3)

    def matrices(self, x: Array) -> Array:
        return rotation_matrices(x)

    def contains(self, x: Array) -> NDArray[np.bool_]:
        return np.linalg.norm(x, axis=1) <= np.pi


class HumerusAngleChart:
    """SO(3) in the humerus angles of appendix solution 1, ``R_H = Ry(-phi_A) Rx(phi_F) Rz(-phi_R)``
    with ``phi_A, phi_R`` in ``[-pi, pi]`` and ``phi_F`` in ``[-pi/2, pi/2]``; the Haar measure is
    ``cos(phi_F) dphi_A dphi_F dphi_R / (8 pi^2)``, exact on a box. Solution 2 is
    ``(phi_A -+ pi, pi - phi_F, phi_R -+ pi)``; the root is split at ``phi_A = 0`` and
    ``phi_R = 0`` so that each cell's shifts are constants (auxiliary inputs)."""

    name = "humerus-angles"
    coordinates = ("phi_a", "phi_f", "phi_r")

    def root(self) -> tuple[Array, Array]:
        lo, hi = [], []
        for a in ((-np.pi, 0.0), (0.0, np.pi)):
            for r in ((-np.pi, 0.0), (0.0, np.pi)):
                lo.append([a[0], -np.pi / 2, r[0]])
                hi.append([a[1], np.pi / 2, r[1]])
        return np.array(lo), np.array(hi)

    def volume(self, lo: Array, hi: Array) -> Array:
        lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
        f_lo = np.clip(lo[:, 1], -np.pi / 2, np.pi / 2)
        f_hi = np.clip(hi[:, 1], -np.pi / 2, np.pi / 2)
        return (np.sin(f_hi) - np.sin(f_lo)) * (hi[:, 0] - lo[:, 0]) * (hi[:, 2] - lo[:, 2]) / (8.0 * np.pi**2)

    def columns(self, x: Any, aux: Any) -> tuple[Any, Any, Any]:
        a, f, r = -x[0], x[1], -x[2]
        ca_, sa, cf, sf, cr, sr = ca.cos(a), ca.sin(a), ca.cos(f), ca.sin(f), ca.cos(r), ca.sin(r)
        Ry = ca.vertcat(ca.horzcat(ca_, 0, sa), ca.horzcat(0, 1, 0), ca.horzcat(-sa, 0, ca_))
        Rx = ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, cf, -sf), ca.horzcat(0, sf, cf))
        Rz = ca.vertcat(ca.horzcat(cr, -sr, 0), ca.horzcat(sr, cr, 0), ca.horzcat(0, 0, 1))
        R = ca.mtimes(ca.mtimes(Ry, Rx), Rz)
        return R[:, 0], R[:, 1], R[:, 2]

    def aux_bounds(self, lo: Array, hi: Array) -> tuple[Array, Array]:
        mid = (lo + hi) / 2.0
        shift = np.stack([np.where(mid[:, 0] > 0.0, np.pi, -np.pi), np.where(mid[:, 2] > 0.0, np.pi, -np.pi)], 1)
        return shift, shift

    def humerus_angles(self, x: Any, aux: Any, c1: Any, c2: Any, c3: Any) -> tuple[tuple[Any, Any, Any], ...]:
        return (x[0], x[1], x[2]), (x[0] - aux[0], np.pi - x[1], x[2] - aux[1])

    def matrices(self, x: Array) -> Array:
        from exoopt.human.rom import humerus_matrix

        return humerus_matrix(x[:, 0], x[:, 1], x[:, 2])

    def contains(self, x: Array) -> NDArray[np.bool_]:
        return np.ones(len(x), bool)


def _angles_from_matrix(c1: Any, c2: Any, c3: Any) -> tuple[tuple[Any, Any, Any], ...]:
    """Both appendix IK solutions from ``R``'s columns (the expressions of `humerus_angles`)."""
    r13, r23, r33, r21, r22 = c3[0], c3[1], c3[2], c1[1], c2[1]
    asin_f = CASADI.asin(-r23)
    return (
        (ca.atan2(-r13, r33), asin_f, ca.atan2(-r21, r22)),
        (ca.atan2(r13, -r33), np.pi - asin_f, ca.atan2(r21, -r22)),
    )


Chart = HumerusAngleChart | RotationVectorChart
CHARTS: dict[str, Chart] = {"humerus-angles": HumerusAngleChart(), "rotation-vector": RotationVectorChart()}


@dataclass
class RomCertifier:
    """Interval classification of cells of rotation vectors for one design (or a box of designs).

    Parameters
    ----------
    model : RomModel
        Its mode, ``eps``, clearance, collision model and constraint set (user constraints
        included) define "reached".
    limits : ShoulderLimits
        Eq. (1)'s constants of the human range.
    torso : HumerusTorsoModel
        The humerus-torso check (``enabled=False`` leaves it out).
    task : DirectionRegion or RecordedRegion
        The region the ROM is measured over.
    form : {"natural", "mean-value"}
        ``"natural"``: the natural interval extension; ``"mean-value"`` evaluates it first and
        the mean-value form (intersected with it) on the cells it leaves open. The mean-value
        form decides more cells of a given size but costs about ten times as much per cell;
        on the paper's design the natural form narrows the bounds faster per second
        (docs/certify.md).
    chart : HumerusAngleChart or RotationVectorChart
        The coordinates SO(3) is paved in (`CHARTS`).
    mean_value_below_deg : float
        With ``form="mean-value"``, only cells whose widest side is below this (degrees of the
        chart's coordinates) get the mean-value form: on larger cells it rarely decides what
        the natural form left open and costs about ten times as much.
    """

    model: RomModel
    limits: ShoulderLimits = ShoulderLimits()
    torso: HumerusTorsoModel = HumerusTorsoModel()
    task: Region = FULL
    form: str = "natural"
    chart: Chart = field(default_factory=HumerusAngleChart)
    mean_value_below_deg: float = 1.0
    function: ca.Function = field(init=False, repr=False)
    n_margins: int = field(init=False)
    _natural: IntervalFunction = field(init=False, repr=False)
    _mean_value: MeanValueForm | None = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.form not in ("mean-value", "natural"):
            raise ValueError(f"form {self.form!r} must be 'mean-value' or 'natural'")
        if not isinstance(self.task, DirectionRegion | RecordedRegion):
            raise TypeError(f"task {self.task!r} is not a DirectionRegion or RecordedRegion")
        self.function = self._build()
        self.n_margins = len(self.model.constraint_set.names)
        self._natural = IntervalFunction(self.function)
        self._mean_value = MeanValueForm(self._good_function) if self.form == "mean-value" else None

    # -- the composed function -------------------------------------------------------------
    def _region_parts(self, c1: Any, c2: Any, c3: Any) -> list[Any]:
        t = self.task
        if isinstance(t, DirectionRegion):
            e = -c3
            az, el = ca.atan2(e[1], e[0]), CASADI.asin(e[2])
            (a0, a1), (e0, e1) = map(math.radians, t.azimuth_deg), map(math.radians, t.elevation_deg)
            parts = []
            # a bound at the edge of its range holds everywhere: left out (it would sit on atan2's cut)
            if t.azimuth_deg[0] > -180.0:
                parts.append(az - a0)
            if t.azimuth_deg[1] < 180.0:
                parts.append(a1 - az)
            if t.elevation_deg[0] > -90.0:
                parts.append(el - e0)
            if t.elevation_deg[1] < 90.0:
                parts.append(e1 - el)
            return parts
        # recorded orientations: cos of the rotation angle to each, less cos of the radius
        Rq = matrix_from_quaternion(np.asarray(t.quaternions, float))
        cos_r = math.cos(math.radians(min(t.radius_deg, 180.0)))
        out = []
        for Rk in Rq:
            tr = ca.dot(ca.DM(Rk[:, 0]), c1) + ca.dot(ca.DM(Rk[:, 1]), c2) + ca.dot(ca.DM(Rk[:, 2]), c3)
            out.append((tr - 1.0) / 2.0 - cos_r)
        return out

    def _build(self) -> ca.Function:
        d = ca.SX.sym("design", 5)
        v = ca.SX.sym("x", 3)
        ab = ca.SX.sym("aux", 2)
        c1, c2, c3 = self.chart.columns(v, ab)
        # the design's margins in both interval forms of the geometry (their atan2 cuts apart,
        # intersected by _answers), given c = z0 . z2 as an input of its own: its enclosure comes
        # from the mean-value form of c alone, about twice as tight as its natural form
        cz = ca.SX.sym("c")
        geo = exo_geometry(d, c1, c3, self.model.mode, 0.0, self.model.collision, CASADI)
        self._c_natural = IntervalFunction(ca.Function("c", [d, v, ab], [geo.c]))
        self._c_mean_value = MeanValueForm(ca.Function("c", [d, v, ab], [ca.dot(geo.z0, geo.z2)]))
        margins = ca.vertcat(
            *(self.model.margins_function(interval_form=k, c_input=True)(d, c1, c3, cz) for k in (1, 2))
        )
        a1, a2 = self.chart.humerus_angles(v, ab, c1, c2, c3)
        sol1 = joint_limit_margins(*a1, self.limits, CASADI)
        sol2 = joint_limit_margins(*a2, self.limits, CASADI)
        torso = [self.torso.margin(-c3, CASADI)] if self.torso.enabled else []
        region = self._region_parts(c1, c2, c3)
        self._n_torso, self._n_region = len(torso), len(region)
        out = ca.vertcat(margins, *sol1, *sol2, *torso, *region)
        names = ["design", "x", "aux", "c"]
        self._good_function = ca.Function("certify_good", [d, v, ab, cz], [margins], names, ["margins"])
        return ca.Function("certify", [d, v, ab, cz], [out], names, ["margins"])

    # -- classification --------------------------------------------------------------------
    def enclose(
        self, design_lo: ArrayLike, design_hi: ArrayLike, lo: Array, hi: Array, form: str
    ) -> tuple[Array, Array]:
        """Bounds over the boxes of design ``[design_lo, design_hi]`` (rad, (5,)) and chart cells
        ``[lo, hi]`` (``(n, 3)``), ``(n, n_out)`` twice: every output of `function` by the natural
        form, the design's margins alone (the first ``n_margins``) by the mean-value form."""
        n = len(lo)
        aux_lo, aux_hi = self.chart.aux_bounds(lo, hi)
        D_lo = np.broadcast_to(np.asarray(design_lo, float), (n, 5))
        D_hi = np.broadcast_to(np.asarray(design_hi, float), (n, 5))
        L = np.hstack([D_lo, lo, aux_lo])
        H = np.hstack([D_hi, hi, aux_hi])
        # c = z0 . z2: the mean-value form of the dot product, clipped to [-1, 1] as the
        # definition clips it, intersected with the natural form of the clipped value
        cl, ch = self._c_natural(L, H)
        ml, mh = self._c_mean_value(L, H)
        with np.errstate(invalid="ignore"):
            cl = np.fmax(cl, np.clip(ml, -1.0, 1.0))
            ch = np.fmin(ch, np.clip(mh, -1.0, 1.0))
        L = np.hstack([L, cl])
        H = np.hstack([H, ch])
        if form == "natural":
            return self._natural(L, H)
        if self._mean_value is None:
            raise ValueError("the mean-value form was not built (form='natural')")
        return self._mean_value(L, H)

    def _good(self, lo: Array, hi: Array) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """Certainly reached, certainly not, from the two forms' margins (columns ``0:2m``), intersected."""
        m = self.n_margins
        with np.errstate(invalid="ignore"):
            ml = np.fmax(lo[:, :m], lo[:, m : 2 * m])
            mh = np.fmin(hi[:, :m], hi[:, m : 2 * m])
        return _certain(ml, mh)

    def _answers(self, lo: Array, hi: Array) -> tuple[NDArray[np.int8], NDArray[np.int8]]:
        good_yes, good_no = self._good(lo, hi)
        m = 2 * self.n_margins
        s1_yes, s1_no = _certain(lo[:, m : m + 6], hi[:, m : m + 6])
        s2_yes, s2_no = _certain(lo[:, m + 6 : m + 12], hi[:, m + 6 : m + 12])
        k = m + 12
        dom_yes, dom_no = s1_yes | s2_yes, s1_no & s2_no
        if self._n_torso:
            t_yes, t_no = _certain(lo[:, k : k + 1], hi[:, k : k + 1])
            dom_yes, dom_no = dom_yes & t_yes, dom_no | t_no
            k += 1
        if self._n_region:
            rl, rh = lo[:, k:], hi[:, k:]
            if isinstance(self.task, DirectionRegion):  # inside every bound
                r_yes, r_no = _certain(rl, rh)
            else:  # within the radius of some recorded orientation
                with np.errstate(invalid="ignore"):
                    r_yes, r_no = np.any(rl > 0.0, axis=1), np.all(rh < 0.0, axis=1)
            dom_yes, dom_no = dom_yes & r_yes, dom_no | r_no
        return _tri(dom_yes, dom_no), _tri(good_yes, good_no)

    def classifier(self, design_lo: ArrayLike, design_hi: ArrayLike) -> Callable[[Array, Array], tuple[Any, Any]]:
        """The paving's classifier for the design box: ``(lo, hi) -> (domain, good)``.

        The natural form decides both answers; with ``form="mean-value"`` the cells it leaves
        open on the design's margins (and not out of the domain) get the mean-value form of the
        margins, intersected with the natural one.
        """

        def classify(lo: Array, hi: Array) -> tuple[NDArray[np.int8], NDArray[np.int8]]:
            dom, good = self._answers(*self.enclose(design_lo, design_hi, lo, hi, "natural"))
            if self._mean_value is not None:
                small = np.max(hi - lo, axis=1) < math.radians(self.mean_value_below_deg)
                open_ = (dom != NO) & (good == UNKNOWN) & small
                if open_.any():
                    yes, no = self._good(*self.enclose(design_lo, design_hi, lo[open_], hi[open_], "mean-value"))
                    good[open_] = _tri(yes, no)
            return dom, good

        return classify

    # -- counterexamples -------------------------------------------------------------------
    def counterexample(
        self, design: ArrayLike, lo: ArrayLike, hi: ArrayLike, rng: np.random.Generator, tries: int = 256
    ) -> dict[str, Any] | None:
        """A rotation of the box ``[lo, hi]`` (rotation vectors, rad) that is human-feasible, in the
        task and not reached by ``design`` (rad, (5,)), with the first constraint it fails (in the
        set's order: reach, collision, singularity, user constraints); None if none of ``tries``
        uniform points of the box inside the ball is one."""
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        v = rng.uniform(lo, hi, (tries, 3))
        v = v[self.chart.contains(v)]
        if len(v) == 0:
            return None
        R = self.chart.matrices(v)
        ok = human_feasibility(R, self.limits, self.torso).feasible & self.task.contains(R)
        if not ok.any():
            return None
        v, R = v[ok], R[ok]
        f = self.model.margins_function()
        vals = np.asarray(f(np.asarray(design, float), R[:, :, 0].T, R[:, :, 2].T), float).reshape(self.n_margins, -1)
        cs = list(self.model.constraint_set)
        for i in range(len(v)):
            for j, c in enumerate(cs):
                if not bool(c.satisfied(vals[j, i])):
                    return {"x": v[i].tolist(), "R": R[i].tolist(), "constraint": c.name, "margin": float(vals[j, i])}
        return None


@dataclass
class CertifiedRom:
    """A certified ROM of one design (or of every design of a tolerance box), in percent."""

    rom_lower: float
    rom_upper: float
    paving: Paving
    tolerance_deg: float

    @property
    def bounds(self) -> Bounds:
        return self.paving.bounds

    def class_volumes(self) -> dict[str, float]:
        """Share of SO(3) (Haar measure) of each class of cells."""
        return dict(zip(STATUS_NAMES, map(float, self.paving.class_volumes()), strict=True))


def certify_rom(
    certifier: RomCertifier,
    design_rad: ArrayLike,
    *,
    width_points: float = 1.0,
    time_limit: float = 60.0,
    tolerance_deg: float = 0.0,
    max_cells: int = 20_000_000,
    batch: int = 50_000,
    progress: Callable[[int, int, Bounds], None] | None = None,
) -> CertifiedRom:
    """Pave SO(3) and bound the ROM of ``design_rad`` (rad, (5,)) to ``width_points`` points.

    ``tolerance_deg`` (>= 0) widens every design angle to ``+- tolerance_deg``: the bounds then
    hold for every design of that box. The root cell is the cube ``[-pi, pi]^3`` around the ball.
    """
    d = np.asarray(design_rad, float).reshape(5)
    if not np.all(np.isfinite(d)):
        raise ValueError(f"design {d.tolist()} has a non-finite angle")
    if not (math.isfinite(tolerance_deg) and tolerance_deg >= 0.0):
        raise ValueError(f"tolerance {tolerance_deg} deg must be a finite angle >= 0")
    if not (math.isfinite(width_points) and width_points >= 0.0):
        raise ValueError(f"width {width_points} points must be finite and >= 0")
    t = math.radians(tolerance_deg)
    classify = certifier.classifier(d - t, d + t)
    chart = certifier.chart
    root = chart.root()
    pv = pave(
        classify,
        chart.volume,
        *root,
        width=width_points / 100.0,
        time_limit=time_limit,
        max_cells=max_cells,
        batch=batch,
        progress=progress,
    )
    b = pv.bounds
    if b.a_hi + b.b_hi <= 0.0:
        raise ValueError("no rotation is human-feasible inside the task: the ROM is undefined")
    return CertifiedRom(100.0 * b.lower, 100.0 * b.upper, pv, float(tolerance_deg))

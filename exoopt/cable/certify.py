"""Certified workspace of a cable layout: force closure for every pose of a cell, or for none.

Mustafa et al.'s workspace matching index (eq. 7) is the volume-weighted share of the
tilt-and-torsion box where the layout is force-closed, estimated at the feature points of the
partition (eq. 5). This module bounds it: the box ``phi in [-pi, pi]``, ``theta in [0,
theta_max]``, ``sigma in [sigma_lo, sigma_hi]`` is paved by bisection
(`exoopt.intervals.paving`) and each cell is classed from interval enclosures of exoopt's own
force-closure test (`exoopt.cable.kernels.closure`): for every pair of cables ``i, j`` whose
columns ``a_i, a_j`` of the structure matrix span a plane, other columns must lie strictly on
both sides of it, i.e. the triple products ``b_ijk = (a_i x a_j) . a_k`` must take both signs.

- ``inside``: for every pair ``i, j`` some ``b_ijk`` is certainly above the test's tolerance and
  some certainly below minus it, over the whole cell: every pose is force-closed (the pair is
  never skipped, since ``a_i x a_j`` cannot vanish where a triple product does not).
- ``outside``: some pair has ``|a_i x a_j|`` certainly above its tolerance and no ``b_ijk``
  that can exceed the tolerance on one side: at every pose that pair fails the test.
- ``undecided``: anything else.

The cells' volumes are those of eq. (6): the Cartesian volume ``theta dtheta dphi dsigma`` of
the cylinder weighted by ``sin theta / theta``, i.e. ``(cos theta_lo - cos theta_hi) dphi
dsigma``, exact on a box.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from exoopt.cable.layout import CableLayout
from exoopt.cable.statics import MM, tilt_torsion_sx
from exoopt.intervals import IntervalFunction, MeanValueForm
from exoopt.intervals.paving import NO, UNKNOWN, YES, Bounds, Paving, pave

Array = NDArray[np.float64]

#: Cell classes in the order of `exoopt.intervals.paving`'s GOOD, BAD, OUTSIDE, OPEN
#: (every cell lies in the workspace box, so the third never occurs).
STATUS_NAMES = ("inside", "outside", "not_workspace", "undecided")

#: The force-closure test's relative tolerance (`exoopt.cable.kernels.closure.fc_sci_batch`).
CLOSURE_TOL = 1e-12


def eq6_volume(lo: Array, hi: Array) -> Array:
    """Eq. (6)'s volume ``(cos theta_lo - cos theta_hi) dphi dsigma`` of cells ``(phi, theta, sigma)``
    (rad, ``(n, 3)``)."""
    lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
    return (np.cos(lo[:, 1]) - np.cos(hi[:, 1])) * (hi[:, 0] - lo[:, 0]) * (hi[:, 2] - lo[:, 2])


@dataclass
class ClosureCertifier:
    """Interval classification of cells of tilt-and-torsion poses by force closure.

    Parameters
    ----------
    layout : CableLayout
    form : {"natural", "mean-value"}
        ``"mean-value"`` adds the mean-value form of the triple products on the cells the
        natural form leaves open.
    """

    layout: CableLayout
    form: str = "mean-value"
    pairs: tuple[tuple[int, int], ...] = field(init=False)
    function: ca.Function = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.form not in ("natural", "mean-value"):
            raise ValueError(f"form {self.form!r} must be 'natural' or 'mean-value'")
        q = ca.SX.sym("q", 3)
        R = tilt_torsion_sx(q[0], q[1], q[2])
        P, B = self.layout.cable_platform_points(), self.layout.cable_base_points()
        m = len(P)
        if m < 4:
            raise ValueError(f"a layout of {m} cables cannot be force-closed in 3 rotations (at least 4)")
        self.m = m
        self.pairs = tuple(itertools.combinations(range(m), 2))
        # cable_column's a_i = p_i x (b_i - p_i) / L_i (m) is (p_i x b_i) / L_i with p_i = R P_i: the same
        # vector with p_i once; a triple product of the a's is that of the p x b over the three lengths
        pts = [R @ ca.DM(Pi) for Pi in P]
        c = [ca.cross(pi * MM, ca.DM(Bi)) for pi, Bi in zip(pts, B, strict=True)]
        lengths = [ca.norm_2(ca.DM(Bi) - pi) for pi, Bi in zip(pts, B, strict=True)]
        dets = [ca.dot(ca.cross(c[i], c[j]), c[k]) for (i, j) in self.pairs for k in range(m) if k not in (i, j)]
        norms2 = [ca.dot(ca.cross(c[i], c[j]), ca.cross(c[i], c[j])) for (i, j) in self.pairs]
        colnorm2 = [ca.dot(ci, ci) for ci in c]
        self._len_index = [(i, j, k) for (i, j) in self.pairs for k in range(m) if k not in (i, j)]
        self.function = ca.Function("closure", [q], [ca.vertcat(*dets, *norms2, *colnorm2, *lengths)])
        self._triple = ca.Function("triple", [q], [ca.vertcat(*dets)])
        self._natural = IntervalFunction(self.function)
        self._mean_value = MeanValueForm(self._triple) if self.form == "mean-value" else None
        self.n_triple = len(dets)

    def _answer(self, tl: Array, th: Array, nl: Array, cn_hi: Array) -> NDArray[np.int8]:
        """Per cell YES (force-closed everywhere), NO (nowhere) or UNKNOWN, from the enclosures of
        the triple products ``tl, th`` (``(n, P (m-2))``), of ``|a_i x a_j|^2`` (lower ``nl``) and
        of ``|a_i|^2`` (upper ``cn_hi``)."""
        n, m = len(tl), self.m
        scale = np.sqrt(np.max(cn_hi, axis=1))  # an upper bound of the test's column scale
        s2, s3 = CLOSURE_TOL * scale**2, CLOSURE_TOL * scale**3
        tl = tl.reshape(n, len(self.pairs), m - 2)
        th = th.reshape(n, len(self.pairs), m - 2)
        with np.errstate(invalid="ignore"):
            pos_sure = np.any(tl > s3[:, None, None], axis=2)
            neg_sure = np.any(th < -s3[:, None, None], axis=2)
            pos_never = np.all(th <= s3[:, None, None], axis=2)
            neg_never = np.all(tl >= -s3[:, None, None], axis=2)
            spans = nl > (s2 * s2)[:, None]  # |a_i x a_j| certainly above s2
        inside = np.all(pos_sure & neg_sure, axis=1)
        outside = np.any(spans & (pos_never | neg_never), axis=1)
        out = np.full(n, UNKNOWN, np.int8)
        out[inside] = YES
        out[outside & ~inside] = NO
        return out

    def _scaled(self, dl: Array, dh: Array, ll: Array, lh: Array) -> tuple[Array, Array]:
        """Enclosures of the triple products of the ``a_i`` from those of the ``p_i x b_i``
        (``dl, dh``) and of the lengths (mm, ``ll, lh``, all positive)."""
        idx = np.array(self._len_index)
        pl = ll[:, idx[:, 0]] * ll[:, idx[:, 1]] * ll[:, idx[:, 2]] * (1 - 1e-15)
        ph = lh[:, idx[:, 0]] * lh[:, idx[:, 1]] * lh[:, idx[:, 2]] * (1 + 1e-15)
        with np.errstate(invalid="ignore", divide="ignore"):
            lo = np.where(dl >= 0, dl / ph, dl / pl) * (1 + np.sign(-dl) * 1e-15)
            hi = np.where(dh >= 0, dh / pl, dh / ph) * (1 + np.sign(dh) * 1e-15)
        return lo, hi

    def classify(self, lo: Array, hi: Array) -> tuple[NDArray[np.int8], NDArray[np.int8]]:
        """The paving's classifier: every cell is in the workspace box; good = force-closed."""
        k, p, m = self.n_triple, len(self.pairs), self.m
        L, H = self._natural(lo, hi)
        nl, cn_hi = L[:, k : k + p], H[:, k + p : k + p + m]
        ll, lh = L[:, k + p + m :], H[:, k + p + m :]
        # the column scale of the test is that of the a_i = (p_i x b_i) / L_i
        with np.errstate(divide="ignore", invalid="ignore"):
            cn_hi = cn_hi / (ll * ll) * (1 + 1e-14)
            # |a_i x a_j|^2 >= |c_i x c_j|^2 / Lmax^4
            nl = nl / np.max(lh, axis=1, keepdims=True) ** 4 * (1 - 1e-14)
        dl, dh = L[:, :k], H[:, :k]
        good = self._answer(*self._scaled(dl, dh, ll, lh), nl, cn_hi)
        if self._mean_value is not None:
            open_ = good == UNKNOWN
            if open_.any():
                ml, mh = self._mean_value(lo[open_], hi[open_])
                with np.errstate(invalid="ignore"):
                    dl2 = np.fmax(dl[open_], ml)
                    dh2 = np.fmin(dh[open_], mh)
                good[open_] = self._answer(*self._scaled(dl2, dh2, ll[open_], lh[open_]), nl[open_], cn_hi[open_])
        return np.full(len(lo), YES, np.int8), good


@dataclass
class CertifiedWorkspace:
    """Certified bounds on the WMI (eq. 7) of a layout over the workspace box."""

    wmi_lower: float
    wmi_upper: float
    paving: Paving

    @property
    def bounds(self) -> Bounds:
        return self.paving.bounds

    def class_volumes(self) -> dict[str, float]:
        """Share of the workspace's eq. (6) volume in each class (``inside``, ``outside``, ``undecided``)."""
        v = self.paving.class_volumes()
        total = float(np.sum(v))
        return {"inside": v[0] / total, "outside": v[1] / total, "undecided": v[3] / total}


def certify_workspace(
    layout: CableLayout,
    *,
    theta_max_deg: float = 140.0,
    sigma_deg: tuple[float, float] = (-90.0, 90.0),
    width: float = 0.02,
    time_limit: float = 60.0,
    form: str = "mean-value",
    max_cells: int = 20_000_000,
    batch: int = 20_000,
    progress: Callable[[int, int, Bounds], None] | None = None,
) -> CertifiedWorkspace:
    """Pave the workspace box and bound the layout's WMI to ``width`` (a share, 0-1).

    The box is ``phi in [-180, 180]``, ``theta in [0, theta_max_deg]``, ``sigma in sigma_deg``
    (degrees; Mustafa et al.'s 140 and +-90 by default).
    """
    for name, v in (("theta_max_deg", theta_max_deg), ("width", width), ("time_limit", time_limit)):
        if not math.isfinite(v):
            raise ValueError(f"{name} {v} is not finite")
    if not (0.0 < theta_max_deg <= 180.0):
        raise ValueError(f"theta_max_deg {theta_max_deg} must be in (0, 180]")
    s_lo, s_hi = (float(s) for s in sigma_deg)
    if not (math.isfinite(s_lo) and math.isfinite(s_hi) and -180.0 <= s_lo < s_hi <= 180.0):
        raise ValueError(f"sigma range {sigma_deg} must satisfy -180 <= lo < hi <= 180")
    cert = ClosureCertifier(layout, form=form)
    lo = np.array([[-np.pi, 0.0, math.radians(s_lo)]])
    hi = np.array([[np.pi, math.radians(theta_max_deg), math.radians(s_hi)]])
    pv = pave(
        cert.classify, eq6_volume, lo, hi, width=width, time_limit=time_limit, max_cells=max_cells, batch=batch,
        progress=progress,
    )  # fmt: skip
    b = pv.bounds
    return CertifiedWorkspace(float(b.lower), float(b.upper), pv)


def closure_at(layout: CableLayout, q: Array) -> NDArray[np.bool_]:
    """Force closure at poses ``q`` (``(n, 3)``: phi, theta, sigma in rad) by the batch kernel."""
    from exoopt.cable.kernels.closure import fc_sci_batch

    q = np.asarray(q, float).reshape(-1, 3)
    fc, _ = fc_sci_batch(
        np.ascontiguousarray(q[:, 0]), np.ascontiguousarray(q[:, 1]), np.ascontiguousarray(q[:, 2]),
        layout.cable_platform_points(), layout.cable_base_points(),
    )  # fmt: skip
    return fc


__all__ = ["STATUS_NAMES", "CertifiedWorkspace", "ClosureCertifier", "certify_workspace", "closure_at", "eq6_volume"]

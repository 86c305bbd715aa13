"""Batch evaluation of cable designs for optimisers (Mustafa et al.; docs/cable-model.md).

A *design* is the four dimensions ``(r1, r2, d1, d2)`` in mm of a layout family
(``"3-3"``, ``"N-N"`` such as ``"4-4"``, or any
`exoopt.cable.configurations.Configuration`). `CableDesignProblem`
fixes the family, the partition resolution, the workspace limits, an optional arm
load and which dimensions are free; it computes the partition, the workspace mask,
the poses' rotation matrices and the load moments once and then scores ``(k, n_free)``
arrays of designs: WMI (eq. 7), GSCI (eq. 8) and, with a load, the wrench-feasible
share ``wfi`` and (with a minimum stiffness) the stiffness-feasible share ``sfi``. The
numbers equal [`evaluate_workspace()`][exoopt.cable.workspace.evaluate_workspace] design by design
(tested); only the partition's elements inside the shoulder workspace are evaluated,
since WMI and GSCI count no others.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from exoopt.cable.configurations import Configuration, configuration
from exoopt.cable.interference import Interference, margins_batch
from exoopt.cable.kernels.closure import fc_sci_batch
from exoopt.cable.layout import DESIGN_BOUNDS_MM, RING_DIMENSIONS, CableLayout, build_layout, layout_n_n, n_n_count
from exoopt.cable.pose import tilt_torsion_matrix
from exoopt.cable.statics import arm_moment, structure_matrix
from exoopt.cable.stiffness import stiffness_feasible
from exoopt.cable.tensions import count_unresolved, minimal_tensions
from exoopt.cable.workspace import (
    WorkspaceLimits,
    global_stiffness_conditioning_index,
    partition,
    workspace_matching_index,
)

Array = NDArray[np.float64]
DIMENSIONS = RING_DIMENSIONS
LayoutFamily = str | Configuration | Callable[[float, float, float, float], CableLayout]


@dataclass(frozen=True)
class ArmLoad:
    """The arm's weight and the admissible cable tensions.

    ``mass_kg`` at ``com_mm`` along the humerus axis (gravity along -y of the base
    frame, [`arm_moment()`][exoopt.cable.statics.arm_moment]); tensions within
    ``[t_min, t_max]`` N. With ``min_stiffness`` (N m/rad) the stiffness-feasible share
    ``sfi`` is scored too, with cables of axial stiffness ``k_prime`` (N).
    """

    mass_kg: float
    com_mm: float
    t_min: float = 0.0
    t_max: float = np.inf
    min_stiffness: float | None = None
    k_prime: float = 1e4


@dataclass
class DesignScores:
    """Scores of ``k`` designs: ``wmi``, ``gsci``, (with a load) ``wfi``, (with a load and
    a minimum stiffness) ``sfi`` and (with interference) ``interference_free``, the
    volume-weighted share of interference-free poses, each ``(k,)``."""

    designs_mm: Array
    wmi: Array
    gsci: Array
    wfi: Array | None = None
    sfi: Array | None = None
    interference_free: Array | None = None
    #: Per design ``(k,)``: poses whose minimal tensions no solve settled (counted as not
    #: wrench-feasible in ``wfi``, but not known to be infeasible); None without a load.
    n_unresolved: NDArray[np.intp] | None = None

    def keys(self) -> Array:
        """``(k, 2)`` keys to minimise lexicographically: ``(-wmi, -gsci)``."""
        return np.stack([-self.wmi, -self.gsci], axis=1)


def layout_builder(family: LayoutFamily) -> Callable[[float, float, float, float], CableLayout]:
    """A function ``(r1, r2, d1, d2) -> CableLayout`` (mm) for a family name or configuration.

    Names: ``"3-3"``, any ``"N-N"`` (one cable per point pair, twist ``180/N``), or the
    name of a 4-6 cable configuration of `exoopt.cable.configurations` (``"2-4"`` ...).
    """
    if isinstance(family, Configuration):
        return family.build
    if callable(family):
        return family
    name = str(family)
    if name in ("3-3", "4-4", "5-5", "6-6"):
        return lambda r1, r2, d1, d2: build_layout(name, r1, r2, d1, d2)
    if name == "2-2":  # the study's 2-2 (every pair joined: four cables), not a two-cable N-N
        return configuration(name).build
    k = n_n_count(name)
    if k is not None:
        return lambda r1, r2, d1, d2: layout_n_n(k, r1, r2, d1, d2)
    return configuration(name).build


class CableDesignProblem:
    """Score designs of one layout family over one workspace partition.

    Parameters
    ----------
    family : str, Configuration or callable
        See `layout_builder()`.
    n : int
        Partition resolution (``4 n^3`` elements; Mustafa et al.'s n = 25).
    limits : WorkspaceLimits, optional
        The shoulder workspace (default: Mustafa et al.'s box).
    free : sequence of str
        Free dimensions, in the column order of the design arrays (default all four).
    fixed : mapping, optional
        Values (mm) of the dimensions that are not free.
    load : ArmLoad, optional
        With a load, ``wfi`` is computed too (minimal tensions per pose; much slower), and
        ``sfi`` when the load names a minimum stiffness (stiffness-optimal tensions per pose).
    bounds : mapping, optional
        ``name -> (lower, upper)`` mm, default `exoopt.cable.layout.DESIGN_BOUNDS_MM`.
    interference : Interference, optional
        Count only interference-free poses (every cable-arm and cable-cable margin
        ``>= 0``) in WMI, GSCI, wfi and sfi, and score ``interference_free``.
    """

    def __init__(
        self,
        family: LayoutFamily,
        n: int = 25,
        limits: WorkspaceLimits | None = None,
        free: Sequence[str] = DIMENSIONS,
        fixed: Mapping[str, float] | None = None,
        load: ArmLoad | None = None,
        bounds: Mapping[str, tuple[float, float]] | None = None,
        interference: Interference | None = None,
    ):
        self.build = layout_builder(family)
        self.family = family
        self.free = tuple(free)
        self.fixed = dict(fixed or {})
        bad = [d for d in (*self.free, *self.fixed) if d not in DIMENSIONS]
        if bad or len(set(self.free)) != len(self.free):
            raise ValueError(f"free dimensions {self.free} must be distinct names among {DIMENSIONS}")
        missing = [d for d in DIMENSIONS if d not in self.free and d not in self.fixed]
        if missing or any(d in self.fixed for d in self.free):
            raise ValueError(f"each of {DIMENSIONS} must be either free or fixed (missing {missing})")
        b = dict(DESIGN_BOUNDS_MM if bounds is None else bounds)
        self.lower = np.array([b[d][0] for d in self.free], float)
        self.upper = np.array([b[d][1] for d in self.free], float)
        limits = WorkspaceLimits() if limits is None else limits
        self.n, self.limits, self.load, self.interference = n, limits, load, interference
        part = partition(n)
        ws = limits.contains(part)
        self.n_poses = int(np.count_nonzero(ws))
        self.phi = np.ascontiguousarray(part.phi[ws])
        self.theta = np.ascontiguousarray(part.theta[ws])
        self.sigma = np.ascontiguousarray(part.sigma[ws])
        self.weight = part.weight[ws]
        self._all = np.ones(self.n_poses, bool)
        self.n_evaluations = 0
        if load is not None:
            self.R = tilt_torsion_matrix(self.phi, self.theta, self.sigma)
            self.w = np.asarray(arm_moment(self.R, load.mass_kg, load.com_mm), float)

    def full(self, x: ArrayLike) -> Array:
        """``(k, 4)`` designs ``(r1, r2, d1, d2)`` mm from ``(k, n_free)`` free values."""
        x = np.atleast_2d(np.asarray(x, float))
        if x.shape[1] != len(self.free):
            raise ValueError(f"designs have {x.shape[1]} columns, expected {len(self.free)} ({self.free})")
        out = np.empty((x.shape[0], 4))
        for c, d in enumerate(DIMENSIONS):
            out[:, c] = x[:, self.free.index(d)] if d in self.free else self.fixed[d]
        return out

    def layout(self, x: ArrayLike) -> CableLayout:
        """Layout of one design (free values, mm)."""
        r1, r2, d1, d2 = self.full(x)[0]
        return self.build(r1, r2, d1, d2)

    def evaluate(self, x: ArrayLike) -> DesignScores:
        """WMI, GSCI (and wfi with a load) of ``(k, n_free)`` designs (mm)."""
        full = self.full(x)
        k = full.shape[0]
        wmi, gsci = np.empty(k), np.empty(k)
        wfi = np.empty(k) if self.load is not None else None
        unres = np.zeros(k, np.intp) if self.load is not None else None
        sfi = np.empty(k) if self.load is not None and self.load.min_stiffness is not None else None
        share = np.empty(k) if self.interference is not None else None
        for i, (r1, r2, d1, d2) in enumerate(full):
            lay = self.build(r1, r2, d1, d2)
            P, B = lay.cable_platform_points(), lay.cable_base_points()
            # with interference only the interference-free poses are scored (the others count for nothing)
            sel: NDArray[np.intp] | slice = slice(None)
            if share is not None and self.interference is not None:
                arm, cab = margins_batch(self.phi, self.theta, self.sigma, lay, self.interference)
                free = (arm >= 0.0) & (cab >= 0.0)
                share[i] = workspace_matching_index(free, self._all, self.weight)
                sel = np.flatnonzero(free)
            ph, th, sg, wt = self.phi[sel], self.theta[sel], self.sigma[sel], self.weight[sel]
            fc, sci = fc_sci_batch(ph, th, sg, P, B)
            den = float(np.sum(self.weight)) or float("nan")
            wmi[i] = float(np.sum(wt[fc])) / den
            gsci[i] = global_stiffness_conditioning_index(sci, fc, wt)
            if wfi is not None and self.load is not None:
                R, w = self.R[sel], self.w[sel]
                A, _ = structure_matrix(R, lay)
                mt = minimal_tensions(A, w, float(self.load.t_min), float(self.load.t_max), 1)
                if unres is not None:
                    unres[i] = count_unresolved(mt.status)
                wfi[i] = float(np.sum(wt[mt.feasible])) / den
                if sfi is not None and self.load.min_stiffness is not None:
                    lo, hi = float(self.load.t_min), float(self.load.t_max)
                    stiff, _ = stiffness_feasible(R, lay, w, lo, hi, self.load.k_prime, self.load.min_stiffness)
                    sfi[i] = float(np.sum(wt[stiff])) / den
        self.n_evaluations += k
        return DesignScores(full, wmi, gsci, wfi, sfi, share, unres)

    def __call__(self, x: ArrayLike) -> Array:
        """Keys ``(k, 2)`` = ``(-wmi, -gsci)`` for `exoopt.optimize.search.complex.complex_search()`."""
        return self.evaluate(x).keys()


def evaluate_designs(
    family: LayoutFamily,
    designs_mm: ArrayLike,
    n: int = 25,
    limits: WorkspaceLimits | None = None,
    load: ArmLoad | None = None,
    interference: Interference | None = None,
) -> DesignScores:
    """Scores of ``(k, 4)`` designs ``(r1, r2, d1, d2)`` mm of one family (one partition)."""
    return CableDesignProblem(family, n, limits, load=load, interference=interference).evaluate(designs_mm)

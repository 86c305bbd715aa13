"""Shoulder workspace of Mustafa et al.: equi-volumetric cylinder partition, WMI and GSCI.

The cylinder has radius pi (tilt theta as polar radius), polar angle phi and
height pi (torsion sigma, from -pi/2 to pi/2). Eq. (5): ``4 n^3`` elements with
feature points ``h_i = (2i-1) pi/2n``, ``r_ij = (2j-1) pi/2n``,
``gamma_ijk = (2k-1) pi / (4(2j-1))``, ``k = 1..4(2j-1)``; every element has the
Cartesian volume ``pi^4 / 4n^3`` and the SO(3) volume weight ``sin theta / theta``
(eq. 6).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from exoopt.cable.interference import Interference, margins_batch
from exoopt.cable.kernels.closure import fc_sci_batch
from exoopt.cable.layout import CableLayout
from exoopt.cable.pose import tilt_torsion_matrix
from exoopt.cable.statics import arm_moment, geometric_stiffness, stiffness_matrix, structure_matrix
from exoopt.cable.stiffness import lambda_min_sci, stiffness_feasible
from exoopt.cable.tensions import count_unresolved, minimal_tensions

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Partition:
    """Feature points of the equi-volumetric partition (radians), each ``(4 n^3,)``."""

    n: int
    phi: Array
    theta: Array
    sigma: Array

    @property
    def weight(self) -> Array:
        """Volume weight ``sin theta / theta`` of eq. (6)."""
        return np.sin(self.theta) / self.theta

    @property
    def element_volume(self) -> float:
        """Cartesian volume of one element, ``pi^4 / 4 n^3``."""
        return np.pi**4 / (4 * self.n**3)


def partition(n: int = 25) -> Partition:
    """Eq. (5) feature points for resolution ``n`` (``4 n^3`` poses)."""
    if n < 1:
        raise ValueError(f"partition resolution n={n} must be at least 1")
    phis, thetas = [], []
    for j in range(1, n + 1):
        k = np.arange(1, 4 * (2 * j - 1) + 1)
        phis.append((2 * k - 1) * np.pi / (4 * (2 * j - 1)))
        thetas.append(np.full(k.size, (2 * j - 1) * np.pi / (2 * n)))
    phi_disc = np.concatenate(phis)
    phi_disc = np.where(phi_disc > np.pi, phi_disc - 2 * np.pi, phi_disc)
    theta_disc = np.concatenate(thetas)
    h = (2 * np.arange(1, n + 1) - 1) * np.pi / (2 * n)
    sigma = np.repeat(h - np.pi / 2, phi_disc.size)
    return Partition(n, np.tile(phi_disc, n), np.tile(theta_disc, n), sigma)


@dataclass(frozen=True)
class WorkspaceLimits:
    """The shoulder joint's workspace in tilt-and-torsion angles (degrees at the surface).

    Mustafa et al.'s box: phi in [-180, 180], theta in [0, 140], sigma in [-90, 90]. An
    irregular boundary is given by ``theta_max_profile``: ``(phi_deg, theta_max_deg)``
    knots, interpolated periodically in phi.
    """

    theta_max_deg: float = 140.0
    sigma_deg: tuple[float, float] = (-90.0, 90.0)
    theta_max_profile: tuple[tuple[float, ...], tuple[float, ...]] | None = None

    def theta_max(self, phi: Array) -> Array:
        """Largest tilt (rad) at tilt azimuth ``phi`` (rad)."""
        if self.theta_max_profile is None:
            return np.full(np.shape(phi), np.radians(self.theta_max_deg))
        x, y = (np.asarray(v, float) for v in self.theta_max_profile)
        return np.radians(np.interp(np.degrees(phi), x, y, period=360.0))

    def contains(self, part: Partition) -> NDArray[np.bool_]:
        lo, hi = np.radians(self.sigma_deg)
        return (part.theta <= self.theta_max(part.phi)) & (part.sigma >= lo) & (part.sigma <= hi)


@dataclass
class WorkspaceResult:
    """Per-pose force closure and SCI over the partition and the global indices."""

    partition: Partition
    in_workspace: NDArray[np.bool_]
    force_closure: NDArray[np.bool_]
    sci: Array
    wmi: float
    gsci: float
    wrench_feasible: NDArray[np.bool_] | None = None
    wfi: float | None = None
    n_sci_eq3_fallback: int = 0
    #: Poses whose minimal tensions no solve settled (clarabel beyond the enumerated cable
    #: counts, after its retries): counted as not wrench-feasible (WFI) or as eq. (3)
    #: fallbacks (tension SCI), but not known to be infeasible.
    n_unresolved: int = 0
    stiffness_feasible: NDArray[np.bool_] | None = None
    sfi: float | None = None
    min_stiffness: float | None = None
    interference: Interference | None = None
    arm_margin: Array | None = None
    cable_margin: Array | None = None
    interference_free: NDArray[np.bool_] | None = None
    interference_free_share: float | None = None


def workspace_matching_index(achieved: NDArray[np.bool_], in_ws: NDArray[np.bool_], weight: Array) -> float:
    """Eq. (7): volume-weighted share of the shoulder workspace that the mechanism achieves."""
    den = np.sum(weight[in_ws])
    return float(np.sum(weight[in_ws & achieved]) / den) if den > 0 else float("nan")


def global_stiffness_conditioning_index(sci: Array, achieved: NDArray[np.bool_], weight: Array) -> float:
    """Eq. (8): volume-weighted mean SCI over the achieved poses."""
    den = np.sum(weight[achieved])
    return float(np.sum(sci[achieved] * weight[achieved]) / den) if den > 0 else 0.0


def evaluate_workspace(
    layout: CableLayout,
    n: int = 25,
    limits: WorkspaceLimits = WorkspaceLimits(),
    load: Callable[[Array], Array] | None = None,
    t_min: float = 0.0,
    t_max: float = np.inf,
    tension_stiffness: bool = False,
    k_prime: float = 1e4,
    min_stiffness: float | None = None,
    interference: Interference | None = None,
) -> WorkspaceResult:
    """Force closure, SCI, WMI and GSCI over the partition of resolution ``n``.

    With ``load`` (a function of rotation matrices ``(k, 3, 3)`` returning moments
    ``(k, 3)`` in N m) the wrench-feasible workspace is also computed: poses inside
    the shoulder workspace where tensions within ``[t_min, t_max]`` balance the load;
    ``wfi`` is its volume-weighted share (the WMI of wrench feasibility).

    With ``tension_stiffness`` the SCI of the force-closed poses includes the
    tension-induced term that eq. (3) drops (`exoopt.cable.statics.geometric_stiffness()`):
    ``K = k' A diag(1/L) A^T + K_g(T)`` with the minimal tensions ``T`` (sum) that hold
    ``load`` (zero when not given) within ``[t_min, t_max]``, and ``k'`` the cables' axial
    stiffness (N); the SCI is that of K's symmetric part. Poses without such tensions keep
    the eq. (3) value (counted in ``n_sci_eq3_fallback``).

    With ``min_stiffness`` (N m/rad; needs ``load``) the stiffness-feasible workspace is also
    computed: poses inside the shoulder workspace where some tensions within
    ``[t_min, t_max]`` hold the load with ``lambda_min(sym K(T)) >= min_stiffness``
    (`exoopt.cable.stiffness.stiffness_feasible()`, ``k'`` = ``k_prime``); ``sfi`` is its
    volume-weighted share.

    With ``interference`` (an [`Interference`][exoopt.cable.interference.Interference]
    geometry) the cable-arm and cable-cable margins of every pose are computed
    (``arm_margin``, ``cable_margin``: the smallest of each per pose, mm) and WMI, GSCI, WFI
    and SFI count only interference-free poses (every margin ``>= 0``);
    ``interference_free_share`` is the volume-weighted share of the workspace that is
    interference-free.
    """
    part = partition(n)
    ws = limits.contains(part)
    P, B = layout.cable_platform_points(), layout.cable_base_points()
    fc, sci = fc_sci_batch(part.phi, part.theta, part.sigma, P, B)
    w = part.weight
    free = np.ones(part.phi.size, bool)
    arm_m = cab_m = None
    if interference is not None:
        arm_m, cab_m = margins_batch(part.phi, part.theta, part.sigma, layout, interference)
        free = (arm_m >= 0.0) & (cab_m >= 0.0)
    ach = fc & ws & free
    res = WorkspaceResult(
        part, ws, fc, sci, workspace_matching_index(fc & free, ws, w), global_stiffness_conditioning_index(sci, ach, w)
    )
    if interference is not None:
        res.interference = interference
        res.arm_margin, res.cable_margin, res.interference_free = arm_m, cab_m, free
        res.interference_free_share = workspace_matching_index(free, ws, w)
    if min_stiffness is not None and load is None:
        raise ValueError("the stiffness-feasible workspace (min_stiffness) needs a load")
    if load is not None:
        idx = np.flatnonzero(ws)
        R = tilt_torsion_matrix(part.phi[idx], part.theta[idx], part.sigma[idx])
        A, _ = structure_matrix(R, layout)
        wl = np.asarray(load(R), float)
        mt = minimal_tensions(A, wl, float(t_min), float(t_max), 1)
        res.n_unresolved += count_unresolved(mt.status)
        wf = np.zeros(part.phi.size, bool)
        wf[idx] = mt.feasible
        wf &= free
        res.wrench_feasible = wf
        res.wfi = workspace_matching_index(wf, ws, w)
        if min_stiffness is not None:
            stiff, _ = stiffness_feasible(R, layout, wl, float(t_min), float(t_max), k_prime, min_stiffness)
            sf = np.zeros(part.phi.size, bool)
            sf[idx] = stiff
            sf &= free
            res.stiffness_feasible = sf
            res.sfi = workspace_matching_index(sf, ws, w)
            res.min_stiffness = float(min_stiffness)
    if tension_stiffness:
        idx = np.flatnonzero(ach)
        R = tilt_torsion_matrix(part.phi[idx], part.theta[idx], part.sigma[idx])
        full, ok, n_unres = tension_sci(R, layout, load, t_min, t_max, k_prime, with_unresolved=True)
        res.n_unresolved += n_unres
        sci2 = res.sci.copy()
        sci2[idx[ok]] = full[ok]
        res.sci = sci2
        res.gsci = global_stiffness_conditioning_index(sci2, ach, w)
        res.n_sci_eq3_fallback = int(np.count_nonzero(~ok))
    return res


def tension_sci(
    R: Array,
    layout: CableLayout,
    load: Callable[[Array], Array] | None,
    t_min: float,
    t_max: float,
    k_prime: float,
    with_unresolved: bool = False,
) -> Any:
    """SCI of the full stiffness ``K = k' A diag(1/L) A^T + K_g(T)`` at orientations ``R``.

    ``T`` are the minimal tensions (sum) holding ``load`` (zero when None) within
    ``[t_min, t_max]``; ``ok`` is False where none exist (SCI then NaN). The SCI is that of
    K's symmetric part. Returns ``(sci, ok)``, each ``(k,)``; with ``with_unresolved``
    also the number of poses whose tensions no solve settled (``ok`` False there, but not
    known to be infeasible).
    """
    if not (np.isfinite(k_prime) and k_prime > 0.0 and t_max > 0.0):
        raise ValueError(f"tension stiffness needs k_prime > 0 (got {k_prime}) and t_max > 0 (got {t_max})")
    A, L = structure_matrix(R, layout)
    wl = np.asarray(load(R), float) if load is not None else np.zeros((len(R), 3))
    mt = minimal_tensions(A, wl, float(t_min), float(min(t_max, 1e12)), 1)
    ok, T = mt.feasible, mt.tensions
    K = stiffness_matrix(A, L, k_prime)
    K[ok] += geometric_stiffness(R[ok], layout, T[ok])
    _, sci = lambda_min_sci(K)
    if with_unresolved:
        return np.where(ok, sci, np.nan), ok, count_unresolved(mt.status)
    return np.where(ok, sci, np.nan), ok


def arm_load(mass_kg: float, com_mm: float) -> Callable[[Array], Array]:
    """Load function for [`evaluate_workspace()`][exoopt.cable.workspace.evaluate_workspace]: the arm's weight
    (see [`arm_moment()`][exoopt.cable.statics.arm_moment])."""
    return lambda R: arm_moment(R, mass_kg, com_mm)


def human_theta_max_profile(
    bin_deg: float = 10.0, n: int = 200_000, seed: int = 0
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """An irregular workspace boundary taken from Carmichael & Liu's healthy shoulder model.

    Uniform rotations are filtered by eq. (1) and the humerus-torso check; their
    elbow directions are expressed in Mustafa et al.'s base frame (`exoopt.frames`)
    and, per ``bin_deg`` bin of tilt azimuth phi, the largest tilt theta reached is
    the boundary ``theta_max(phi)``. Returns ``(phi_deg knots, theta_max_deg)`` for
    [`WorkspaceLimits`][exoopt.cable.workspace.WorkspaceLimits].
    """
    from exoopt.frames import seed000_to_seed001
    from exoopt.human.rom import human_feasibility
    from exoopt.rotations import matrix_from_quaternion
    from exoopt.sampling.so3 import random_rotations

    R = matrix_from_quaternion(random_rotations(n, seed))
    R = R[human_feasibility(R).feasible]
    e = seed000_to_seed001(-R[:, :, 2])
    theta = np.degrees(np.arccos(np.clip(e[:, 2], -1.0, 1.0)))
    phi = np.degrees(np.arctan2(e[:, 1], e[:, 0]))
    edges = np.arange(-180.0, 180.0 + 1e-9, bin_deg)
    centres, tmax = [], []
    for lo, hi in itertools.pairwise(edges):
        sel = (phi >= lo) & (phi < hi)
        if np.any(sel):
            centres.append(0.5 * (lo + hi))
            tmax.append(float(np.max(theta[sel])))
    return tuple(centres), tuple(tmax)

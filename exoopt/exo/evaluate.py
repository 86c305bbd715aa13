"""Exoskeleton range of motion (Carmichael & Liu eqs. (9)-(11)) for one design or many.

[`RomModel`][exoopt.exo.RomModel] holds everything an evaluation depends on (samples, IK mode,
``eps``, clearance, collision model, constraint set), validated once. Counts are
exclusive, in this order, among the human-feasible samples of the task:
unreachable (reach group fails, eq. 5), then colliding (collision group, eq. 6),
then singular (singularity group, eq. 8), then other (a user group fails).
``ROM = 100 % * n_reached / n_human`` (eq. 10).

Sample codes: 0 reached, 1 unreachable, 2 colliding, 3 singular, 4 other
(fails only user-group constraints); [`per_sample()`][exoopt.exo.RomModel.per_sample] gives -1 to samples
that are not human-feasible or lie outside the task.

The counting kernel (`exoopt.exo.kernels`) evaluates the built-in
groups a set holds in full; every other constraint is evaluated by its numpy
definition, per design and vectorised over samples, and combined with the
kernel's codes, so every path counts the same constraint set the same way.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from exoopt.constraints.core import Constraint, ConstraintSet
from exoopt.exo.collision import CollisionModel
from exoopt.exo.design import Design
from exoopt.exo.kernels import (
    COLLIDING,
    OTHER,
    REACHED,
    SINGULAR,
    UNREACHABLE,
    classify_design,
    classify_designs,
    count_design,
    count_designs,
    design_vectors,
)
from exoopt.exo.margins import (
    KERNEL_GROUPS,
    default_constraints,
    exo_geometry,
    sigma_min_from_gram,
)
from exoopt.exo.margins import margins_function as _margins_function
from exoopt.exo.rom_result import PerSample, RomResult
from exoopt.exo.samples import SampleSet
from exoopt.ops import NUMPY

__all__ = [
    "PerSample",
    "RomModel",
    "RomResult",
    "SampleSet",
    "as_design",
]

Array = NDArray[np.float64]


#: Exclusive failure code of each built-in group; any other group counts as OTHER.
_GROUP_CODE = {"reach": UNREACHABLE, "collision": COLLIDING, "singularity": SINGULAR}
_PASS = np.int8(127)  # a code above every failure code, for taking the first failure


@dataclass(frozen=True)
class _Plan:
    """How a constraint set is evaluated: kernel groups plus numpy-defined extras."""

    constraints: ConstraintSet
    reach: bool
    singularity: bool
    kernel_collision: CollisionModel
    extra: tuple[tuple[Constraint, int], ...]


@functools.lru_cache(maxsize=64)
def _plan(constraints: ConstraintSet | None, collision: CollisionModel) -> _Plan:
    cs = constraints if constraints is not None else default_constraints(collision.enabled)
    if not collision.enabled:  # the switch removes the built-in collision checks from any set
        builtin = set(KERNEL_GROUPS["collision"])
        cs = ConstraintSet([c for c in cs if c not in builtin])
    present = set(cs)
    on = {g: all(c in present for c in items) for g, items in KERNEL_GROUPS.items()}
    if not on["reach"]:  # the kernel's collision and singularity forms hold only where reachable
        on["collision"] = on["singularity"] = False
    known = {c for g, items in KERNEL_GROUPS.items() if on[g] for c in items}
    extra = tuple((c, _GROUP_CODE.get(c.group, OTHER)) for c in cs if c not in known)
    kernel_collision = collision if on["collision"] else dataclasses.replace(collision, enabled=False)
    return _Plan(cs, on["reach"], on["singularity"], kernel_collision, extra)


def _check(mode: int, eps: float) -> None:
    if mode not in (1, 2):
        raise ValueError(f"mode {mode} must be 1 or 2")
    _check_eps(eps)


def _check_eps(eps: float) -> None:
    if not (np.isfinite(eps) and 0.0 <= eps <= 1.0):
        raise ValueError(f"eps {eps} must be a finite number in [0, 1] (sigma_min of unit columns is <= 1)")


def as_design(design: Any, what: str = "design") -> Design:
    """``design`` itself when it is a [`Design`][exoopt.exo.Design]; else a clear `TypeError`.

    A bare sequence of five numbers is refused because it cannot say whether it holds
    degrees or radians: build ``Design.from_degrees([...])`` or ``Design(*radians)``; a
    sequence of designs belongs to [`RomModel.evaluate_many()`][exoopt.exo.RomModel.evaluate_many].
    """
    if isinstance(design, Design):
        return design
    if isinstance(design, list | tuple | np.ndarray):
        items = list(design)
        if items and all(isinstance(d, Design) for d in items):
            raise TypeError(f"{what} is a sequence of {len(items)} designs: use evaluate_many for several designs")
        raise TypeError(
            f"{what} {design!r} is a {type(design).__name__}, not a Design: build one with "
            "Design.from_degrees([a0x, a0y, a1, a2, a3]) (degrees) or Design(*radians)"
        )
    raise TypeError(f"{what} must be a Design, got {type(design).__name__}")


def _design_array(designs_rad: ArrayLike) -> Array:
    D = np.atleast_2d(np.asarray(designs_rad, float))
    if D.ndim != 2 or D.shape[1] != 5:
        raise ValueError(f"designs have shape {np.shape(designs_rad)}, expected (m, 5) radians")
    return D


@dataclass(frozen=True, eq=False)
class RomModel:
    """Everything the ROM of a design depends on, validated once.

    Attributes
    ----------
    samples : SampleSet
        Must hold at least one human-feasible sample in its task.
    mode : {1, 2}
        IK mode (sign of ``theta2``).
    eps : float
        Singularity threshold on ``sigma_min(J)``, finite, in ``[0, 1]``.
    clearance_deg : float
        Degrees every collision margin must keep beyond the arm and torso radii; finite,
        >= 0, and each radius plus it below 90 deg.
    collision : CollisionModel
        ``enabled=False`` removes the built-in collision constraints from any set.
    constraints : ConstraintSet or None
        The constraint set; None means ``default_constraints(collision.enabled)``.

    Raises
    ------
    ValueError
        With a one-line message naming the offending value.
    """

    samples: SampleSet
    mode: int = 2
    eps: float = 0.0
    clearance_deg: float = 0.0
    collision: CollisionModel = CollisionModel()
    constraints: ConstraintSet | None = None
    _plan: _Plan = field(init=False, repr=False)

    def __post_init__(self) -> None:
        _check(self.mode, self.eps)
        object.__setattr__(self, "mode", int(self.mode))
        object.__setattr__(self, "eps", float(self.eps))
        if not isinstance(self.collision, CollisionModel):
            raise ValueError(f"collision {self.collision!r} is not a CollisionModel")
        self.collision.check_clearance(self.clearance_deg)
        object.__setattr__(self, "clearance_deg", float(self.clearance_deg))
        if self.constraints is not None and not isinstance(self.constraints, ConstraintSet):
            raise ValueError(f"constraints {self.constraints!r} is not a ConstraintSet")
        if not isinstance(self.samples, SampleSet):
            raise ValueError(f"samples {self.samples!r} is not a SampleSet (build one with SampleSet.default())")
        if self.samples.n_human == 0:
            raise ValueError(f"no human-feasible samples in task {self.samples.task_name}")
        object.__setattr__(self, "_plan", _plan(self.constraints, self.collision))

    # --- properties -----------------------------------------------------------------

    @property
    def threaded(self) -> bool:
        """Whether counting runs wholly in the threaded kernel (on every core already).

        False when a constraint of the set has no kernel form (its numpy definition runs in
        one thread).
        """
        return not self._plan.extra

    @property
    def n_human(self) -> int:
        """Human-feasible samples inside the task (the denominator of eq. 10)."""
        return self.samples.n_human

    @property
    def clearance(self) -> float:
        """The clearance in radians."""
        return math.radians(self.clearance_deg)

    @property
    def constraint_set(self) -> ConstraintSet:
        """The constraint set evaluated (defaults resolved, collision removed when disabled)."""
        return self._plan.constraints

    def replace(self, **changes: Any) -> RomModel:
        """A copy with some fields changed, validated again."""
        return dataclasses.replace(self, **changes)

    # --- internals --------------------------------------------------------------------

    def _eps(self, eps: float | ArrayLike | None, m: int) -> float | Array:
        if eps is None:
            return self.eps
        e = np.asarray(eps, float)
        if e.ndim == 0:
            _check_eps(float(e))
            return float(e)
        if e.shape != (m,):
            raise ValueError(f"eps has shape {e.shape}, expected a number or ({m},) for {m} designs")
        bad = ~(np.isfinite(e) & (e >= 0.0) & (e <= 1.0))
        if bad.any():
            _check_eps(float(e[bad][0]))
        return e

    def _vectors(self, D: Array, eps: float | Array) -> Array:
        p = self._plan
        return design_vectors(
            D, self.mode, eps, p.kernel_collision, self.clearance, reach=p.reach, singularity=p.singularity
        )

    def _geometry_active(self, design_rad: Array, eps: float) -> Any:
        cols = self.samples.cols
        return exo_geometry(design_rad, cols[:3], cols[3:], self.mode, eps, self.collision, NUMPY, self.clearance)

    def _codes(self, design_rad: Array, v: Array, eps: float) -> NDArray[np.int8]:
        """Exclusive codes (0-4) of the active samples: kernel codes combined with the extras."""
        code = classify_design(v, self.samples.cols)
        extra = self._plan.extra
        if not extra:
            return code
        geo = self._geometry_active(design_rad, eps)
        k = np.where(code == REACHED, _PASS, code)
        for c, cls in extra:
            fail = ~c.satisfied(np.asarray(c.evaluate(geo, NUMPY), float))
            k = np.where(fail, np.minimum(k, np.int8(cls)), k)
        return np.where(k == _PASS, np.int8(REACHED), k).astype(np.int8)

    def _result(self, design: Design, counts: NDArray[np.int64]) -> RomResult:
        s = self.samples
        reached = int(counts[REACHED])
        return RomResult(
            design_deg=design.as_dict_deg(),
            mode=self.mode,
            eps=self.eps,
            rom_percent=100.0 * reached / s.n_human,
            n_samples=s.n_samples,
            n_human=s.n_human,
            n_reached=reached,
            n_unreachable=int(counts[UNREACHABLE]),
            n_collision=int(counts[COLLIDING]),
            n_singular=int(counts[SINGULAR]),
            task=s.task_name,
            collision=self.collision.to_dict(),
            n_normalised=s.n_normalised,
            n_human_outside_limits=s.human.n_outside_limits,
            n_human_torso_collision=s.human.n_torso_collision,
            n_other=int(counts[OTHER]),
            clearance_deg=self.clearance_deg,
        )

    # --- evaluation ----------------------------------------------------------------------

    def counts(self, designs_rad: ArrayLike, eps: float | ArrayLike | None = None) -> NDArray[np.int64]:
        """Exclusive counts of designs over the active samples.

        Parameters
        ----------
        designs_rad : array_like, shape (m, 5) or (5,)
            ``a0x, a0y, a1, a2, a3`` in radians.
        eps : float or array_like of shape (m,), optional
            Singularity threshold, one for all designs or one per design; None means
            the model's ``eps``.

        Returns
        -------
        ndarray of int64, shape (m, 5)
            ``[reached, unreachable, colliding, singular, other]`` per design; each row
            sums to ``n_human``.
        """
        D = _design_array(designs_rad)
        m = D.shape[0]
        e = self._eps(eps, m)
        V = self._vectors(D, e)
        cols = self.samples.cols
        out = np.zeros((m, 5), np.int64)
        if not self._plan.extra:
            out[:, :4] = count_design(V[0], cols)[None] if m == 1 else count_designs(V, cols)
            return out
        E = np.broadcast_to(np.asarray(e, float), (m,))
        for j in range(m):
            out[j] = np.bincount(self._codes(D[j], V[j], float(E[j])), minlength=5)
        return out

    def codes(self, designs_rad: ArrayLike, eps: float | ArrayLike | None = None) -> NDArray[np.int8]:
        """Exclusive codes (0-4, see the module) of many designs on the active samples.

        Parameters
        ----------
        designs_rad : array_like, shape (m, 5) or (5,)
            ``a0x, a0y, a1, a2, a3`` in radians.
        eps : float or array_like of shape (m,), optional
            As in [`counts()`][exoopt.exo.RomModel.counts].

        Returns
        -------
        ndarray of int8, shape (m, n_human)
            One row per design, the active samples in input order; a row's `numpy.bincount`
            is that design's row of `counts()`.
        """
        D = _design_array(designs_rad)
        m = D.shape[0]
        e = self._eps(eps, m)
        V = self._vectors(D, e)
        if not self._plan.extra:
            cols = self.samples.cols
            return classify_design(V[0], cols)[None] if m == 1 else np.asarray(classify_designs(V, cols))
        E = np.broadcast_to(np.asarray(e, float), (m,))
        return np.stack([self._codes(D[j], V[j], float(E[j])) for j in range(m)])

    def rom_of_designs(self, designs_rad: ArrayLike, eps: float | ArrayLike | None = None) -> Array:
        """ROM (percent), shape ``(m,)``, of ``(m, 5)`` radian designs; the optimisers' fast path.

        ``eps`` as in [`counts()`][exoopt.exo.RomModel.counts].
        """
        return 100.0 * self.counts(designs_rad, eps)[:, REACHED] / self.samples.n_human

    def rom_percent(self, designs_deg: Design | list[Design] | ArrayLike) -> float | Array:
        """ROM (percent) of designs given at the surface: the way to evaluate a ROM.

        Parameters
        ----------
        designs_deg : Design, list of Design, or array-like, shape (5,) or (m, 5)
            A [`Design`][exoopt.exo.Design], several, or the angles ``a0x, a0y, a1, a2, a3``
            in degrees, one design per row.

        Returns
        -------
        float or ndarray, shape (m,)
            One number for one design (a `Design` or a ``(5,)`` row), else one per design.
        """
        if isinstance(designs_deg, Design):
            return float(self.rom_of_designs(designs_deg.as_array()[None, :])[0])
        if isinstance(designs_deg, list | tuple) and designs_deg and all(isinstance(d, Design) for d in designs_deg):
            return self.rom_of_designs(np.stack([d.as_array() for d in designs_deg]))
        D = np.asarray(designs_deg, float)
        if D.ndim not in (1, 2) or D.shape[-1] != 5:
            raise ValueError(f"designs_deg has shape {D.shape}; give (5,) or (m, 5) angles in degrees")
        out = self.rom_of_designs(np.radians(np.atleast_2d(D)))
        return float(out[0]) if D.ndim == 1 else out

    def evaluate(self, design: Design, per_constraint: bool = True) -> RomResult:
        """ROM and exclusive failure counts of one design; with ``per_constraint`` (default)
        also [`failures_by_constraint()`][exoopt.exo.RomModel.failures_by_constraint]."""
        design = as_design(design)
        res = self._result(design, self.counts(design.as_array())[0])
        if per_constraint:
            res.failures_by_constraint = self.failures_by_constraint(design)
        return res

    def evaluate_many(self, designs: list[Design]) -> list[RomResult]:
        """ROM of many designs in one (parallel, when the kernel covers the set) call."""
        if isinstance(designs, Design):
            raise TypeError("evaluate_many takes a sequence of designs; use evaluate for one Design")
        designs = [as_design(d, f"designs[{i}]") for i, d in enumerate(designs)]
        if not designs:
            return []
        C = self.counts(np.stack([d.as_array() for d in designs]))
        return [self._result(d, c) for d, c in zip(designs, C, strict=True)]

    def classify(self, design: Design) -> NDArray[np.int8]:
        """Exclusive codes (0-4, see the module) of the active samples, shape ``(n_human,)``,
        in input order of the active ones."""
        d = as_design(design).as_array()
        return self._codes(d, self._vectors(d[None, :], self.eps)[0], self.eps)

    def margins(self, design_rad: ArrayLike, eps: float | None = None) -> dict[str, Array]:
        """Every constraint's numeric margin on the active samples.

        Parameters
        ----------
        design_rad : array_like, shape (5,)
            Radians.
        eps : float, optional
            None means the model's ``eps``.

        Returns
        -------
        dict of name -> ndarray, shape (n_human,)
            Margins in each constraint's unit (rad or 1), clearance and ``eps`` already
            subtracted, from the numpy definitions; satisfied when ``>= 0`` (``> 0`` strict).
        """
        e = self.eps if eps is None else float(self._eps(eps, 1))
        geo = self._geometry_active(np.asarray(design_rad, float), e)
        n = self.samples.n_human
        return {k: np.broadcast_to(np.asarray(v, float), (n,)) for k, v in self._plan.constraints.margins(geo).items()}

    def margins_function(self, interval_form: int = 0, c_input: bool = False) -> ca.Function:
        """CasADi ``(design[5], col1[3], col3[3]) -> margins[m]`` of the constraint set, with
        ``eps`` and the clearance baked in; outputs follow ``constraint_set.names``.
        ``interval_form`` (1 or 2) writes the middle axis in the forms interval arithmetic
        prefers ([`exo_geometry`][exoopt.exo.exo_geometry]), the same function wherever the
        design reaches; ``c_input`` takes ``c = z0 . z2`` as a fourth input."""
        p = self._plan
        return _margins_function(
            self.mode, self.eps, self.collision, p.constraints, self.clearance, interval_form, c_input
        )

    def failures_by_constraint(self, design: Design) -> dict[str, int]:
        """Per named constraint, how many active samples violate it (not exclusive).

        A reach-group constraint is counted over all active samples; every other
        constraint only over the samples that pass the reach group, since beyond reach
        the geometry (and so the other margins) is undefined.
        """
        m = self.margins(as_design(design).as_array())
        cs = self._plan.constraints
        reach_ok = np.ones(self.samples.n_human, bool)
        for c in cs:
            if c.group == "reach":
                reach_ok &= c.satisfied(m[c.name])
        out = {}
        for c in cs:
            fail = ~c.satisfied(m[c.name])
            if c.group != "reach":
                fail &= reach_ok
            out[c.name] = int(np.count_nonzero(fail))
        return out

    def per_sample(self, design: Design) -> PerSample:
        """Every check on every input sample, from the numpy margin definitions.

        ``reached`` is ``human_feasible & in_task`` and every group satisfied; ``code``
        the exclusive outcome (see [`PerSample`][exoopt.exo.PerSample]).
        """
        design = as_design(design)
        s = self.samples
        cs = self._plan.constraints
        R = s.R
        geo = exo_geometry(
            design.as_array(), R[:, :, 0].T, R[:, :, 2].T, self.mode, self.eps, self.collision, NUMPY, self.clearance
        )
        ok = cs.group_satisfied(cs.margins(geo))
        n = s.n_samples
        true = np.ones(n, bool)
        reach = np.broadcast_to(ok.get("reach", true), (n,))
        free = np.broadcast_to(ok.get("collision", true), (n,))
        nons = np.broadcast_to(ok.get("singularity", true), (n,))
        other = true.copy()
        for k, v in ok.items():
            if k not in _GROUP_CODE:
                other &= v
        sig = sigma_min_from_gram(np.cos(design.a1), np.cos(design.a2), geo.c)
        act = s.active
        reached = act & reach & free & nons & other
        code = np.full(n, -1, np.int8)
        code[act & ~reach] = UNREACHABLE
        code[act & reach & ~free] = COLLIDING
        code[act & reach & free & ~nons] = SINGULAR
        code[act & reach & free & nons & ~other] = OTHER
        code[reached] = REACHED
        return PerSample(s.human.feasible, s.in_task, reach, free, nons, reached, np.asarray(sig), code, other)


# --- module-level wrappers (one RomModel per call) -------------------------------------
# One signature for all six: the design(s), the samples, then ``mode = 2``, ``eps = 0`` and the
# collision model (positional or keyword), then keyword-only ``constraints`` and
# ``clearance_deg``; each builds the `RomModel` of these and calls its method of the same name.

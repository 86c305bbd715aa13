"""Exoskeleton range of motion (seed 000 eqs. (9)-(11)) for one design or many.

Counts are exclusive, in this order, among the human-feasible samples of the
task: unreachable (eq. 5 fails), then colliding (eq. 6), then singular (eq. 8).
``ROM = 100 % * n_reached / n_human`` (eq. 10).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from exoopt.constraints.core import ConstraintSet
from exoopt.constraints.exo import default_constraints, exo_geometry, sigma_min_from_gram
from exoopt.constraints.kernels import (
    COLLIDING,
    REACHED,
    SINGULAR,
    UNREACHABLE,
    classify_design,
    count_design,
    count_designs,
    design_vector,
    design_vectors,
)
from exoopt.exo.collision import CollisionModel
from exoopt.exo.design import Design
from exoopt.human.rom import HumanFeasibility, HumerusTorsoModel, ShoulderLimits, human_feasibility
from exoopt.rotations import matrix_from_quaternion, normalize_quaternions
from exoopt.sampling.so3 import rotation_set
from exoopt.tasks import FULL, Region

Array = NDArray[np.float64]


@dataclass
class SampleSet:
    """Humerus orientations with their human feasibility and task membership.

    Attributes
    ----------
    quaternions : ndarray, shape (n, 4)
        Unit quaternions of ``R_H`` (torso frame), input order.
    R : ndarray, shape (n, 3, 3)
    human : HumanFeasibility
    in_task : ndarray of bool, shape (n,)
    n_normalised : int
        Input quaternions that were not unit length and were normalised.
    """

    quaternions: Array
    R: Array
    human: HumanFeasibility
    in_task: NDArray[np.bool_]
    task_name: str = "full"
    n_normalised: int = 0
    cols: Array = field(init=False, repr=False)
    active: NDArray[np.bool_] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.active = self.human.feasible & self.in_task
        sel = self.R[self.active]
        self.cols = np.ascontiguousarray(np.concatenate([sel[:, :, 0].T, sel[:, :, 2].T], axis=0))

    @property
    def n_samples(self) -> int:
        return int(self.quaternions.shape[0])

    @property
    def n_human(self) -> int:
        """Human-feasible samples inside the task (the denominator of eq. 10)."""
        return int(np.count_nonzero(self.active))

    @classmethod
    def from_quaternions(
        cls,
        q: Array,
        task: Region = FULL,
        limits: ShoulderLimits = ShoulderLimits(),
        torso: HumerusTorsoModel = HumerusTorsoModel(),
    ) -> SampleSet:
        """Samples from quaternions ``(n, 4)``; non-unit ones are normalised and counted."""
        unit, changed = normalize_quaternions(q)
        R = matrix_from_quaternion(unit)
        return cls(unit, R, human_feasibility(R, limits, torso), task.contains(R), task.name, int(changed.sum()))

    @classmethod
    def default(
        cls,
        task: Region = FULL,
        method: str = "repulsion",
        n: int = 30_000,
        seed: int = 0,
        limits: ShoulderLimits = ShoulderLimits(),
        torso: HumerusTorsoModel = HumerusTorsoModel(),
    ) -> SampleSet:
        """The built-in set (seed 000: 30,000 evenly spread rotations)."""
        return cls.from_quaternions(rotation_set(method, n, seed).quaternions, task, limits, torso)


@dataclass
class RomResult:
    """ROM of one design over a sample set."""

    design_deg: dict[str, float]
    mode: int
    eps: float
    rom_percent: float
    n_samples: int
    n_human: int
    n_reached: int
    n_unreachable: int
    n_collision: int
    n_singular: int
    task: str
    collision: dict[str, Any]
    n_normalised: int = 0
    n_human_outside_limits: int = 0
    n_human_torso_collision: int = 0
    failures_by_constraint: dict[str, int] | None = None

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["design"] = d.pop("design_deg")
        if d["failures_by_constraint"] is None:
            del d["failures_by_constraint"]
        return d


def _result(
    design: Design, mode: int, eps: float, counts: NDArray[np.int64], samples: SampleSet, collision: CollisionModel
) -> RomResult:
    n_h = samples.n_human
    reached = int(counts[REACHED])
    return RomResult(
        design_deg=design.as_dict_deg(),
        mode=mode,
        eps=eps,
        rom_percent=100.0 * reached / n_h if n_h else float("nan"),
        n_samples=samples.n_samples,
        n_human=n_h,
        n_reached=reached,
        n_unreachable=int(counts[UNREACHABLE]),
        n_collision=int(counts[COLLIDING]),
        n_singular=int(counts[SINGULAR]),
        task=samples.task_name,
        collision=collision.to_dict(),
        n_normalised=samples.n_normalised,
        n_human_outside_limits=samples.human.n_outside_limits,
        n_human_torso_collision=samples.human.n_torso_collision,
    )


def _check(mode: int, eps: float) -> None:
    if mode not in (1, 2):
        raise ValueError(f"mode {mode} must be 1 or 2")
    if not (np.isfinite(eps) and eps >= 0.0):
        raise ValueError(f"eps {eps} must be a finite number >= 0")


def evaluate(
    design: Design,
    samples: SampleSet,
    mode: int = 2,
    eps: float = 0.0,
    collision: CollisionModel = CollisionModel(),
    per_constraint: bool = False,
) -> RomResult:
    """ROM and exclusive failure counts of one design (fast kernel).

    With ``per_constraint`` the result also holds, for every named constraint,
    how many human-feasible task samples violate it (not exclusive).
    """
    _check(mode, eps)
    v = design_vector(design.as_array(), mode, eps, collision)
    res = _result(design, mode, eps, count_design(v, samples.cols), samples, collision)
    if per_constraint:
        res.failures_by_constraint = failures_by_constraint(design, samples, mode, eps, collision)
    return res


def evaluate_many(
    designs: list[Design],
    samples: SampleSet,
    mode: int = 2,
    eps: float = 0.0,
    collision: CollisionModel = CollisionModel(),
) -> list[RomResult]:
    """ROM of many designs in one parallel kernel call."""
    _check(mode, eps)
    if not designs:
        return []
    V = design_vectors(np.stack([d.as_array() for d in designs]), mode, eps, collision)
    counts = count_designs(V, samples.cols)
    return [_result(d, mode, eps, c, samples, collision) for d, c in zip(designs, counts, strict=True)]


def rom_of_designs(
    designs_rad: Array, samples: SampleSet, mode: int, eps: float, collision: CollisionModel = CollisionModel()
) -> Array:
    """ROM (percent) of designs given as an ``(m, 5)`` radian array; the optimisers' fast path."""
    _check(mode, eps)
    V = design_vectors(np.atleast_2d(designs_rad), mode, eps, collision)
    counts = count_designs(V, samples.cols)
    n_h = max(samples.n_human, 1)
    return 100.0 * counts[:, REACHED] / n_h


@dataclass
class PerSample:
    """Per-sample outcome in input order (all ``(n,)``)."""

    human_feasible: NDArray[np.bool_]
    in_task: NDArray[np.bool_]
    reachable: NDArray[np.bool_]
    collision_free: NDArray[np.bool_]
    nonsingular: NDArray[np.bool_]
    reached: NDArray[np.bool_]
    sigma_min: Array
    code: NDArray[np.int8]


def per_sample(
    design: Design,
    samples: SampleSet,
    mode: int = 2,
    eps: float = 0.0,
    collision: CollisionModel = CollisionModel(),
    constraints: ConstraintSet | None = None,
) -> PerSample:
    """Evaluate every check on every input sample from the margin definitions.

    ``reached`` is ``human_feasible & in_task & reachable & collision_free & nonsingular``;
    ``code`` is the exclusive outcome (0 reached, 1 unreachable, 2 colliding,
    3 singular, -1 not human-feasible or outside the task).
    """
    _check(mode, eps)
    cs = constraints if constraints is not None else default_constraints(collision.enabled)
    R = samples.R
    geo = exo_geometry(design.as_array(), R[:, :, 0].T, R[:, :, 2].T, mode, eps, collision)
    ok = cs.group_satisfied(cs.margins(geo))
    n = samples.n_samples
    true = np.ones(n, bool)
    reach = ok.get("reach", true)
    free = ok.get("collision", true)
    nons = ok.get("singularity", true)
    others = [v for k, v in ok.items() if k not in ("reach", "collision", "singularity")]
    sig = sigma_min_from_gram(np.cos(design.a1), np.cos(design.a2), geo.c)
    reached = samples.active & reach & free & nons
    for o in others:
        reached &= o
    code = np.full(n, -1, np.int8)
    act = samples.active
    code[act & ~reach] = UNREACHABLE
    code[act & reach & ~free] = COLLIDING
    code[act & reach & free & ~nons] = SINGULAR
    code[reached] = REACHED
    return PerSample(samples.human.feasible, samples.in_task, reach, free, nons, reached, np.asarray(sig), code)


def failures_by_constraint(
    design: Design,
    samples: SampleSet,
    mode: int,
    eps: float,
    collision: CollisionModel = CollisionModel(),
    constraints: ConstraintSet | None = None,
) -> dict[str, int]:
    """Per named constraint, how many active samples violate it (not exclusive)."""
    cs = constraints if constraints is not None else default_constraints(collision.enabled)
    R = samples.R[samples.active]
    geo = exo_geometry(design.as_array(), R[:, :, 0].T, R[:, :, 2].T, mode, eps, collision)
    m = cs.margins(geo)
    return {c.name: int(np.count_nonzero(~c.satisfied(np.asarray(m[c.name])))) for c in cs}


def classify(
    design: Design, samples: SampleSet, mode: int, eps: float, collision: CollisionModel = CollisionModel()
) -> NDArray[np.int8]:
    """Kernel codes (0-3) of the active samples, in input order of the active ones."""
    _check(mode, eps)
    return classify_design(design_vector(design.as_array(), mode, eps, collision), samples.cols)

"""IPOPT refinement stages of exoskeleton problems.

Adapters between an [`ExoProblem`][exoopt.optimize.ExoProblem] (free variables in degrees)
and `exoopt.optimize.exo.refine` (five design angles in radians, the model's symbolic
margins from [`margins_function`][exoopt.exo.RomModel.margins_function]), and the two refinement
stages of the pipeline: ``refine-rom`` (`RomRefineStage`) and ``refine-hard``
(`HardRefineStage`).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from exoopt.exo.design import PARAMETER_NAMES
from exoopt.optimize.core.checkpoint import done_of, state_check
from exoopt.optimize.core.codec import is_type
from exoopt.optimize.core.pipeline import Context, State
from exoopt.optimize.core.problem import Problem
from exoopt.optimize.core.resumable import run_resumable
from exoopt.optimize.core.settings import Settings
from exoopt.optimize.core.stage_result import StageResult, ranks_ahead
from exoopt.optimize.exo.problem import ExoProblem
from exoopt.optimize.search.ipopt import certifies
from exoopt.optimize.search.sampling import sobol_points

Array = NDArray[np.float64]


def _indices(problem: ExoProblem) -> list[int]:
    return [PARAMETER_NAMES.index(n) for n in problem.free]


def bounds_rad(problem: ExoProblem) -> tuple[Array, Array]:
    """Five-angle bounds (rad) with the held variables fixed at their reference values."""
    ref = np.radians([problem.reference[n] for n in PARAMETER_NAMES])
    lo, hi = ref.copy(), ref.copy()
    for j, i in enumerate(_indices(problem)):
        lo[i], hi[i] = np.radians(problem.lower[j]), np.radians(problem.upper[j])
    return lo, hi


def to_rad(problem: ExoProblem, X: Array) -> Array:
    """Free variables (deg) -> five design angles (rad), ``(k, 5)``."""
    return problem.designs_rad(np.atleast_2d(X))[0]


def to_free(problem: ExoProblem, D: Array) -> Array:
    """Five design angles (rad) -> free variables (deg), ``(n_free,)``."""
    x = np.degrees(np.asarray(D, float))[_indices(problem)]
    return np.clip(x, problem.lower, problem.upper)


def _scales(problem: ExoProblem) -> Array:
    return np.array([c.scale for c in problem.model.constraints], float)


def _gate(problem: ExoProblem) -> int | None:
    names = problem.model.constraints.names
    return names.index("reach") if "reach" in names else None


def _count(problem: ExoProblem):
    def count(D: Array) -> NDArray[np.int64]:
        return np.asarray(problem.model.counts(np.atleast_2d(D))[:, 0], np.int64)

    return count


def _stage(problem: ExoProblem, method: str, res: Any, t0: float) -> StageResult:
    x = to_free(problem, res.x)
    ev = problem.evaluate(x[None, :])
    statuses = [r.status for r in res.solves]
    ok = sum(1 for r in res.solves if getattr(r, "success", False))
    summary = f"{len(statuses)} IPOPT solves, {ok} succeeded"
    if statuses:
        common = max(set(statuses), key=statuses.count)
        summary += f" (most: {common})"
    return StageResult(
        method,
        x,
        ev,
        int(res.n_solves),
        time.perf_counter() - t0,
        summary,
        [],
        x[None, :],
        {"solver": {"statuses": statuses, "feasible": bool(res.feasible)}},
        certified=method == "ipopt-exchange" and certifies(statuses, bool(res.feasible)),
    )


#: Elite designs refined by the surrogate, and its sample subset (IPOPT time grows with both).
ROM_REFINE_STARTS = 3
ROM_REFINE_SAMPLES = 1500


def refine_rom_stage(problem: ExoProblem, elite: Array, seed: int = 0) -> StageResult:
    """Surrogate refinement of the ROM count from the first designs of ``elite`` (free variables, deg)."""
    from exoopt.optimize.exo.refine import refine_rom

    t0 = time.perf_counter()
    m = problem.model
    lo, hi = bounds_rad(problem)
    res = refine_rom(
        m.margins_function(),
        _scales(problem),
        m.samples.cols,
        lo,
        hi,
        to_rad(problem, elite[:ROM_REFINE_STARTS]),
        _count(problem),
        gate=_gate(problem),
        seed=seed,
        max_samples=ROM_REFINE_SAMPLES,
        max_iter=40,
    )
    return _stage(problem, "ipopt-surrogate", res, t0)


def refine_hard_stage(problem: ExoProblem, starts: Array) -> StageResult:
    """Exchange-method refinement of ``min f s.t. every margin >= its floor on every required sample``."""
    from exoopt.optimize.exo.refine_hard import refine_hard

    t0 = time.perf_counter()
    m = problem.model
    lo, hi = bounds_rad(problem)
    required = np.ones(m.samples.cols.shape[1], bool)
    f = problem.objective_casadi()
    assert f is not None
    res = refine_hard(
        m.margins_function(),
        _scales(problem),
        m.samples.cols,
        required,
        lo,
        hi,
        to_rad(problem, starts),
        f,
        gate=_gate(problem),
    )
    return _stage(problem, "ipopt-exchange", res, t0)


#: Global-stage designs that start the hard-margin refinement (beside ``starts`` Sobol points).
HARD_ELITE = 3


def _refine_start(problem: ExoProblem, item: tuple[Array, int]) -> StageResult:
    """One work item of the ROM refinement: the IPOPT surrogate refinement from one elite design."""
    x0, seed = item
    return refine_rom_stage(problem, x0[None, :], seed=seed)


def _merge_refine_starts(results: list[StageResult], seconds: float) -> StageResult:
    """The refinement stage from its starts: the first best start's design, every solve's status."""
    from exoopt.optimize.search.ipopt import SUCCESS_STATUSES

    best = results[0]
    for r in results[1:]:
        if ranks_ahead(r.evaluation, best.evaluation):
            best = r
    statuses = [st for r in results for st in r.extra["solver"]["statuses"]]
    ok = sum(st in SUCCESS_STATUSES for st in statuses)
    summary = f"{len(statuses)} IPOPT solves, {ok} succeeded"
    if statuses:
        summary += f" (most: {max(set(statuses), key=statuses.count)})"
    solver = {"statuses": statuses, "feasible": all(bool(r.extra["solver"]["feasible"]) for r in results)}
    return StageResult(
        best.method,
        best.x,
        best.evaluation,
        sum(r.n_evaluations for r in results),
        seconds,
        summary,
        [],
        best.x[None, :],
        {"solver": solver},
    )


def _exo(problem: Problem) -> ExoProblem:
    if not isinstance(problem, ExoProblem):  # pragma: no cover - only exoskeleton pipelines name these stages
        raise TypeError(f"an IPOPT refinement of the exoskeleton does not apply to a {problem.mechanism} problem")
    return problem


class RomRefineStage:
    """IPOPT on a smooth surrogate of the ROM from the global stage's best designs, one start per work item."""

    name = "refine-rom"
    record = True

    def run(self, problem: Problem, state: State, settings: Settings, context: Context) -> StageResult:
        exo = _exo(problem)
        t0 = time.perf_counter()
        elite = state.global_stage.elite[:ROM_REFINE_STARTS]
        done = run_resumable(
            _refine_start,
            exo,
            [(e, settings.seed) for e in elite],
            kind="refine",
            index=context.index,
            executor=context.executor,
            checkpoint=context.checkpoint,
        )
        return _merge_refine_starts(done, time.perf_counter() - t0)


class HardRefineStage:
    """The exchange method on every margin of every required sample (``reached_percent = 100``)."""

    name = "refine-hard"
    record = True

    def run(self, problem: Problem, state: State, settings: Settings, context: Context) -> StageResult:
        exo = _exo(problem)
        starts = np.vstack(
            [state.global_stage.elite[:HARD_ELITE], sobol_points(exo, settings.starts, settings.seed + 7)]
        )
        return refine_hard_stage(exo, starts)


state_check("refine", ("done",), done_of("a stage result", is_type("StageResult")))

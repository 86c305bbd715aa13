"""IPOPT refinement stages of exoskeleton problems, and the margin report of a design.

Adapters between an [`ExoProblem`][exoopt.optimize.ExoProblem] (free variables in degrees)
and `exoopt.optimize.refine` (five design angles in radians, the model's symbolic
margins from [`margins_function()`][exoopt.evaluate.RomModel.margins_function]).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from exoopt.exo.design import PARAMETER_NAMES
from exoopt.optimize.problem import ExoProblem
from exoopt.optimize.stages import StageResult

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
    )


#: Elite designs refined by the surrogate, and its sample subset (IPOPT time grows with both).
ROM_REFINE_STARTS = 3
ROM_REFINE_SAMPLES = 1500


def refine_rom_stage(problem: ExoProblem, elite: Array, seed: int = 0) -> StageResult:
    """Surrogate refinement of the ROM count from the first designs of ``elite`` (free variables, deg)."""
    from exoopt.optimize.refine import refine_rom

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
    from exoopt.optimize.refine import refine_hard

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


def margin_report(problem: ExoProblem, x: Array) -> tuple[dict[str, float], dict[str, str]]:
    """Smallest margin per constraint over the samples the design reaches, or, when every
    sample is required (``reached_percent = 100``), over all of them.

    Margins in degrees for angular constraints (``unit == "rad"``), unitless otherwise;
    NaN (``null`` in JSON) when there is no such sample.
    """
    m = problem.model
    D, eps = problem.designs_rad(np.asarray(x)[None, :])
    e = float(eps[0]) if "eps" in problem.free else None
    g = m.margins(D[0], eps=e)
    if problem.required_percent is not None and problem.required_percent >= 100.0:
        sel = np.ones(m.samples.cols.shape[1], bool)
    else:
        sel = _reached_mask(problem, D[0], e)
    out: dict[str, float] = {}
    units: dict[str, str] = {}
    for c in m.constraints:
        v = np.asarray(g[c.name], float)[sel]
        deg = c.unit == "rad"
        val = float(np.min(v)) if v.size else float("nan")
        out[c.name] = float(np.degrees(val)) if deg else val
        units[c.name] = "deg" if deg else c.unit
    return out, units


def _reached_mask(problem: ExoProblem, d: Array, eps: float | None) -> NDArray[np.bool_]:
    m = problem.model if eps is None else problem.model.replace(eps=eps)
    from exoopt.exo.design import Design

    return np.asarray(m.classify(Design(*d)) == 0)


def violation_report(problem: ExoProblem, x: Array) -> dict[str, Any]:
    """What a design that misses ``reached_percent`` violates: the shortfall and, per constraint,
    how many required samples fail it."""
    from exoopt.exo.design import Design

    D, _ = problem.designs_rad(np.asarray(x)[None, :])
    res = problem.model.evaluate(Design(*D[0]))
    return {
        "reached_percent": {"required": problem.required_percent, "achieved": float(res.rom_percent)},
        "failures_by_constraint": res.failures_by_constraint,
    }

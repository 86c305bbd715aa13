"""Compass (pattern) search: the polish of one design by coordinate moves that shrink until a minimum step."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.core.problem import Problem
from exoopt.optimize.core.stage_result import StageResult, rank_order, ranks_ahead, rows_of
from exoopt.optimize.search.population import record_generation

if TYPE_CHECKING:
    pass

Array = NDArray[np.float64]


def pattern_search(
    problem: Problem,
    x0: Array,
    *,
    step_fraction: float = 0.05,
    min_fraction: float = 1e-3,
    max_evaluations: int = 4000,
    method: str = "pattern",
) -> StageResult:
    """Compass search on the exact objective from ``x0``: all 2n coordinate moves of the current step
    evaluated at once, the best strict improvement taken, the step halved when none improves.

    Steps are fractions of each variable's range; exact counts make this a sound polish of
    a piecewise-constant objective where gradients are zero.
    """
    t0 = time.perf_counter()
    span = problem.upper - problem.lower
    x = np.clip(np.asarray(x0, float), problem.lower, problem.upper)
    cur = problem.evaluate(x[None, :])
    n = 1
    frac = step_fraction
    history: list[dict[str, float]] = []
    free = np.flatnonzero(span > 0)
    it = 0
    while frac >= min_fraction and n < max_evaluations and free.size:
        moves = []
        for j in free:
            for s in (-1.0, 1.0):
                y = x.copy()
                y[j] = np.clip(y[j] + s * frac * span[j], problem.lower[j], problem.upper[j])
                if y[j] != x[j]:
                    moves.append(y)
        if not moves:
            break
        Y = np.array(moves)
        ev = problem.evaluate(Y)
        n += len(Y)
        i = int(rank_order(ev)[0])
        cand = rows_of(ev, [i])
        it += 1
        if ranks_ahead(cand, cur):
            x, cur = Y[i], cand
        else:
            frac *= 0.5
        record_generation(history, it, n, ev, cur)
    return StageResult(method, x, cur, n, time.perf_counter() - t0, f"step {frac:.2g} of range", history, x[None, :])

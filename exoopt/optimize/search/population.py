"""Population evaluation.

A whole population of designs evaluated at once, in coarse blocks over an executor, and the
per-generation history record.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.core.problem import Evaluation, Problem
from exoopt.optimize.core.stage_result import rank_order

if TYPE_CHECKING:
    from exoopt.parallel import Executor

Array = NDArray[np.float64]


def population_stats(ev: Evaluation) -> tuple[float, int]:
    """Mean objective of the feasible designs (of all when none is), and how many are feasible."""
    feas = ev.violation <= 0
    obj = ev.objective[feas] if np.any(feas) else ev.objective
    return float(np.mean(obj)), int(np.count_nonzero(feas))


def record_generation(
    history: list[dict[str, float]],
    gen: int,
    n_eval: int,
    ev: Evaluation,
    best: Evaluation,
    stats: tuple[float, int] | None = None,
) -> None:
    mean, n_feasible = stats if stats is not None else population_stats(ev)
    history.append(
        {
            "generation": gen,
            "n_evaluations": n_eval,
            "best": float(best.objective[0]),
            "mean": mean,
            "n_feasible": n_feasible,
            "best_violation": float(best.violation[0]),
        }
    )


#: Designs per block below which the default backend keeps a population in this process
#: (the exoskeleton's counting kernel is threaded already; a cable design costs ~500 times more).
MIN_BLOCK = {"exo": 4096, "cable": 8}


def _evaluate_block(problem: Problem, X: Array) -> Evaluation:
    """One work item: the evaluation of a block of designs (runs on a worker)."""
    return problem.evaluate(X)


def evaluate_population(problem: Problem, X: Array, executor: Executor | None = None) -> Evaluation:
    """``problem.evaluate(X)`` split into coarse blocks over ``executor`` (same rows, same order).

    Parameters
    ----------
    problem : Problem
    X : ndarray, shape (k, n_free)
    executor : Executor, optional
        None: this process.

    Returns
    -------
    Evaluation
        Of the ``k`` designs, identical to ``problem.evaluate(X)``.
    """
    from exoopt.parallel import block_slices

    X = np.atleast_2d(np.asarray(X, float))
    if executor is None or (not executor.explicit and problem.threaded):
        return problem.evaluate(X)  # the default backend: the threaded kernel is faster here than processes
    blocks = block_slices(len(X), executor, MIN_BLOCK.get(problem.mechanism, 1))
    if len(blocks) == 1:
        return problem.evaluate(X)
    return concat_evaluations(executor.map(_evaluate_block, problem, [X[b] for b in blocks]))


def concat_evaluations(parts: list[Evaluation]) -> Evaluation:
    """The rows of several evaluations, in order."""
    first = parts[0]
    return Evaluation(
        np.vstack([p.keys for p in parts]),
        np.concatenate([p.violation for p in parts]),
        np.concatenate([p.objective for p in parts]),
        {k: np.concatenate([p.metrics[k] for p in parts]) for k in first.metrics if all(k in p.metrics for p in parts)},
    )


def elite_of(X: Array, ev: Evaluation, k: int) -> Array:
    order = rank_order(ev)
    out: list[Array] = []
    for i in order:
        if not any(np.allclose(X[i], e, rtol=0, atol=1e-9) for e in out):
            out.append(X[i])
        if len(out) >= k:
            break
    return np.array(out)

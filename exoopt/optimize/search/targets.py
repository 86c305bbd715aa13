"""Polishing a Pareto front target by target.

The resumable loop over the targets (`run_targets`, checkpointed after every one), the stage
result it gives (`targets_result`) and the non-dominated merge of a front and its polished
designs (`merged_front`). Used by the ROM-eps front (`exoopt.optimize.exo.front`) and the cable
front (`exoopt.optimize.cable.front`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.core.checkpoint import done_of, state_check
from exoopt.optimize.core.codec import is_type
from exoopt.optimize.core.problem import Problem
from exoopt.optimize.core.stage_result import StageResult, rank_order, rows_of

if TYPE_CHECKING:
    from exoopt.optimize.core.checkpoint import Checkpoint

Array = NDArray[np.float64]


def run_targets(
    targets: Array,
    polish: Callable[[float, list[StageResult]], StageResult],
    checkpoint: Checkpoint | None = None,
    stage_index: int = 0,
) -> list[StageResult]:
    """``polish(target, done_before)`` for each target in order, checkpointed after every one
    (``kind`` ``"front-polish"``; the targets a saved state of stage ``stage_index`` holds are
    not run again); the results in target order. ``done_before``: the results of the targets
    done so far, in target order (the warm starts of the next)."""
    saved = checkpoint.running(stage_index, "front-polish") if checkpoint is not None else None
    done: dict[int, StageResult] = dict(saved["done"]) if saved is not None else {}
    for k, e in enumerate(targets):
        if k in done:
            continue
        done[k] = polish(float(e), [done[i] for i in sorted(done)])
        if checkpoint is not None:
            checkpoint.step({"index": stage_index, "kind": "front-polish", "done": done})
    return [done[k] for k in range(len(targets))]


def targets_result(
    method: str,
    P: Array,
    ev: Any,
    values: Array,
    runs: list[StageResult],
    seconds: float,
    status: str,
    extra: dict[str, Any],
) -> StageResult:
    """The result of a polish target by target (`run_targets`): the best of the polished designs
    ``P`` (one row per target, ``ev`` their evaluation), one history row per target with its
    ``values`` (the ROM, the WMI) as the best and their running mean, ``elite`` all of ``P``."""
    b = int(rank_order(ev)[0])
    return StageResult(
        method,
        P[b],
        rows_of(ev, [b]),
        sum(r.n_evaluations for r in runs),
        seconds,
        status,
        [
            {
                "generation": k + 1,
                "n_evaluations": sum(r.n_evaluations for r in runs[: k + 1]),
                "best": float(values[k]),
                "mean": float(np.mean(values[: k + 1])),
                "n_feasible": k + 1,
                "best_violation": 0.0,
            }
            for k in range(len(runs))
        ],
        P,
        extra,
    )


def merged_front(problem: Problem, X: Array) -> tuple[Array, Any]:
    """The non-dominated designs of ``X`` ``(k, n_free)`` of a two-objective problem and their
    evaluation, by the second objective, smallest first (the feasible ones; the least violating
    when none is)."""
    from exoopt.optimize.search.nsga2 import nondominated

    ev = problem.evaluate(X)
    feas = ev.violation <= 0
    if not np.any(feas):
        feas = ev.violation <= ev.violation.min()
    Xf = X[feas]
    evf = rows_of(ev, np.flatnonzero(feas))
    idx = nondominated(evf.keys[:, :2])[::-1]
    return Xf[idx], rows_of(evf, idx)


state_check("front-polish", ("done",), done_of("a stage result", is_type("StageResult")))

__all__ = ["merged_front", "run_targets", "targets_result"]

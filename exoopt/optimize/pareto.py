"""Pareto fronts by NSGA-II (pymoo): ROM against the singularity margin eps, or WMI against GSCI.

Both objectives are maximised; requirements act as the inequality constraint
``violation <= 0``. The front reported is the non-dominated set of every design
evaluated during the run (not only the last population), sorted by the second objective, smallest first.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.problem import Evaluation, Problem
from exoopt.optimize.stages import Progress, StageResult, take

Array = NDArray[np.float64]


def nondominated(F: Array) -> NDArray[np.int64]:
    """Indices of the rows of ``F`` (``(k, 2)``, minimised) that no other row dominates,
    duplicates kept once, sorted by the second column."""
    order = np.lexsort((F[:, 0], F[:, 1]))  # by second objective, then first
    keep: list[int] = []
    best0 = np.inf
    last: tuple[float, float] | None = None
    for i in order:
        f0, f1 = float(F[i, 0]), float(F[i, 1])
        if f0 < best0:
            if last is not None and last[1] == f1 and keep:
                keep.pop()  # same second objective, better first: replaces the previous point
            keep.append(int(i))
            best0 = f0
            last = (f0, f1)
    return np.array(keep, np.int64)


def run_nsga2(
    problem: Problem,
    *,
    population: int = 100,
    generations: int = 100,
    seed: int = 0,
    progress: Progress | None = None,
) -> tuple[StageResult, list[dict[str, float]]]:
    """NSGA-II over the problem's bounds; returns the stage and the front as rows
    (the two objectives, then every variable, surface units)."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.callback import Callback
    from pymoo.core.problem import Problem as PymooProblem
    from pymoo.operators.sampling.lhs import LHS
    from pymoo.optimize import minimize

    t0 = time.perf_counter()
    seen_X: list[Array] = []
    seen_F: list[Array] = []
    seen_V: list[Array] = []
    history: list[dict[str, float]] = []
    state = {"n": 0}

    class _P(PymooProblem):
        def __init__(self) -> None:
            super().__init__(n_var=problem.n_free, n_obj=2, n_ieq_constr=1, xl=problem.lower, xu=problem.upper)

        def _evaluate(self, X: Array, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
            ev = problem.evaluate(X)
            state["n"] += len(X)
            seen_X.append(X.copy())
            seen_F.append(ev.keys[:, :2].copy())
            seen_V.append(ev.violation.copy())
            out["F"] = ev.keys[:, :2]
            out["G"] = ev.violation[:, None]

    class _CB(Callback):
        def notify(self, algorithm: Any) -> None:
            F = algorithm.pop.get("F")
            feas = algorithm.pop.get("G")[:, 0] <= 0
            F = F[feas] if np.any(feas) else F
            front = nondominated(F)
            history.append(
                {
                    "generation": algorithm.n_gen,
                    "n_evaluations": state["n"],
                    "best": float(-F[:, 0].min()),
                    "mean": float(-F[:, 0].mean()),
                    "n_feasible": int(np.count_nonzero(feas)),
                    "best_violation": 0.0,
                    "front_size": int(front.size),
                }
            )
            if progress is not None:
                progress(
                    "nsga2",
                    int(algorithm.n_gen),
                    float(-F[:, 0].min()),
                    state["n"] / max(time.perf_counter() - t0, 1e-9),
                )

    minimize(
        _P(),
        NSGA2(pop_size=population, sampling=LHS()),
        ("n_gen", generations),
        seed=seed,
        callback=_CB(),
        verbose=False,
    )
    X = np.vstack(seen_X)
    F = np.vstack(seen_F)
    V = np.concatenate(seen_V)
    feas = V <= 0
    if not np.any(feas):
        feas = V <= V.min()
    Xf, Ff = X[feas], F[feas]
    idx = nondominated(Ff)[::-1]  # by the second objective, smallest first
    names = [t for t in problem.terms]
    rows = []
    full = problem.full(Xf[idx])
    for r, i in enumerate(idx):
        row = {names[0] if names[0] != "rom" else "rom_percent": float(-Ff[i, 0]), names[1]: float(-Ff[i, 1])}
        for n in problem.names:
            if n not in row:
                row[n] = float(full[n][r])
        rows.append(row)
    # the stage's "best": the front's point with the largest first objective
    j = int(idx[np.argmin(Ff[idx, 0])])
    ev: Evaluation = take(problem.evaluate(Xf[[j]]), [0])
    st = StageResult(
        "nsga2",
        Xf[j],
        ev,
        state["n"],
        time.perf_counter() - t0,
        f"{generations} generations, front of {len(rows)}",
        history,
        Xf[idx],
    )
    return st, rows

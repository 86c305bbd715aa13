"""Pareto fronts by NSGA-II (pymoo): ROM against the singularity margin eps, or WMI against GSCI.

Both objectives are maximised; requirements act as the inequality constraint
``violation <= 0``. The front reported is the non-dominated set of every design
evaluated during the run (not only the last population), sorted by the second objective, smallest first.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.core.pipeline import Context, State
from exoopt.optimize.core.problem import Evaluation, Problem
from exoopt.optimize.core.settings import Settings
from exoopt.optimize.core.stage_result import Progress, StageResult, rows_of
from exoopt.optimize.search.evolution import PymooView, run_pymoo
from exoopt.optimize.search.population import evaluate_population

if TYPE_CHECKING:
    from exoopt.optimize.core.checkpoint import Checkpoint
    from exoopt.parallel import Executor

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


def front_rows(problem: Problem, X: Array, F: Array) -> list[dict[str, float]]:
    """A front as rows: the two objectives (``rom_percent`` for ``rom``) from ``F`` ``(k, 2)``
    (the minimised keys, negated back), then every variable of ``X`` ``(k, n_free)`` (surface units)."""
    names = [t if t != "rom" else "rom_percent" for t in problem.terms]
    full = problem.all_variables(X)
    rows = []
    for r in range(len(X)):
        row = {names[0]: float(-F[r, 0]), names[1]: float(-F[r, 1])}
        for n in problem.names:
            if n not in row:
                row[n] = float(full[n][r])
        rows.append(row)
    return rows


def run_nsga2(
    problem: Problem,
    *,
    population: int = 100,
    generations: int = 100,
    seed: int = 0,
    progress: Progress | None = None,
    executor: Executor | None = None,
    checkpoint: Checkpoint | None = None,
    stage_index: int = 0,
) -> tuple[StageResult, list[dict[str, float]]]:
    """NSGA-II over the problem's bounds; returns the stage and the front as rows
    (the two objectives, then every variable, surface units).

    Populations are evaluated in blocks over ``executor``; with a ``checkpoint`` the algorithm
    (with its random generator), every design seen and the history are saved after every
    generation, and a saved state of stage ``stage_index`` is resumed from.
    """
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.operators.sampling.lhs import LHS

    t0 = time.perf_counter()
    state: dict[str, Any] = {"n": 0, "X": [], "F": [], "V": []}
    history: list[dict[str, float]] = []

    def evaluate(X: Array, out: dict[str, Any]) -> None:
        ev = evaluate_population(problem, X, executor)
        state["n"] += len(X)
        state["X"].append(X.copy())
        state["F"].append(ev.keys[:, :2].copy())
        state["V"].append(ev.violation.copy())
        out["F"] = ev.keys[:, :2]
        out["G"] = ev.violation[:, None]

    def notify(algorithm: Any, gen: int) -> None:
        F = algorithm.pop.get("F")
        feas = algorithm.pop.get("G")[:, 0] <= 0
        F = F[feas] if np.any(feas) else F
        front = nondominated(F)
        history.append(
            {
                "generation": gen,
                "n_evaluations": state["n"],
                "best": float(-F[:, 0].min()),
                "mean": float(-F[:, 0].mean()),
                "n_feasible": int(np.count_nonzero(feas)),
                "best_violation": 0.0,
                "front_size": int(front.size),
            }
        )
        if progress is not None:
            progress("nsga2", gen, float(-F[:, 0].min()), state["n"] / max(time.perf_counter() - t0, 1e-9))

    run_pymoo(
        "nsga2",
        lambda: NSGA2(pop_size=population, sampling=LHS()),
        PymooView(problem.n_free, problem.lower, problem.upper, evaluate, n_obj=2),
        generations,
        seed,
        evaluate,
        notify,
        state,
        history,
        checkpoint,
        stage_index,
    )
    X = np.vstack(state["X"])
    F = np.vstack(state["F"])
    V = np.concatenate(state["V"])
    feas = V <= 0
    if not np.any(feas):
        feas = V <= V.min()
    Xf, Ff = X[feas], F[feas]
    idx = nondominated(Ff)[::-1]  # by the second objective, smallest first
    rows = front_rows(problem, Xf[idx], Ff[idx])
    # the stage's "best": the front's point with the largest first objective
    j = int(idx[np.argmin(Ff[idx, 0])])
    ev: Evaluation = rows_of(problem.evaluate(Xf[[j]]), [0])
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


class Nsga2Stage:
    """The Pareto front of a two-objective problem (`run_nsga2`); the front is in ``extra["pareto_front"]``."""

    name = "nsga2"
    record = True

    def run(self, problem: Problem, state: State, settings: Settings, context: Context) -> StageResult:
        st, front = run_nsga2(
            problem,
            population=settings.population,
            generations=settings.generations,
            seed=settings.seed,
            progress=context.progress,
            executor=context.executor,
            checkpoint=context.checkpoint,
            stage_index=context.index,
        )
        st.extra["pareto_front"] = front
        return st

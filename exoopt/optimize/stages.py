"""Search stages over a :class:`~exoopt.optimize.problem.Problem`: GA, multistart points, grid, pattern search.

Each stage takes the problem, minimises its lexicographic keys subject to
``violation <= 0`` (infeasible designs rank behind every feasible one, by violation),
evaluates whole populations at once, and returns a :class:`StageResult` with its
per-generation history. Randomness comes only from the ``seed`` argument.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.problem import Evaluation, Problem

Array = NDArray[np.float64]
#: ``progress(stage, generation, best_objective, designs_per_second)``
Progress = Callable[[str, int, float, float], None]


@dataclass
class StageResult:
    """Outcome of one stage.

    Attributes
    ----------
    method : str
    x : ndarray, shape (n_free,)
        Best design found (free variables, surface units).
    evaluation : Evaluation
        Of ``x`` alone (one row).
    n_evaluations : int
    seconds : float
    status : str
    history : list of dict
        Per generation: ``generation, n_evaluations, best, mean, n_feasible``.
    elite : ndarray, shape (k, n_free)
        The best distinct designs, best first.
    """

    method: str
    x: Array
    evaluation: Evaluation
    n_evaluations: int
    seconds: float
    status: str = "done"
    history: list[dict[str, float]] = field(default_factory=list)
    elite: Array = field(default_factory=lambda: np.zeros((0, 0)))
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def objective(self) -> float:
        return float(self.evaluation.objective[0])

    @property
    def violation(self) -> float:
        return float(self.evaluation.violation[0])


def rank_order(ev: Evaluation) -> NDArray[np.int64]:
    """Indices from best to worst: feasible first by their keys, then infeasible by violation."""
    keys = [ev.keys[:, j] for j in reversed(range(ev.keys.shape[1]))]
    return np.lexsort((*keys, ev.violation)).astype(np.int64)


def scalar_fitness(ev: Evaluation) -> Array:
    """One number to minimise per design: the first key, later keys as tie-breakers."""
    f = ev.keys[:, 0].astype(float).copy()
    for j in range(1, ev.keys.shape[1]):
        f += 1e-7**j * ev.keys[:, j]
    return f


def take(ev: Evaluation, idx: Any) -> Evaluation:
    """Rows ``idx`` of an evaluation."""
    return Evaluation(ev.keys[idx], ev.violation[idx], ev.objective[idx], {k: v[idx] for k, v in ev.metrics.items()})


def better(a: Evaluation, b: Evaluation) -> bool:
    """Whether the single design of ``a`` ranks strictly ahead of that of ``b``."""
    va, vb = float(a.violation[0]), float(b.violation[0])
    if va != vb and (va > 0 or vb > 0):
        return va < vb
    return tuple(a.keys[0]) < tuple(b.keys[0])


def _record(history: list[dict[str, float]], gen: int, n_eval: int, ev: Evaluation, best: Evaluation) -> None:
    feas = ev.violation <= 0
    obj = ev.objective[feas] if np.any(feas) else ev.objective
    history.append(
        {
            "generation": gen,
            "n_evaluations": n_eval,
            "best": float(best.objective[0]),
            "mean": float(np.mean(obj)),
            "n_feasible": int(np.count_nonzero(feas)),
            "best_violation": float(best.violation[0]),
        }
    )


def _elite(X: Array, ev: Evaluation, k: int) -> Array:
    order = rank_order(ev)
    out: list[Array] = []
    for i in order:
        if not any(np.allclose(X[i], e, rtol=0, atol=1e-9) for e in out):
            out.append(X[i])
        if len(out) >= k:
            break
    return np.array(out)


def run_ga(
    problem: Problem,
    *,
    population: int = 500,
    generations: int = 100,
    seed: int = 0,
    n_elite: int = 10,
    progress: Progress | None = None,
    defaults: bool = False,
    algorithm: str = "ga",
) -> StageResult:
    """An evolutionary search (pymoo) over the problem's bounds: a real-coded GA or differential evolution.

    ``algorithm="ga"``: Latin-hypercube initial population, binary tournament selection,
    simulated binary crossover (probability 0.9, index 10) and polynomial mutation (index
    15), survival of the best of parents and offspring. ``algorithm="de"``: differential
    evolution DE/rand/1/bin (Storn & Price 1997) — each trial vector is a random member plus
    a scaled difference of two others (scale factor dithered in [0.5, 1] per vector),
    binomial crossover with probability 0.9, one-to-one survival — from a Latin-hypercube
    population. Both take constraints as pymoo inequality ``G = violation`` and cost
    ``population * generations`` evaluations. ``defaults=True`` runs pymoo's GA with its
    default operators instead (the generic baseline of the documentation's comparison).
    """
    from pymoo.algorithms.soo.nonconvex.de import DE
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.core.callback import Callback
    from pymoo.core.problem import Problem as PymooProblem
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM
    from pymoo.operators.sampling.lhs import LHS
    from pymoo.optimize import minimize

    t0 = time.perf_counter()
    algorithm_name = "ga-pymoo-defaults" if defaults else algorithm
    state: dict[str, Any] = {"n": 0, "best": None, "bestx": None}
    history: list[dict[str, float]] = []

    def consider(X: Array, ev: Evaluation) -> None:
        i = int(rank_order(ev)[0])
        cand = take(ev, [i])
        if state["best"] is None or better(cand, state["best"]):
            state["best"], state["bestx"] = cand, X[i].copy()

    class _P(PymooProblem):
        def __init__(self) -> None:
            super().__init__(n_var=problem.n_free, n_obj=1, n_ieq_constr=1, xl=problem.lower, xu=problem.upper)

        def _evaluate(self, X: Array, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
            ev = problem.evaluate(X)
            state["n"] += len(X)
            state["last"] = ev
            consider(X, ev)
            out["F"] = scalar_fitness(ev)[:, None]
            out["G"] = ev.violation[:, None]

    class _CB(Callback):
        def notify(self, algorithm: Any) -> None:
            pop = algorithm.pop
            F = pop.get("F")[:, 0]
            ev = Evaluation(F[:, None], np.maximum(pop.get("G")[:, 0], 0.0), _objective_from_fitness(problem, F))
            _record(history, algorithm.n_gen, state["n"], ev, state["best"])
            if progress is not None:
                el = time.perf_counter() - t0
                best = float(state["best"].objective[0])
                progress(algorithm_name, int(algorithm.n_gen), best, state["n"] / max(el, 1e-9))

    if algorithm not in ("ga", "de"):
        raise ValueError(f"algorithm {algorithm!r} is not 'ga' or 'de'")
    if defaults:
        algo: Any = GA(pop_size=population)
    elif algorithm == "de":
        algo = DE(pop_size=population, sampling=LHS(), variant="DE/rand/1/bin", CR=0.9, dither="vector")
    else:
        algo = GA(
            pop_size=population,
            sampling=LHS(),
            crossover=SBX(prob=0.9, eta=10),
            mutation=PM(eta=15),
            eliminate_duplicates=True,
        )
    res = minimize(_P(), algo, ("n_gen", generations), seed=seed, callback=_CB(), verbose=False)
    pop = res.pop if res.pop is not None else None
    X = pop.get("X") if pop is not None else state["bestx"][None, :]
    ev = problem.evaluate(X)
    elite = _elite(np.vstack([state["bestx"][None, :], X]), _concat(state["best"], ev), n_elite)
    return StageResult(
        algorithm_name,
        state["bestx"],
        state["best"],
        state["n"],
        time.perf_counter() - t0,
        f"{generations} generations",
        history,
        elite,
    )


def _objective_from_fitness(problem: Problem, F: Array) -> Array:
    return -F if problem.sense == "maximize" else F


def _concat(a: Evaluation, b: Evaluation) -> Evaluation:
    return Evaluation(
        np.vstack([a.keys, b.keys]),
        np.concatenate([a.violation, b.violation]),
        np.concatenate([a.objective, b.objective]),
        {k: np.concatenate([a.metrics[k], b.metrics[k]]) for k in a.metrics if k in b.metrics},
    )


def sobol_points(problem: Problem, n: int, seed: int) -> Array:
    """``n`` scrambled Sobol points in the bounds (scipy.stats.qmc), shape ``(n, n_free)``."""
    from scipy.stats import qmc

    m = max(1, int(np.ceil(np.log2(max(n, 1)))))
    pts = qmc.Sobol(d=problem.n_free, scramble=True, seed=seed).random_base2(m)[:n]
    return qmc.scale(pts, problem.lower, problem.upper) if problem.n_free else pts


def run_sample(
    problem: Problem,
    X: Array,
    method: str,
    *,
    n_elite: int = 10,
    chunk: int = 20_000,
    progress: Progress | None = None,
) -> StageResult:
    """Evaluate a given set of designs (Sobol starts, a grid) in chunks; the best and the elite."""
    t0 = time.perf_counter()
    best_x: Array | None = None
    best: Evaluation | None = None
    elites: list[Array] = []
    elite_ev: Evaluation | None = None
    history: list[dict[str, float]] = []
    n = 0
    for gen, i in enumerate(range(0, len(X), chunk), start=1):
        Xi = X[i : i + chunk]
        ev = problem.evaluate(Xi)
        n += len(Xi)
        j = int(rank_order(ev)[0])
        cand = take(ev, [j])
        if best is None or better(cand, best):
            best, best_x = cand, Xi[j].copy()
        top = rank_order(ev)[: n_elite * 4]
        elites.append(Xi[top])
        elite_ev = take(ev, top) if elite_ev is None else _concat(elite_ev, take(ev, top))
        _record(history, gen, n, ev, best)
        if progress is not None:
            progress(method, gen, float(best.objective[0]), n / max(time.perf_counter() - t0, 1e-9))
    assert best is not None and best_x is not None and elite_ev is not None
    elite = _elite(np.vstack(elites), elite_ev, n_elite)
    return StageResult(method, best_x, best, n, time.perf_counter() - t0, f"{n} designs", history, elite)


def grid_points(problem: Problem, step: float) -> Array:
    """Every free variable from its lower bound in ``step`` increments up to its upper bound."""
    axes = [
        np.arange(lo, hi + 1e-9, step) if hi > lo else np.array([lo])
        for lo, hi in zip(problem.lower, problem.upper, strict=True)
    ]
    return np.array(list(itertools.product(*axes)), float).reshape(-1, problem.n_free)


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
        cand = take(ev, [i])
        it += 1
        if better(cand, cur):
            x, cur = Y[i], cand
        else:
            frac *= 0.5
        _record(history, it, n, ev, cur)
    return StageResult(method, x, cur, n, time.perf_counter() - t0, f"step {frac:.2g} of range", history, x[None, :])

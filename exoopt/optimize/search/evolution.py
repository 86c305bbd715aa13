"""Evolutionary searches over a [`Problem`][exoopt.optimize.Problem]: differential evolution and the
GA (pymoo, `run_evolution`), in independent restarts that share a budget (`run_restarts`), and the
DE of the selection stage and the front polish (`de_search`).

Each search minimises the problem's lexicographic keys subject to ``violation <= 0``
(infeasible designs rank behind every feasible one, by violation), evaluates whole populations
at once (`exoopt.optimize.search.population`), and returns a `StageResult` with its
per-generation history. Randomness comes only from the ``seed`` argument. The stages built on
these searches are in `exoopt.optimize.search.global_stages`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from pymoo.core.problem import Problem as PymooProblem

from exoopt.optimize.core.codec import CheckpointError
from exoopt.optimize.core.problem import Evaluation, Problem
from exoopt.optimize.core.stage_result import Progress, StageResult, rank_order, ranks_ahead, rows_of, scalar_fitness
from exoopt.optimize.search import pymoo_state  # registers the check of a saved DE, GA or NSGA-II state
from exoopt.optimize.search.population import concat_evaluations, elite_of, evaluate_population, record_generation

if TYPE_CHECKING:
    from exoopt.optimize.core.checkpoint import Checkpoint
    from exoopt.parallel import Executor

Array = NDArray[np.float64]


class PymooView(PymooProblem):
    """The GA's (and NSGA-II's) view of a problem for pymoo: bounds, ``n_obj`` objectives, one constraint.

    ``fn(X, out)`` evaluates (it holds the problem and the executor; it is never saved with a
    checkpoint, which holds the algorithm's state as data).
    """

    def __init__(
        self, n_var: int, xl: Array, xu: Array, fn: Callable[[Array, dict[str, Any]], None], n_obj: int = 1
    ) -> None:
        super().__init__(n_var=n_var, n_obj=n_obj, n_ieq_constr=1, xl=xl, xu=xu)
        self.fn: Callable[[Array, dict[str, Any]], None] | None = fn

    def _evaluate(self, X: Array, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        assert self.fn is not None
        self.fn(X, out)


def run_pymoo(
    kind: str,
    make: Callable[[], Any],
    pymoo_problem: Any,
    generations: int,
    seed: int,
    evaluate: Callable[[Array, dict[str, Any]], None],
    notify: Callable[[Any, int], None],
    state: dict[str, Any],
    history: list[dict[str, float]],
    checkpoint: Checkpoint | None,
    stage_index: int,
) -> Any:
    """Run a pymoo algorithm one generation at a time, with a checkpoint after each; or resume it.

    Parameters
    ----------
    kind : str
        The stage's name in the checkpoint (a saved state of another kind is not resumed).
    make : callable
        ``make()`` builds the algorithm of a fresh run.
    pymoo_problem : PymooView
        Set up with ``termination=("n_gen", generations)`` and ``seed``.
    evaluate : callable
        ``evaluate(X, out)`` (the one ``pymoo_problem`` calls; never saved with a checkpoint).
    notify : callable
        ``notify(algorithm, generation)`` after every generation, as a pymoo callback.
    state, history : dict, list
        The caller's running state and history rows: saved with every checkpoint and, on
        resume, updated in place from the saved ones (only from a saved state of the same
        ``state["restart"]``, 0 when absent).
    checkpoint : Checkpoint or None
    stage_index : int

    Returns
    -------
    pymoo Algorithm
        After its last generation.
    """
    saved = checkpoint.running(stage_index, kind) if checkpoint is not None else None
    if saved is not None and saved["state"].get("restart", 0) != state.get("restart", 0):
        saved = None  # another restart of the same stage was running: this one starts afresh
    algo: Any = make()
    algo.setup(pymoo_problem, termination=("n_gen", generations), seed=seed, verbose=False)
    if saved is not None:
        assert checkpoint is not None
        checkpoint.restore_random()
        where = f"--resume {str(checkpoint.folder)!r}"
        try:
            pymoo_state.restore(algo, saved["algorithm"])  # data only: the population, counters, random state
        except CheckpointError as exc:
            raise CheckpointError(f"{where}: {exc}") from None
        bestx = saved["state"].get("bestx")
        if bestx is not None and len(bestx) != int(pymoo_problem.n_var):
            raise CheckpointError(
                f"{where}: the {kind} stage's state.bestx has {len(bestx)} values, not {int(pymoo_problem.n_var)}"
            )
        state.update(saved["state"])
        history[:] = saved["history"]
    # pymoo's own loop (Algorithm.run), one generation at a time so that each can be checkpointed
    while algo.has_next():
        algo.next()
        notify(algo, int(algo.n_gen) - 1)  # the generation just finished, as a pymoo callback sees it
        if checkpoint is not None:
            checkpoint.step(
                {
                    "index": stage_index,
                    "kind": kind,
                    "algorithm": pymoo_state.capture(algo),
                    "state": state,
                    "history": history,
                }
            )
    return algo


def run_evolution(
    problem: Problem,
    *,
    population: int = 500,
    generations: int = 100,
    seed: int = 0,
    n_elite: int = 10,
    progress: Progress | None = None,
    defaults: bool = False,
    executor: Executor | None = None,
    checkpoint: Checkpoint | None = None,
    stage_index: int = 0,
    algorithm: str = "ga",
    restart: int = 0,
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

    Each generation's population is evaluated in blocks over ``executor``
    (`evaluate_population()`); with a ``checkpoint``, the algorithm object (with its
    random generator), the incumbent and the history are saved after every generation, and a
    saved state of stage ``stage_index`` and the same ``restart`` (the run's number within a
    restarted global stage, `run_restarts`) is resumed from.
    """
    from pymoo.algorithms.soo.nonconvex.de import DE
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM
    from pymoo.operators.sampling.lhs import LHS

    if algorithm not in ("ga", "de"):
        raise ValueError(f"algorithm {algorithm!r} is not 'ga' or 'de'")
    name = "ga-pymoo-defaults" if defaults else algorithm
    t0 = time.perf_counter()
    state: dict[str, Any] = {"n": 0, "best": None, "bestx": None, "restart": int(restart)}
    history: list[dict[str, float]] = []

    def consider(X: Array, ev: Evaluation) -> None:
        i = int(rank_order(ev)[0])
        cand = rows_of(ev, [i])
        if state["best"] is None or ranks_ahead(cand, state["best"]):
            state["best"], state["bestx"] = cand, X[i].copy()

    def evaluate(X: Array, out: dict[str, Any]) -> None:
        ev = evaluate_population(problem, X, executor)
        state["n"] += len(X)
        consider(X, ev)
        out["F"] = scalar_fitness(ev)[:, None]
        out["G"] = ev.violation[:, None]

    def notify(algo: Any, gen: int) -> None:
        pop = algo.pop
        F = pop.get("F")[:, 0]
        ev = Evaluation(F[:, None], np.maximum(pop.get("G")[:, 0], 0.0), _objective_from_fitness(problem, F))
        record_generation(history, gen, state["n"], ev, state["best"])
        if progress is not None:
            el = time.perf_counter() - t0
            progress(name, gen, float(state["best"].objective[0]), state["n"] / max(el, 1e-9))

    def make() -> Any:
        if defaults:
            return GA(pop_size=population)
        if algorithm == "de":
            return DE(pop_size=population, sampling=LHS(), variant="DE/rand/1/bin", CR=0.9, dither="vector")
        return GA(
            pop_size=population,
            sampling=LHS(),
            crossover=SBX(prob=0.9, eta=10),
            mutation=PM(eta=15),
            eliminate_duplicates=True,
        )

    algo = run_pymoo(
        "ga",
        make,
        PymooView(problem.n_free, problem.lower, problem.upper, evaluate),
        generations,
        seed,
        evaluate,
        notify,
        state,
        history,
        checkpoint,
        stage_index,
    )
    res = algo.result()
    pop = res.pop if res.pop is not None else None
    X = pop.get("X") if pop is not None else state["bestx"][None, :]
    ev = evaluate_population(problem, X, executor)
    elite = elite_of(np.vstack([state["bestx"][None, :], X]), concat_evaluations([state["best"], ev]), n_elite)
    return StageResult(
        name,
        state["bestx"],
        state["best"],
        state["n"],
        time.perf_counter() - t0,
        f"{generations} generations",
        history,
        elite,
    )


def de_search(
    problem: Any, X0: Array, *, population: int, generations: int, rng: np.random.Generator
) -> tuple[Array, float, int]:
    """Maximise ROM by DE/rand/1/bin from the rows of ``X0`` (at most ``population``; the rest
    Latin-hypercube); ``(best x, its ROM, evaluations)``.

    ``problem`` is a ROM problem (an ``ExoProblem``: ``lower``, ``upper`` and ``rom(X)``). Each
    trial vector is a random member plus a difference of two others scaled by a factor dithered
    in [0.5, 1] per vector, binomial crossover with probability 0.9 (one coordinate always from
    the trial), out-of-bounds coordinates moved back between the bound and the parent, and
    one-to-one survival (ties go to the trial). Random numbers come only from ``rng``.
    """
    lo, hi = problem.lower, problem.upper
    d = len(lo)
    X0 = np.clip(np.atleast_2d(np.asarray(X0, float)).reshape(-1, d)[:population], lo, hi)
    k = population - len(X0)
    if k > 0:
        u = (rng.permuted(np.tile(np.arange(k), (d, 1)), axis=1).T + rng.random((k, d))) / k
        X0 = np.vstack([X0, lo + u * (hi - lo)])
    X = X0
    f = problem.rom(X)
    n_eval = len(X)
    idx = np.arange(population)
    for _ in range(generations):
        r = np.array([rng.choice(np.delete(idx, i), 3, replace=False) for i in idx])
        F = rng.uniform(0.5, 1.0, (population, 1))
        V = X[r[:, 0]] + F * (X[r[:, 1]] - X[r[:, 2]])
        V = np.where(V < lo, lo + rng.random(V.shape) * (X - lo), V)
        V = np.where(V > hi, hi - rng.random(V.shape) * (hi - X), V)
        cross = rng.random((population, d)) < 0.9
        cross[idx, rng.integers(0, d, population)] = True
        U = np.where(cross, V, X)
        fu = problem.rom(U)
        n_eval += population
        ok = fu >= f
        X = np.where(ok[:, None], U, X)
        f = np.where(ok, fu, f)
    b = int(np.argmax(f))
    return X[b], float(f[b]), n_eval


def restart_seed(seed: int, k: int) -> int:
    """The seed of run ``k`` of a restarted evolutionary stage (run 0 keeps ``seed``)."""
    return int(seed) if k == 0 else (int(seed) + 104_729 * int(k)) % 2**32


def restart_generations(generations: int, restarts: int) -> list[int]:
    """``generations`` split over ``restarts`` runs as evenly as possible, the first runs one longer."""
    if not 1 <= restarts <= generations:
        raise ValueError(f"restarts {restarts} must be between 1 and the generations ({generations})")
    q, r = divmod(int(generations), int(restarts))
    return [q + (1 if k < r else 0) for k in range(restarts)]


def run_restarts(
    problem: Problem,
    *,
    restarts: int = 1,
    population: int = 500,
    generations: int = 100,
    seed: int = 0,
    n_elite: int = 10,
    progress: Progress | None = None,
    executor: Executor | None = None,
    checkpoint: Checkpoint | None = None,
    stage_index: int = 0,
    algorithm: str = "ga",
) -> StageResult:
    """`run_evolution` split into ``restarts`` independent runs that share its budget.

    Run ``k`` has its own Latin-hypercube start and seed (`restart_seed`) and
    `restart_generations` of the ``generations``, so the stage costs ``population *
    generations`` evaluations whatever ``restarts`` is; independent populations settle in
    different basins of a multimodal count more often than one population twice as long does.
    ``restarts=1`` is `run_evolution` itself.

    Returns
    -------
    StageResult
        The best design of every run (the first wins ties); ``elite`` the runs' elites
        together, best first (up to ``restarts * n_elite`` distinct designs); ``history`` the
        runs' generations one after another, evaluations counted from the stage's start and
        ``best`` the best of the stage so far (the rest of a row is its run's).

    With a ``checkpoint``, the run that was going when the stage stopped is resumed; the runs
    before it are recomputed without saving (they are deterministic), the runs after it start
    afresh.

    Raises
    ------
    CheckpointError
        The saved ``state.restart`` is not one of the ``restarts`` runs (refused before any
        evaluation, naming the folder).
    """
    gens = restart_generations(generations, restarts)
    kw: dict[str, Any] = {
        "population": population,
        "n_elite": n_elite,
        "executor": executor,
        "stage_index": stage_index,
        "algorithm": algorithm,
    }
    saved = checkpoint.running(stage_index, "ga") if checkpoint is not None else None
    resume = saved["state"].get("restart", 0) if saved is not None else 0
    if not 0 <= resume < restarts:
        assert checkpoint is not None
        raise CheckpointError(
            f"--resume {str(checkpoint.folder)!r}: the ga stage's state.restart {resume} is not one of "
            f"the {restarts} restarts of the run's settings"
        )
    if restarts == 1:
        return run_evolution(
            problem, generations=generations, seed=seed, checkpoint=checkpoint, progress=progress, **kw
        )
    t0 = time.perf_counter()
    sign = -1.0 if problem.sense == "maximize" else 1.0
    shown: dict[str, Any] = {"offset": 0, "best": None}

    def stage_progress(name: str, gen: int, best: float, rate: float) -> None:
        """A run's progress as the stage's: generations counted on, the best of the stage so far."""
        if shown["best"] is None or sign * best < sign * shown["best"]:
            shown["best"] = best
        assert progress is not None
        progress(name, shown["offset"] + gen, shown["best"], rate)

    def one(k: int, g: int) -> StageResult:
        r = run_evolution(
            problem,
            generations=g,
            seed=restart_seed(seed, k),
            checkpoint=checkpoint if k >= resume else None,
            restart=k,
            progress=stage_progress if progress is not None else None,
            **kw,
        )
        shown["offset"] += g
        return r

    runs = [one(k, g) for k, g in enumerate(gens)]
    best = runs[0]
    for r in runs[1:]:
        if ranks_ahead(r.evaluation, best.evaluation):
            best = r
    X = np.vstack([r.elite for r in runs])
    elite = elite_of(X, evaluate_population(problem, X, executor), restarts * n_elite)
    history: list[dict[str, float]] = []
    n = 0
    lead: tuple[float, float] | None = None  # (best, best_violation) of the stage so far

    def rank(b: float, v: float) -> tuple[bool, float, float]:
        return (v > 0, v, sign * b)

    for r in runs:
        for h in r.history:
            here = (h["best"], h["best_violation"])
            if lead is None or rank(*here) < rank(*lead):
                lead = here
            history.append(
                {
                    **h,
                    "generation": len(history) + 1,
                    "n_evaluations": n + h["n_evaluations"],
                    "best": lead[0],
                    "best_violation": lead[1],
                }
            )
        n += r.n_evaluations
    return StageResult(
        best.method,
        best.x,
        best.evaluation,
        n,
        time.perf_counter() - t0,
        f"{restarts} runs of {'/'.join(str(g) for g in sorted(set(gens), reverse=True))} generations",
        history,
        elite,
    )


def _objective_from_fitness(problem: Problem, F: Array) -> Array:
    return -F if problem.sense == "maximize" else F

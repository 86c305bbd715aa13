"""A pymoo algorithm's state as data, for a checkpoint, and back.

`capture()` takes what a running DE, GA or NSGA-II needs to continue after its last
generation — the generation counter, how far its termination is, the evaluation count, the
random generator's bit-generator state, and the population: every design's ``X``, ``F``,
``G``, ``H`` and ``CV``, the per-design data pymoo keeps (``rank``, ``crowding``,
``n_gen``, ...) and which of its values were evaluated — as arrays, numbers and strings.
`restore()` puts it into an algorithm built and set up afresh (same operators, problem,
termination and seed), so that its next generations are those of the uninterrupted run.
No pymoo object is ever saved.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from exoopt.optimize.core.checkpoint import need, state_check
from exoopt.optimize.core.codec import CheckpointError

_VALUES = ("X", "F", "G", "H", "CV")


def _stack(values: list[Any]) -> np.ndarray | None:
    if any(v is None for v in values):
        return None
    return np.array([np.asarray(v, float) for v in values], float)


def _column(values: list[Any]) -> Any:
    """One data key over the population: an array when every value is a number, else a list."""
    if values and all(isinstance(v, bool | int | float | np.number | np.bool_) for v in values):
        return np.asarray(values)
    return [v.tolist() if isinstance(v, np.ndarray) else v for v in values]


def capture(algo: Any) -> dict[str, Any]:
    """The state of a set-up pymoo algorithm after a generation (see the module docstring)."""
    pop = list(algo.pop) if algo.pop is not None else []
    keys = sorted({k for ind in pop for k in ind.data})
    state: dict[str, Any] = {
        "n_iter": int(algo.n_iter),
        "perc": float(algo.termination.perc),
        "n_eval": int(algo.evaluator.n_eval),
        "random": algo.random_state.bit_generator.state,
        "data": {k: _column([ind.data.get(k) for ind in pop]) for k in keys},
        "evaluated": [sorted(ind.evaluated) for ind in pop],
    }
    for name in _VALUES:
        state[name] = _stack([getattr(ind, "_" + name) for ind in pop])
    return state


def restore(algo: Any, state: dict[str, Any]) -> None:
    """Put a `capture()`\\ d state into ``algo``, built and ``setup`` as the original was.

    Raises
    ------
    CheckpointError
        The state does not fit this algorithm (another population size or number of variables).
    """
    from pymoo.core.population import Population

    for key in PYMOO_KEYS:
        if key not in state:
            raise CheckpointError(f"the algorithm state has no {key!r}")
    X = state["X"]
    n_var = int(algo.problem.n_var)
    if not (isinstance(X, np.ndarray) and X.ndim == 2 and X.shape[1] == n_var and np.all(np.isfinite(X))):
        raise CheckpointError(f"the saved population is not finite designs of {n_var} variables")
    n = len(X)
    for name in _VALUES[1:]:
        v = state[name]
        if v is not None and not (isinstance(v, np.ndarray) and v.ndim == 2 and len(v) == n):
            raise CheckpointError(f"the saved population's {name} does not have {n} rows")
    data = state["data"]
    if not isinstance(data, dict) or any(len(v) != n for v in data.values()):
        raise CheckpointError(f"the saved population's data does not have {n} entries")
    if not (isinstance(state["evaluated"], list) and len(state["evaluated"]) == n):
        raise CheckpointError(f"the saved population's 'evaluated' does not have {n} entries")
    pop = Population.new(X=X)
    for i, ind in enumerate(pop):
        for name in _VALUES[1:]:
            if state[name] is not None:
                setattr(ind, "_" + name, np.array(state[name][i], float))
        for k, col in data.items():
            ind.data[k] = col[i]
        ind.evaluated = {str(e) for e in state["evaluated"][i]}
    algo.pop = pop
    algo.off = None
    algo.n_iter = int(state["n_iter"])
    algo.is_initialized = True
    algo.start_time = time.time()
    algo.termination.perc = float(state["perc"])
    algo.evaluator.n_eval = int(state["n_eval"])
    try:
        algo.random_state.bit_generator.state = state["random"]
    except (TypeError, ValueError, KeyError) as exc:
        raise CheckpointError(f"the saved random state cannot be used ({type(exc).__name__})") from None
    algo._set_optimum()


#: Fields of a pymoo algorithm's saved state.
PYMOO_KEYS = ("n_iter", "perc", "n_eval", "random", "X", "F", "G", "H", "CV", "data", "evaluated")


#: The most generations a saved algorithm can have run (the ``generations`` limit).
MAX_GENERATIONS = 100_000


def _count(v: Any, hi: int) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= hi


def _check_pymoo_state(kind: str, current: dict[str, Any]) -> None:
    """Every value of a saved DE, GA or NSGA-II state checked as if a user had typed it."""
    from exoopt.optimize.core.codec import is_type, numeric_problem, rows_problem

    algo = current["algorithm"]
    need(isinstance(algo, dict), f"the {kind} stage's algorithm state is not a mapping")
    for key in PYMOO_KEYS:
        need(key in algo, f"the {kind} stage's algorithm state has no {key!r}")
    need(_count(algo["n_iter"], MAX_GENERATIONS + 1), f"the {kind} stage's n_iter {algo['n_iter']!r} is not a count")
    need(_count(algo["n_eval"], 10**12), f"the {kind} stage's n_eval {algo['n_eval']!r} is not a count")
    perc = algo["perc"]
    need(
        isinstance(perc, int | float) and not isinstance(perc, bool) and 0.0 <= perc <= 1.0,
        f"the {kind} stage's perc {perc!r} is not a fraction",
    )
    need(isinstance(algo["random"], dict), f"the {kind} stage's random state is not a mapping")
    problem = numeric_problem("X", algo["X"], 2)
    for name in _VALUES[1:]:
        if problem is None and algo[name] is not None:
            problem = numeric_problem(name, algo[name], 2, len(algo["X"]))
    need(problem is None, f"the {kind} stage's population: {problem}")
    state = current["state"]
    need(isinstance(state, dict), f"the {kind} stage's 'state' is not a mapping")
    for key in ("n", "restart"):
        if key in state:
            need(_count(state[key], 10**12), f"the {kind} stage's state.{key} {state[key]!r} is not a count")
    if state.get("best") is not None:
        need(is_type("Evaluation")(state["best"]), f"the {kind} stage's state.best is not an evaluation")
    if state.get("bestx") is not None:
        bad = numeric_problem("state.bestx", state["bestx"], 1)
        ok = bad is None and bool(np.all(np.isfinite(state["bestx"])))
        need(ok, f"the {kind} stage's state.bestx is not a design")
    bad = rows_problem("history", current["history"])
    need(bad is None, f"the {kind} stage's {bad}")


def _fits_pymoo_state(kind: str, current: dict[str, Any], problem: Any) -> None:
    """A saved DE, GA or NSGA-II state against the problem resumed: its population and
    incumbent of the problem's number of variables (these stages search every free variable)."""
    n = int(problem.n_free)
    cols = int(current["algorithm"]["X"].shape[1])
    need(cols == n, f"the {kind} stage's population has {cols} variables, not the problem's {n}")
    bestx = current["state"].get("bestx")
    if bestx is not None:
        need(len(bestx) == n, f"the {kind} stage's state.bestx has {len(bestx)} values, not the problem's {n}")


#: Objectives of an NSGA-II stage (the first two keys of the problem's evaluation).
NSGA2_OBJECTIVES = 2


def _check_nsga2_state(kind: str, current: dict[str, Any]) -> None:
    """A saved NSGA-II state (`_check_pymoo_state`) and its lists of every design seen, ``X``,
    their objectives ``F`` and violations ``V``: one table of each per evaluated population."""
    from exoopt.optimize.core.codec import numeric_problem

    _check_pymoo_state(kind, current)
    state = current["state"]
    for key in ("X", "F", "V"):
        need(isinstance(state.get(key), list), f"the {kind} stage's state.{key} is not a list")
    need(
        len(state["X"]) == len(state["F"]) == len(state["V"]),
        f"the {kind} stage's state.X, state.F and state.V are not lists of the same length",
    )
    for i, (X, F, V) in enumerate(zip(state["X"], state["F"], state["V"], strict=True)):
        bad = numeric_problem(f"state.X[{i}]", X, 2)
        if bad is None and not np.all(np.isfinite(X)):
            bad = f"state.X[{i}] is not finite designs"
        bad = bad or numeric_problem(f"state.F[{i}]", F, 2, len(X), nan=True)
        bad = bad or numeric_problem(f"state.V[{i}]", V, 1, len(X))
        need(bad is None, f"the {kind} stage's {bad}")


def _fits_nsga2_state(kind: str, current: dict[str, Any], problem: Any) -> None:
    """A saved NSGA-II state against the problem resumed (`_fits_pymoo_state`): every design
    seen of its number of variables, with the stage's two objectives."""
    _fits_pymoo_state(kind, current, problem)
    n = int(problem.n_free)
    state = current["state"]
    F = current["algorithm"]["F"]
    if F is not None:
        need(F.shape[1] == NSGA2_OBJECTIVES, f"the {kind} stage's population has {F.shape[1]} objectives, not 2")
    for i, (X, F) in enumerate(zip(state["X"], state["F"], strict=True)):
        need(X.shape[1] == n, f"the {kind} stage's state.X[{i}] has {X.shape[1]} variables, not the problem's {n}")
        m = NSGA2_OBJECTIVES
        need(F.shape[1] == m, f"the {kind} stage's state.F[{i}] has {F.shape[1]} objectives, not the stage's {m}")


state_check("ga", ("algorithm", "state", "history"), _check_pymoo_state, _fits_pymoo_state)
state_check("nsga2", ("algorithm", "state", "history"), _check_nsga2_state, _fits_nsga2_state)


__all__ = ["capture", "restore"]

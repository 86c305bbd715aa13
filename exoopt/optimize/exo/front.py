"""ε-constraint polishing of a ROM-ε front: each target margin re-optimised for ROM, then the non-dominated filter.

NSGA-II spreads its evaluations over both objectives and the whole ε range, so its front lies
below what a single-objective run finds at a fixed ε. The polish closes the gap: for each
target ``ε_t`` on a grid over the ε bounds (every 0.05 by default) the ROM at exactly
``ε_t`` is maximised over the design angles by differential evolution (DE/rand/1/bin, scale
factor dithered in [0.5, 1] per trial vector, crossover 0.9, one-to-one survival) started
from the front's designs nearest to ``ε_t`` and from the polished designs of the targets done
before it (warm starts), the rest of the population Latin-hypercube; its best design is then
polished by a compass search on the exact count; last, a target's design is replaced by a
larger target's where that one counts more (`monotone_sweep()`). The front reported is the non-dominated set
of NSGA-II's designs and the polished ones (`exoopt.optimize.search.nsga2.nondominated()`),
so no point is dominated by another and the front's best ROM at ``ε' >= ε_t`` is at least
the polished ROM at ``ε_t``.

Because the ROM cannot rise when ε does (a larger margin only removes samples), the
polished design of a smaller target is a feasible start for a larger one and vice versa.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.core.stage_result import StageResult
from exoopt.optimize.search.evolution import de_search
from exoopt.optimize.search.pattern import pattern_search
from exoopt.optimize.search.targets import merged_front, run_targets, targets_result

if TYPE_CHECKING:
    from exoopt.optimize.core.checkpoint import Checkpoint
    from exoopt.optimize.core.pipeline import Context, State
    from exoopt.optimize.core.settings import Settings
    from exoopt.optimize.exo.problem import ExoProblem

Array = NDArray[np.float64]

#: Grid step of the target margins.
EPS_STEP = 0.05
#: The front designs that seed the DE of a target (its population and generations are the
#: ``front_population`` and ``front_generations`` settings).
WARM = 8


def eps_targets(lower: float, upper: float, step: float = EPS_STEP) -> Array:
    """Target margins ``lower, lower + step, ...`` up to ``upper`` (both ends included)."""
    n = int(np.floor((upper - lower) / step + 1e-9))
    t = lower + step * np.arange(n + 1, dtype=np.float64)
    if upper - t[-1] > 1e-9:
        t = np.append(t, upper)
    return np.round(t, 12)


def fixed_eps_problem(problem: ExoProblem, eps: float) -> ExoProblem:
    """The single-objective problem ``maximise ROM`` at ``eps`` held, over the front's design angles."""
    keep = [j for j, n in enumerate(problem.free) if n != "eps"]
    spec = dataclasses.replace(
        problem.spec,
        objective={"sense": "maximize", "terms": ["rom"]},
        bounds={k: v for k, v in problem.spec.bounds.items() if k != "eps"},
    )
    return dataclasses.replace(
        problem,
        spec=spec,
        free=tuple(problem.free[j] for j in keep),
        lower=problem.lower[keep].copy(),
        upper=problem.upper[keep].copy(),
        reference={**problem.reference, "eps": float(eps)},
        model=problem.model.replace(eps=float(eps)),
        _validation=None,
        large_sets={},
    )


def polish_target(
    problem: ExoProblem, eps: float, starts: Array, seed: int, population: int, generations: int
) -> StageResult:
    """One target: DE at ``eps`` from ``starts`` (design angles), then a compass search; ``x`` includes ``eps``."""
    t0 = time.perf_counter()
    sub = fixed_eps_problem(problem, eps)
    rng = np.random.default_rng([int(seed), round(eps * 1e6)])
    x, _, n = de_search(sub, starts, population=population, generations=generations, rng=rng)
    st = pattern_search(sub, x, step_fraction=0.02, min_fraction=1e-3, max_evaluations=1500, method="front-polish")
    full = np.empty(problem.n_free)
    j_eps = problem.free.index("eps")
    full[[j for j in range(problem.n_free) if j != j_eps]] = st.x
    full[j_eps] = eps
    ev = problem.evaluate(full[None, :])
    return StageResult(
        "front-polish", full, ev, n + st.n_evaluations, time.perf_counter() - t0, f"eps {eps:g}", [], full[None, :]
    )


def _starts(problem: ExoProblem, eps: float, X: Array, done: list[StageResult], warm: int) -> Array:
    """Design angles of the front members nearest to ``eps`` and of the targets polished so far (nearest first)."""
    j_eps = problem.free.index("eps")
    keep = [j for j in range(problem.n_free) if j != j_eps]
    order = np.argsort(np.abs(X[:, j_eps] - eps), kind="stable")[:warm]
    prev = sorted(done, key=lambda r: abs(float(r.x[j_eps]) - eps))
    rows = [r.x[keep] for r in prev] + [X[i, keep] for i in order]
    return np.array(rows).reshape(-1, len(keep))


def polish_front(
    problem: ExoProblem,
    front_X: Array,
    *,
    seed: int = 0,
    targets: Array | None = None,
    population: int,
    generations: int,
    warm: int = WARM,
    checkpoint: Checkpoint | None = None,
    stage_index: int = 0,
) -> StageResult:
    """ε-constraint polishing of a ROM-ε front (see the module docstring).

    Parameters
    ----------
    problem : ExoProblem
        A ``maximize = ["rom", "eps"]`` problem.
    front_X : ndarray, shape (k, n_free)
        The front's designs (free variables with ``eps``, surface units).
    seed : int
    targets : ndarray, optional
        Target margins (default: `eps_targets()` over the ε bounds).
    population, generations, warm : int
        DE per target, and how many front designs seed it.
    checkpoint : Checkpoint, optional
        Saved after every target (``kind`` ``"front-polish"``); a saved state of stage
        ``stage_index`` is resumed from.

    Returns
    -------
    StageResult
        ``elite``: one polished design per target (with its ``eps``), in target order; ``x``
        the one of largest ROM; ``extra["targets"]`` and ``extra["rom"]``.
    """
    t0 = time.perf_counter()
    j_eps = problem.free.index("eps")
    t = eps_targets(float(problem.lower[j_eps]), float(problem.upper[j_eps])) if targets is None else targets
    X = np.atleast_2d(np.asarray(front_X, float))

    def one(e: float, before: list[StageResult]) -> StageResult:
        return polish_target(problem, e, _starts(problem, e, X, before, warm), seed, population, generations)

    runs = run_targets(t, one, checkpoint, stage_index)
    P = monotone_sweep(problem, np.array([r.x for r in runs]))
    ev = problem.evaluate(P)
    return targets_result(
        "front-polish",
        P,
        ev,
        ev.objective,
        runs,
        time.perf_counter() - t0,
        f"{len(t)} targets, eps {t[0]:g} to {t[-1]:g}",
        {"targets": [float(e) for e in t], "rom": [float(v) for v in ev.objective]},
    )


def monotone_sweep(problem: ExoProblem, P: Array) -> Array:
    """Each target's design replaced by a larger target's when that one counts more at this target's ε.

    ``P`` ``(k, n_free)``: one polished design per target, in increasing ε. A larger margin
    only removes samples, so a design polished for a larger ε is a candidate at every smaller
    one; the sweep makes the polished ROM non-increasing in ε.
    """
    j_eps = problem.free.index("eps")
    P = P.copy()
    for k in range(len(P) - 2, -1, -1):
        Y = P[k:].copy()
        Y[:, j_eps] = P[k, j_eps]
        rom = problem.rom(Y)
        b = int(np.argmax(rom))  # first of the best: the target's own design on a tie
        P[k] = Y[b]
    return P


def rom_eps_front_rows(problem: ExoProblem, X: Array, ev: Any, selection: Any = None) -> list[dict[str, float]]:
    """The rows of ``pareto.csv``: ``rom_percent``, ``eps``, every variable, and with a selection
    set (`exoopt.optimize.exo.sample_sets.LargeSet`) each design's ``selection_rom_percent``."""
    full = problem.all_variables(X)
    sel = problem.rom(X, selection.model) if selection is not None and len(X) else None
    rows = []
    for r in range(len(X)):
        row = {"rom_percent": float(ev.objective[r]), "eps": float(full["eps"][r])}
        for n in problem.names:
            if n not in row:
                row[n] = float(full[n][r])
        if sel is not None:
            row["selection_rom_percent"] = float(sel[r])
        rows.append(row)
    return rows


class FrontPolishStage:
    """The ε-constraint polish of a ROM-ε front (``"front-polish"``), after NSGA-II: its result's
    ``elite`` holds one polished design per target ε, ``extra["pareto_front"]`` the merged,
    non-dominated front as ``pareto.csv`` rows (with each point's ROM on the selection set when
    ``selection_samples`` is not 0). Checkpointed after every target."""

    name = "front-polish"
    record = True

    def run(self, problem: Any, state: State, settings: Settings, context: Context) -> StageResult:

        nsga = state.global_stage
        st = polish_front(
            problem,
            nsga.elite,
            seed=int(settings.seed),
            population=int(settings.front_population),
            generations=int(settings.front_generations),
            checkpoint=context.checkpoint,
            stage_index=context.index,
        )
        Xf, evf = merged_front(problem, np.vstack([nsga.elite, st.elite]))
        n = int(settings.selection_samples)
        sel = problem.large_set("selection", n) if n else None
        st.extra["pareto_front"] = rom_eps_front_rows(problem, Xf, evf, sel)
        return st


__all__ = [
    "FrontPolishStage",
    "eps_targets",
    "fixed_eps_problem",
    "monotone_sweep",
    "polish_front",
    "polish_target",
    "rom_eps_front_rows",
]

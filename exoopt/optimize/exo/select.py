"""The selection stage.

The candidates of a ROM problem re-ranked on the large selection set, a short differential
evolution from them there, and the best on that set returned.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.core.stage_result import StageResult, rank_order, rows_of
from exoopt.optimize.exo.sample_sets import SEED_BASE, LargeSet, binomial_se
from exoopt.optimize.search.evolution import de_search
from exoopt.optimize.search.pattern import pattern_search

if TYPE_CHECKING:
    from exoopt.optimize.core.pipeline import Context, State
    from exoopt.optimize.core.settings import Settings
    from exoopt.optimize.exo.problem import ExoProblem

Array = NDArray[np.float64]

#: The population of the selection stage's differential evolution (its generations are the
#: ``select_generations`` setting, its polish ``select_polish``).
SELECT_POPULATION = 100
#: The polish on the selection set: compass search from this fraction of each range, down to ``POLISH_MIN``.
POLISH_STEP = 0.02


POLISH_MIN = 1e-3


POLISH_BUDGET = 1500


class SelectStage:
    """The selection stage (``"select"``): the incumbent, every recorded stage's elite and design and
    the file's reference design re-ranked on the selection set (``selection_samples`` rotations),
    a DE of ``select_generations`` generations from them on it, the best ``select_polish``
    polished there (`select_stage()`); the best on the selection set becomes the incumbent
    whatever its ROM on the training set (its result says ``replaces_incumbent``). The result's
    ``evaluation`` is on the problem's own sample set, like every stage's;
    ``extra["selection_rom_percent"]`` is the chosen design's ROM on the selection set."""

    name = "select"
    record = True

    def run(self, problem: Any, state: State, settings: Settings, context: Context) -> StageResult:
        sel = problem.large_set("selection", int(settings.selection_samples))
        assert sel is not None
        x, _ = state.incumbent()
        candidates = np.vstack(
            [
                np.asarray(x, float)[None, :],
                *(st.elite for st in state.stages if st.elite.size),
                *(st.x[None, :] for st in state.stages),
                problem.reference_x()[None, :],
            ]
        )
        st = select_stage(
            problem,
            candidates,
            sel,
            n_polish=int(settings.select_polish),
            generations=int(settings.select_generations),
            seed=int(settings.seed),
        )
        ev = problem.evaluate(st.x[None, :])
        extra = {**st.extra, "selection_rom_percent": st.objective, "replaces_incumbent": True}
        return StageResult(st.method, st.x, ev, st.n_evaluations, st.seconds, st.status, st.history, st.elite, extra)


def distinct(X: Array, atol: float = 1e-9) -> Array:
    """The rows of ``X`` with repeats (within ``atol`` in every column) removed, first kept."""
    out: list[Array] = []
    for x in np.atleast_2d(np.asarray(X, float)):
        if not any(np.allclose(x, e, rtol=0, atol=atol) for e in out):
            out.append(x)
    return np.array(out).reshape(-1, np.atleast_2d(X).shape[1])


def select_stage(
    problem: ExoProblem,
    candidates: Array,
    selection: LargeSet,
    *,
    n_polish: int,
    generations: int,
    seed: int = 0,
    polish: bool = True,
) -> StageResult:
    """Finish a ROM design on the selection set: re-rank ``candidates``, search from them, polish, return the best.

    1. The distinct candidates are ranked by their ROM on the selection set.
    2. Differential evolution (`exoopt.optimize.search.evolution.de_search`: DE/rand/1/bin, scale factor
       dithered in [0.5, 1], crossover 0.9, one-to-one survival) runs ``generations``
       generations of `SELECT_POPULATION` designs on the selection set, its population the
       best-ranked candidates (the rest Latin-hypercube), random numbers from ``seed``.
    3. The best ``n_polish`` distinct designs so far (by ROM on the selection set) are polished by a
       compass search on the selection set's exact count (steps from 2 % of each range down
       to 0.1 %, at most `POLISH_BUDGET` designs each).
    4. The design returned is the best on the selection set of every design of 1–3, so it is
       never below the best candidate there.

    Parameters
    ----------
    problem : ExoProblem
        A maximise-ROM problem (its training model is not used here).
    candidates : ndarray, shape (k, n_free)
        Free variables (surface units), e.g. the global stage's elite and every refined design.
    selection : LargeSet
    n_polish : int
        Designs polished by the compass search (0: none).
    generations : int
        Of the DE on the selection set (0: none).
    seed : int
        Of the DE's random numbers.
    polish : bool
        False: re-rank only (no DE, no compass search).

    Returns
    -------
    StageResult
        Method ``"select"``; ``x`` the best design on the selection set, ``evaluation`` its
        evaluation *on the selection set*, ``elite`` every design ranked (best first),
        ``extra["selection_rom"]`` their ROMs, ``extra["n_candidates"]`` the distinct candidates,
        ``extra["rerank_best"]`` the best candidate's ROM on the selection set before the search.
    """
    t0 = time.perf_counter()
    sel = problem.on_model(selection.model)
    C = distinct(candidates)
    ev = sel.evaluate(C)
    n_eval = len(C)
    order = rank_order(ev)
    X = [C[i] for i in order]
    roms = [float(ev.objective[i]) for i in order]  # of X, on the selection set
    rerank_best = roms[0]
    history: list[dict[str, float]] = []

    def add(x: Array, rom: float, first: bool = False) -> None:
        X.insert(0 if first else len(X), x)
        roms.insert(0 if first else len(roms), rom)
        history.append(
            {
                "generation": len(history) + 1,
                "n_evaluations": n_eval,
                "best": max(roms),
                "mean": float(np.mean(roms)),
                "n_feasible": len(roms),
                "best_violation": 0.0,
            }
        )

    if polish and generations > 0:
        rng = np.random.default_rng([int(seed), SEED_BASE["selection"]])
        x, rom, n = de_search(
            sel, C[order[:SELECT_POPULATION]], population=SELECT_POPULATION, generations=generations, rng=rng
        )
        n_eval += n
        add(x, rom, first=True)  # ahead of the candidates it ties with
    if polish and n_polish > 0:
        ranked = np.argsort(-np.array(roms), kind="stable")  # best ROM first
        starts = distinct(np.array(X)[ranked])[:n_polish]
        for x0 in starts:
            st = pattern_search(
                sel,
                x0,
                step_fraction=POLISH_STEP,
                min_fraction=POLISH_MIN,
                max_evaluations=POLISH_BUDGET,
                method="select",
            )
            n_eval += st.n_evaluations
            add(st.x, st.objective)
    R = distinct(np.array(X))
    final = sel.evaluate(R)
    order2 = rank_order(final)
    best = int(order2[0])
    searched = f", DE {generations} generations" if polish and generations > 0 else ""
    return StageResult(
        "select",
        R[best],
        rows_of(final, [best]),
        n_eval,
        time.perf_counter() - t0,
        f"{len(C)} candidates on {selection.n_human} samples{searched}, best {n_polish if polish else 0} polished",
        history,
        R[order2],
        {
            "selection_rom": [float(final.objective[i]) for i in order2],
            "n_candidates": len(C),
            "rerank_best": rerank_best,
        },
    )


def rom_on(problem: ExoProblem, x: Array, large: LargeSet) -> tuple[float, float]:
    """ROM (percent) of one design on a large set and its binomial standard error."""
    r = float(problem.rom(np.asarray(x, float)[None, :], large.model)[0])
    return r, binomial_se(r, large.n_human)


def se_of(rom_percent: float, n_human: int) -> float:
    """`binomial_se()` of one ROM, as a float (NaN for ``n_human`` 0)."""
    return math.nan if n_human < 1 else float(binomial_se(rom_percent, n_human))


__all__ = ["SelectStage", "distinct", "rom_on", "se_of", "select_stage"]

"""The polish of a cable front of WMI against GSCI: the WMI end and WMI at GSCI ≥ g, then the non-dominated filter.

NSGA-II spreads its evaluations over the whole trade-off, so its front lies below what
Mustafa et al.'s single-objective search (maximise WMI, GSCI between equal WMIs) finds at
either end. The polish closes the gap with that search's own local method:

1. targets ``g_0 = 0`` (the WMI end: WMI maximised, GSCI breaking ties, since every GSCI is at
   least 0) and ``g_1 < … < g_K`` evenly spaced over the front's GSCI range, from the GSCI
   of its best-WMI design to its largest GSCI (`gsci_targets`);
2. at each target, in that order, WMI is maximised subject to ``GSCI >= g`` (GSCI breaking
   ties, `gsci_problem`) by the modified complex search (Box; Deb 1998) whose initial
   complex holds the designs nearest to the target — the front's and the targets' done
   before, those meeting ``GSCI >= g`` first, nearest to ``g`` first — and random points for
   the rest, then by the compass search of the single-objective pipeline
   (`polish_gsci_target`);
3. each target's design is replaced by the best of the designs polished at or above it that
   meet its requirement (`best_at_or_above`), so the polished WMI cannot rise with ``g``;
4. the front reported is the non-dominated set of NSGA-II's designs and the polished ones
   ([`merged_front`][exoopt.optimize.search.targets.merged_front]), so no point is dominated by
   another and the front's best WMI at GSCI ≥ g is at least the polished WMI at ``g``.

Each target is one item of [`run_targets`][exoopt.optimize.search.targets.run_targets], the loop the
ROM-ε front's polish runs too: checkpointed after every target, resumed from the last.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.core.stage_result import Progress, StageResult, rank_order, rows_of
from exoopt.optimize.search.pattern import pattern_search
from exoopt.optimize.search.targets import merged_front, run_targets, targets_result

if TYPE_CHECKING:
    from exoopt.optimize.cable.problem import CableProblem
    from exoopt.optimize.core.checkpoint import Checkpoint
    from exoopt.optimize.core.pipeline import Context, State
    from exoopt.optimize.core.settings import Settings

Array = NDArray[np.float64]

#: GSCI targets above the WMI end.
TARGETS = 6
#: Decimals a GSCI target is rounded down to (so that the front's design at the top stays feasible).
DECIMALS = 3


def gsci_targets(lower: float, upper: float, k: int = TARGETS) -> Array:
    """``0`` (the WMI end), then ``k`` targets ``lower + (upper - lower) j / k``, ``j = 1 … k``,
    rounded down to `DECIMALS` decimals, repeats dropped (``(m,)``, increasing)."""
    if not (np.isfinite(lower) and np.isfinite(upper)):
        raise ValueError(f"the front's GSCI range {lower}..{upper} is not finite")
    g = lower + (upper - lower) * np.arange(1, k + 1) / k
    g = np.minimum(np.floor(g * 10**DECIMALS) / 10**DECIMALS, upper)
    g = g[g > 0]
    return np.unique(np.concatenate([[0.0], g]))


def gsci_problem(problem: CableProblem, g: float) -> CableProblem:
    """The single-objective problem ``maximise WMI`` (GSCI between equal WMIs, as Mustafa et al.)
    subject to ``GSCI >= g`` and the file's own requirements, over the front's variables."""
    require = dict(problem.spec.require)
    if g > 0:
        require["gsci"] = max(float(g), float(require.get("gsci", 0.0)))
    spec = dataclasses.replace(problem.spec, objective={"sense": "maximize", "terms": ["wmi"]}, require=require)
    return dataclasses.replace(problem, spec=spec)


def _complex_keys(problem: CableProblem) -> Any:
    """The complex search's keys of ``problem``: a penalty (``1e6 +`` the violation, 0 when every
    requirement is met), then the problem's lexicographic keys (as the complex stage ranks)."""

    def keys(X: Array) -> Array:
        ev = problem.evaluate(X)
        big = np.where(ev.violation > 0, 1e6 + ev.violation, 0.0)
        return np.column_stack([big, ev.keys])

    return keys


def polish_gsci_target(
    problem: CableProblem, g: float, starts: Array, seed: int, iterations: int, index: int = 0
) -> StageResult:
    """One target: the complex search at ``GSCI >= g`` from ``starts`` (``(k, n_free)``, the first
    ``min(k, n_free)`` of the initial complex of ``2 n_free`` points), then the compass search
    (``problem.polish_budget`` evaluations); the result's evaluation is the front problem's."""
    from exoopt.optimize.search.complex import complex_search

    t0 = time.perf_counter()
    sub = gsci_problem(problem, g)
    lo, hi = problem.lower.copy(), problem.upper.copy()
    hi = np.where(hi <= lo, lo + 1e-9, hi)  # a fixed variable, as the complex stage holds it
    res = complex_search(
        _complex_keys(sub),
        lo,
        hi,
        seed=np.random.default_rng([int(seed), int(index)]),
        max_iter=int(iterations),
        initial=np.asarray(starts, float).reshape(-1, problem.n_free)[: problem.n_free],
    )
    st = pattern_search(sub, res.x_best, method="cable-front-polish", max_evaluations=problem.polish_budget)
    x = st.x
    ev = problem.evaluate(x[None, :])
    return StageResult(
        "cable-front-polish",
        x,
        ev,
        res.n_evaluations + st.n_evaluations,
        time.perf_counter() - t0,
        f"gsci >= {g:g}: complex {res.status}",
        [],
        x[None, :],
    )


def warm_starts(g: float, X: Array, wmi: Array, gsci: Array, violation: Array) -> Array:
    """The rows of ``X`` ``(k, n_free)`` (designs with their ``wmi``, ``gsci`` and ``violation``,
    each ``(k,)``) in the order they seed target ``g``: those meeting ``GSCI >= g`` and the
    file's requirements first, by WMI (largest first, then GSCI), then the others, nearest to
    ``GSCI = g`` first; the first of equals kept first."""
    ok = (gsci >= g) & (violation <= 0)
    key = np.where(ok, -wmi, g - gsci)
    order = np.lexsort((np.where(ok, -gsci, 0.0), key, ~ok))
    return X[order]


def best_at_or_above(problem: CableProblem, targets: Array, P: Array) -> Array:
    """Each target's design ``P[k]`` replaced by the best (WMI, then GSCI) of ``P[k:]`` that meets
    ``GSCI >= targets[k]``, itself on a tie; ``P`` ``(m, n_free)``, one polished design per target."""
    ev = problem.evaluate(P)
    out = P.copy()
    for k in range(len(P)):
        ok = [j for j in range(k, len(P)) if ev.metrics["gsci"][j] >= targets[k] and ev.violation[j] <= 0]
        if ok:
            b = ok[int(rank_order(rows_of(ev, ok))[0])]
            out[k] = P[b]
    return out


def polish_cable_front(
    problem: CableProblem,
    front_X: Array,
    *,
    seed: int = 0,
    iterations: int = 150,
    targets: Array | None = None,
    checkpoint: Checkpoint | None = None,
    stage_index: int = 0,
    progress: Progress | None = None,
) -> StageResult:
    """The polish of a cable front (see the module docstring).

    Parameters
    ----------
    problem : CableProblem
        A ``maximize = ["wmi", "gsci"]`` problem.
    front_X : ndarray, shape (k, n_free)
        NSGA-II's front (mm).
    seed : int
    iterations : int
        Reflection steps of the complex search per target.
    targets : ndarray, optional
        GSCI targets (default: `gsci_targets` over the front's range).
    checkpoint : Checkpoint, optional
        Saved after every target; a saved state of stage ``stage_index`` is resumed from.
    progress : callable, optional
        ``progress("cable-front-polish", target number, its WMI, designs per second)`` after each target.

    Returns
    -------
    StageResult
        ``elite``: one polished design per target, in target order; ``x`` the best WMI (GSCI
        between equals); ``extra["targets"]``, ``extra["wmi"]``, ``extra["gsci"]`` per target.
    """
    t0 = time.perf_counter()
    X = np.atleast_2d(np.asarray(front_X, float))
    fev = problem.evaluate(X)
    if targets is None:
        b = int(rank_order(fev)[0])
        feas = fev.violation <= 0
        top = float(np.max(fev.metrics["gsci"][feas])) if np.any(feas) else float(fev.metrics["gsci"][b])
        targets = gsci_targets(float(fev.metrics["gsci"][b]), top)
    t = np.asarray(targets, float)
    index = {float(g): k for k, g in enumerate(t)}

    def one(g: float, before: list[StageResult]) -> StageResult:
        Y = np.vstack([np.array([r.x for r in before]).reshape(-1, problem.n_free), X])

        wmi = np.concatenate([[float(r.evaluation.metrics["wmi"][0]) for r in before], fev.metrics["wmi"]])
        gsci = np.concatenate([[float(r.evaluation.metrics["gsci"][0]) for r in before], fev.metrics["gsci"]])
        viol = np.concatenate([[float(r.evaluation.violation[0]) for r in before], fev.violation])
        starts = warm_starts(g, Y, wmi, gsci, viol)
        r = polish_gsci_target(problem, g, starts, seed, iterations, index[g])
        if progress is not None:
            progress("cable-front-polish", index[g] + 1, r.objective, r.n_evaluations / max(r.seconds, 1e-9))
        return r

    runs = run_targets(t, one, checkpoint, stage_index)
    P = best_at_or_above(problem, t, np.array([r.x for r in runs]))
    ev = problem.evaluate(P)
    wmi, gsci = ev.metrics["wmi"], ev.metrics["gsci"]
    return targets_result(
        "cable-front-polish",
        P,
        ev,
        wmi,
        runs,
        time.perf_counter() - t0,
        f"{len(t)} targets, gsci >= {t[0]:g} to {t[-1]:g}",
        {"targets": [float(g) for g in t], "wmi": [float(v) for v in wmi], "gsci": [float(v) for v in gsci]},
    )


class CableFrontPolishStage:
    """The polish of a cable front of WMI against GSCI (``"cable-front-polish"``), after NSGA-II:
    its result's ``elite`` holds one polished design per GSCI target, ``x`` the WMI end,
    ``extra["pareto_front"]`` the merged, non-dominated front as ``pareto.csv`` rows.
    Checkpointed after every target."""

    name = "cable-front-polish"
    record = True

    def run(self, problem: Any, state: State, settings: Settings, context: Context) -> StageResult:
        from exoopt.optimize.search.nsga2 import front_rows

        nsga = state.global_stage
        st = polish_cable_front(
            problem,
            nsga.elite,
            seed=int(settings.seed),
            iterations=int(settings.front_population) * int(settings.front_generations) // 4,
            checkpoint=context.checkpoint,
            stage_index=context.index,
            progress=context.progress,
        )
        Xf, evf = merged_front(problem, np.vstack([nsga.elite, st.elite]))
        st.extra["pareto_front"] = front_rows(problem, Xf, evf.keys[:, :2])
        return st


__all__ = [
    "CableFrontPolishStage",
    "best_at_or_above",
    "gsci_problem",
    "gsci_targets",
    "polish_cable_front",
    "polish_gsci_target",
    "warm_starts",
]

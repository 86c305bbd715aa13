"""Large independent sample sets for choosing and checking a ROM design, and the stage that uses them.

The global search counts reached samples on the problem's own (training) set — 30,000
rotations by default, about 5,200 of them human-feasible — because it evaluates tens of
thousands of designs. A design picked as the best of so many on one set is fitted to that set:
its ROM on other rotations is lower (the optimiser's *optimism*), and on a few problems the
training set's best lies in a basin that is a point lower elsewhere. Two further sets, each
many times larger and drawn independently of the training set and of each other, correct for it:

- the **selection set** (1,000,000 rotations by default, about 174,000 human-feasible over the
  whole space) is where the design is finished (`select_stage()`): the global stage's elite,
  every refined design and the file's design are re-ranked on it, a short differential
  evolution started from them searches on it, the best few may be polished there by a compass
  search, and the design returned is the best on it. Its rotations are a super-Fibonacci set
  turned by one random rotation
  ([`rotated_super_fibonacci_rotations`][exoopt.sampling.rotated_super_fibonacci_rotations]):
  an unbiased, randomised quasi-Monte Carlo set whose ROM varies about four times less from
  seed to seed than that of as many random rotations, so the search on it chases less noise;
- the **validation set** (as many uniformly random rotations,
  [`random_rotations`][exoopt.sampling.random_rotations]), never used to choose anything, gives
  ``validation_rom_percent`` and its binomial standard error (`binomial_se()`).

Both have seeds derived from the training set's seed (`large_set_seed()`), so they are
deterministic for a problem and seed and share no rotation with the training set (a built-in
repulsion or super-Fibonacci set, or a random one with another seed). Building one takes about a
second, so nothing is cached on disk. The task, human model, IK mode, ``eps``, clearance,
collision model and constraint set are the problem's: a task problem (A, B, a recorded task)
keeps the rotations in its own region, so its region is sampled at the same density as the
full space. Problems whose samples come from a file have no large sets (the file's rotations
are the data).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.core.stage_result import StageResult, rank_order, take
from exoopt.optimize.search.evolution import de_search
from exoopt.optimize.search.pattern import pattern_search

if TYPE_CHECKING:
    from exoopt.evaluate import RomModel
    from exoopt.optimize.core.pipeline import Context, State
    from exoopt.optimize.core.settings import Settings
    from exoopt.optimize.exo.problem import ExoProblem

Array = NDArray[np.float64]

#: Default size (rotations over the whole space) of the selection and of the validation set.
DEFAULT_LARGE_SAMPLES = 1_000_000
#: How each large set's rotations are drawn.
METHODS = {"selection": "super-fibonacci-rotated", "validation": "random"}
#: Seeds of the large sets are these plus the training set's seed.
SEED_BASE = {"selection": 1_000_003, "validation": 2_000_029}
#: How many of the best designs the selection stage polishes by default (0: none; measured, the
#: polish after the DE changes the validation ROM by less than its standard error, see
#: docs/optimisation.md).
SELECT_POLISH = 0
#: The selection stage's differential evolution: population, and generations by default (0: none).
SELECT_POPULATION = 100
SELECT_GENERATIONS = 40
#: The polish on the selection set: compass search from this fraction of each range, down to ``POLISH_MIN``.
POLISH_STEP = 0.02
POLISH_MIN = 1e-3
POLISH_BUDGET = 1500


def large_set_seed(role: str, training_seed: int) -> int:
    """The seed of the ``role`` (``"selection"`` or ``"validation"``) set of a training set's seed."""
    if role not in SEED_BASE:
        raise ValueError(f"large sample set role {role!r} is not selection or validation")
    return SEED_BASE[role] + int(training_seed)


def binomial_se(rom_percent: float | Array, n_human: int) -> Any:
    """Standard error (percentage points) of a ROM counted on ``n_human`` independent samples.

    ``100 * sqrt(p (1 - p) / n)`` with ``p = rom_percent / 100`` (the count is binomial).
    """
    if n_human < 1:
        raise ValueError(f"n_human {n_human} must be at least 1")
    p = np.asarray(rom_percent, float) / 100.0
    se = 100.0 * np.sqrt(p * (1.0 - p) / n_human)
    return float(se) if se.ndim == 0 else se


@dataclass(frozen=True)
class LargeSet:
    """One large sample set and the ROM model over it.

    Attributes
    ----------
    role : str
        ``"selection"`` or ``"validation"``.
    method : str
        How its rotations were drawn: ``"random"``
        ([`random_rotations`][exoopt.sampling.random_rotations]) or ``"super-fibonacci-rotated"``
        ([`rotated_super_fibonacci_rotations`][exoopt.sampling.rotated_super_fibonacci_rotations]).
    seed : int
    n_samples : int
        Rotations drawn over the whole space.
    model : RomModel
        The problem's model with these samples.
    """

    role: str
    method: str
    seed: int
    n_samples: int
    model: RomModel

    @property
    def n_human(self) -> int:
        """Human-feasible samples in the task (the ROM's denominator)."""
        return int(self.model.n_human)

    def info(self) -> dict[str, Any]:
        """``method``, ``seed``, ``n_samples``, ``n_human`` (as recorded in ``result.json``)."""
        return {"method": self.method, "seed": self.seed, "n_samples": self.n_samples, "n_human": self.n_human}


def training_info(problem: ExoProblem) -> dict[str, Any]:
    """The problem's own sample set as `LargeSet.info()` describes a large one."""
    o = problem.spec.options
    s = problem.model.samples
    if "samples" in o:
        return {"method": "file", "seed": None, "n_samples": s.n_samples, "n_human": s.n_human}
    return {
        "method": str(o.get("sampler", "repulsion")),
        "seed": int(o.get("seed", 0)),
        "n_samples": s.n_samples,
        "n_human": s.n_human,
    }


def build_large_set(problem: ExoProblem, role: str, n_samples: int) -> LargeSet | None:
    """The ``role`` set of ``n_samples`` rotations for ``problem`` (None when its samples come from a
    file or ``n_samples`` is 0), drawn as `METHODS` says.

    Raises
    ------
    ValueError
        ``n_samples`` negative or 1, or no human-feasible sample in the problem's task.
    """
    from exoopt.model_options import ModelOptions
    from exoopt.sampling.so3 import random_rotations, rotated_super_fibonacci_rotations

    if n_samples < 0 or n_samples == 1:
        raise ValueError(f"{role}_samples {n_samples} must be 0 (off) or at least 2")
    o = problem.spec.options
    if n_samples == 0 or "samples" in o:
        return None
    seed = large_set_seed(role, int(o.get("seed", 0)))
    opts = ModelOptions.from_mapping({k: v for k, v in o.items() if k not in ("task_file",)})
    if "task_file" in o:
        opts = dataclasses.replace(opts, task_file=str(problem.spec.resolve(o["task_file"])))
    draw = rotated_super_fibonacci_rotations if METHODS[role] == "super-fibonacci-rotated" else random_rotations
    samples = opts.sample_set(draw(int(n_samples), seed))
    if samples.n_human == 0:
        raise ValueError(f"the {role} set of {n_samples} rotations holds no human-feasible sample of the task")
    model = problem.model.replace(samples=samples)
    return LargeSet(role, METHODS[role], seed, int(n_samples), model)


def large_set(problem: ExoProblem, role: str, n_samples: int) -> LargeSet | None:
    """[`build_large_set`][exoopt.optimize.exo.sample_sets.build_large_set], built once per problem, role and size."""
    cache: dict[tuple[str, int], LargeSet | None] = problem.__dict__.setdefault("_large_sets", {})
    if (role, n_samples) not in cache:
        cache[(role, n_samples)] = build_large_set(problem, role, n_samples)
    return cache[(role, n_samples)]


def sample_sets(problem: ExoProblem, settings: Settings | None, x: Array) -> dict[str, dict[str, Any]]:
    """Each sample set's method, seed, size and human-feasible count with the ROM of ``x`` on it and
    its binomial standard error: ``training`` (the problem's own), and with ``settings`` the
    ``selection`` set (of a maximise-ROM problem) and the ``validation`` set when their sizes are not 0."""
    X = np.asarray(x, float)[None, :]
    tr = training_info(problem)
    r = float(problem.rom(X)[0])
    out = {"training": {**tr, "rom_percent": r, "rom_se": float(binomial_se(r, tr["n_human"]))}}
    if settings is None:
        return out
    sizes = {"selection": settings.selection_samples if problem.sense == "maximize" else 0}
    sizes["validation"] = settings.validation_samples
    for role, n in sizes.items():
        large = large_set(problem, role, int(n)) if n else None
        if large is not None:
            r = float(problem.rom(X, large.model)[0])
            out[role] = {**large.info(), "rom_percent": r, "rom_se": float(binomial_se(r, large.n_human))}
    return out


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
        sel = large_set(problem, "selection", int(settings.selection_samples))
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


def on_model(problem: ExoProblem, model: RomModel) -> ExoProblem:
    """The same problem counted on another model's samples (for searches on a large set)."""
    return dataclasses.replace(problem, model=model, _validation=None)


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
    n_polish: int = SELECT_POLISH,
    generations: int = SELECT_GENERATIONS,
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
    sel = on_model(problem, selection.model)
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
        take(final, [best]),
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


__all__ = [
    "DEFAULT_LARGE_SAMPLES",
    "LargeSet",
    "SelectStage",
    "binomial_se",
    "build_large_set",
    "distinct",
    "large_set",
    "large_set_seed",
    "on_model",
    "rom_on",
    "sample_sets",
    "select_stage",
    "training_info",
]

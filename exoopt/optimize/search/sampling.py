"""Designs evaluated as given.

Scrambled Sobol points and regular grids over the bounds, in resumable blocks (`run_sample`).
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.core.checkpoint import done_of, state_check
from exoopt.optimize.core.codec import CheckpointError, is_type
from exoopt.optimize.core.problem import Evaluation, Problem
from exoopt.optimize.core.stage_result import Progress, StageResult, rank_order, ranks_ahead, rows_of
from exoopt.optimize.search.population import concat_evaluations, elite_of, population_stats, record_generation

if TYPE_CHECKING:
    from exoopt.optimize.core.checkpoint import Checkpoint
    from exoopt.parallel import Executor

Array = NDArray[np.float64]


def sobol_points(problem: Problem, n: int, seed: int) -> Array:
    """``n`` scrambled Sobol points in the bounds (scipy.stats.qmc), shape ``(n, n_free)``."""
    from scipy.stats import qmc

    m = max(1, int(np.ceil(np.log2(max(n, 1)))))
    pts = qmc.Sobol(d=problem.n_free, scramble=True, seed=seed).random_base2(m)[:n]
    return qmc.scale(pts, problem.lower, problem.upper) if problem.n_free else pts


def _sample_block(problem: Problem, item: tuple[Array, int, bool]) -> dict[str, Any]:
    """One work item of `run_sample()`: a block's best design, its ``n_top`` best and its statistics."""
    X, n_top, keep = item
    ev = problem.evaluate(X)
    order = rank_order(ev)
    j = int(order[0])
    top = order[:n_top]
    return {
        "n": len(X),
        "x": X[j].copy(),
        "cand": rows_of(ev, [j]),
        "top_x": X[top],
        "top_ev": rows_of(ev, top),
        "stats": population_stats(ev),
        "all": ev if keep else None,
    }


def run_sample(
    problem: Problem,
    X: Array,
    method: str,
    *,
    n_elite: int = 10,
    chunk: int = 20_000,
    progress: Progress | None = None,
    executor: Executor | None = None,
    checkpoint: Checkpoint | None = None,
    stage_index: int = 0,
    keep: bool = False,
    resumed: dict[int, dict[str, Any]] | None = None,
) -> StageResult:
    """Evaluate a given set of designs (Sobol starts, a grid) in blocks of ``chunk``; the best and the elite.

    The blocks are the work items of ``executor`` (in any order; they are combined in
    order, so the result and the history do not depend on the backend). With a
    ``checkpoint``, every finished block is saved and a resumed run evaluates only the
    blocks not yet done. ``keep=True`` also returns every design's evaluation, in
    ``extra["evaluation"]`` (with a checkpoint, each block's is saved beside it).
    ``resumed`` holds the saved blocks already checked by `resumed_blocks` (a command that
    checks them before it reports anything); the others are checked here.
    """
    from exoopt.optimize.core.resumable import run_resumable

    t0 = time.perf_counter()
    n_blocks = max(1, math.ceil(len(X) / chunk))
    best_x: Array | None = None
    best: Evaluation | None = None
    elites: list[Array] = []
    elite_ev: Evaluation | None = None
    history: list[dict[str, float]] = []
    parts: list[Evaluation] = []
    n = 0

    def fold(b: int, r: dict[str, Any]) -> None:
        nonlocal best, best_x, elite_ev, n
        n += r["n"]
        if best is None or ranks_ahead(r["cand"], best):
            best, best_x = r["cand"], r["x"]
        elites.append(r["top_x"])
        elite_ev = r["top_ev"] if elite_ev is None else concat_evaluations([elite_ev, r["top_ev"]])
        if keep:
            parts.append(r["all"])
        record_generation(history, b + 1, n, r["cand"], best, stats=r["stats"])
        if progress is not None:
            progress(method, b + 1, float(best.objective[0]), n / max(time.perf_counter() - t0, 1e-9))

    def restore(b: int, r: dict[str, Any]) -> dict[str, Any]:
        if resumed is not None and b in resumed:
            return resumed[b]
        return restore_block(problem, X, b, r, chunk=chunk, checkpoint=checkpoint, keep=keep)

    def arrived(b: int, r: dict[str, Any]) -> None:
        """A kept block's evaluation goes to its own file (the checkpoint holds the rest)."""
        if checkpoint is not None and keep:
            checkpoint.save_block(b, r["all"])

    run_resumable(
        _sample_block,
        problem,
        [(X[b * chunk : (b + 1) * chunk], n_elite * 4, keep) for b in range(n_blocks)],
        kind="sample",
        index=stage_index,
        executor=executor,
        checkpoint=checkpoint,
        fold=fold,
        restore=restore,
        arrived=arrived,
        saved=lambda done: {i: {**v, "all": None} for i, v in done.items()},
    )
    assert best is not None and best_x is not None and elite_ev is not None
    elite = elite_of(np.vstack(elites), elite_ev, n_elite)
    extra = {"evaluation": concat_evaluations(parts)} if keep else {}
    return StageResult(method, best_x, best, n, time.perf_counter() - t0, f"{n} designs", history, elite, extra)


def restore_block(
    problem: Problem, X: Array, b: int, r: dict[str, Any], *, chunk: int, checkpoint: Checkpoint | None, keep: bool
) -> dict[str, Any]:
    """Block ``b``'s saved summary ``r`` of `run_sample` over ``X``, checked against the designs
    its index implies (`check_block`), with its evaluation read back from its file when kept
    (`check_kept_block`)."""
    designs = X[b * chunk : (b + 1) * chunk]
    check_block(problem, b, designs, r, checkpoint)
    if keep and checkpoint is not None:
        ev = checkpoint.load_block(b)
        if not is_type("Evaluation")(ev) or len(ev.objective) != len(designs):
            raise CheckpointError(f"{_where(checkpoint)}: block {b:06d} does not hold one row per design")
        check_kept_block(b, designs, r, ev, checkpoint)
        return {**r, "all": ev}
    return r


def resumed_blocks(
    problem: Problem,
    X: Array,
    *,
    chunk: int,
    checkpoint: Checkpoint | None,
    stage_index: int = 0,
    keep: bool = False,
) -> dict[int, dict[str, Any]]:
    """Every block of `run_sample` over ``X`` that ``checkpoint`` holds as done, checked
    (`restore_block`): a command calls it before it reports anything, so that a refused block
    is the only line it prints, and hands the result to `run_sample` (``resumed``).

    Raises
    ------
    CheckpointError
        A block that is not the one its place in ``X`` implies, naming the folder and the block.
    """
    saved = checkpoint.running(stage_index, "sample") if checkpoint is not None else None
    if saved is None:
        return {}
    return {
        b: restore_block(problem, X, b, r, chunk=chunk, checkpoint=checkpoint, keep=keep)
        for b, r in saved["done"].items()
    }


#: The largest grid step of an exoskeleton problem (degrees), as for the built-in grid.
MAX_EXO_STEP_DEG = 180.0


def check_grid(problem: Problem, step: float, what: str = "optimizer.step") -> None:
    """Refuse a grid that would not search every bounded variable or is too large.

    Parameters
    ----------
    problem : Problem
        Its free variables' bounds (surface units: degrees, mm, ε unitless).
    step : float
        The grid step, the same for every variable.
    what : str
        How the message names the step (``"--step"``, ``"optimizer.step"``).

    Raises
    ------
    ProblemError
        A step that is not positive, above `MAX_EXO_STEP_DEG` for the exoskeleton, wider
        than a variable's range (the grid would hold its lower bound only), or a grid of more
        than `exoopt.grids.MAX_GRID_POINTS` designs.
    """
    from exoopt.grids import MAX_GRID_POINTS, grid_size
    from exoopt.optimize.core.schema import ProblemError

    if not (math.isfinite(step) and step > 0):
        raise ProblemError(f"{what} {step:g} must be a positive number")
    if getattr(problem, "mechanism", None) == "exo" and step > MAX_EXO_STEP_DEG:
        raise ProblemError(f"{what} {step:g} must be between 1 and {MAX_EXO_STEP_DEG:g} degrees")
    for name, lo, hi in zip(problem.free, problem.lower, problem.upper, strict=True):
        if hi > lo and step > hi - lo + 1e-9:
            raise ProblemError(
                f"{what} {step:g} is wider than the range of {name} ({lo:g} to {hi:g}): the grid would search "
                f"{name} = {lo:g} only; give a step of at most {hi - lo:g}, or equal bounds to fix {name}"
            )
    n = grid_size(problem.lower, problem.upper, step)
    if n > MAX_GRID_POINTS:
        raise ProblemError(
            f"{what} {step:g} gives {n:,} designs; use a larger step (at most {MAX_GRID_POINTS:,} designs)"
        )


def grid_points(problem: Problem, step: float) -> Array:
    """Every free variable from its lower bound in ``step`` increments up to its upper bound.

    Shape ``(grid_size(problem.lower, problem.upper, step), n_free)``, the last variable varying
    fastest; check it first with `check_grid` (no allocation).
    """
    from exoopt.grids import grid_axis, product_grid

    axes = [grid_axis(float(lo), float(hi), step) for lo, hi in zip(problem.lower, problem.upper, strict=True)]
    return product_grid(axes).reshape(-1, problem.n_free)


def _where(checkpoint: Checkpoint | None) -> str:
    return f"--resume {str(checkpoint.folder)!r}" if checkpoint is not None else "checkpoint"


def check_block(problem: Problem, b: int, designs: Array, r: dict[str, Any], checkpoint: Checkpoint | None) -> None:
    """Refuse a saved block summary that is not of the designs ``designs`` its index ``b`` implies.

    Its count must be theirs, its best design and elite must be among them, and its best
    design's figures must be what evaluating it gives now (one evaluation per block): a block
    moved, swapped or edited is one `CheckpointError` naming the folder and the block.
    """
    where = f"{_where(checkpoint)}: block {b}"
    if not (isinstance(r["n"], int) and not isinstance(r["n"], bool) and r["n"] == len(designs)):
        raise CheckpointError(f"{where} counts {r['n']!r} designs, not the {len(designs)} of its place in the grid")
    x, top = r["x"], r["top_x"]
    shape_ok = isinstance(x, np.ndarray) and x.shape == (designs.shape[1],)
    shape_ok = shape_ok and isinstance(top, np.ndarray) and top.ndim == 2 and top.shape[1:] == designs.shape[1:]
    if not shape_ok or not all(np.any(np.all(designs == row, axis=1)) for row in (x, *top)):
        raise CheckpointError(f"{where}: its best designs are not among the designs of its place in the grid")
    again = problem.evaluate(x[None, :]).objective
    saved = r["cand"].objective
    if saved.shape != again.shape or not np.allclose(saved, again, rtol=1e-9, atol=1e-12, equal_nan=True):
        raise CheckpointError(f"{where}: its best design's objective {saved.tolist()} is not what it evaluates to")


def _same(a: Any, b: Any) -> bool:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.shape == b.shape and bool(np.all((a == b) | (np.isnan(a) & np.isnan(b))))


def check_kept_block(b: int, designs: Array, r: dict[str, Any], ev: Evaluation, checkpoint: Checkpoint | None) -> None:
    """Refuse a block's kept file (every design's figures) that is not the one its summary was
    made from: its statistics (mean objective, feasible count) and the figures of the summary's
    best designs must be those of the file's rows of the same designs, so a file of another
    block (blocks swapped, their hashes updated) or an edited one is one `CheckpointError`
    naming the folder and the block (the summary itself is checked by `check_block`)."""
    where = f"{_where(checkpoint)}: block {b}"
    bad = CheckpointError(f"{where}: its file does not hold the figures of its designs (moved, swapped or edited)")
    stats, top = r["stats"], r["top_ev"]
    if not (isinstance(stats, tuple | list) and len(stats) == 2 and is_type("Evaluation")(top)):
        raise bad
    mean, n_feasible = population_stats(ev)
    if n_feasible != stats[1] or not _same(mean, stats[0]):
        raise bad
    for i, row in enumerate((r["x"], *r["top_x"])):
        j = int(np.flatnonzero(np.all(designs == row, axis=1))[0])  # among them: check_block
        saved = r["cand"] if i == 0 else rows_of(top, [i - 1])
        if not (_same(ev.objective[j], saved.objective[0]) and _same(ev.violation[j], saved.violation[0])):
            raise bad


#: Fields of a finished block's summary (`run_sample`'s work item).
_SAMPLE_KEYS = ("n", "x", "cand", "top_x", "top_ev", "stats")
state_check(
    "sample",
    ("done",),
    done_of(
        "a block's summary",
        lambda v: isinstance(v, dict) and all(k in v for k in _SAMPLE_KEYS) and is_type("Evaluation")(v["cand"]),
    ),
)

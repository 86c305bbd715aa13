"""``optimize(problem, seed=...)``: global search, refinement, polish and validation of one problem.

Stages, per kind of problem (every stage is recorded in ``OptimizeResult.stages``):

- *maximise ROM* (exoskeleton): a global stage (differential evolution by default, population
  100 for 500 generations; Carmichael & Liu's GA, multistart, grid or the complex method on request)
  over the exact counting kernel; IPOPT refinement of a smooth surrogate of the count from
  the global stage's elite (a refined design is accepted only if its exact count is at least
  the incumbent's); a compass search on the exact count; the best design is then evaluated
  on an independent sample set (validation).
- *minimise an expression* with ``reached_percent`` (exoskeleton): a GA with the requirement
  as a constraint; with ``reached_percent = 100`` IPOPT solves ``min f s.t. g_ij >= m_i`` for
  every required sample and constraint by an exchange method from the GA's best designs and
  Sobol starts; the result is verified by the exact kernel.
- *cable problems*: the modified complex search of Mustafa et al. (default), or a GA, then a
  compass search.
- *Pareto fronts* (``maximize = ["rom", "eps"]`` or ``["wmi", "gsci"]``): NSGA-II.

A design replaces the incumbent only when it ranks ahead of it by the exact evaluation, so
a failed refinement never makes the answer worse.
"""

from __future__ import annotations

import math
import platform
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.problem import Evaluation, ExoProblem, Problem
from exoopt.optimize.stages import (
    Progress,
    StageResult,
    better,
    grid_points,
    pattern_search,
    run_ga,
    run_sample,
    sobol_points,
    take,
)

if TYPE_CHECKING:
    from exoopt.optimize.checkpoint import Checkpoint
    from exoopt.parallel import Executor

Array = NDArray[np.float64]


#: Global-stage designs that start the hard-margin refinement (beside ``starts`` Sobol points).
HARD_ELITE = 3
#: Evaluations of the final compass search (a cable design costs ~500 times an exoskeleton design).
POLISH_BUDGET = {"exo": 4000, "cable": 160}


def default_settings(problem: Problem) -> dict[str, Any]:
    """The ``[optimizer]`` defaults for a problem's objective."""
    if problem.is_pareto:
        return {
            "method": "nsga2",
            "population": 100,
            "generations": 100,
            "refine": False,
            "seed": 0,
            "elite": 10,
            "starts": 1,
            "step": 10.0,
        }
    from exoopt.optimize.cable_task import CableTaskProblem

    if isinstance(problem, CableTaskProblem):
        # the global stage only seeds IPOPT, which does the fine work on every pose
        return {
            "method": "complex",
            "population": 24,
            "generations": 10,
            "refine": True,
            "seed": 0,
            "elite": 3,
            "starts": 3,
            "step": 25.0,
        }
    if problem.mechanism == "cable":
        return {
            "method": "complex",
            "population": 40,
            "generations": 25,
            "refine": True,
            "seed": 0,
            "elite": 4,
            "starts": 4,
            "step": 25.0,
        }
    if problem.sense == "minimize":
        return {
            "method": "ga",
            "population": 200,
            "generations": 50,
            "refine": True,
            "seed": 0,
            "elite": 6,
            "starts": 3,
            "step": 10.0,
        }
    return {
        "method": "de",
        "population": 100,
        "generations": 500,
        "refine": True,
        "seed": 0,
        "elite": 5,
        "starts": 32,
        "step": 10.0,
    }


def settings_for(problem: Problem, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Defaults, then the file's ``[optimizer]``, then ``overrides`` (command line), validated."""
    s = default_settings(problem)
    s.update(problem.spec.optimizer)
    for k, v in (overrides or {}).items():
        if v is not None:
            s[k] = v
    from exoopt.optimize.schema import METHODS

    if s["method"] not in METHODS[problem.mechanism]:
        raise ValueError(f"method {s['method']!r} is not one of {', '.join(METHODS[problem.mechanism])}")
    if problem.is_pareto != (s["method"] == "nsga2"):
        raise ValueError(f"method {s['method']!r}: a Pareto objective takes nsga2 and only it takes nsga2")
    from exoopt.optimize.schema import OPTIMIZER_LIMITS

    for k, (lo, hi) in OPTIMIZER_LIMITS.items():
        if k in s and int(s[k]) < lo:
            raise ValueError(f"{k} {s[k]} must be at least {lo}")
        if k in s and int(s[k]) > hi:
            raise ValueError(f"{k} {s[k]} must be at most {hi:,}")
    if s["method"] == "nsga2":
        need, have = nsga2_memory(int(s["population"])), physical_memory()
        if have is not None and need > have // 2:
            raise ValueError(
                f"population {s['population']:,} does not fit in memory for nsga2: sorting "
                f"{2 * int(s['population']):,} designs by dominance takes about {need / 2**30:,.0f} GiB, "
                f"this machine has {have / 2**30:,.0f} GiB"
            )
    return s


def nsga2_memory(population: int) -> int:
    """Bytes NSGA-II's non-dominated sorting may take for ``population``: a dominance matrix of
    the parents and offspring, ``(2 population)^2`` 8-byte entries (an upper estimate)."""
    return 8 * (2 * population) ** 2


def physical_memory() -> int | None:
    """This machine's memory in bytes, or None where the system does not say."""
    import os

    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


@dataclass
class OptimizeResult:
    """What [`optimize()`][exoopt.optimize.optimize] found (surface units throughout; see ``to_dict`` for the JSON)."""

    problem: Problem
    status: str
    x: Array
    evaluation: Evaluation
    reference: dict[str, Any]
    stages: list[StageResult]
    settings: dict[str, Any]
    seconds: float
    validation_rom_percent: float | None = None
    min_margins: dict[str, float] = field(default_factory=dict)
    margin_units: dict[str, str] = field(default_factory=dict)
    violations: dict[str, Any] = field(default_factory=dict)
    pareto: list[dict[str, float]] = field(default_factory=list)
    history: list[dict[str, Any]] = field(default_factory=list)

    @property
    def design(self) -> dict[str, float]:
        return self.problem.design_dict(self.x)

    @property
    def objective(self) -> float:
        return float(self.evaluation.objective[0])

    @property
    def n_evaluations(self) -> int:
        return int(sum(s.n_evaluations for s in self.stages))

    @property
    def exit_status(self) -> int:
        """0 when the design meets every requirement, 1 when none was found."""
        return 0 if self.status in ("optimal", "feasible") else 1

    def metrics(self) -> dict[str, float]:
        return {k: float(v[0]) for k, v in self.evaluation.metrics.items()}

    def to_dict(self) -> dict[str, Any]:
        from exoopt import __version__

        p = self.problem
        d: dict[str, Any] = {
            "status": self.status,
            "problem": str(p.spec.path) if p.spec.path else None,
            "description": p.spec.description,
            "objective_name": _objective_name(p),
            "objective": self.objective,
            "design": _rounded(self.design),
            **self.metrics(),
            "reference": self.reference,
        }
        if p.mechanism == "exo":
            d["validation_rom_percent"] = self.validation_rom_percent
            d["min_margins"] = self.min_margins
            d["margin_units"] = self.margin_units
        if p.spec.require:
            d["require"] = dict(p.spec.require)
        from exoopt.optimize.cable_task import CableTaskProblem

        if isinstance(p, CableTaskProblem):
            from exoopt.optimize.cable_nlp import task_report

            d.update(task_report(p, self.stages))
        if self.violations:
            d["violations"] = self.violations
        if p.spec.published:
            d["published"] = dict(p.spec.published)
        d["bounds"] = {n: [float(lo), float(hi)] for n, lo, hi in zip(p.free, p.lower, p.upper, strict=True)}
        d["stages"] = [_stage_dict(s) for s in self.stages]
        d["model"] = model_dict(p)
        d["optimizer"] = self.settings
        d["n_evaluations"] = self.n_evaluations
        d["seconds"] = round(self.seconds, 3)
        d["seed"] = int(self.settings["seed"])
        if self.pareto:
            d["pareto"] = self.pareto
        d["versions"] = versions(__version__)
        return d


def _rounded(d: dict[str, float]) -> dict[str, float]:
    return {k: round(float(v), 10) for k, v in d.items()}


def _objective_name(p: Problem) -> str:
    t = p.terms
    return f"{p.sense} {t}" if isinstance(t, str) else f"{p.sense} {', '.join(t)}"


def _stage_dict(s: StageResult) -> dict[str, Any]:
    return {
        "method": s.method,
        "best": float(s.evaluation.objective[0]),
        "best_violation": float(s.evaluation.violation[0]),
        "evaluations": int(s.n_evaluations),
        "seconds": round(s.seconds, 3),
        "status": s.status,
        **({"solver": s.extra["solver"]} if "solver" in s.extra else {}),
    }


def versions(exoopt_version: str) -> dict[str, str]:
    import casadi
    import numpy
    import scipy

    out = {
        "exoopt": exoopt_version,
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "casadi": str(getattr(casadi, "__version__", "unknown")),
    }
    try:
        import pymoo

        out["pymoo"] = pymoo.__version__
    except ImportError:  # pragma: no cover
        pass
    return out


def model_dict(p: Problem) -> dict[str, Any]:
    """The model in effect, as reported in ``result.json``."""
    if isinstance(p, ExoProblem):
        m = p.model
        return {
            "mechanism": "exo",
            "mode": m.mode,
            "eps": None if "eps" in p.free else m.eps,
            "clearance": m.clearance_deg,
            "task": m.samples.task_name,
            "n_samples": m.samples.n_samples,
            "n_human": m.samples.n_human,
            "collision": m.collision.to_dict(),
            "constraints": list(m.constraints.names) if m.constraints is not None else None,
        }
    return p.model_dict()  # type: ignore[attr-defined, no-any-return]


# ---------------------------------------------------------------------------------------------
def optimize(
    problem: Problem,
    seed: int | None = None,
    *,
    method: str | None = None,
    population: int | None = None,
    generations: int | None = None,
    starts: int | None = None,
    refine: bool | None = None,
    progress: Progress | None = None,
    executor: Executor | None = None,
    checkpoint: Checkpoint | None = None,
) -> OptimizeResult:
    """Find the best design of ``problem`` (see the module docstring for the stages).

    Parameters
    ----------
    problem : Problem
        From [`Problem.from_toml()`][exoopt.optimize.Problem.from_toml].
    seed : int, optional
        Overrides ``[optimizer] seed``; the same problem and seed give the same result.
    method, population, generations, starts, refine : optional
        Override the file's ``[optimizer]`` table.
    progress : callable, optional
        ``progress(stage, generation, best, designs_per_second)``.
    executor : Executor, optional
        Where the populations, grid blocks, multistart starts and IPOPT starts are
        evaluated (`exoopt.parallel`; default: this process). Every backend gives the
        same result.
    checkpoint : Checkpoint, optional
        Saved after every generation, block and start and after every stage
        (`exoopt.optimize.checkpoint`); a resumed checkpoint's finished stages are
        taken from it and its running stage continues where it stopped, so the result is
        that of an uninterrupted run.

    Returns
    -------
    OptimizeResult

    Raises
    ------
    Interrupted
        A signal asked to stop (see `exoopt.optimize.checkpoint.stop_on_signals()`),
        after the checkpoint was written.
    """
    s = settings_for(
        problem,
        {
            "seed": seed,
            "method": method,
            "population": population,
            "generations": generations,
            "starts": starts,
            "refine": refine,
        },
    )
    t0 = time.perf_counter()
    stages: list[StageResult] = []
    ck = checkpoint

    def staged(run: Any) -> StageResult:
        """Stage number ``len(stages)``: from the checkpoint when it finished there, else run."""
        i = len(stages)
        if ck is not None and i < len(ck.stages):
            st: StageResult = ck.stages[i]
        else:
            st = run(i)
            if ck is not None:
                ck.stage_done(st)
        stages.append(st)
        return st

    if problem.is_pareto:
        from exoopt.optimize.pareto import run_nsga2

        def pareto(i: int) -> StageResult:
            st, front = run_nsga2(
                problem,
                population=int(s["population"]),
                generations=int(s["generations"]),
                seed=int(s["seed"]),
                progress=progress,
                executor=executor,
                checkpoint=ck,
                stage_index=i,
            )
            st.extra["pareto_front"] = front
            return st

        st = staged(pareto)
        return _finish(problem, st.x, st.evaluation, stages, s, t0, pareto=st.extra["pareto_front"])

    glob = staged(lambda i: _global_stage(problem, s, progress, executor, ck, i))
    x, ev = glob.x, glob.evaluation

    from exoopt.optimize.cable_task import CableTaskProblem

    if isinstance(problem, CableTaskProblem):
        from exoopt.optimize.cable_nlp import refine_task_stage, task_starts, verification_stage

        if s["refine"]:
            starts0 = task_starts(problem, glob, int(s["starts"]), int(s["seed"]))
            st = staged(lambda i: refine_task_stage(problem, starts0, executor=executor, checkpoint=ck, stage_index=i))
            if better(st.evaluation, ev):
                x, ev = st.x, st.evaluation
        staged(lambda i: verification_stage(problem, x))
        return _finish(problem, x, ev, stages, s, t0)

    if s["refine"]:
        for run_refinement in _refinements(problem, glob, s, progress, executor, ck):
            st = staged(run_refinement)
            if better(st.evaluation, ev):
                x, ev = st.x, st.evaluation
    polish = staged(
        lambda i: pattern_search(problem, x, method="pattern", max_evaluations=POLISH_BUDGET[problem.mechanism])
    )
    if better(polish.evaluation, ev):
        x, ev = polish.x, polish.evaluation
    return _finish(problem, x, ev, stages, s, t0)


def _global_stage(
    problem: Problem,
    s: dict[str, Any],
    progress: Progress | None,
    executor: Executor | None = None,
    ck: Checkpoint | None = None,
    index: int = 0,
) -> StageResult:
    method = s["method"]
    seed = int(s["seed"])
    n_elite = int(s["elite"])
    if method in ("ga", "de"):
        return run_ga(
            problem,
            population=int(s["population"]),
            generations=int(s["generations"]),
            seed=seed,
            n_elite=n_elite,
            progress=progress,
            executor=executor,
            checkpoint=ck,
            stage_index=index,
            algorithm=method,
        )
    if method == "grid":
        X = grid_points(problem, float(s["step"]))
        return run_sample(
            problem, X, "grid", n_elite=n_elite, progress=progress, executor=executor, checkpoint=ck, stage_index=index
        )
    if method == "multistart":
        return _multistart(problem, s, progress, executor, ck, index)
    if method == "complex":
        return _complex(problem, s, progress, executor, ck, index)
    raise ValueError(f"unknown method {method!r}")  # pragma: no cover - validated before


def _start(problem: Problem, x0: Array) -> StageResult:
    """One work item of the multistart stage: a compass search from ``x0``."""
    return pattern_search(problem, x0, step_fraction=0.1, max_evaluations=600, method="multistart")


def _multistart(
    problem: Problem,
    s: dict[str, Any],
    progress: Progress | None,
    executor: Executor | None = None,
    ck: Checkpoint | None = None,
    index: int = 0,
) -> StageResult:
    """Scrambled Sobol starts, each polished by a compass search on the exact objective (one work item each)."""
    from exoopt.parallel import SerialExecutor

    t0 = time.perf_counter()
    n = int(s["starts"])
    X0 = sobol_points(problem, n, int(s["seed"]))
    saved = ck.running(index, "multistart") if ck is not None else None
    done: dict[int, StageResult] = dict(saved["done"]) if saved is not None else {}
    runs: list[StageResult] = []
    n_eval = 0
    best: StageResult | None = None
    history: list[dict[str, float]] = []

    def fold() -> None:
        nonlocal n_eval, best
        while len(runs) in done:
            r = done[len(runs)]
            n_eval += r.n_evaluations
            runs.append(r)
            if best is None or better(r.evaluation, best.evaluation):
                best = r
            history.append(
                {
                    "generation": len(runs),
                    "n_evaluations": n_eval,
                    "best": best.objective,
                    "mean": float(np.mean([q.objective for q in runs])),
                    "n_feasible": sum(q.violation <= 0 for q in runs),
                    "best_violation": best.violation,
                }
            )
            if progress is not None:
                progress("multistart", len(runs), best.objective, n_eval / max(time.perf_counter() - t0, 1e-9))

    fold()
    todo = [i for i in range(n) if i not in done]
    for k, r in (executor or SerialExecutor()).imap(_start, problem, [X0[i] for i in todo]):
        done[todo[k]] = r
        fold()
        if ck is not None:
            ck.step({"index": index, "kind": "multistart", "done": done})
    assert best is not None
    order = sorted(range(len(runs)), key=lambda i: (runs[i].violation, tuple(runs[i].evaluation.keys[0])))
    elite = np.array([runs[i].x for i in order[: int(s["elite"])]])
    return StageResult(
        "multistart", best.x, best.evaluation, n_eval, time.perf_counter() - t0, f"{n} starts", history, elite
    )


def _complex_restart(
    problem: Problem, item: tuple[Array, Array, int, int], progress: Progress | None = None, t0: float = 0.0
) -> tuple[Any, int, list[dict[str, float]]]:
    """One work item of the complex stage: one restart; ``(result, evaluations, history rows)``."""
    from exoopt.optimize.complex import complex_search, lex_order

    lo, hi, seed, max_iter = item
    count = {"n": 0}

    def keys(X: Array) -> Array:
        ev = problem.evaluate(X)
        count["n"] += len(X)
        big = np.where(ev.violation > 0, 1e6 + ev.violation, 0.0)
        return np.column_stack([big, ev.keys])

    sign = -1.0 if problem.sense == "maximize" else 1.0
    rows: list[dict[str, float]] = []

    def cb(it: int, pts: Array, k: Array) -> None:
        # one history row per iteration: column 0 of the keys is the penalty, column 1 the objective
        feasible = k[:, 0] == 0.0
        b = lex_order(k)[0]
        rows.append(
            {
                "n_evaluations": count["n"],
                "best": sign * float(k[b, 1]) if feasible[b] else float("nan"),
                "mean": sign * float(k[feasible, 1].mean()) if np.any(feasible) else float("nan"),
                "n_feasible": int(np.count_nonzero(feasible)),
                "best_violation": float(k[b, 0] - 1e6) if not feasible[b] else 0.0,
            }
        )
        if progress is not None:
            progress(
                "complex",
                it,
                float(-k[:, 1].min() if problem.sense == "maximize" else k[:, 1].min()),
                count["n"] / max(time.perf_counter() - t0, 1e-9),
            )

    res = complex_search(keys, lo, hi, seed=seed, max_iter=max_iter, callback=cb)
    return res, count["n"], rows


def _complex(
    problem: Problem,
    s: dict[str, Any],
    progress: Progress | None,
    executor: Executor | None = None,
    ck: Checkpoint | None = None,
    index: int = 0,
) -> StageResult:
    """Mustafa et al.'s optimiser: the modified complex search (Box; Deb 1998), restarted ``starts`` times.

    Each restart is one work item (in this process, with progress per iteration, when there is
    one worker); the restarts are combined in order and checkpointed as they finish.
    """
    t0 = time.perf_counter()
    lo, hi = problem.lower.copy(), problem.upper.copy()
    fixed = hi <= lo
    hi = np.where(fixed, lo + 1e-9, hi)
    history: list[dict[str, float]] = []
    n_eval = 0
    best_x: Array | None = None
    best_ev: Evaluation | None = None
    statuses: list[str] = []
    ends: list[Array] = []
    n = int(s["starts"])
    max_iter = int(s["population"]) * int(s["generations"]) // 4
    items = [(lo, hi, int(s["seed"]) * 1000 + r, max_iter) for r in range(n)]
    saved = ck.running(index, "complex") if ck is not None else None
    done: dict[int, tuple[Any, int, list[dict[str, float]]]] = dict(saved["done"]) if saved is not None else {}

    def fold() -> None:
        nonlocal n_eval, best_x, best_ev
        while len(statuses) in done:
            res, k, rows = done[len(statuses)]
            for h in rows:  # this restart's iterations, counted after the restarts before it
                history.append({"generation": len(history) + 1, **h, "n_evaluations": n_eval + h["n_evaluations"]})
            n_eval += k
            statuses.append(res.status)
            ev = problem.evaluate(res.x_best[None, :])
            ends.append(res.x_best)
            if best_ev is None or better(ev, best_ev):
                best_x, best_ev = res.x_best, ev

    def finished(r: int, out: tuple[Any, int, list[dict[str, float]]]) -> None:
        done[r] = out
        fold()
        if ck is not None:
            ck.step({"index": index, "kind": "complex", "done": done})

    fold()
    todo = [r for r in range(n) if r not in done]
    if executor is None or executor.n_workers <= 1:
        for r in todo:
            finished(r, _complex_restart(problem, items[r], progress, t0))
    else:
        for j, out in executor.imap(_complex_restart, problem, [items[r] for r in todo]):
            finished(todo[j], out)
            if progress is not None and best_ev is not None:
                progress("complex", len(statuses), float(best_ev.objective[0]), n_eval / (time.perf_counter() - t0))
    assert best_x is not None and best_ev is not None
    return StageResult(
        "complex", best_x, best_ev, n_eval, time.perf_counter() - t0, ",".join(statuses), history, np.array(ends)
    )


def _refine_start(problem: Problem, item: tuple[Array, int]) -> StageResult:
    """One work item of the ROM refinement: the IPOPT surrogate refinement from one elite design."""
    from exoopt.optimize.exo_refine import refine_rom_stage

    x0, seed = item
    assert isinstance(problem, ExoProblem)
    return refine_rom_stage(problem, x0[None, :], seed=seed)


def _merge_refine_starts(results: list[StageResult], seconds: float) -> StageResult:
    """The refinement stage from its starts: the first best start's design, every solve's status."""
    from exoopt.optimize.refine import SUCCESS_STATUSES

    best = results[0]
    for r in results[1:]:
        if better(r.evaluation, best.evaluation):
            best = r
    statuses = [st for r in results for st in r.extra["solver"]["statuses"]]
    ok = sum(st in SUCCESS_STATUSES for st in statuses)
    summary = f"{len(statuses)} IPOPT solves, {ok} succeeded"
    if statuses:
        summary += f" (most: {max(set(statuses), key=statuses.count)})"
    solver = {"statuses": statuses, "feasible": all(bool(r.extra["solver"]["feasible"]) for r in results)}
    return StageResult(
        best.method,
        best.x,
        best.evaluation,
        sum(r.n_evaluations for r in results),
        seconds,
        summary,
        [],
        best.x[None, :],
        {"solver": solver},
    )


def _refinements(
    problem: Problem,
    glob: StageResult,
    s: dict[str, Any],
    progress: Progress | None,
    executor: Executor | None = None,
    ck: Checkpoint | None = None,
) -> list[Any]:
    """The refinement stages to run, each a function of its stage number returning its result."""
    if not isinstance(problem, ExoProblem) or "eps" in problem.free:
        return []
    from exoopt.optimize.exo_refine import ROM_REFINE_STARTS, refine_hard_stage

    if problem.sense == "maximize":

        def rom(index: int) -> StageResult:
            """One IPOPT start per work item, checkpointed after each."""
            from exoopt.parallel import SerialExecutor

            t0 = time.perf_counter()
            elite = glob.elite[:ROM_REFINE_STARTS]
            saved = ck.running(index, "refine") if ck is not None else None
            done: dict[int, StageResult] = dict(saved["done"]) if saved is not None else {}
            todo = [k for k in range(len(elite)) if k not in done]
            items = [(elite[k], int(s["seed"])) for k in todo]
            for j, r in (executor or SerialExecutor()).imap(_refine_start, problem, items):
                done[todo[j]] = r
                if ck is not None:
                    ck.step({"index": index, "kind": "refine", "done": done})
            return _merge_refine_starts([done[k] for k in range(len(elite))], time.perf_counter() - t0)

        return [rom]
    if problem.required_percent is not None and problem.required_percent >= 100.0:
        starts = np.vstack([glob.elite[:HARD_ELITE], sobol_points(problem, int(s["starts"]), int(s["seed"]) + 7)])
        return [lambda index: refine_hard_stage(problem, starts)]
    return []


def _finish(
    problem: Problem,
    x: Array,
    ev: Evaluation,
    stages: list[StageResult],
    s: dict[str, Any],
    t0: float,
    pareto: list[dict[str, float]] | None = None,
) -> OptimizeResult:
    from exoopt.optimize.cable_task import CableTaskProblem

    problem.check_objective_found(float(ev.objective[0]))
    ref = _reference(problem)
    if isinstance(problem, CableTaskProblem):
        from exoopt.optimize.cable_nlp import task_status

        status = task_status(problem, x, stages)
    else:
        status = _status(problem, x, ev, stages)
    feasible = status != "infeasible"
    res = OptimizeResult(problem, status, np.asarray(x, float), ev, ref, stages, s, 0.0, pareto=pareto or [])
    if isinstance(problem, ExoProblem):
        from exoopt.optimize.exo_refine import margin_report, violation_report

        res.min_margins, res.margin_units = margin_report(problem, x)
        if "eps" not in problem.free:
            vm = problem.validation_model()
            if vm is not None:
                res.validation_rom_percent = float(problem.rom(np.asarray(x)[None, :], vm)[0])
        if not feasible:
            res.violations = violation_report(problem, x)
    elif isinstance(problem, CableTaskProblem):
        if not feasible:
            from exoopt.optimize.cable_nlp import task_report

            rep = task_report(problem, stages)
            res.violations = {
                "wrench_feasible_percent": {
                    "required": problem.percent,
                    "achieved": 100.0 * rep["poses_held"] / problem.n_poses,
                },
                "failing_poses": rep.get("failing_poses", []),
            }
    elif not feasible:
        res.violations = {
            k: {"required": v, "achieved": float(ev.metrics[k][0])}
            for k, v in problem.spec.require.items()
            if k in ev.metrics
        }
    res.history = [{"stage": st.method, **h} for st in stages for h in st.history]
    res.seconds = time.perf_counter() - t0
    return res


def _status(problem: Problem, x: Array, ev: Evaluation, stages: list[StageResult]) -> str:
    """``infeasible`` (a requirement missed), ``optimal`` (a certificate: every sample reached, or
    the design is IPOPT's converged, verified solution of the hard-margin NLP), else ``feasible``."""
    if float(ev.violation[0]) > 0:
        return "infeasible"
    if problem.sense == "maximize" and "rom_percent" in ev.metrics and float(ev.metrics["rom_percent"][0]) >= 100.0:
        return "optimal"
    for st in stages:
        solver = st.extra.get("solver", {})
        if (
            st.method == "ipopt-exchange"
            and solver.get("feasible")
            and "Solve_Succeeded" in solver.get("statuses", [])
            and np.allclose(st.x, x, rtol=0, atol=1e-9)
        ):
            return "optimal"
    return "feasible"


def _reference(problem: Problem) -> dict[str, Any]:
    """The file's design under the same model, with the same figures."""
    v = problem.full(np.zeros((1, problem.n_free)))
    x = np.array([problem.reference[n] for n in problem.free])
    ev = problem.evaluate(x[None, :])
    out: dict[str, Any] = {
        "design": _rounded({n: float(v[n][0]) for n in problem.names}),
        "objective": float(ev.objective[0]),
        "in_bounds": problem.reference_in_bounds(),
        "meets_requirements": bool(ev.violation[0] <= 0),
    }
    out["design"].update(_rounded(problem.design_dict(x)))
    out.update({k: float(m[0]) for k, m in ev.metrics.items()})
    if isinstance(problem, ExoProblem) and "eps" not in problem.free:
        vm = problem.validation_model()
        if vm is not None:
            out["validation_rom_percent"] = float(problem.rom(x[None, :], vm)[0])
    if not math.isfinite(out["objective"]):  # pragma: no cover
        out["objective"] = None
    return out


__all__ = ["OptimizeResult", "default_settings", "optimize", "settings_for", "take"]

"""``optimize(problem, seed=...)``: global search, refinement, polish and validation of one problem.

Stages, per kind of problem (every stage is recorded in ``OptimizeResult.stages``):

- *maximise ROM* (exoskeleton): a global stage (differential evolution by default, population
  100 for 500 generations; Carmichael & Liu's GA, multistart, grid or the complex method on request)
  over the exact counting kernel; on request IPOPT refinement of a smooth surrogate of the count
  and a compass search on the exact count; then the selection stage, which finishes the design
  on a large independent sample set: the elite (the DE's final population), every refined
  design and the file's design re-ranked there and a short differential evolution from them
  there, the best returned ([`exoopt.optimize.exo.sample_sets`][exoopt.optimize.exo.sample_sets]);
  the design is then evaluated on a third, independent set (validation).
- *minimise an expression* with ``reached_percent`` (exoskeleton): a GA with the requirement
  as a constraint; with ``reached_percent = 100`` IPOPT solves ``min f s.t. g_ij >= m_i`` for
  every required sample and constraint by an exchange method from the GA's best designs and
  Sobol starts; the result is verified by the exact kernel.
- *cable problems*: the modified complex search of Mustafa et al. (default), or a GA, then a
  compass search.
- *Pareto fronts* (``maximize = ["rom", "eps"]`` or ``["wmi", "gsci"]``): NSGA-II; a ROM-ε front
  is then polished at ε = 0, 0.05, … ([`exoopt.optimize.exo.front`][exoopt.optimize.exo.front]), a
  cable front at its WMI end and at GSCI ≥ g ([`exoopt.optimize.cable.front`][exoopt.optimize.cable.front]).

A design replaces the incumbent only when it ranks ahead of it by the exact evaluation, so
a failed refinement never makes the answer worse.

The stages are a pipeline: the problem names them
([`stage_names`][exoopt.optimize.Problem.stage_names]), `STAGES`
holds them, and `optimize` runs each as ``stage.run(problem, state, settings, context)``
([`exoopt.optimize.core.pipeline`][exoopt.optimize.core.pipeline] says how to add one). This module
keeps the orchestration and the result.
"""

from __future__ import annotations

import os
import platform
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.core.checkpoint import Checkpoint
from exoopt.optimize.core.pipeline import Context, State
from exoopt.optimize.core.problem import Evaluation, Problem, rounded
from exoopt.optimize.core.settings import Settings, nsga2_memory, physical_memory, settings_for
from exoopt.optimize.core.stage_result import Progress, StageResult
from exoopt.optimize.registry import stage

if TYPE_CHECKING:
    from exoopt.parallel import Executor

Array = NDArray[np.float64]


@dataclass
class OptimizeResult:
    """What [`optimize()`][exoopt.optimize.optimize] found (surface units throughout; see ``to_dict`` for the JSON)."""

    problem: Problem
    status: str
    x: Array
    evaluation: Evaluation
    reference: dict[str, Any]
    stages: list[StageResult]
    settings: Settings
    seconds: float
    report: dict[str, Any] = field(default_factory=dict)
    violations: dict[str, Any] = field(default_factory=dict)
    pareto: list[dict[str, float]] = field(default_factory=list)
    history: list[dict[str, Any]] = field(default_factory=list)

    def __getattr__(self, name: str) -> Any:
        """The kind's report entries and the design's metrics as attributes
        (``result.validation_rom_percent``, ``result.rom_percent``, ``result.wmi``)."""
        if name.startswith("_"):
            raise AttributeError(name)
        report = self.__dict__.get("report", {})
        if name in report:
            return report[name]
        ev = self.__dict__.get("evaluation")
        if ev is not None and name in ev.metrics:
            return float(ev.metrics[name][0])
        held = ", ".join([*report, *(ev.metrics if ev is not None else {})])
        raise AttributeError(f"{type(self).__name__!r} has no attribute {name!r} (it reports {held})")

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
            "design": rounded(self.design),
            **self.metrics(),
            "reference": self.reference,
        }
        d.update(self.report)
        if p.spec.require:
            d["require"] = dict(p.spec.require)
        if self.violations:
            d["violations"] = self.violations
        if p.spec.published:
            d["published"] = dict(p.spec.published)
        d["bounds"] = {n: [float(lo), float(hi)] for n, lo, hi in zip(p.free, p.lower, p.upper, strict=True)}
        d["stages"] = [_stage_dict(s) for s in self.stages]
        d["model"] = p.model_dict()
        d["optimizer"] = dict(self.settings)
        d["n_evaluations"] = self.n_evaluations
        d["seconds"] = round(self.seconds, 3)
        d["seed"] = int(self.settings.seed)
        if self.pareto:
            d["pareto"] = self.pareto
        d["versions"] = versions(__version__)
        return d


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


# ---------------------------------------------------------------------------------------------
def optimize(
    problem: Problem,
    seed: int | None = None,
    *,
    progress: Progress | None = None,
    executor: Executor | None = None,
    checkpoint: Checkpoint | str | os.PathLike[str] | None = None,
    resume: bool = False,
    **optimizer_keys: Any,
) -> OptimizeResult:
    """Find the best design of ``problem`` (see the module docstring for the stages).

    Parameters
    ----------
    problem : Problem
        From [`Problem.from_toml()`][exoopt.optimize.Problem.from_toml], or built in code
        (``exoopt.ExoProblem(mode=2, ...)``).
    seed : int, optional
        Overrides ``[optimizer] seed``; the same problem and seed give the same result.
    progress : callable, optional
        ``progress(stage, generation, best, designs_per_second)``.
    executor : Executor, optional
        Where the populations, grid blocks, multistart starts and IPOPT starts are
        evaluated (`exoopt.parallel`; default: this process). Every backend gives the
        same result.
    checkpoint : Checkpoint or path, optional
        Saved after every generation, block and start and after every stage
        (`exoopt.optimize.core.checkpoint`); a resumed checkpoint's finished stages are
        taken from it and its running stage continues where it stopped, so the result is
        that of an uninterrupted run. A folder is opened as a checkpoint of this problem
        (its identity: `Problem.identity_digest`), resumed when ``resume`` is true.
    resume : bool
        With a checkpoint folder: continue the run saved there.
    **optimizer_keys
        Any ``[optimizer]`` setting (`exoopt.optimize.core.settings.Settings`: ``method``,
        ``population``, ``generations``, ``restarts``, ``selection_samples = 0`` to turn the
        selection stage off, ``validation_samples = 0`` the validation, ``front_polish``, ...),
        overriding the problem's; ``None`` values are ignored. One that no stage of this run
        reads (``starts`` with DE, ``step`` without the grid) is named in a `UserWarning`
        (the command line refuses it); a problem file's key its own run does not read is refused.

    Returns
    -------
    OptimizeResult

    Raises
    ------
    TypeError
        ``problem`` is not a problem.
    ValueError
        An unknown setting or a value out of its range (one line).
    Interrupted
        A signal asked to stop (see `exoopt.optimize.core.signals.stop_on_signals()`),
        after the checkpoint was written.
    """
    if not isinstance(problem, Problem):
        raise TypeError(
            f"problem is a {type(problem).__name__}: build one with exoopt.ExoProblem(...), "
            "exoopt.CableProblem(...), exoopt.CableTaskProblem(...) or Problem.from_toml(path)"
        )
    settings = settings_for(problem, {"seed": seed, **optimizer_keys})
    if settings.method == "grid":  # a grid that cannot be built is refused before any work
        from exoopt.optimize.search.sampling import check_grid

        check_grid(problem, float(settings.step))
    ck: Checkpoint | None
    if checkpoint is None or isinstance(checkpoint, Checkpoint):
        ck = checkpoint
    else:
        ck = Checkpoint.open(
            os.fspath(checkpoint),
            problem.spec.path,
            dict(settings),
            resume,
            problem.identity_digest(),
            problem.input_digests(),
        )
    if ck is not None:
        ck.check_problem(problem)  # saved designs of another length: refused before any stage runs
    t0 = time.perf_counter()
    state = State()
    reports: dict[str, Any] = {}
    for name in problem.stage_names(settings):
        st = stage(name)
        context = Context(progress, executor, ck, len(state.stages))
        if not st.record:  # a report on the final design
            reports.update(st.run(problem, state, settings, context).extra)
        elif ck is not None and context.index < len(ck.stages):  # finished before the checkpoint
            state.add(ck.stages[context.index])
        else:
            result = st.run(problem, state, settings, context)
            if ck is not None:
                ck.stage_done(result)
            state.add(result)
    return _finish(problem, state, settings, t0, reports)


def _finish(problem: Problem, state: State, settings: Settings, t0: float, reports: dict[str, Any]) -> OptimizeResult:
    """The result: the incumbent, its status and the problem's reports on it and on the reference."""
    x, ev = state.incumbent()
    problem.check_objective_found(float(ev.objective[0]))
    x = np.asarray(x, float)
    ref = problem.reference_report(settings)
    status = _status(problem, x, ev, state.stages)
    fronts = [st.extra["pareto_front"] for st in state.stages if "pareto_front" in st.extra]
    pareto: list[dict[str, float]] = fronts[-1] if fronts else []  # the last stage's front (after a polish)
    margins = problem.margins_report(x, ev, status != "infeasible")
    report = problem.result_section(reports, margins, state.stages)
    res = OptimizeResult(problem, status, x, ev, ref, state.stages, settings, 0.0, report, pareto=pareto)
    res.violations = margins.get("violations", {})
    res.history = [{"stage": st.method, **h} for st in state.stages for h in st.history]
    res.seconds = time.perf_counter() - t0
    return res


def _status(problem: Problem, x: Array, ev: Evaluation, stages: list[StageResult]) -> str:
    """``infeasible`` (a requirement missed, or the kind's final check fails), ``optimal`` (the
    objective is at its best possible value, e.g. every sample reached, or a stage certified the
    design: `StageResult.certified`), else ``feasible``."""
    if float(ev.violation[0]) > 0 or not problem.final_check(x, stages):
        return "infeasible"
    if problem.at_best_possible(ev):
        return "optimal"
    if any(st.certified and np.allclose(st.x, x, rtol=0, atol=1e-9) for st in stages):
        return "optimal"
    return "feasible"


__all__ = [
    "OptimizeResult",
    "nsga2_memory",
    "optimize",
    "physical_memory",
    "settings_for",
]

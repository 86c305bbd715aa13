"""Design optimisation: problems, global searches, refinement, Pareto fronts.

This layer sits above both mechanisms (`exoopt.exo`, `exoopt.cable`) and is imported by
neither. It is built in wings, each rule an import contract checked in CI:

- `exoopt.optimize.core` -- the engine, which knows no mechanism: the problem base, the
  settings (each declared once), the schema, problems built in code, the stage protocol and
  results, the resumable loop, checkpoints and signals; it imports nothing from the wings;
- `exoopt.optimize.search` -- the optimisers (DE and GA with restarts, Sobol and grid sampling,
  the compass search, Box's complex method, NSGA-II, target polishing); it imports only the core;
- `exoopt.optimize.exo` and `exoopt.optimize.cable` -- one wing per mechanism (its problem,
  schema part, default settings, model, refinement, fronts and stages); neither imports the other;
- `exoopt.optimize.registry` -- the table of every stage; `exoopt.optimize.run` --
  [`optimize()`][exoopt.optimize.optimize], the orchestrator: the only modules that import the
  mechanism wings.

This package is callable as `optimize()` (``exoopt.optimize(problem, seed=1)``).

Example
-------
>>> import exoopt                                          # doctest: +SKIP
>>> result = exoopt.optimize(exoopt.ExoProblem(mode=2, eps=0.0), seed=1)
>>> result.design, result.rom_percent, result.validation_rom_percent
"""

import sys
import types
from typing import Any

from exoopt.optimize.cable.problem import CableProblem
from exoopt.optimize.cable.task import CableTaskProblem
from exoopt.optimize.core.problem import Evaluation, Problem
from exoopt.optimize.core.schema import ProblemError, ProblemSpec, load_problem
from exoopt.optimize.exo.model import load_user_constraints
from exoopt.optimize.exo.problem import ExoProblem
from exoopt.optimize.run import OptimizeResult, optimize


class _CallableModule(types.ModuleType):
    """This package, callable as [`optimize()`][exoopt.optimize.optimize]: ``exoopt.optimize(problem, seed=1)``
    (the package and the function share the name)."""

    def __call__(self, problem: Problem, seed: int | None = None, **keys: Any) -> OptimizeResult:
        return optimize(problem, seed, **keys)


sys.modules[__name__].__class__ = _CallableModule

__all__ = [
    "CableProblem",
    "CableTaskProblem",
    "Evaluation",
    "ExoProblem",
    "OptimizeResult",
    "Problem",
    "ProblemError",
    "ProblemSpec",
    "load_problem",
    "load_user_constraints",
    "optimize",
]

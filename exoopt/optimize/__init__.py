"""Design optimisation: problems, global searches, refinement, Pareto fronts.

This layer sits above both mechanisms' evaluation layers and is imported by none of them.

- `exoopt.optimize.core.schema` -- the problem-file schema (strict, one module);
- `exoopt.optimize.core.problem` -- the problem object every optimiser takes (the base, with
  what differs between mechanisms as methods), one kind per module:
  `exoopt.optimize.exo.problem`, `exoopt.optimize.cable.problem`, `exoopt.optimize.cable.task`
  (a cable design for a task of poses, with its NLP and stages in `exoopt.optimize.cable.nlp`);
- `exoopt.optimize.core.settings` -- the typed ``[optimizer]`` settings and their defaults;
- `exoopt.optimize.core.pipeline` / `exoopt.optimize.registry` -- the shape of a stage
  and the table of every stage (how to add one: `exoopt.optimize.core.pipeline`);
- `exoopt.optimize.core.resumable` -- the one resumable loop over work items;
- `exoopt.optimize.search.evolution` -- GA (pymoo), Sobol starts, grid and compass search;
- `exoopt.optimize.search.global_stages` -- the global stages built on them;
- `exoopt.optimize.search.complex` -- Box's complex method as modified by Deb (1998);
- `exoopt.optimize.cable.configurations` -- the configuration study's optimisation;
- `exoopt.optimize.exo.refine` / `exoopt.optimize.exo.refine_stages` -- IPOPT refinement;
- `exoopt.optimize.search.nsga2` -- NSGA-II fronts; `exoopt.optimize.exo.front` and
  `exoopt.optimize.cable.front` -- their polish (ROM-ε; WMI against GSCI);
- `exoopt.optimize.search.finishing` -- the compass-search polish and the validation;
- `exoopt.optimize.run` -- [`optimize()`][exoopt.optimize.optimize], the front door.

Example
-------
>>> from exoopt.optimize import Problem, optimize          # doctest: +SKIP
>>> result = optimize(Problem.from_toml("problems/seed000_table3_mode2_eps0.toml"), seed=1)
>>> result.design, result.objective, result.to_dict()["validation_rom_percent"]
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

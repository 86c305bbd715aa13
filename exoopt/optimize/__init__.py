"""Design optimisation: problems, global searches, refinement, Pareto fronts.

This layer sits above both mechanisms' evaluation layers and is imported by none of them.

- `exoopt.optimize.schema` -- the problem-file schema (strict, one module);
- `exoopt.optimize.problem` -- the problem object every optimiser takes (the base, with
  what differs between mechanisms as methods), one kind per module:
  `exoopt.optimize.exo_problem`, `exoopt.optimize.cable_problem`, `exoopt.optimize.cable_task`
  (a cable design for a task of poses, with its NLP and stages in `exoopt.optimize.cable_nlp`);
- `exoopt.optimize.settings` -- the typed ``[optimizer]`` settings and their defaults;
- `exoopt.optimize.pipeline` / `exoopt.optimize.registry` -- the shape of a stage
  and the table of every stage (how to add one: `exoopt.optimize.pipeline`);
- `exoopt.optimize.resumable` -- the one resumable loop over work items;
- `exoopt.optimize.stages` -- GA (pymoo), Sobol starts, grid and compass search;
- `exoopt.optimize.global_stages` -- the global stages built on them;
- `exoopt.optimize.complex` -- Box's complex method as modified by Deb (1998);
- `exoopt.optimize.configurations` -- the configuration study's optimisation;
- `exoopt.optimize.refine` / `exoopt.optimize.exo_refine` -- IPOPT refinement;
- `exoopt.optimize.pareto` -- NSGA-II fronts; `exoopt.optimize.front` and
  `exoopt.optimize.cable_front` -- their polish (ROM-ε; WMI against GSCI);
- `exoopt.optimize.finishing` -- the compass-search polish and the validation;
- `exoopt.optimize.run` -- [`optimize()`][exoopt.optimize.optimize], the front door.

Example
-------
>>> from exoopt.optimize import Problem, optimize          # doctest: +SKIP
>>> result = optimize(Problem.from_toml("problems/seed000_table3_mode2_eps0.toml"), seed=1)
>>> result.design, result.objective, result.to_dict()["validation_rom_percent"]
"""

from exoopt.optimize.cable_problem import CableProblem
from exoopt.optimize.cable_task import CableTaskProblem
from exoopt.optimize.exo_problem import ExoProblem
from exoopt.optimize.problem import Evaluation, Problem
from exoopt.optimize.run import OptimizeResult, optimize
from exoopt.optimize.schema import ProblemError, ProblemSpec, load_problem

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
    "optimize",
]

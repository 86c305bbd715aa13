"""Design optimisation: problems, global searches, refinement, Pareto fronts.

This layer sits above both mechanisms' evaluation layers and is imported by none of them.

- `exoopt.optimize.schema` -- the problem-file schema (strict, one module);
- `exoopt.optimize.problem` / `exoopt.optimize.cable_problem` -- the problem
  object every optimiser takes;
- `exoopt.optimize.stages` -- GA (pymoo), Sobol starts, grid and compass search;
- `exoopt.optimize.complex` -- Box's complex method as modified by Deb (1998);
- `exoopt.optimize.refine` / `exoopt.optimize.exo_refine` -- IPOPT refinement;
- `exoopt.optimize.pareto` -- NSGA-II fronts;
- `exoopt.optimize.run` -- [`optimize()`][exoopt.optimize.optimize], the front door.

Example
-------
>>> from exoopt.optimize import Problem, optimize          # doctest: +SKIP
>>> result = optimize(Problem.from_toml("problems/seed000_table3_mode2_eps0.toml"), seed=1)
>>> result.design, result.objective, result.to_dict()["validation_rom_percent"]
"""

from exoopt.optimize.problem import Evaluation, ExoProblem, Problem
from exoopt.optimize.run import OptimizeResult, optimize
from exoopt.optimize.schema import ProblemError, ProblemSpec, load_problem

__all__ = [
    "Evaluation",
    "ExoProblem",
    "OptimizeResult",
    "Problem",
    "ProblemError",
    "ProblemSpec",
    "load_problem",
    "optimize",
]

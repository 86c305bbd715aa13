"""exoopt: optimal design of wearable shoulder robots.

Two mechanisms: the 3R spherical shoulder exoskeleton of Carmichael & Liu and the
cable-driven spherical shoulder rehabilitator of Mustafa et al. Degrees at the
surface (command line, files, plots), radians inside.

The front door (each name is imported on first use)::

    import exoopt

    problem = exoopt.ExoProblem(mode=2, eps=0.0, optimizer={"population": 60, "generations": 10})
    result = exoopt.optimize(problem, seed=1)
    print(result.design, result.rom_percent)

- problems: [`ExoProblem`][exoopt.optimize.ExoProblem], [`CableProblem`][exoopt.optimize.CableProblem],
  [`CableTaskProblem`][exoopt.optimize.cable.task.CableTaskProblem] (built from the keys of a problem file,
  or ``Problem.from_toml(path)``), [`Constraint`][exoopt.constraints.Constraint] (a constraint
  written in code), [`optimize`][exoopt.optimize.optimize] and its ``OptimizeResult``,
  ``ProblemError``;
- the exoskeleton's range of motion: [`RomModel`][exoopt.exo.RomModel] over a
  [`SampleSet`][exoopt.exo.SampleSet] for a [`Design`][exoopt.exo.Design];
- the rehabilitator's cable tensions: [`minimal_tensions`][exoopt.cable.tensions.minimal_tensions].

Packages
--------
- [`exoopt.exo`][exoopt.exo] -- the 3R exoskeleton: design, kinematics, collision model, its
  constraints and counting kernel, task regions, sample sets and ROM evaluation;
- [`exoopt.human`][exoopt.human] -- the human shoulder's range of motion;
- [`exoopt.constraints`][exoopt.constraints] -- named constraints and sets of them;
- [`exoopt.sampling`][exoopt.sampling] -- rotation sample sets on SO(3);
- [`exoopt.cable`][exoopt.cable] -- the cable-driven rehabilitator: layouts, statics, tensions, workspace indices;
- [`exoopt.optimize`][exoopt.optimize] -- problems, optimisers and refinement (the core, the
  search wing and one wing per mechanism);
- `exoopt.cli` -- the ``exoopt`` command line.

Modules: `exoopt.frames`, `exoopt.rotations`, `exoopt.spherical`, `exoopt.grids`,
`exoopt.plotting`, `exoopt.results`, `exoopt.fileio`, `exoopt.csvfiles`.
"""

from __future__ import annotations

import importlib
from importlib.metadata import PackageNotFoundError, version
from typing import Any

try:
    __version__: str = version("exoopt")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

#: The front door: name -> the module that defines it (imported on first use, so that
#: ``import exoopt`` stays light and no module of the package imports another through it).
_API = {
    "ExoProblem": "exoopt.optimize",
    "CableProblem": "exoopt.optimize",
    "CableTaskProblem": "exoopt.optimize",
    "OptimizeResult": "exoopt.optimize",
    "Problem": "exoopt.optimize",
    "ProblemError": "exoopt.optimize",
    "Constraint": "exoopt.constraints",
    "ConstraintSet": "exoopt.constraints",
    "RomModel": "exoopt.exo",
    "SampleSet": "exoopt.exo",
    "Design": "exoopt.exo",
    "minimal_tensions": "exoopt.cable",
    "MinimalTensionsResult": "exoopt.cable",
}


def __getattr__(name: str) -> Any:
    if name == "optimize":  # the package, callable as the function: exoopt.optimize(problem, seed=...)
        return importlib.import_module("exoopt.optimize")
    if name in _API:
        value = getattr(importlib.import_module(_API[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'exoopt' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_API, "optimize"])


__all__ = ["__version__", "optimize", *_API]

"""exoopt: optimal design of wearable shoulder robots.

Two mechanisms: the 3R spherical shoulder exoskeleton of Carmichael & Liu and the
cable-driven spherical shoulder rehabilitator of Mustafa et al. Degrees at the
surface (command line, files, plots), radians inside.

Packages
--------
- [`exoopt.exo`][exoopt.exo] -- the 3R exoskeleton: [`Design`][exoopt.exo.Design], kinematics, collision model;
- [`exoopt.human`][exoopt.human] -- the human shoulder's range of motion;
- [`exoopt.constraints`][exoopt.constraints] -- named constraints (reach, collision, singularity, user) and their
  kernels;
- [`exoopt.sampling`][exoopt.sampling] -- rotation sample sets on SO(3);
- [`exoopt.cable`][exoopt.cable] -- the cable-driven rehabilitator: layouts, statics, tensions, workspace indices;
- [`exoopt.optimize`][exoopt.optimize] -- problem files, optimisers and refinement;
- `exoopt.cli` -- the ``exoopt`` command line.

Modules: [`exoopt.exo.evaluate`][exoopt.exo.evaluate] (ROM of designs, [`evaluate()`][exoopt.exo.evaluate.evaluate]),
`exoopt.exo.tasks`, `exoopt.frames`, `exoopt.rotations`, `exoopt.spherical`,
`exoopt.plotting`, `exoopt.results`, `exoopt.fileio`, `exoopt.csvfiles`.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__: str = version("exoopt")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

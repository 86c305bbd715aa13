"""exoopt: optimal design of wearable shoulder robots.

Two mechanisms: the 3R spherical shoulder exoskeleton of seed 000 (Carmichael & Liu) and the
cable-driven spherical shoulder rehabilitator of seed 001 (Mustafa et al.). Degrees at the
surface (command line, files, plots), radians inside.

Packages
--------
- :mod:`exoopt.exo` -- the 3R exoskeleton: :class:`~exoopt.exo.design.Design`, kinematics, collision model;
- :mod:`exoopt.human` -- the human shoulder's range of motion;
- :mod:`exoopt.constraints` -- named constraints (reach, collision, singularity, user) and their kernels;
- :mod:`exoopt.sampling` -- rotation sample sets on SO(3);
- :mod:`exoopt.cable` -- the cable-driven rehabilitator: layouts, statics, tensions, workspace indices;
- :mod:`exoopt.optimize` -- problem files, optimisers and refinement;
- :mod:`exoopt.cli` -- the ``exoopt`` command line.

Modules: :mod:`exoopt.evaluate` (ROM of designs, :func:`~exoopt.evaluate.evaluate`),
:mod:`exoopt.tasks`, :mod:`exoopt.frames`, :mod:`exoopt.rotations`, :mod:`exoopt.spherical`,
:mod:`exoopt.plotting`, :mod:`exoopt.results`, :mod:`exoopt.fileio`, :mod:`exoopt.csvfiles`.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__: str = version("exoopt")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

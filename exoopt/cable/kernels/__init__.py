"""Fast exact batch methods for the cable mechanism (numba), one module per family.

- `exoopt.cable.kernels.closure` -- force closure by the strict induced-vector test and
  the stiffness condition index of eq. (3), per pose, from tilt-and-torsion angles
  (`fc_sci_batch()`);
- `exoopt.cable.kernels.min_tensions` -- exact minimal tensions (sum or Euclidean norm) by
  enumerating the faces of the tension box (`min_tensions_batch()`, `face_table()`,
  `tension_faces()`);
- `exoopt.cable.kernels.stiffness` -- exact stiffness-optimal tensions (the SDP of
  `exoopt.cable.stiffness`) by a barrier method with a certified duality gap
  (`max_stiffness_batch()`, the ``SDP_*`` status codes);
- `exoopt.cable.kernels.peak` -- exact peak (min-max) tensions by vertex enumeration, one
  design or many (`peak_tension_batch()`, `peak_tension_designs()`, `peak_faces()`);
- `exoopt.cable.kernels.interference` -- the smallest cable-arm and cable-cable margins
  per pose (`interference_batch()`);
- `exoopt.cable.kernels.common` -- the numba helpers several families share (the
  tilt-and-torsion rotation, the structure matrix of one pose, 3x3 eigenvalues).

Every public name is importable from here as well as from its module. Each kernel is
compiled once and cached on disk (``cache=True``). numba's cache of a function is
invalidated only by a change to the function's own file: after editing a helper that
another module calls (``common``, or ``min_tensions._solve_face``, which ``stiffness``
calls), delete this package's ``__pycache__`` so that the callers are compiled again.
"""

from __future__ import annotations

from exoopt.cable.kernels.closure import fc_sci_batch
from exoopt.cable.kernels.interference import interference_batch
from exoopt.cable.kernels.min_tensions import face_table, min_tensions_batch, tension_faces
from exoopt.cable.kernels.peak import (
    PEAK_CHUNK,
    PEAK_PARALLEL_PAIRS,
    peak_faces,
    peak_tension_batch,
    peak_tension_designs,
)
from exoopt.cable.kernels.stiffness import (
    SDP_ABOVE,
    SDP_BELOW,
    SDP_FALLBACK,
    SDP_INFEASIBLE,
    SDP_OPTIMAL,
    max_stiffness_batch,
)

__all__ = [
    "PEAK_CHUNK",
    "PEAK_PARALLEL_PAIRS",
    "SDP_ABOVE",
    "SDP_BELOW",
    "SDP_FALLBACK",
    "SDP_INFEASIBLE",
    "SDP_OPTIMAL",
    "face_table",
    "fc_sci_batch",
    "interference_batch",
    "max_stiffness_batch",
    "min_tensions_batch",
    "peak_faces",
    "peak_tension_batch",
    "peak_tension_designs",
    "tension_faces",
]

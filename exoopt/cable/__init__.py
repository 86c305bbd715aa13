"""The cable-driven spherical shoulder rehabilitator of Mustafa et al. (docs/cable-model.md).

Lengths in mm, angles in radians inside (degrees at the command line), moments in N m,
tensions in N.

Its modules:

- `exoopt.cable.layout` -- cable layouts (3-3, N-N, any points and cables):
  [`CableLayout`][exoopt.cable.layout.CableLayout];
- `exoopt.cable.pose` -- tilt-and-torsion orientations ``R = Rz(phi) Ry(theta) Rz(-phi) Rz(sigma)``;
- `exoopt.cable.statics` -- structure matrix, stiffness and arm moment (eqs. (2)-(4));
- `exoopt.cable.tensions` -- force closure and minimal tensions as convex programs (cvxpy, clarabel);
- `exoopt.cable.kernels` -- the fast exact batch methods (numba) the workspace and the optimisers use:
  force closure and SCI, minimal, stiffness-optimal and peak tensions, interference margins;
- `exoopt.cable.workspace` -- the shoulder workspace partition, WMI, GSCI and WFI;
- `exoopt.cable.design_eval` -- batch evaluation of ``(r1, r2, d1, d2)`` designs for optimisers;
- `exoopt.cable.configurations` -- Mustafa et al.'s study of symmetric layouts with 4 to 6 cables.

The names below are imported on first use, so ``import exoopt.cable`` stays light (cvxpy and
numba load only when a solver or kernel is needed).
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> the module defining it.
_EXPORTS = {
    "CableLayout": "layout",
    "build_layout": "layout",
    "layout_3_3": "layout",
    "layout_n_n": "layout",
    "tilt_torsion_matrix": "pose",
    "tilt_torsion_angles": "pose",
    "structure_matrix": "statics",
    "arm_moment": "statics",
    "minimal_tensions": "tensions",
    "MinimalTensionsResult": "tensions",
    "WorkspaceLimits": "workspace",
    "WorkspaceResult": "workspace",
    "evaluate_workspace": "workspace",
    "arm_load": "workspace",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f"exoopt.cable.{_EXPORTS[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'exoopt.cable' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))

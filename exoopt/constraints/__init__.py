"""Per-sample constraints as named margins ``g(design, sample) >= 0`` (docs/constraints.md).

The generic part: a [`Constraint`][exoopt.constraints.Constraint] (name, group, margin
function, unit, scale) and a [`ConstraintSet`][exoopt.constraints.ConstraintSet]. The
exoskeleton's constraints (reach, collision, singularity) are defined in
`exoopt.exo.margins` (the names are in [`exoopt.exo`][exoopt.exo]).
"""

from exoopt.constraints.core import Constraint, ConstraintSet

__all__ = ["Constraint", "ConstraintSet"]

"""Per-sample constraints as named margins ``g(design, sample) >= 0`` (docs/constraints.md)."""

from exoopt.constraints.core import Constraint, ConstraintSet
from exoopt.constraints.exo import (
    CHECK_POINTS,
    ExoGeometry,
    default_constraints,
    exo_geometry,
    margins_function,
    sigma_min_from_gram,
)

__all__ = [
    "CHECK_POINTS",
    "Constraint",
    "ConstraintSet",
    "ExoGeometry",
    "default_constraints",
    "exo_geometry",
    "margins_function",
    "sigma_min_from_gram",
]

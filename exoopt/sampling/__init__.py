"""Sets of rotations in SO(3): repulsion, super-Fibonacci (plain or randomly turned) and uniform random."""

from exoopt.sampling.so3 import (
    RotationSet,
    covering_radius,
    mean_nearest_neighbour_angle,
    random_rotations,
    repulsion_rotations,
    rotated_super_fibonacci_rotations,
    rotation_set,
    super_fibonacci_rotations,
)

__all__ = [
    "RotationSet",
    "covering_radius",
    "mean_nearest_neighbour_angle",
    "random_rotations",
    "repulsion_rotations",
    "rotated_super_fibonacci_rotations",
    "rotation_set",
    "super_fibonacci_rotations",
]

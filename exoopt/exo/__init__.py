"""The 3R spherical shoulder exoskeleton of Carmichael & Liu §3."""

from exoopt.exo.collision import CollisionModel
from exoopt.exo.design import BOUNDS_DEG, PARAMETER_NAMES, Design
from exoopt.exo.kinematics import (
    CLOSING,
    base_rotation,
    forward_kinematics,
    inverse_kinematics,
    jacobian,
    link_rotation,
)

__all__ = [
    "BOUNDS_DEG",
    "CLOSING",
    "PARAMETER_NAMES",
    "CollisionModel",
    "Design",
    "base_rotation",
    "forward_kinematics",
    "inverse_kinematics",
    "jacobian",
    "link_rotation",
]

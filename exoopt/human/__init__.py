"""The healthy human shoulder's range of motion (Carmichael & Liu §2 and appendix)."""

from exoopt.human.rom import (
    HumerusTorsoModel,
    ShoulderLimits,
    human_feasibility,
    humerus_angles,
    humerus_matrix,
    joint_limit_margins,
)

__all__ = [
    "HumerusTorsoModel",
    "ShoulderLimits",
    "human_feasibility",
    "humerus_angles",
    "humerus_matrix",
    "joint_limit_margins",
]

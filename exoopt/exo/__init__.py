"""The 3R spherical shoulder exoskeleton of Carmichael & Liu §3: its design, kinematics and
collision model, its named constraints (reach, collision, singularity; eqs. (5)-(8)), the
counting kernel, the task regions and the range of motion of designs (eq. (10)).

Modules: `design`, `kinematics`, `collision` (the mechanism); `margins` (its constraints,
defined once on `exoopt.ops`), `kernels` (their numba counting form); `tasks` (task regions),
`samples` (sample sets), `evaluate` ([`RomModel`][exoopt.exo.RomModel], the one way to
evaluate a ROM) and `rom_result` (what it reports).
"""

from exoopt.exo.collision import CollisionModel
from exoopt.exo.design import BOUNDS_DEG, PARAMETER_NAMES, Design
from exoopt.exo.evaluate import RomModel
from exoopt.exo.kinematics import (
    CLOSING,
    base_rotation,
    forward_kinematics,
    inverse_kinematics,
    jacobian,
    link_rotation,
)
from exoopt.exo.margins import (
    CHECK_POINTS,
    ExoGeometry,
    default_constraints,
    exo_geometry,
    margins_function,
    sigma_min_from_gram,
)
from exoopt.exo.rom_result import PerSample, RomResult
from exoopt.exo.samples import SampleSet

__all__ = [
    "BOUNDS_DEG",
    "CHECK_POINTS",
    "CLOSING",
    "PARAMETER_NAMES",
    "CollisionModel",
    "Design",
    "ExoGeometry",
    "PerSample",
    "RomModel",
    "RomResult",
    "SampleSet",
    "base_rotation",
    "default_constraints",
    "exo_geometry",
    "forward_kinematics",
    "inverse_kinematics",
    "jacobian",
    "link_rotation",
    "margins_function",
    "sigma_min_from_gram",
]

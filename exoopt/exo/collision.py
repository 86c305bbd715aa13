"""Sphere-region model of exoskeleton-wearer collision (Carmichael & Liu eq. (6), Fig. 5).

On the unit sphere about the shoulder two regions are occupied by the wearer:
the upper arm, a cap of angular radius ``arm_radius_deg`` about the elbow
direction ``-R_H[:, 2]``; and the torso, every point within ``torso_radius_deg``
of the minor great-circle arc from ``torso_a`` to ``torso_b`` (unit vectors in
the torso frame G). The exoskeleton collides when a joint axis direction
(z0, z1, z2) or a link mid-point (normalised z0+z1, z1+z2) lies in either region.
The paper publishes none of these values: the defaults are fitted to its
published results by ``scripts/fit_collision.py`` (see docs/reproduction.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


def _unit(v: tuple[float, float, float], name: str) -> tuple[float, float, float]:
    a = np.asarray(v, float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"collision {name}={v} is not a finite 3-vector")
    n = float(np.linalg.norm(a))
    if n == 0.0:
        raise ValueError(f"collision {name}={v} is the zero vector")
    return tuple(float(x) for x in a / n)  # type: ignore[return-value]


def direction_from_angles(azimuth_deg: float, elevation_deg: float) -> tuple[float, float, float]:
    """Unit vector in the torso frame from azimuth (from +x lateral towards +y anterior) and
    elevation (towards +z superior), degrees."""
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    return (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))


#: Fitted default parameters (``scripts/fit_collision.py``, result in docs/collision-fit.json;
#: see docs/reproduction.md): an upper-arm cap of 50.1 deg and a torso band of 44.3 deg half-width
#: about the arc from medial (azimuth 192 deg, elevation 4.2 deg) down to the inferior direction.
FITTED = {
    "arm_radius_deg": 50.0887,
    "torso_a": direction_from_angles(192.1968, 4.2494),
    "torso_b": direction_from_angles(206.0549, -86.8293),
    "torso_radius_deg": 44.3068,
}


@dataclass(frozen=True)
class CollisionModel:
    """Parameters of the sphere-region collision model (angles in degrees, vectors in frame G).

    ``enabled=False`` switches the collision check off (every sample collision-free).
    """

    arm_radius_deg: float = float(FITTED["arm_radius_deg"])  # type: ignore[arg-type]
    torso_a: tuple[float, float, float] = field(default=FITTED["torso_a"])  # type: ignore[assignment]
    torso_b: tuple[float, float, float] = field(default=FITTED["torso_b"])  # type: ignore[assignment]
    torso_radius_deg: float = float(FITTED["torso_radius_deg"])  # type: ignore[arg-type]
    enabled: bool = True

    def __post_init__(self) -> None:
        for name in ("arm_radius_deg", "torso_radius_deg"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 <= v < 90.0):
                raise ValueError(f"collision {name}={v} must be in [0, 90) degrees")
        a = _unit(self.torso_a, "torso_a")
        b = _unit(self.torso_b, "torso_b")
        if abs(float(np.dot(a, b))) > 1.0 - 1e-12:
            raise ValueError(f"collision torso_a={self.torso_a} and torso_b={self.torso_b} coincide or are antipodal")
        object.__setattr__(self, "torso_a", a)
        object.__setattr__(self, "torso_b", b)

    @property
    def arm_radius(self) -> float:
        """Upper-arm cap radius (rad)."""
        return math.radians(self.arm_radius_deg)

    @property
    def torso_radius(self) -> float:
        """Torso band half-width (rad)."""
        return math.radians(self.torso_radius_deg)

    def check_clearance(self, clearance_deg: float) -> None:
        """Raise ValueError unless ``clearance_deg`` is finite, >= 0 and keeps both regions below 90 deg.

        The kernel's cosine tests of the enlarged regions (`exoopt.exo.kernels`)
        hold only for radii below a right angle.
        """
        if not (math.isfinite(clearance_deg) and clearance_deg >= 0.0):
            raise ValueError(f"clearance_deg {clearance_deg} must be a finite number >= 0")
        for name in ("arm_radius_deg", "torso_radius_deg"):
            r = getattr(self, name)
            if not r + clearance_deg < 90.0:
                raise ValueError(f"clearance_deg {clearance_deg} plus collision {name}={r} must stay below 90 degrees")

    def radii(self, clearance: float = 0.0) -> tuple[float, float]:
        """Upper-arm and torso radii (rad) enlarged by ``clearance`` (rad).

        The one place a clearance enters: the collision margins
        (`exoopt.exo.margins`) subtract these angles and the counting kernel
        (`exoopt.exo.kernels`) compares with their cosines and sines.
        """
        return self.arm_radius + clearance, self.torso_radius + clearance

    def to_dict(self) -> dict[str, object]:
        return {
            "enabled": self.enabled,
            "arm_radius_deg": self.arm_radius_deg,
            "torso_a": list(self.torso_a),
            "torso_b": list(self.torso_b),
            "torso_radius_deg": self.torso_radius_deg,
        }

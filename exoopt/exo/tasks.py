"""Task regions: subsets of humerus orientations (Carmichael & Liu §4.2).

Read Task A as orientations whose elbow direction, projected on the horizontal
plane, points between 0 deg (lateral, +x) and 70 deg towards anterior (+y), and
Task B between 70 deg and 180 deg (anterior to medial). Users define their own
regions by azimuth and elevation ranges or by recorded orientations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from exoopt.rotations import quaternion_from_matrix

__all__ = [
    "FULL",
    "TASKS",
    "TASK_A",
    "TASK_B",
    "DirectionRegion",
    "RecordedRegion",
]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class DirectionRegion:
    """Orientations whose elbow direction ``-R_H[:, 2]`` lies in an azimuth/elevation box (degrees).

    Azimuth is measured in the horizontal plane from +x (lateral) towards +y
    (anterior), in ``(-180, 180]``; elevation from the horizontal plane towards +z.
    """

    name: str
    azimuth_deg: tuple[float, float] = (-180.0, 180.0)
    elevation_deg: tuple[float, float] = (-90.0, 90.0)

    def __post_init__(self) -> None:
        lo, hi = self.azimuth_deg
        if not (math.isfinite(lo) and math.isfinite(hi) and -180.0 <= lo <= hi <= 180.0):
            raise ValueError(f"task azimuth range {self.azimuth_deg} must satisfy -180 <= lo <= hi <= 180")
        lo, hi = self.elevation_deg
        if not (math.isfinite(lo) and math.isfinite(hi) and -90.0 <= lo <= hi <= 90.0):
            raise ValueError(f"task elevation range {self.elevation_deg} must satisfy -90 <= lo <= hi <= 90")

    def contains(self, R: Array) -> NDArray[np.bool_]:
        """Membership of orientations ``R`` (``(n, 3, 3)``), shape ``(n,)``."""
        e = -R[..., :, 2]
        az = np.degrees(np.arctan2(e[..., 1], e[..., 0]))
        el = np.degrees(np.arcsin(np.clip(e[..., 2], -1.0, 1.0)))
        return (
            (az >= self.azimuth_deg[0])
            & (az <= self.azimuth_deg[1])
            & (el >= self.elevation_deg[0])
            & (el <= self.elevation_deg[1])
        )


@dataclass(frozen=True)
class RecordedRegion:
    """Orientations within ``radius_deg`` (rotation angle) of any recorded orientation.

    ``quaternions`` is ``(k, 4)``, scalar first, torso frame.
    """

    name: str
    quaternions: Array
    radius_deg: float = 10.0

    def contains(self, R: Array) -> NDArray[np.bool_]:
        q = quaternion_from_matrix(R)
        rec = np.asarray(self.quaternions, float)
        tree = cKDTree(np.vstack([rec, -rec]))
        d, _ = tree.query(q, k=1)
        ang = 4.0 * np.arcsin(np.clip(d / 2.0, 0.0, 1.0))
        return ang <= math.radians(self.radius_deg)


FULL = DirectionRegion("full")
TASK_A = DirectionRegion("A", azimuth_deg=(0.0, 70.0))
TASK_B = DirectionRegion("B", azimuth_deg=(70.0, 180.0))
TASKS = {"full": FULL, "A": TASK_A, "B": TASK_B}
Region = DirectionRegion | RecordedRegion

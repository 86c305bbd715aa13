"""Human shoulder range of motion: eq. (1), the appendix IK and a humerus-torso check.

Frames follow Carmichael & Liu: torso frame G with x lateral, y anterior, z superior
(right arm); humerus frame H with z from elbow to shoulder and y from elbow to
wrist. The humerus angles relate to ``R_H`` by
``R_H = Ry(-phi_A) Rx(phi_F) Rz(-phi_R)``, which is what the appendix's
solution 1 inverts. All angles inside are radians.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from exoopt.ops import NUMPY, Ops
from exoopt.rotations import rot_x, rot_y, rot_z
from exoopt.spherical import arc_distance

Array = NDArray[np.float64]

#: Names of the six margins of eq. (1), in order.
LIMIT_NAMES = (
    "abduction_min",
    "abduction_max",
    "flexion_min",
    "flexion_max",
    "rotation_min",
    "rotation_max",
)


@dataclass(frozen=True)
class ShoulderLimits:
    """Joint-limit constants of eq. (1), in degrees (Table 1 defaults: healthy subject).

    Change them to describe an impaired subject, e.g. ``ShoulderLimits(phi_AM_deg=90)``.
    """

    phi_Am_deg: float = -10.0
    phi_AM_deg: float = 170.0
    phi_Fm_deg: float = -60.0
    phi_FM_deg: float = 170.0
    phi_Rm_deg: float = -90.0
    phi_RM_deg: float = 60.0

    def __post_init__(self) -> None:
        for name in ("phi_Am_deg", "phi_AM_deg", "phi_Fm_deg", "phi_FM_deg", "phi_Rm_deg", "phi_RM_deg"):
            v = getattr(self, name)
            if not np.isfinite(v):
                raise ValueError(f"shoulder limit {name}={v} is not finite")
        for lo, hi in (("phi_Am_deg", "phi_AM_deg"), ("phi_Fm_deg", "phi_FM_deg"), ("phi_Rm_deg", "phi_RM_deg")):
            if getattr(self, lo) >= getattr(self, hi):
                raise ValueError(f"shoulder limit {lo}={getattr(self, lo)} is not below {hi}={getattr(self, hi)}")

    def radians(self) -> tuple[float, float, float, float, float, float]:
        """``(phi_Am, phi_AM, phi_Fm, phi_FM, phi_Rm, phi_RM)`` in radians."""
        return tuple(  # type: ignore[return-value]
            float(np.radians(v))
            for v in (
                self.phi_Am_deg,
                self.phi_AM_deg,
                self.phi_Fm_deg,
                self.phi_FM_deg,
                self.phi_Rm_deg,
                self.phi_RM_deg,
            )
        )


def joint_limit_margins(
    phi_a: Any, phi_f: Any, phi_r: Any, limits: ShoulderLimits = ShoulderLimits(), ops: Ops = NUMPY
) -> list[Any]:
    """The six margins (rad) of eq. (1); the angles are inside the limits when all are >= 0.

    Works on numbers, arrays and CasADi symbols (``ops``). Order: `LIMIT_NAMES`.
    """
    am, aM, fm, fM, rm, rM = limits.radians()
    pi = np.pi
    r_lo = rm + 7.0 / 9.0 * phi_a - 1.0 / 9.0 * phi_f + 4.0 / (9.0 * pi) * phi_a * phi_f
    r_hi = rM + 4.0 / 9.0 * phi_a - 5.0 / 9.0 * phi_f + 10.0 / (9.0 * pi) * phi_a * phi_f
    return [
        phi_a - am,
        aM - phi_a,
        phi_f - (fm + phi_a / 3.0),
        (fM - phi_a / 6.0) - phi_f,
        phi_r - r_lo,
        r_hi - phi_r,
    ]


def humerus_angles(R: ArrayLike) -> tuple[Array, Array]:
    """Both appendix IK solutions of the humerus angles.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Humerus orientations ``R_H`` in the torso frame.

    Returns
    -------
    sol1, sol2 : ndarray, shape (3, ...)
        ``(phi_A, phi_F, phi_R)`` in radians for solution 1 and solution 2.
    """
    R = np.asarray(R, float)
    r13, r23, r33 = R[..., 0, 2], R[..., 1, 2], R[..., 2, 2]
    r21, r22 = R[..., 1, 0], R[..., 1, 1]
    asin_f = np.arcsin(np.clip(-r23, -1.0, 1.0))
    sol1 = np.stack([np.arctan2(-r13, r33), asin_f, np.arctan2(-r21, r22)])
    sol2 = np.stack([np.arctan2(r13, -r33), np.pi - asin_f, np.arctan2(r21, -r22)])
    return sol1, sol2


def humerus_matrix(phi_a: ArrayLike, phi_f: ArrayLike, phi_r: ArrayLike) -> Array:
    """``R_H = Ry(-phi_A) Rx(phi_F) Rz(-phi_R)`` (rad); shape ``(..., 3, 3)``."""
    return rot_y(-np.asarray(phi_a, float)) @ rot_x(phi_f) @ rot_z(-np.asarray(phi_r, float))


@dataclass(frozen=True)
class HumerusTorsoModel:
    """Humerus-torso collision (Carmichael & Liu §2: "collision between the humerus and torso is also checked").

    The paper gives no model. exoopt uses the sphere-region primitive of the
    exoskeleton collision model: the elbow direction ``-R_H[:, 2]`` collides with
    the torso when its angular distance to the minor great-circle arc from
    ``arc_a`` to ``arc_b`` (unit vectors, torso frame) is below ``radius_deg``.
    The default region is the trunk below and medial of the shoulder: the arm
    cannot pass through the chest into adduction across the body below
    shoulder level.
    """

    arc_a: tuple[float, float, float] = (-0.3420201433256687, 0.0, -0.9396926207859084)
    arc_b: tuple[float, float, float] = (-1.0, 0.0, 0.0)
    radius_deg: float = 15.0
    enabled: bool = True

    def margin(self, elbow: Any, ops: Ops = NUMPY) -> Any:
        """Clearance (rad) of elbow directions (``(3, ...)``) from the torso region; >= 0 is free."""
        return arc_distance(elbow, np.asarray(self.arc_a), np.asarray(self.arc_b), ops) - np.radians(self.radius_deg)


@dataclass
class HumanFeasibility:
    """Per-sample human feasibility of a set of humerus orientations.

    Attributes (all ``(n,)`` boolean)
    ----------
    within_limits : eq. (1) holds for either appendix IK solution.
    torso_free : the humerus-torso check passes (all True when disabled).
    feasible : both.
    """

    within_limits: NDArray[np.bool_]
    torso_free: NDArray[np.bool_]
    feasible: NDArray[np.bool_] = field(init=False)

    def __post_init__(self) -> None:
        self.feasible = self.within_limits & self.torso_free

    @property
    def n_outside_limits(self) -> int:
        return int(np.count_nonzero(~self.within_limits))

    @property
    def n_torso_collision(self) -> int:
        """Samples within eq. (1) removed by the humerus-torso check."""
        return int(np.count_nonzero(self.within_limits & ~self.torso_free))


def human_feasibility(
    R: ArrayLike,
    limits: ShoulderLimits = ShoulderLimits(),
    torso: HumerusTorsoModel = HumerusTorsoModel(),
) -> HumanFeasibility:
    """Which humerus orientations ``R`` (``(n, 3, 3)``) are biomechanically feasible."""
    R = np.asarray(R, float)
    inside = np.zeros(R.shape[:-2], bool)
    for sol in humerus_angles(R):
        g = joint_limit_margins(sol[0], sol[1], sol[2], limits)
        inside |= np.all(np.stack(g) >= 0.0, axis=0)
    if torso.enabled:
        elbow = -np.moveaxis(R[..., :, 2], -1, 0)
        free = torso.margin(elbow) >= 0.0
    else:
        free = np.ones_like(inside)
    return HumanFeasibility(inside, free)

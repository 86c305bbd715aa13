"""Conversions between the two seeds' frames for the same (right) upper arm.

Carmichael & Liu torso frame G: x lateral, y anterior, z superior. Mustafa et al. base frame B:
x anterior, y superior, z lateral. Both are right-handed with a common origin at
the shoulder centre, so ``R_GB`` is a cyclic permutation.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: ``R_GB``: maps Mustafa et al. base-frame coordinates to Carmichael & Liu torso-frame coordinates.
R_G_FROM_B = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def seed001_to_seed000(v: ArrayLike) -> NDArray[np.float64]:
    """Vectors ``(..., 3)`` in Mustafa et al.'s base frame expressed in Carmichael & Liu's torso frame."""
    return np.asarray(v, float) @ R_G_FROM_B.T


def seed000_to_seed001(v: ArrayLike) -> NDArray[np.float64]:
    """Vectors ``(..., 3)`` in Carmichael & Liu's torso frame expressed in Mustafa et al.'s base frame."""
    return np.asarray(v, float) @ R_G_FROM_B

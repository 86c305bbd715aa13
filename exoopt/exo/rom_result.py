"""What a ROM evaluation reports.

The counts of one design (`RomResult`) and every check on every sample (`PerSample`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass
class RomResult:
    """ROM of one design over a sample set.

    ``n_reached + n_unreachable + n_collision + n_singular + n_other == n_human``;
    ``n_other`` counts samples that fail only user-group constraints.
    """

    design_deg: dict[str, float]
    mode: int
    eps: float
    rom_percent: float
    n_samples: int
    n_human: int
    n_reached: int
    n_unreachable: int
    n_collision: int
    n_singular: int
    task: str
    collision: dict[str, Any]
    n_normalised: int = 0
    n_human_outside_limits: int = 0
    n_human_torso_collision: int = 0
    failures_by_constraint: dict[str, int] | None = None
    n_other: int = 0
    clearance_deg: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["design"] = d.pop("design_deg")
        if d["failures_by_constraint"] is None:
            del d["failures_by_constraint"]
        return d


@dataclass
class PerSample:
    """Per-sample outcome in input order (all ``(n,)``).

    ``reachable``, ``collision_free``, ``nonsingular`` and ``other_ok`` say whether the
    sample satisfies every constraint of the reach, collision, singularity and user
    groups; ``sigma_min`` is the smallest singular value of ``J`` (0 where no ``J``
    exists, i.e. unreachable samples); ``code`` the exclusive outcome (0 reached,
    1 unreachable, 2 colliding, 3 singular, 4 other, -1 not human-feasible or outside
    the task).
    """

    human_feasible: NDArray[np.bool_]
    in_task: NDArray[np.bool_]
    reachable: NDArray[np.bool_]
    collision_free: NDArray[np.bool_]
    nonsingular: NDArray[np.bool_]
    reached: NDArray[np.bool_]
    sigma_min: Array
    code: NDArray[np.int8]
    other_ok: NDArray[np.bool_] | None = None

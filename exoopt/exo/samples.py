"""Humerus orientation samples with their human feasibility and task membership.

A `SampleSet` is what the ROM of Carmichael & Liu eq. (10) counts over.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from exoopt.exo.tasks import FULL, Region
from exoopt.human.rom import HumanFeasibility, HumerusTorsoModel, ShoulderLimits, human_feasibility
from exoopt.rotations import matrix_from_quaternion, normalize_quaternions
from exoopt.sampling.so3 import rotation_set

Array = NDArray[np.float64]


@dataclass
class SampleSet:
    """Humerus orientations with their human feasibility and task membership.

    Attributes
    ----------
    quaternions : ndarray, shape (n, 4)
        Unit quaternions of ``R_H`` (torso frame), input order.
    R : ndarray, shape (n, 3, 3)
    human : HumanFeasibility
    in_task : ndarray of bool, shape (n,)
    n_normalised : int
        Input quaternions that were not unit length and were normalised.
    """

    quaternions: Array
    R: Array
    human: HumanFeasibility
    in_task: NDArray[np.bool_]
    task_name: str = "full"
    n_normalised: int = 0
    cols: Array = field(init=False, repr=False)
    active: NDArray[np.bool_] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.active = self.human.feasible & self.in_task
        sel = self.R[self.active]
        self.cols = np.ascontiguousarray(np.concatenate([sel[:, :, 0].T, sel[:, :, 2].T], axis=0))

    @property
    def n_samples(self) -> int:
        return int(self.quaternions.shape[0])

    @property
    def n_human(self) -> int:
        """Human-feasible samples inside the task (the denominator of eq. 10)."""
        return int(self.cols.shape[1])

    @classmethod
    def from_quaternions(
        cls,
        q: Array,
        task: Region = FULL,
        limits: ShoulderLimits = ShoulderLimits(),
        torso: HumerusTorsoModel = HumerusTorsoModel(),
    ) -> SampleSet:
        """Samples from quaternions ``(n, 4)``; non-unit ones are normalised and counted."""
        unit, changed = normalize_quaternions(q)
        R = matrix_from_quaternion(unit)
        return cls(unit, R, human_feasibility(R, limits, torso), task.contains(R), task.name, int(changed.sum()))

    @classmethod
    def default(
        cls,
        task: Region = FULL,
        method: str = "repulsion",
        n: int = 30_000,
        seed: int = 0,
        limits: ShoulderLimits = ShoulderLimits(),
        torso: HumerusTorsoModel = HumerusTorsoModel(),
    ) -> SampleSet:
        """The built-in set (Carmichael & Liu: 30,000 evenly spread rotations)."""
        return cls.from_quaternions(rotation_set(method, n, seed).quaternions, task, limits, torso)

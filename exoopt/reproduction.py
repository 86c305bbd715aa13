"""Carmichael & Liu reproduction: the published cases, the exhaustive grid and the collision-model fit.

Used by ``scripts/fit_collision.py``, ``scripts/reproduction_table.py`` and the
regression tests, so that the table in docs/reproduction.md, the fit and the
tests compute the same numbers.
"""

from __future__ import annotations

from functools import cache

import numpy as np
from numpy.typing import NDArray

from exoopt.exo.collision import CollisionModel, direction_from_angles
from exoopt.exo.design import design_grid as grid_designs
from exoopt.exo.evaluate import RomModel
from exoopt.exo.samples import SampleSet
from exoopt.exo.tasks import TASKS
from exoopt.published import published, seed000_cases

Array = NDArray[np.float64]


@cache
def task_samples(task: str) -> SampleSet:
    """The default sample set restricted to a named task (``full``, ``A``, ``B``)."""
    return SampleSet.default(TASKS[task])


def case_roms(collision: CollisionModel) -> Array:
    """ROM (percent) of the ten published cases (Table 3 then Table 4) under ``collision``."""
    out = []
    for c in seed000_cases():
        d = np.radians(np.asarray(c["design"], float))
        model = RomModel(task_samples(c["task"]), c["mode"], c["eps"], collision=collision)
        out.append(model.rom_of_designs(d)[0])
    return np.array(out)


def grid_best(
    collision: CollisionModel, mode: int = 2, eps: float = 0.0, step_deg: float = 10.0
) -> tuple[float, Array]:
    """Best ROM (percent) over the exhaustive grid and its design (degrees)."""
    G = grid_designs(step_deg)
    r = RomModel(task_samples("full"), mode, eps, collision=collision).rom_of_designs(np.radians(G))
    i = int(np.argmax(r))
    return float(r[i]), G[i]


def model_from_vector(p: Array) -> CollisionModel:
    """Collision model from the fit vector ``(arm_radius, a_az, a_el, b_az, b_el, torso_radius)`` (deg)."""
    return CollisionModel(
        float(p[0]), direction_from_angles(p[1], p[2]), direction_from_angles(p[3], p[4]), float(p[5])
    )


def published_grid_best() -> float:
    return float(published()["seed000"]["exhaustive_grid"]["best_rom"])

"""Every stage of the optimiser, by name: the one table [`optimize`][exoopt.optimize.optimize] runs from.

A new stage is one file (its class, see
[`exoopt.optimize.core.pipeline`][exoopt.optimize.core.pipeline]) and one line here.
"""

from __future__ import annotations

from exoopt.optimize.cable.front import CableFrontPolishStage
from exoopt.optimize.cable.task_stages import TaskRefineStage, TaskVerifyStage
from exoopt.optimize.core.pipeline import Stage
from exoopt.optimize.exo.front import FrontPolishStage
from exoopt.optimize.exo.refine_stages import HardRefineStage, RomRefineStage
from exoopt.optimize.exo.select import SelectStage
from exoopt.optimize.search.finishing import PolishStage, ValidationStage
from exoopt.optimize.search.global_stages import ComplexStage, EvolutionStage, GridStage, MultistartStage
from exoopt.optimize.search.nsga2 import Nsga2Stage

#: Stage name -> stage. Global searches are chosen by ``[optimizer] method``; the others are
#: named by the problem's pipeline (`stage_names`).
STAGES: dict[str, Stage] = {
    # global searches
    "de": EvolutionStage("de"),
    "ga": EvolutionStage("ga"),
    "grid": GridStage(),
    "multistart": MultistartStage(),
    "complex": ComplexStage(),
    "nsga2": Nsga2Stage(),
    # refinements
    "refine-rom": RomRefineStage(),
    "refine-hard": HardRefineStage(),
    "refine-cable-task": TaskRefineStage(),
    # fronts
    "front-polish": FrontPolishStage(),
    "cable-front-polish": CableFrontPolishStage(),
    # finishing
    "polish": PolishStage(),
    "select": SelectStage(),
    "validate": ValidationStage(),
    "verify-cable-task": TaskVerifyStage(),
}


def stage(name: str) -> Stage:
    """The stage registered as ``name`` (ValueError naming the known ones otherwise)."""
    try:
        return STAGES[name]
    except KeyError:
        raise ValueError(f"unknown stage {name!r} (known: {', '.join(STAGES)})") from None


__all__ = ["STAGES", "stage"]

"""The stages after the search: the compass search on the exact objective, and the validation.

``polish`` (`PolishStage`) is recorded like a search stage; ``validate``
(`ValidationStage`) reports on the final design without changing it.
"""

from __future__ import annotations

import time

import numpy as np

from exoopt.optimize.core.pipeline import Context, State
from exoopt.optimize.core.problem import Problem
from exoopt.optimize.core.settings import Settings
from exoopt.optimize.core.stage_result import StageResult
from exoopt.optimize.search.pattern import pattern_search


class PolishStage:
    """A compass search from the incumbent, ``problem.polish_budget`` evaluations at most."""

    name = "polish"
    record = True

    def run(self, problem: Problem, state: State, settings: Settings, context: Context) -> StageResult:
        x, _ = state.incumbent()
        return pattern_search(problem, x, method="pattern", max_evaluations=problem.polish_budget)


class ValidationStage:
    """The final design on an independent evaluation
    ([`validation_report`][exoopt.optimize.Problem.validation_report]); its figures are in
    ``extra`` (``validation_rom_percent`` for the exoskeleton)."""

    name = "validate"
    record = False

    def run(self, problem: Problem, state: State, settings: Settings, context: Context) -> StageResult:
        t0 = time.perf_counter()
        x, ev = state.incumbent()
        report = problem.validation_report(np.asarray(x), settings)
        return StageResult("validation", x, ev, 0, time.perf_counter() - t0, "done", extra=report)


__all__ = ["PolishStage", "ValidationStage"]

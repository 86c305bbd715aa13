"""The shape of every optimisation stage: the `Stage` protocol, its `Context` and the run's `State`.

[`optimize`][exoopt.optimize.optimize] runs a problem's pipeline
([`stage_names`][exoopt.optimize.Problem.stage_names]): each name is looked up in
`STAGES` and its stage is run as
``stage.run(problem, state, settings, context)``, which returns a
`StageResult`. A recorded stage (``record = True``) is
checkpointed when it finishes, listed in the result's ``stages`` and its design replaces the
incumbent when it ranks ahead of it; a final stage (``record = False``, e.g. the validation)
reports on the incumbent without changing it, and its ``extra`` goes into the result.

Adding a stage
--------------
1. Write a class with ``name``, ``record`` and ``run`` (one file, e.g.
   ``exoopt/optimize/my_stage.py``); long work made of independent items goes through
   [`run_resumable`][exoopt.optimize.core.resumable.run_resumable] with ``context.checkpoint`` and
   ``context.index`` so that it resumes; a stage of one piece needs nothing more (it is
   checkpointed when it finishes).
2. Add one line to `STAGES`: ``"my-stage": MyStage(),``.
3. Name it in the pipeline of the problems that run it: a global method is chosen by
   ``[optimizer] method`` (add it to the mechanisms' `MechanismSchema.methods`); a refinement
   or final stage is returned by the kind's
   [`refinement_stages`][exoopt.optimize.Problem.refinement_stages] or
   [`final_stages`][exoopt.optimize.Problem.final_stages].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.core.problem import Evaluation, Problem
from exoopt.optimize.core.stage_result import Progress, StageResult, ranks_ahead

if TYPE_CHECKING:
    from exoopt.optimize.core.checkpoint import Checkpoint
    from exoopt.optimize.core.settings import Settings
    from exoopt.parallel import Executor

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Context:
    """Where a stage runs and reports.

    Attributes
    ----------
    progress : callable or None
        ``progress(stage, generation, best, designs_per_second)``.
    executor : Executor or None
        Where its work items run (None: this process).
    checkpoint : Checkpoint or None
        Saved after each generation, block or start (`exoopt.optimize.core.checkpoint`).
    index : int
        The stage's number in the run (its place in the checkpoint).
    """

    progress: Progress | None = None
    executor: Executor | None = None
    checkpoint: Checkpoint | None = None
    index: int = 0


@dataclass
class State:
    """The run so far: the recorded stages and the incumbent.

    Attributes
    ----------
    stages : list of StageResult
        Finished recorded stages, in order (``stages[0]`` the global stage).
    x : ndarray, shape (n_free,), or None
        The incumbent design (None before the first stage).
    evaluation : Evaluation or None
        Of ``x`` alone.
    """

    stages: list[StageResult] = field(default_factory=list)
    x: Array | None = None
    evaluation: Evaluation | None = None

    @property
    def global_stage(self) -> StageResult:
        """The first stage's result (its elite starts the refinements)."""
        return self.stages[0]

    def add(self, st: StageResult) -> None:
        """Record a finished stage; its design becomes the incumbent when it ranks ahead."""
        self.stages.append(st)
        # a stage that decides on other evidence (the selection set) says so in its result
        if st.extra.get("replaces_incumbent") or self.evaluation is None or ranks_ahead(st.evaluation, self.evaluation):
            self.x, self.evaluation = st.x, st.evaluation

    def incumbent(self) -> tuple[Array, Evaluation]:
        """``(x, evaluation)`` of the incumbent (after the first stage)."""
        assert self.x is not None and self.evaluation is not None
        return self.x, self.evaluation


class Stage(Protocol):
    """One step of the optimiser (see the module docstring).

    Attributes
    ----------
    name : str
        Its key in `STAGES`.
    record : bool
        Whether its result is a stage of the run (checkpointed, in ``stages``, competing
        for the incumbent) or a report on the final design.
    """

    name: str
    record: bool

    def run(self, problem: Problem, state: State, settings: Settings, context: Context) -> StageResult:
        """Run the stage on ``problem`` after ``state``; its result (one design and its evaluation)."""
        ...


__all__ = ["Context", "Stage", "State"]

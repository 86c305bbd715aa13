"""The optimiser's settings: one typed, validated record, with defaults per kind of problem as one table.

`settings_for` layers, in order: the defaults of the problem's kind (`DEFAULTS`,
chosen by [`settings_kind`][exoopt.optimize.Problem.settings_kind]), the problem file's
``[optimizer]`` table, and the overrides (the command line, [`optimize`][exoopt.optimize.optimize]'s
keywords); then it checks the method against the problem's allowed stages and every count
against its minimum.

A `Settings` reads like the mapping ``result.json`` reports as ``optimizer``
(``settings["population"]``, ``dict(settings)``), so that the checkpoint's identity and the
report stay what they were.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, fields, replace
from typing import TYPE_CHECKING, Any

from exoopt.optimize.core.schema import OPTIMIZER_LIMITS

if TYPE_CHECKING:
    from exoopt.optimize.core.problem import Problem

#: Smallest and largest value of each count (the problem-file schema checks the same limits).
MINIMA = {k: lo for k, (lo, _) in OPTIMIZER_LIMITS.items()}


@dataclass(frozen=True, eq=False)
class Settings(Mapping[str, Any]):
    """The ``[optimizer]`` settings of one run.

    Attributes
    ----------
    method : str
        The global stage (a key of `STAGES`).
    population, generations : int
        Of DE, GA and NSGA-II; the complex search runs ``population * generations // 4``
        iterations per restart.
    refine : bool
        Whether the refinement stages of the problem run.
    seed : int
    elite : int
        Distinct best designs a global stage hands on.
    starts : int
        Multistart starts, complex restarts, Sobol starts of the hard-margin refinement.
    step : float
        Grid step (surface units: degrees, mm).
    polish : bool
        Whether the compass search on the problem's sample set runs after the refinements.
    selection_samples, validation_samples : int
        Rotations of the selection and the validation set of a ROM problem
        ([`exoopt.optimize.exo.sample_sets`][exoopt.optimize.exo.sample_sets]); 0 turns the selection stage
        or the validation off.
    select_polish : int
        Best designs the selection stage polishes on the selection set by a compass search (0: none).
    select_generations : int
        Generations of the selection stage's differential evolution on the selection set (0: none).
    restarts : int
        Independent runs the DE or GA global stage splits its ``generations`` over
        (``exoopt.optimize.search.evolution.run_restarts``; 1: one run; never more runs than generations).
    front_polish : bool
        Whether a front is polished: a ROM-ε front at ε = 0, 0.05, …
        ([`exoopt.optimize.exo.front`][exoopt.optimize.exo.front]), a cable front at its WMI end and at
        GSCI ≥ g ([`exoopt.optimize.cable.front`][exoopt.optimize.cable.front]).
    front_population, front_generations : int
        The polish's DE per target ε (ROM-ε front); for a cable front the complex search runs
        ``front_population * front_generations // 4`` iterations per target, as the complex stage.
    """

    method: str
    population: int
    generations: int
    refine: bool
    seed: int
    elite: int
    starts: int
    step: float
    polish: bool = True
    selection_samples: int = 0
    validation_samples: int = 0
    select_polish: int = 0
    select_generations: int = 0
    restarts: int = 1
    front_polish: bool = False
    front_population: int = 100
    front_generations: int = 300

    # -- the mapping view (the order of the fields, as result.json lists them) --------------------
    def __getitem__(self, key: str) -> Any:
        if key not in _NAMES:
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(_NAMES)

    def __len__(self) -> int:
        return len(_NAMES)

    def __repr__(self) -> str:
        return f"Settings({', '.join(f'{k}={v!r}' for k, v in self.items())})"

    def updated(self, values: Mapping[str, Any]) -> Settings:
        """A copy with ``values`` (``None`` values ignored), each checked for its type."""
        out: dict[str, Any] = {}
        for k, v in values.items():
            if v is None:
                continue
            if k not in _NAMES:
                raise ValueError(f"unknown optimizer setting {k!r} (known: {', '.join(_NAMES)})")
            out[k] = _typed(k, v)
        return replace(self, **out)


_NAMES = tuple(f.name for f in fields(Settings))
_INTS = (
    "population",
    "generations",
    "seed",
    "elite",
    "starts",
    "selection_samples",
    "validation_samples",
    "select_polish",
    "select_generations",
    "restarts",
    "front_population",
    "front_generations",
)


def _typed(key: str, v: Any) -> Any:
    """A setting's value in its type (integers stay integers, a step stays as given), or ValueError."""
    if key == "method":
        if not isinstance(v, str):
            raise ValueError(f"method {v!r} is not a name")
        return v
    if key in ("refine", "polish", "front_polish"):
        return bool(v)
    if key == "step":
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ValueError(f"step {v!r} is not a finite number")
        return v
    if isinstance(v, bool):
        raise ValueError(f"{key} {v!r} is not an integer")
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{key} {v!r} is not an integer") from None
    if not f.is_integer():
        raise ValueError(f"{key} {v!r} is not an integer")
    return int(v)


#: Rotations of the default selection and validation sets.
LARGE_SAMPLES = 1_000_000

#: The defaults per kind of problem (`settings_kind`).
DEFAULTS: dict[str, Settings] = {
    # cable fronts of WMI against GSCI: NSGA-II, then the polish of the WMI end and of WMI at
    # GSCI >= g (the complex search, 24 * 25 // 4 = 150 iterations per target, and a compass search)
    "pareto": Settings(
        "nsga2", 100, 100, False, 0, 10, 1, 10.0, front_polish=True, front_population=24, front_generations=25
    ),
    # ROM-eps fronts: NSGA-II, then the eps-constraint polish; the selection set's ROM per point
    "exo-pareto": Settings(
        "nsga2", 100, 100, False, 0, 10, 1, 10.0, front_polish=True, selection_samples=LARGE_SAMPLES
    ),
    # cable rehabilitators: Mustafa et al.'s modified complex search, four restarts
    "cable": Settings("complex", 40, 25, True, 0, 4, 4, 25.0),
    # cable tasks of poses: a short complex search seeds IPOPT, which does the fine work on every pose
    "cable-task": Settings("complex", 24, 10, True, 0, 3, 3, 25.0),
    # exoskeleton, minimise an expression: a GA with the requirement as a constraint
    "exo-minimize": Settings("ga", 200, 50, True, 0, 6, 3, 10.0, validation_samples=LARGE_SAMPLES),
    # exoskeleton, maximise ROM: differential evolution, 100 x 500 designs on the training set in
    # three independent runs, then their final populations finished on the selection set
    # (re-ranked, DE 100 x 40 from them); the IPOPT surrogate and the compass searches on the
    # training and the selection set: measured, off
    "exo-maximize": Settings(
        "de",
        100,
        500,
        False,
        0,
        100,
        32,
        10.0,
        polish=False,
        selection_samples=LARGE_SAMPLES,
        validation_samples=LARGE_SAMPLES,
        select_polish=0,
        select_generations=40,
        restarts=3,
    ),
}


def default_settings(problem: Problem) -> Settings:
    """The ``[optimizer]`` defaults for a problem's kind (a row of `DEFAULTS`)."""
    return DEFAULTS[problem.settings_kind()]


def settings_for(problem: Problem, overrides: Mapping[str, Any] | None = None) -> Settings:
    """Defaults, then the file's ``[optimizer]``, then ``overrides`` (``None`` values ignored), validated.

    Raises
    ------
    ValueError
        A method the problem does not take, a Pareto objective without NSGA-II (or NSGA-II
        without one), a count below its minimum (one line).
    """
    s = default_settings(problem).updated(problem.spec.optimizer).updated(overrides or {})
    allowed = problem.allowed_methods()
    if s.method not in allowed:
        raise ValueError(f"method {s.method!r} is not one of {', '.join(allowed)}")
    if problem.is_pareto != (s.method == "nsga2"):
        raise ValueError(f"method {s.method!r}: a Pareto objective takes nsga2 and only it takes nsga2")
    for k, (lo, hi) in OPTIMIZER_LIMITS.items():
        if s[k] < lo:
            raise ValueError(f"{k} {s[k]} must be at least {lo}")
        if s[k] > hi:
            raise ValueError(f"{k} {s[k]} must be at most {hi:,}")
    for k in ("selection_samples", "validation_samples"):
        if s[k] == 1:
            raise ValueError(f"{k} 1 must be 0 (off) or at least 2")
    if s.method == "nsga2":
        need, have = nsga2_memory(s.population), physical_memory()
        if have is not None and need > have // 2:
            raise ValueError(
                f"population {s.population:,} does not fit in memory for nsga2: sorting "
                f"{2 * s.population:,} designs by dominance takes about {need / 2**30:,.0f} GiB, "
                f"this machine has {have / 2**30:,.0f} GiB"
            )
    return s


def nsga2_memory(population: int) -> int:
    """Bytes NSGA-II's non-dominated sorting may take for ``population``: a dominance matrix of
    the parents and offspring, ``(2 population)^2`` 8-byte entries (an upper estimate)."""
    return 8 * (2 * population) ** 2


def physical_memory() -> int | None:
    """This machine's memory in bytes, or None where the system does not say."""
    import os

    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


__all__ = ["DEFAULTS", "MINIMA", "Settings", "default_settings", "nsga2_memory", "physical_memory", "settings_for"]

"""The configuration study's optimisation: the best r1, r2, d1, d2 of one symmetric cable layout.

Mustafa et al. compare the symmetric 4-6 cable configurations
(`exoopt.cable.configurations`) by the best design of each, found by the modified complex
search (`complex_search`): WMI first, GSCI between equal WMI,
within their bounds (§4). ``scripts/configuration_study.py`` runs every configuration.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from exoopt.cable.configurations import Configuration, configuration
from exoopt.cable.design_eval import CableDesignProblem
from exoopt.cable.workspace import WorkspaceLimits
from exoopt.optimize.search.complex import complex_search, lex_less

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ConfigurationOptimum:
    """Best design of one configuration found by the complex search (mm; WMI, GSCI).

    ``start_*`` describe the best point of the first search's initial complex;
    ``statuses`` the stopping reason of each restart.
    """

    name: str
    m: int
    design_mm: tuple[float, float, float, float]
    wmi: float
    gsci: float
    start_design_mm: tuple[float, float, float, float]
    start_wmi: float
    start_gsci: float
    n_evaluations: int
    seconds: float
    statuses: tuple[str, ...]


def optimise_configuration(
    config: Configuration | str,
    n: int = 25,
    *,
    seed: int = 0,
    restarts: int = 3,
    max_iter: int = 300,
    x_tol: float = 1e-3,
    limits: WorkspaceLimits | None = None,
    interference: Any = None,
) -> ConfigurationOptimum:
    """Maximise WMI, then GSCI, over r1, r2, d1, d2 within Mustafa et al.'s bounds (§4).

    ``restarts`` independent complex searches (`complex_search`,
    seeds spawned from ``seed``) on the partition of resolution ``n``; the
    lexicographically best result is returned. Deterministic for a seed. With
    ``interference`` (an [`Interference`][exoopt.cable.interference.Interference] geometry)
    WMI and GSCI count only interference-free poses.
    """
    cfg = configuration(config) if isinstance(config, str) else config
    prob = CableDesignProblem(cfg, n, limits, interference=interference)
    t0 = time.perf_counter()
    best = None
    statuses = []
    first = None
    for child in np.random.SeedSequence(seed).spawn(restarts):
        r = complex_search(
            prob, prob.lower, prob.upper, seed=np.random.default_rng(child), max_iter=max_iter, x_tol=x_tol
        )
        statuses.append(r.status)
        if first is None:
            first = r
        if best is None or lex_less(r.f_best, best.f_best):
            best = r
    assert best is not None and first is not None
    return ConfigurationOptimum(
        name=cfg.name,
        m=cfg.m,
        design_mm=_as4(best.x_best),
        wmi=float(-best.f_best[0]),
        gsci=float(-best.f_best[1]),
        start_design_mm=_as4(first.x_initial_best),
        start_wmi=float(-first.f_initial_best[0]),
        start_gsci=float(-first.f_initial_best[1]),
        n_evaluations=prob.n_evaluations,
        seconds=time.perf_counter() - t0,
        statuses=tuple(statuses),
    )


def _as4(x: Array) -> tuple[float, float, float, float]:
    a, b, c, d = (float(v) for v in x)
    return a, b, c, d


__all__ = ["ConfigurationOptimum", "optimise_configuration"]

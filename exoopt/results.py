"""The result folder of an optimisation run (surface layer: files and pictures).

``write_result_dir(result, folder)`` writes, each file atomically:

- ``result.json`` -- `to_dict()`;
- ``history.csv`` -- one row per generation of every stage:
  ``stage,generation,n_evaluations,best,mean,n_feasible,best_violation`` (an infinite figure
  written ``inf`` or ``-inf``, an undefined one ``nan``);
- ``convergence.png`` -- best and mean objective per generation;
- ``rom-map.png`` (exoskeleton) or ``workspace.png`` (cable) -- the best design
  (the problem's ``plot_design``);
- ``pareto.csv`` and ``pareto.png`` for a Pareto objective;
- the files only the problem's kind writes (its ``write_result_files``): for a cable task of
  poses ``tensions.csv`` (per pose: whether it holds the load, its peak tension, the tensions
  that hold it, the slack to each bound, ``lambda_min`` with ``min_stiffness``, the smallest
  interference margin with ``interference``), and ``tensions.png`` as its design picture.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

from exoopt.csvfiles import write_csv
from exoopt.fileio import atomic_write, dumps_json

#: Every file `write_result_dir()` may write: a fresh run removes these from its folder first
#: (`remove_earlier_results()`), so no file of another run is left beside its own.
RESULT_FILES = (
    "result.json",
    "history.csv",
    "convergence.png",
    "rom-map.png",
    "workspace.png",
    "pareto.csv",
    "pareto.png",
    "tensions.csv",
    "tensions.png",
)


def remove_earlier_results(folder: str | os.PathLike[str]) -> list[str]:
    """Remove the `RESULT_FILES` of an earlier run from ``folder``; returns the names removed.

    Only those names, and only regular files or links, are removed; anything else in the
    folder is left as it is. A missing folder removes nothing.
    """
    removed = []
    for name in RESULT_FILES:
        p = Path(folder) / name
        if p.is_symlink() or p.is_file():
            p.unlink()
            removed.append(name)
    return removed


__all__ = [
    "HISTORY_COLUMNS",
    "RESULT_FILES",
    "pareto_columns",
    "remove_earlier_results",
    "write_history",
    "write_result_dir",
]

HISTORY_COLUMNS = ("stage", "generation", "n_evaluations", "best", "mean", "n_feasible", "best_violation")


def _fmt(v: Any) -> str:
    """A history figure as text: ``nan``, ``inf`` and ``-inf`` as themselves (an infinite best or
    mean is an infeasible generation's, not an undefined one), others to 10 significant digits."""
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return f"{v:.10g}"
    return str(v)


def write_history(result: Any, path: str | os.PathLike[str]) -> None:
    rows = [[_fmt(h.get(c, "")) for c in HISTORY_COLUMNS] for h in result.history]
    write_csv(path, HISTORY_COLUMNS, rows)


def pareto_columns(result: Any) -> list[str]:
    """``eps, rom_percent`` then the design variables (exoskeleton); ``wmi, gsci`` then them (cable);
    last ``selection_rom_percent`` (each point's ROM on the selection set) when the run has one."""
    last = ["selection_rom_percent"] if result.pareto and "selection_rom_percent" in result.pareto[0] else []
    return list(result.problem.pareto_columns()) + last


def write_result_dir(result: Any, folder: str | os.PathLike[str], plots: bool = True) -> list[Path]:
    """Write the run's files into ``folder`` (created if missing); returns the paths written."""
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    d = result.to_dict()
    with atomic_write(out / "result.json", "w", encoding="utf-8") as fh:
        fh.write(dumps_json(d) + "\n")
    written.append(out / "result.json")
    write_history(result, out / "history.csv")
    written.append(out / "history.csv")
    p = result.problem
    written += p.write_result_files(result, out)
    if result.pareto:
        cols = pareto_columns(result)
        write_csv(out / "pareto.csv", cols, [[_fmt(r[c]) for c in cols] for r in result.pareto])
        written.append(out / "pareto.csv")
    if not plots:
        return written
    from exoopt.plotting import plot_convergence, plot_pareto

    labels: dict[str, str] = {"rom": "ROM (% of the human range)", "wmi": "WMI", "wfi": "wrench-feasible share wfi"}
    terms = p.terms
    name = labels.get(str(terms[0]), str(terms[0])) if isinstance(terms, list) else f"{terms} (minimised)"
    plot_convergence(result.history, out / "convergence.png", name, title=p.describe())
    written.append(out / "convergence.png")
    if result.pareto:
        x, y = p.pareto_axes()
        plot_pareto(
            result.pareto,
            x,
            y,
            out / "pareto.png",
            p.pareto_reference_points(),
            title=p.describe(),
            **_optima(result),
        )
        written.append(out / "pareto.png")
    written.append(p.plot_design(result.x, out / p.design_picture))
    written += p.extra_pictures(result, out)
    return written


def _optima(result: Any) -> dict[str, Any]:
    """The single-objective optima of a front's polish, as [`plot_pareto`][exoopt.plotting.plot_pareto]'s
    keywords: ``(eps, rom)`` per target ε of a ROM-ε front; ``(gsci, wmi)`` per GSCI target of a
    cable front, whose WMI end (WMI maximised, GSCI between equals) is also the ``optimum``."""
    for st in result.stages:
        if st.method == "front-polish":
            return {"optima": [(float(e), float(r)) for e, r in zip(st.extra["targets"], st.extra["rom"], strict=True)]}
        if st.method == "cable-front-polish":
            pts = [(float(g), float(w)) for g, w in zip(st.extra["gsci"], st.extra["wmi"], strict=True)]
            return {
                "optima": pts[1:],
                "optima_label": "polished: WMI maximised at GSCI ≥ g",
                "optimum": (*pts[0], "WMI maximised (GSCI breaks ties)"),
            }
    return {}

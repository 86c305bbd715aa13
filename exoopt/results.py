"""The result folder of an optimisation run (surface layer: files and pictures).

``write_result_dir(result, folder)`` writes, each file atomically:

- ``result.json`` -- `to_dict()`;
- ``history.csv`` -- one row per generation of every stage:
  ``stage,generation,n_evaluations,best,mean,n_feasible,best_violation``;
- ``convergence.png`` -- best and mean objective per generation;
- ``rom-map.png`` (exoskeleton) or ``workspace.png`` (cable) -- the best design;
- ``pareto.csv`` and ``pareto.png`` for a Pareto objective.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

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
    if isinstance(v, float):
        return "nan" if not np.isfinite(v) else f"{v:.10g}"
    return str(v)


def write_history(result: Any, path: str | os.PathLike[str]) -> None:
    rows = [[_fmt(h.get(c, "")) for c in HISTORY_COLUMNS] for h in result.history]
    write_csv(path, HISTORY_COLUMNS, rows)


def pareto_columns(result: Any) -> list[str]:
    """``eps, rom_percent`` then the design variables (exoskeleton); ``wmi, gsci`` then them (cable);
    last ``selection_rom_percent`` (each point's ROM on the selection set) when the run has one."""
    p = result.problem
    first = ["eps", "rom_percent"] if p.mechanism == "exo" else ["wmi", "gsci"]
    last = ["selection_rom_percent"] if result.pareto and "selection_rom_percent" in result.pareto[0] else []
    return first + [n for n in p.names if n not in first] + last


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
        x, y = ("eps", "rom_percent") if p.mechanism == "exo" else ("gsci", "wmi")
        plot_pareto(
            result.pareto,
            x,
            y,
            out / "pareto.png",
            _reference_points(result),
            title=p.describe(),
            optima=_optima(result),
        )
        written.append(out / "pareto.png")
    if p.mechanism == "exo":
        written.append(_rom_map(result, out / "rom-map.png"))
    else:
        written.append(_workspace(result, out / "workspace.png"))
    return written


def _reference_points(result: Any) -> list[tuple[float, float, str]]:
    """Carmichael & Liu's Table 3 designs of the problem's mode under the same model (exoskeleton fronts)."""
    p = result.problem
    if p.mechanism != "exo":
        x = np.array([p.reference[n] for n in p.free])
        ev = p.evaluate(x[None, :])
        return [(float(ev.metrics["gsci"][0]), float(ev.metrics["wmi"][0]), "reference")]
    from exoopt.published import seed000_cases

    pts = []
    for c in seed000_cases():
        if c["task"] != "full" or c["mode"] != p.model.mode:
            continue
        rom = p.model.rom_of_designs(np.radians([c["design"]]), eps=np.array([c["eps"]]))[0]
        pts.append((float(c["eps"]), float(rom), f"Table 3 ε {c['eps']:g}"))
    return pts


def _optima(result: Any) -> list[tuple[float, float]]:
    """The single-objective optima of the front's ε-constraint polish (``(eps, rom)`` per target)."""
    for st in result.stages:
        if st.method == "front-polish":
            return [(float(e), float(r)) for e, r in zip(st.extra["targets"], st.extra["rom"], strict=True)]
    return []


def _rom_map(result: Any, path: Path) -> Path:
    from exoopt.exo.design import Design
    from exoopt.plotting import plot_rom_map

    p = result.problem
    D, eps = p.designs_rad(result.x[None, :])
    m = p.model.replace(eps=float(eps[0])) if "eps" in p.free else p.model
    design = Design(*D[0])
    plot_rom_map(m.samples, m.per_sample(design), m.evaluate(design), path)
    return path


def _workspace(result: Any, path: Path) -> Path:
    from exoopt.cable.design_eval import layout_builder
    from exoopt.cable.workspace import arm_load, evaluate_workspace
    from exoopt.plotting import plot_cable_workspace

    p = result.problem
    v = result.design
    layout = layout_builder(p.family)(v["r1"], v["r2"], v["d1"], v["d2"])
    kw: dict[str, Any] = {}
    if p.load is not None:
        kw = {"load": arm_load(p.load.mass_kg, p.load.com_mm), "t_min": p.load.t_min, "t_max": p.load.t_max}
    res = evaluate_workspace(layout, p.n, p.limits, **kw)
    plot_cable_workspace(res, path, layout=layout, limits=p.limits)
    return path

"""The result folder of an optimisation run (surface layer: files and pictures).

``write_result_dir(result, folder)`` writes, each file atomically:

- ``result.json`` -- `to_dict()`;
- ``history.csv`` -- one row per generation of every stage:
  ``stage,generation,n_evaluations,best,mean,n_feasible,best_violation``;
- ``convergence.png`` -- best and mean objective per generation;
- ``rom-map.png`` (exoskeleton) or ``workspace.png`` (cable) -- the best design;
- ``pareto.csv`` and ``pareto.png`` for a Pareto objective;
- for a cable task of poses, ``tensions.csv`` (per pose: whether it holds the load, its peak
  tension, the tensions that hold it, the slack to each bound, ``lambda_min`` with
  ``min_stiffness``, the smallest interference margin with ``interference``) and
  ``tensions.png`` (the tensions along the task, the reference design's peak beside them)
  instead of ``workspace.png``.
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
    if isinstance(v, float):
        return "nan" if not np.isfinite(v) else f"{v:.10g}"
    return str(v)


def write_history(result: Any, path: str | os.PathLike[str]) -> None:
    rows = [[_fmt(h.get(c, "")) for c in HISTORY_COLUMNS] for h in result.history]
    write_csv(path, HISTORY_COLUMNS, rows)


def pareto_columns(result: Any) -> list[str]:
    """``eps, rom_percent`` then the design variables (exoskeleton); ``wmi, gsci`` then them (cable)."""
    p = result.problem
    first = ["eps", "rom_percent"] if p.mechanism == "exo" else ["wmi", "gsci"]
    return first + [n for n in p.names if n not in first]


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
    task = _verification(result)
    if task is not None:
        write_tensions(result, task, out / "tensions.csv")
        written.append(out / "tensions.csv")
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
        plot_pareto(result.pareto, x, y, out / "pareto.png", _reference_points(result), title=p.describe())
        written.append(out / "pareto.png")
    if p.mechanism == "exo":
        written.append(_rom_map(result, out / "rom-map.png"))
    elif task is not None:
        written.append(_task_tensions(result, task, out / "tensions.png"))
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


def _verification(result: Any) -> dict[str, Any] | None:
    """The final verification of a cable task (the ``verify`` stage's record), or None."""
    for st in reversed(result.stages):
        if st.method == "verify" and "verification" in st.extra:
            return dict(st.extra["verification"])
    return None


def tension_columns(m: int, stiffness: bool, interference: bool) -> list[str]:
    """Header of ``tensions.csv``."""
    cols = ["pose", "phi", "theta", "sigma", "held", "peak"] + [f"t{i + 1}" for i in range(m)]
    cols += ["slack_tmin", "slack_tmax"]
    if stiffness:
        cols.append("lambda_min")
    if interference:
        cols.append("clearance")
    return cols


def write_tensions(result: Any, v: dict[str, Any], path: str | os.PathLike[str]) -> None:
    """``tensions.csv`` of a verified cable task (angles in degrees, tensions in N, ``lambda_min``
    in N m/rad, clearance in mm; empty cells where a pose cannot be held)."""
    p = result.problem
    deg = np.degrees(p.poses)
    m = p.family.m
    lam, clr = v.get("lambda_min"), v.get("clearance")
    cols = tension_columns(m, lam is not None, clr is not None)
    rows = []
    for j in range(p.n_poses):
        t = [np.nan if x is None else float(x) for x in v["tensions"][j]]
        ok = all(np.isfinite(t))
        row = [str(j + 1), *(_fmt(float(a)) for a in deg[j]), str(int(v["held"][j]))]
        row.append("" if v["peak"][j] is None else _fmt(float(v["peak"][j])))
        row += [_fmt(x) if ok else "" for x in t]
        row += [_fmt(min(t) - p.t_min), _fmt(p.t_max - max(t))] if ok else ["", ""]
        if lam is not None:
            row.append("" if lam[j] is None else _fmt(float(lam[j])))
        if clr is not None:
            row.append("" if clr[j] is None else _fmt(float(clr[j])))
        rows.append(row)
    write_csv(path, cols, rows)


def _task_tensions(result: Any, v: dict[str, Any], path: Path) -> Path:
    from exoopt.plotting import plot_task_tensions

    p = result.problem
    T = np.array([[np.nan if x is None else float(x) for x in row] for row in v["tensions"]])
    ref = np.array([p.reference[n] for n in p.free], float)
    ref_peak = p.peaks(ref[None, :])[0]
    d = result.design
    title = f"{p.layout_name} layout r1 {d['r1']:.0f}, r2 {d['r2']:.0f}, d1 {d['d1']:.0f}, d2 {d['d2']:.0f} mm"
    r = p.reference
    label = f"reference {r['r1']:.0f}/{r['r2']:.0f}/{r['d1']:.0f}/{r['d2']:.0f} mm"
    plot_task_tensions(T, v["held"], p.t_min, p.t_max, path, title, ref_peak, label)
    return path

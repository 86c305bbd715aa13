"""Measure the tables of docs/optimisation.md: ``exoopt optimize`` against the papers and generic optimisers.

Sections (``--rows``, comma-separated; default all):

- ``table3``: the eight Table 3 problems of Carmichael & Liu; ``tasks``: its tasks A and B (Table 4).
  Each is run by :func:`exoopt.optimize.optimize` with the file's settings and ``seed=0``,
  then by scipy's differential evolution and by pymoo's GA with its default operators on the
  same model with the same number of design evaluations;
- ``grid``: the exhaustive 10 deg grid (``exoopt grid --step 10 --json``) of mode 1 and mode 2, eps 0;
- ``pareto``: the ROM-eps fronts (NSGA-II) of mode 1 and mode 2; copies ``pareto.png`` to docs/img/;
- ``cable``: Mustafa et al.'s 3-3 design optimisation (WMI) and the arm-weight problem (WFI);
- ``cable-front``: the 3-3 front of WMI against GSCI (NSGA-II, then the polish) for seeds 0 and 1,
  per GSCI target beside the single-objective run (``seed001_3_3.toml``, the same seed) with
  ``[require] gsci = g``; copies seed 0's ``pareto.png`` to docs/img/pareto-cable.png;
- ``hard``: the hard-margin reaching problem (minimise a1 + a2, every sample reached).

Every run is seeded, so the figures are deterministic (the seconds are not). Each invocation
updates its sections of ``docs/optimisation-results.json`` (others are kept), then prints the
markdown tables of every section the file holds. ``--print-only`` prints them without running.

docs/optimisation.md does not hold copies of these tables: its markers ``<!-- generated: NAME -->``
(``rom-tables``, ``rom-verdict``, ``grid-table``, ``pareto-table``, ``cable-table``, ``cable-front-table``,
``hard-tables``, ``seconds``) and the figures its prose quotes, ``{{ opt.NAME }}`` (see
``rom_facts``), are filled in from the results file by the site's build (``fill``, called by
``scripts/mkdocs_hooks.py``). Updating the JSON updates the page; write new prose figures as
``{{ opt.NAME }}``, adding the figure to ``rom_facts`` if it is not there yet.

    python scripts/optimisation_tables.py --rows table3,tasks
    python scripts/optimisation_tables.py --rows grid,pareto,cable,hard
    python scripts/optimisation_tables.py --rows cable-front
    python scripts/optimisation_tables.py --print-only
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"
RESULTS = ROOT / "docs" / "optimisation-results.json"
IMG = ROOT / "docs" / "img"

TABLE3 = [f"seed000_table3_mode{m}_eps{e}.toml" for m in (1, 2) for e in ("0", "0.1", "0.2", "0.3")]
TASKS = ["seed000_task_A.toml", "seed000_task_B.toml"]
GRIDS = ["seed000_table3_mode1_eps0.toml", "seed000_table3_mode2_eps0.toml"]
PARETO = {1: "seed000_pareto_mode1.toml", 2: "seed000_pareto_mode2.toml"}
CABLE = ["seed001_3_3.toml", "seed001_3_3_arm_weight.toml"]
CABLE_FRONT = "seed001_3_3_pareto.toml"
CABLE_FRONT_SEEDS = (0, 1)
HARD = "seed000_hard_margin_reaching.toml"
SECTIONS = ("table3", "tasks", "grid", "pareto", "cable", "cable-front", "hard")
EPS_TARGETS = (0.0, 0.1, 0.2, 0.3)


def _rel(p: Path) -> str:
    return str(p.relative_to(ROOT))


def _machine() -> dict[str, Any]:
    import pymoo
    import scipy

    from exoopt import __version__

    return {
        "cpus": os.cpu_count(),
        "processor": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "pymoo": pymoo.__version__,
        "exoopt": __version__,
    }


# --------------------------------------------------------------------------------------------- runs
def run_de(problem: Any, budget: int, seed: int = 0) -> dict[str, Any]:
    """scipy's differential evolution on ``-ROM``, one batch call per generation, about ``budget`` designs."""
    from scipy.optimize import differential_evolution

    n = problem.n_free
    popsize = 20  # 20 * n designs per generation
    maxiter = max(1, round(budget / (popsize * n)) - 1)
    count = {"n": 0}

    def f(X: np.ndarray) -> np.ndarray:  # vectorized: X is (n_var, S), one column per design
        X = np.asarray(X, float)
        X = X.T if X.ndim == 2 else X[None, :]
        count["n"] += len(X)
        return -problem.evaluate(X).objective

    t0 = time.perf_counter()
    res = differential_evolution(
        f,
        list(zip(problem.lower, problem.upper, strict=True)),
        popsize=popsize,
        maxiter=maxiter,
        tol=0.0,
        polish=False,
        seed=seed,
        vectorized=True,
        updating="deferred",
    )
    x = np.asarray(res.x, float)
    return {
        "best": float(problem.evaluate(x[None, :]).objective[0]),
        "validation": float(problem.rom(x[None, :], problem.validation_model())[0]),
        "design": problem.design_dict(x),
        "n_evaluations": int(count["n"]),
        "popsize": popsize,
        "maxiter": maxiter,
        "nit": int(res.nit),
        "seconds": round(time.perf_counter() - t0, 2),
    }


def run_pymoo_ga(problem: Any, budget: int, seed: int = 0) -> dict[str, Any]:
    """pymoo's GA with its default operators, population 100, ``budget // 100`` generations."""
    from exoopt.optimize.search.evolution import run_ga

    t0 = time.perf_counter()
    st = run_ga(problem, population=100, generations=max(1, budget // 100), seed=seed, defaults=True)
    x = np.asarray(st.x, float)
    return {
        "best": float(st.objective),
        "validation": float(problem.rom(x[None, :], problem.validation_model())[0]),
        "design": problem.design_dict(x),
        "n_evaluations": int(st.n_evaluations),
        "seconds": round(time.perf_counter() - t0, 2),
    }


def _stages(r: Any) -> list[dict[str, Any]]:
    return r.to_dict()["stages"]


def rom_row(name: str) -> dict[str, Any]:
    """exoopt, the paper's design, DE and pymoo's GA on one maximise-ROM problem."""
    from exoopt.optimize import Problem, optimize

    path = PROBLEMS / name
    problem = Problem.from_toml(path)
    r = optimize(problem, seed=0)
    budget = r.n_evaluations
    row = {
        "problem": _rel(path),
        "description": problem.spec.description,
        "published_rom": problem.spec.published.get("rom_percent"),
        "reference_rom": r.reference["rom_percent"],
        "reference_validation": r.reference.get("validation_rom_percent"),
        "exoopt": {
            "best": r.objective,
            "validation": r.validation_rom_percent,
            "design": r.design,
            "status": r.status,
            "n_evaluations": budget,
            "seconds": round(r.seconds, 2),
            "stages": _stages(r),
        },
    }
    print(f"{name}: exoopt {r.objective:.2f} ({budget} evaluations, {r.seconds:.1f} s)", file=sys.stderr)
    g = optimize(problem, seed=0, method="ga", population=500, generations=100)
    row["exoopt_ga"] = {
        "best": g.objective,
        "validation": g.validation_rom_percent,
        "design": g.design,
        "n_evaluations": g.n_evaluations,
        "seconds": round(g.seconds, 2),
    }
    print(f"  exoopt with Carmichael & Liu's GA {g.objective:.2f}", file=sys.stderr)
    row["de"] = run_de(problem, budget)
    print(f"  DE {row['de']['best']:.2f} ({row['de']['seconds']} s)", file=sys.stderr)
    row["pymoo_ga"] = run_pymoo_ga(problem, budget)
    print(f"  pymoo GA {row['pymoo_ga']['best']:.2f} ({row['pymoo_ga']['seconds']} s)", file=sys.stderr)
    return row


def grid_row(name: str) -> dict[str, Any]:
    """``exoopt grid PROBLEM --step 10 --json`` and the Table 3 exoopt best of the same problem."""
    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-m", "exoopt", "grid", f"problems/{name}", "--step", "10", "--json"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    )
    d = json.loads(out.stdout)
    best = d["best"][0]
    return {
        "problem": f"problems/{name}",
        "n_evaluated": d["n_evaluated"],
        "best_rom": best["rom_percent"],
        "best_design": best["design"],
        "seconds": round(time.perf_counter() - t0, 2),
    }


def pareto_row(mode: int) -> dict[str, Any]:
    from exoopt.optimize import Problem, optimize
    from exoopt.results import write_result_dir

    path = PROBLEMS / PARETO[mode]
    problem = Problem.from_toml(path)
    r = optimize(problem, seed=0)
    with tempfile.TemporaryDirectory() as tmp:
        write_result_dir(r, tmp, plots=True)
        IMG.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(Path(tmp) / "pareto.png", IMG / f"pareto-mode{mode}.png")
    front = sorted(({k: float(v) for k, v in p.items()} for p in r.pareto), key=lambda p: p["eps"])
    at: dict[str, Any] = {}
    for t in EPS_TARGETS:
        below = [p for p in front if p["eps"] <= t + 1e-12]
        above = [p for p in front if p["eps"] >= t - 1e-12]
        at[f"{t:g}"] = {
            "below": max(below, key=lambda p: p["eps"]) if below else None,  # largest eps <= t
            "above": min(above, key=lambda p: p["eps"]) if above else None,  # smallest eps >= t
        }
    print(f"pareto mode {mode}: {len(front)} points, {r.seconds:.1f} s", file=sys.stderr)
    return {
        "problem": _rel(path),
        "n_points": len(front),
        "n_evaluations": r.n_evaluations,
        "seconds": round(r.seconds, 2),
        "front": front,
        "at": at,
        "image": f"img/pareto-mode{mode}.png",
    }


def cable_row(name: str) -> dict[str, Any]:
    from exoopt.optimize import Problem, optimize

    path = PROBLEMS / name
    problem = Problem.from_toml(path)
    r = optimize(problem, seed=0)
    d = r.to_dict()
    keys = [k for k in ("wmi", "gsci", "wfi") if k in d]
    print(f"{name}: {r.objective:.4f} ({r.seconds:.1f} s)", file=sys.stderr)
    return {
        "problem": _rel(path),
        "objective": d["objective_name"],
        "status": r.status,
        "design": r.design,
        "metrics": {k: d[k] for k in keys},
        "reference_design": {k: d["reference"]["design"][k] for k in r.design},
        "reference_metrics": {k: d["reference"][k] for k in keys if k in d["reference"]},
        "published": d.get("published", {}),
        "n_evaluations": r.n_evaluations,
        "seconds": round(r.seconds, 2),
        "stages": d["stages"],
    }


def _best_at(rows: list[dict[str, Any]], g: float) -> float | None:
    """The largest WMI of the front ``rows`` at GSCI >= ``g`` (None when no point reaches ``g``)."""
    w = [r["wmi"] for r in rows if r["gsci"] >= g]
    return max(w) if w else None


def cable_front_row(seed: int) -> dict[str, Any]:
    """The cable front of ``seed`` (NSGA-II alone, after the polish, its timing) and, per GSCI
    target, the single-objective run of the same seed at ``GSCI >= g`` (g = 0: the default run)."""
    from exoopt.optimize import Problem, optimize
    from exoopt.optimize.cable.front import gsci_problem
    from exoopt.results import write_result_dir

    path = PROBLEMS / CABLE_FRONT
    r = optimize(Problem.from_toml(path), seed=seed)
    load = os.getloadavg()[0]
    if seed == 0:
        with tempfile.TemporaryDirectory() as tmp:
            write_result_dir(r, tmp, plots=True)
            IMG.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(Path(tmp) / "pareto.png", IMG / "pareto-cable.png")
    nsga = [{k: float(v) for k, v in p.items()} for p in r.stages[0].extra["pareto_front"]]
    front = [{k: float(v) for k, v in p.items()} for p in r.pareto]
    pol = r.stages[1].extra
    single = Problem.from_toml(PROBLEMS / "seed001_3_3.toml")
    rows = []
    for g, w, gs in zip(pol["targets"], pol["wmi"], pol["gsci"], strict=True):
        s = optimize(gsci_problem(single, g), seed=seed)
        rows.append(
            {
                "gsci": g,
                "nsga2": _best_at(nsga, g),
                "front": _best_at(front, g),
                "polished": {"wmi": w, "gsci": gs},
                "single": {
                    "wmi": float(s.evaluation.metrics["wmi"][0]),
                    "gsci": float(s.evaluation.metrics["gsci"][0]),
                    "status": s.status,
                    "seconds": round(s.seconds, 2),
                    "design": s.design,
                },
            }
        )
        print(f"cable front seed {seed}, gsci >= {g:g}: front {rows[-1]['front']:.4f}, single "
              f"{rows[-1]['single']['wmi']:.4f}", file=sys.stderr)
    return {
        "problem": _rel(path),
        "seed": seed,
        "n_points": len(front),
        "n_nsga2_points": len(nsga),
        "design": r.design,
        "seconds": round(r.seconds, 2),
        "load": round(load, 2),
        "stages": [
            {"method": st.method, "evaluations": st.n_evaluations, "seconds": round(st.seconds, 2)} for st in r.stages
        ],
        "rows": rows,
        "image": "img/pareto-cable.png",
    }


def hard_row() -> dict[str, Any]:
    from exoopt.optimize import Problem, optimize

    path = PROBLEMS / HARD
    problem = Problem.from_toml(path)
    r = optimize(problem, seed=0)
    statuses = [s.extra.get("solver", {}).get("statuses") for s in r.stages]
    stages = _stages(r)
    for s, st in zip(stages, statuses, strict=True):
        if st is not None:
            s["ipopt_statuses"] = st
    print(f"hard margin: {r.status} {r.objective:.3f} ({r.seconds:.1f} s)", file=sys.stderr)
    return {
        "problem": _rel(path),
        "status": r.status,
        "design": r.design,
        "objective": r.objective,
        "rom_percent": float(r.evaluation.metrics["rom_percent"][0]),
        "reference_objective": r.reference["objective"],
        "reference_rom_percent": r.reference["rom_percent"],
        "reference_meets_requirements": r.reference["meets_requirements"],
        "min_margins": r.min_margins,
        "margin_units": r.margin_units,
        "n_evaluations": r.n_evaluations,
        "seconds": round(r.seconds, 2),
        "stages": stages,
    }


def run_section(name: str) -> Any:
    if name == "table3":
        return [rom_row(p) for p in TABLE3]
    if name == "tasks":
        return [rom_row(p) for p in TASKS]
    if name == "grid":
        return [grid_row(p) for p in GRIDS]
    if name == "pareto":
        return {str(m): pareto_row(m) for m in PARETO}
    if name == "cable":
        return [cable_row(p) for p in CABLE]
    if name == "cable-front":
        runs = [cable_front_row(s) for s in CABLE_FRONT_SEEDS]
        return {"date": time.strftime("%Y-%m-%d", time.gmtime()), "runs": runs}
    if name == "hard":
        return hard_row()
    raise ValueError(name)


# ------------------------------------------------------------------------------------------ tables
def _f(v: Any, nd: int = 2) -> str:
    return "–" if v is None else f"{v:.{nd}f}"


def _label(problem: str) -> str:
    stem = Path(problem).stem.replace("seed000_", "").replace("seed001_", "")
    if stem.startswith("table3_"):
        m, e = stem.split("_")[1:]
        return f"Table 3, mode {m[-1]}, eps {e[3:]}"
    if stem.startswith("task_"):
        return f"Table 4, task {stem[-1]}"
    if stem == "3_3":
        return "3-3, WMI"
    if stem == "3_3_arm_weight":
        return "3-3 under a 2 kg arm, WFI"
    return stem


def rom_table(rows: list[dict[str, Any]]) -> str:
    """Two tables (so that no column is hidden at the site's width): exoopt against the paper,
    then the generic optimisers on the same model and budget."""
    out = [
        "| problem | paper (published) | paper's design, this model (validation) | exoopt best | exoopt validation "
        "| exoopt with Carmichael & Liu's GA 500 × 100 (validation) |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        e, eg = r["exoopt"], r.get("exoopt_ga", {})
        out.append(
            f"| {_label(r['problem'])} | {_f(r['published_rom'])} | {_f(r['reference_rom'])} "
            f"({_f(r['reference_validation'])}) | {_f(e['best'])} | {_f(e['validation'])} "
            f"| {_f(eg.get('best'))} ({_f(eg.get('validation'))}) |"
        )
    out += [
        "",
        "| problem | exoopt best | DE best (validation) | pymoo GA best (validation) | evaluations exoopt / DE / GA "
        "| seconds exoopt / DE / GA |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        e, de, ga = r["exoopt"], r["de"], r["pymoo_ga"]
        out.append(
            f"| {_label(r['problem'])} | {_f(e['best'])} | {_f(de['best'])} ({_f(de['validation'])}) "
            f"| {_f(ga['best'])} ({_f(ga['validation'])}) "
            f"| {e['n_evaluations']:,} / {de['n_evaluations']:,} / {ga['n_evaluations']:,} "
            f"| {e['seconds']:.1f} / {de['seconds']:.1f} / {ga['seconds']:.1f} |"
        )
    return "\n".join(out)


def _points(values: list[float]) -> str:
    """``0.04–0.27`` (or one value) for a list of differences in points."""
    lo, hi = min(values), max(values)
    return f"{lo:.2f}" if abs(hi - lo) < 0.005 else f"{lo:.2f}–{hi:.2f}"


def _rows(names: list[str]) -> str:
    return "; ".join(names) if names else "none"


def rom_facts(rows: list[dict[str, Any]]) -> dict[str, str]:
    """The figures the prose of docs/optimisation.md quotes, computed from the same rows as its tables."""
    tol = 1e-9
    f: dict[str, str] = {"n_rows": str(len(rows))}
    for r in rows:  # each row's figures, e.g. best_table3_mode2_eps0
        stem = Path(r["problem"]).stem.replace("seed000_", "")
        f[f"best_{stem}"] = _f(r["exoopt"]["best"])
        f[f"validation_{stem}"] = _f(r["exoopt"]["validation"])
        f[f"paper_design_{stem}"] = _f(r["reference_rom"])
        f[f"de_{stem}"] = _f(r["de"]["best"])
    with_ga = [r for r in rows if r.get("exoopt_ga", {}).get("best") is not None]
    ga_lower = [
        (_label(r["problem"]), r["exoopt"]["best"] - r["exoopt_ga"]["best"])
        for r in with_ga
        if r["exoopt_ga"]["best"] < r["exoopt"]["best"] - tol
    ]
    ga_higher = [
        r
        for r in rows
        if r.get("exoopt_ga", {}).get("best") is not None and r["exoopt_ga"]["best"] > r["exoopt"]["best"] + tol
    ]
    f["ga_lower_rows"] = str(len(ga_lower))
    f["ga_lower_by"] = _points([d for _, d in ga_lower]) if ga_lower else "0"
    f["ga_higher_rows"] = str(len(ga_higher))
    f["ga_lower_list"] = _rows([n for n, _ in ga_lower])
    generic = [max(r["de"]["best"], r["pymoo_ga"]["best"]) for r in rows]
    strict = [
        (_label(r["problem"]), r["exoopt"]["best"] - g)
        for r, g in zip(rows, generic, strict=True)
        if r["exoopt"]["best"] > g + tol
    ]
    f["strictly_highest_rows"] = str(len(strict))
    f["strictly_highest_by"] = _points([d for _, d in strict]) if strict else "0"
    f["strictly_highest_list"] = _rows([n for n, _ in strict])
    f["tied_rows"] = str(sum(abs(r["exoopt"]["best"] - g) <= tol for r, g in zip(rows, generic, strict=True)))
    above_ref = [r["exoopt"]["best"] - r["reference_rom"] for r in rows]
    f["above_paper_design_by"] = _points(above_ref)
    above_pub = [_label(r["problem"]) for r in rows if r["exoopt"]["best"] > r["published_rom"] + tol]
    f["above_published_list"] = _rows(above_pub)
    drop = [r["exoopt"]["best"] - r["exoopt"]["validation"] for r in rows]
    f["validation_drop_max"] = f"{max(drop):.2f}"
    f["validation_rise_rows"] = str(sum(d < -tol for d in drop))
    short = [
        f"{_label(r['problem'])} after {r['de']['n_evaluations']:,}"
        for r in rows
        if r["de"]["n_evaluations"] < r["exoopt"]["n_evaluations"] - 100
    ]
    f["de_stopped_rows"] = str(len(short))
    f["de_stopped_list"] = _rows(short)
    return f


def rom_verdict(rows: list[dict[str, Any]]) -> str:
    lost = []
    for r in rows:
        e = r["exoopt"]["best"]
        for k, name in (("de", "DE"), ("pymoo_ga", "pymoo GA")):
            if r[k]["best"] > e + 1e-9:
                lost.append(f"{_label(r['problem'])}: {name} {r[k]['best'] - e:+.2f} points")
        if r["reference_rom"] > e + 1e-9:
            lost.append(f"{_label(r['problem'])}: paper's design {r['reference_rom'] - e:+.2f} points")
    val = []
    for r in rows:
        e = r["exoopt"]["validation"]
        for v, name in (
            (r["de"]["validation"], "DE"),
            (r["pymoo_ga"]["validation"], "pymoo GA"),
            (r["reference_validation"], "paper's design"),
        ):
            if v is not None and v > e + 1e-9:
                val.append(f"{_label(r['problem'])}: {name} {v - e:+.2f}")
    out = (
        "On the optimisation sample set exoopt's best is at least as high as DE's, pymoo's GA's and the "
        "paper's design's on every row."
        if not lost
        else "On the optimisation sample set exoopt's best is lower on: " + "; ".join(lost) + "."
    )
    if val:
        out += " On the validation set exoopt's design is below another design on: " + "; ".join(val) + "."
    return out


def grid_table(grid: list[dict[str, Any]], table3: list[dict[str, Any]] | None) -> str:
    best = {r["problem"]: r["exoopt"]["best"] for r in table3 or []}
    out = [
        "| problem | designs on the 10° grid | grid best ROM % | grid best design (a0x, a0y, a1, a2, a3) "
        "| exoopt best ROM % | seconds (grid) |",
        "|---|---:|---:|---|---:|---:|",
    ]
    for g in grid:
        d = g["best_design"]
        des = ", ".join(f"{d[k]:g}" for k in ("a0x", "a0y", "a1", "a2", "a3"))
        out.append(
            f"| {_label(g['problem'])} | {g['n_evaluated']:,} | {_f(g['best_rom'])} | {des} "
            f"| {_f(best.get(g['problem']))} | {g['seconds']:.1f} |"
        )
    return "\n".join(out)


def pareto_table(pareto: dict[str, Any], table3: list[dict[str, Any]] | None) -> str:
    t3 = {}
    for r in table3 or []:
        stem = Path(r["problem"]).stem
        m, e = stem.split("_")[2:]
        t3[(m[-1], float(e[3:]))] = r
    out = [
        "| mode | eps | front: largest eps ≤ eps (ROM %) | front: smallest eps ≥ eps (ROM %) "
        "| Table 3 paper's design, this model | Table 3 exoopt best |",
        "|---|---:|---|---|---:|---:|",
    ]
    for mode, p in sorted(pareto.items()):
        for t in EPS_TARGETS:
            a = p["at"][f"{t:g}"]
            lo = f"{a['below']['eps']:.4f} ({a['below']['rom_percent']:.2f})" if a["below"] else "–"
            hi = f"{a['above']['eps']:.4f} ({a['above']['rom_percent']:.2f})" if a["above"] else "–"
            r = t3.get((mode, t))
            out.append(
                f"| {mode} | {t:g} | {lo} | {hi} | {_f(r['reference_rom'] if r else None)} "
                f"| {_f(r['exoopt']['best'] if r else None)} |"
            )
    foot = "; ".join(
        f"mode {m}: {p['n_points']} front points, {p['n_evaluations']:,} evaluations, {p['seconds']:.1f} s"
        for m, p in sorted(pareto.items())
    )
    return "\n".join(out) + f"\n\n{foot}."


def cable_table(rows: list[dict[str, Any]]) -> str:
    out = [
        "| problem | design | r1, r2, d1, d2 (mm) | WMI | GSCI | WFI | status | evaluations | seconds |",
        "|---|---|---|---:|---:|---:|---|---:|---:|",
    ]

    def des(d: dict[str, float]) -> str:
        return ", ".join(f"{d[k]:.1f}" for k in ("r1", "r2", "d1", "d2"))

    for r in rows:
        m, rm, pub = r["metrics"], r["reference_metrics"], r["published"]
        lab = _label(r["problem"])
        out.append(
            f"| {lab} | exoopt ({r['objective']}) | {des(r['design'])} | {_f(m.get('wmi'), 3)} "
            f"| {_f(m.get('gsci'), 3)} | {_f(m.get('wfi'), 3)} | {r['status']} | {r['n_evaluations']:,} "
            f"| {r['seconds']:.1f} |"
        )
        out.append(
            f"| {lab} | Mustafa et al.'s design, this model | {des(r['reference_design'])} | {_f(rm.get('wmi'), 3)} "
            f"| {_f(rm.get('gsci'), 3)} | {_f(rm.get('wfi'), 3)} | | | |"
        )
        if pub:
            out.append(
                f"| {lab} | Mustafa et al.'s design, published | 398, 103, 148, 96 | {_f(pub.get('wmi'), 3)} "
                f"| {_f(pub.get('gsci'), 3)} | – | | | |"
            )
    return "\n".join(out)


def cable_front_table(cf: dict[str, Any]) -> str:
    out = [
        "| seed | GSCI ≥ g | NSGA-II alone: best WMI | polished at g: WMI (GSCI) | front: best WMI "
        "| single-objective run: WMI (GSCI) | front − single run |",
        "|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for run in cf["runs"]:
        for r in run["rows"]:
            p, s = r["polished"], r["single"]
            out.append(
                f"| {run['seed']} | {r['gsci']:.3f} | {_f(r['nsga2'], 4)} | {p['wmi']:.4f} ({p['gsci']:.3f}) "
                f"| {_f(r['front'], 4)} | {s['wmi']:.4f} ({s['gsci']:.3f}) | {r['front'] - s['wmi']:+.4f} |"
            )
    foot = "; ".join(
        f"seed {run['seed']}: {run['n_points']} front points ({run['n_nsga2_points']} from NSGA-II alone), "
        + ", ".join(f"{s['method']} {s['evaluations']:,} designs {s['seconds']:.0f} s" for s in run["stages"])
        + f", {run['seconds']:.0f} s in all (load average {run['load']:.1f})"
        for run in cf["runs"]
    )
    end = [(run["rows"][0]["front"] - run["rows"][0]["single"]["wmi"], run["seed"]) for run in cf["runs"]]
    worst = min((r["front"] - r["single"]["wmi"], run["seed"], r["gsci"]) for run in cf["runs"] for r in run["rows"])
    rows = [(run["seed"], r) for run in cf["runs"] for r in run["rows"] if r["nsga2"] is not None]
    lift = max((r["front"] - r["nsga2"], seed, r["gsci"]) for seed, r in rows)
    return (
        "\n".join(out)
        + f"\n\nMeasured {cf['date']}; {foot}. The front's best WMI (any GSCI) against the default "
        "single-objective run: "
        + ", ".join(f"{d:+.4f} (seed {s})" for d, s in end)
        + f"; smallest margin of the front over the single run at any target: {worst[0]:+.4f} (seed {worst[1]}, "
        f"g = {worst[2]:.3f}); largest gain of the polish over NSGA-II alone: {lift[0]:+.4f} (seed {lift[1]}, "
        f"g = {lift[2]:.3f})."
    )


def hard_table(h: dict[str, Any]) -> str:
    d = h["design"]
    des = ", ".join(f"{d[k]:.2f}" for k in ("a0x", "a0y", "a1", "a2", "a3"))
    lines = [
        "| | design (a0x, a0y, a1, a2, a3) ° | a1 + a2 (°) | reached % | status |",
        "|---|---|---:|---:|---|",
        f"| exoopt | {des} | {h['objective']:.2f} | {h['rom_percent']:.2f} | {h['status']} |",
        f"| Carmichael & Liu's design (71.5, 32.3, 63.8, 71.1, -25.7) | same model | {h['reference_objective']:.2f} "
        f"| {h['reference_rom_percent']:.2f} | "
        f"{'meets' if h['reference_meets_requirements'] else 'misses'} the requirement |",
        "",
        "| stage | evaluations | best a1 + a2 | violation | status | seconds |",
        "|---|---:|---:|---:|---|---:|",
    ]
    for s in h["stages"]:
        lines.append(
            f"| {s['method']} | {s['evaluations']:,} | {s['best']:.3f} | {s['best_violation']:.3g} "
            f"| {s['status']} | {s['seconds']:.1f} |"
        )
    for s in h["stages"]:
        if "ipopt_statuses" in s:
            c = Counter(s["ipopt_statuses"])
            lines.append("")
            lines.append(
                f"IPOPT exchange solves ({len(s['ipopt_statuses'])}): "
                + ", ".join(f"{k} × {v}" for k, v in c.most_common())
                + "."
            )
    lines.append("")
    lines.append("| min margin (after clearance / eps) | value |")
    lines.append("|---|---:|")
    for k, v in h["min_margins"].items():
        unit = h["margin_units"].get(k, "")
        lines.append(f"| {k} | {v:.4g}{' °' if unit == 'deg' else ' (σ_min − ε, unitless)'} |")
    return "\n".join(lines)


# ------------------------------------------------------------------ the selection stage, seeds, fronts
def _pm(d: dict[str, Any], role: str) -> str:
    return f"{d[role]:.2f} ± {d[role + '_se']:.2f}"


def fidelity_table(fid: dict[str, Any]) -> str:
    out = [
        "| problem | human-feasible samples: training / selection / validation "
        "| exoopt: training | selection | validation "
        "| scipy DE: training / selection / validation | pymoo GA: training / selection / validation "
        "| previous exoopt (validation) | paper's design (validation) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in fid["rows"]:
        s = r["sets"]
        e = r["exoopt"]

        def three(k: str, r: dict[str, Any] = r) -> str:
            d = r.get(k)
            return "–" if d is None else f"{d['training']:.2f} / {d['selection']:.2f} / {d['validation']:.2f}"

        prev = r.get("exoopt_previous")
        out.append(
            f"| {r['label']} | {s['training']['n_human']:,} / {s['selection']['n_human']:,} / "
            f"{s['validation']['n_human']:,} | {_pm(e, 'training')} | {_pm(e, 'selection')} | {_pm(e, 'validation')} "
            f"| {three('de')} | {three('pymoo_ga')} | {_f(prev['validation'] if prev else None)} "
            f"| {_f(r['paper']['validation'])} |"
        )
    return "\n".join(out)


def fidelity_verdict(fid: dict[str, Any]) -> str:
    rows = fid["rows"]
    lost, gaps = [], []
    for r in rows:
        e = r["exoopt"]
        for k, name in (("de", "scipy DE"), ("pymoo_ga", "pymoo GA")):
            if k in r and r[k]["validation"] > e["validation"] + 1e-9:
                pr = r.get("paired", {}).get(k)
                se = f" ± {pr['se']:.2f} paired standard error" if pr else ""
                lost.append(f"{r['label']} ({name} {r[k]['validation'] - e['validation']:+.2f}{se})")
        se = (e["selection_se"] ** 2 + e["validation_se"] ** 2) ** 0.5
        gaps.append((abs(e["selection"] - e["validation"]) / se, r["label"], e["selection"] - e["validation"]))
    worst = max(gaps)
    n_out = sum(g[0] > 2 for g in gaps)
    out = (
        f"On the validation set exoopt's design is at least as high as both generic optimisers' "
        f"on all {len(rows)} rows."
        if not lost
        else f"On the validation set exoopt's design is below a generic optimiser's on {len(lost)} of "
        f"{len(rows)} rows: " + "; ".join(lost) + " (the paired standard error counts the samples on which the "
        "two designs differ)."
    )
    drop = [r["exoopt"]["training"] - r["exoopt"]["validation"] for r in rows]
    out += (
        f" Training minus validation ROM of the returned design: {min(drop):+.2f} to {max(drop):+.2f} points "
        f"(the optimism of the training set); between the selection and the validation set the difference is "
        f"within two standard errors (of the difference of two independent counts) on {len(rows) - n_out} of "
        f"{len(rows)} rows "
        f"(largest: {worst[1]}, {worst[2]:+.2f} points, {worst[0]:.1f} standard errors)."
    )
    return out


#: The selection stage's parts as the refinement section measures them, each added to the one before.
REFINEMENT_STEPS = (
    ("rerank", "candidates re-ranked only"),
    ("default", "+ DE on the selection set (default)"),
    ("select_polish", "+ compass polish of the best 2 there"),
    ("compass", "+ training-set compass"),
    ("ipopt", "+ IPOPT surrogate"),
)


def refinement_table(fid: dict[str, Any]) -> str:
    out = [
        "| problem | "
        + " | ".join(f"{name} (selection / validation)" for _, name in REFINEMENT_STEPS)
        + " | seconds: IPOPT / training compass / selection stage |",
        "|---|" + "---:|" * (len(REFINEMENT_STEPS) + 1),
    ]
    for r in fid["refinement"]:

        def sv(k: str, r: dict[str, Any] = r) -> str:
            return f"{r[k]['selection']:.2f} / {r[k]['validation']:.2f}"

        out.append(
            f"| {r['label']} | "
            + " | ".join(sv(k) for k, _ in REFINEMENT_STEPS)
            + f" | {r['ipopt_seconds']:.1f} / {r['compass_seconds']:.1f} / {r['default']['select_seconds']:.1f} |"
        )
    return "\n".join(out)


def refinement_verdict(fid: dict[str, Any]) -> str:
    ref = fid["refinement"]
    parts = []
    for k, name in REFINEMENT_STEPS[1:]:
        base = "rerank" if k == "default" else "default"
        d = [r[k]["validation"] - r[base]["validation"] for r in ref]
        ds = [r[k]["selection"] - r[base]["selection"] for r in ref]
        se = [r[base]["validation_se"] for r in ref]
        up = [r["label"] for r, x, e in zip(ref, d, se, strict=True) if x > e]
        down = [r["label"] for r, x, e in zip(ref, d, se, strict=True) if x < -e]
        parts.append(
            f"{name.removeprefix('+ ')} (against {dict(REFINEMENT_STEPS)[base].removeprefix('+ ')}) changes the "
            f"selection-set ROM by {min(ds):+.2f} to {max(ds):+.2f} points and the validation ROM by {min(d):+.2f} to "
            f"{max(d):+.2f} points; by more than one validation standard error ({min(se):.2f}–{max(se):.2f} points) "
            f"up on {', '.join(up) if up else 'no row'} and down on {', '.join(down) if down else 'no row'}"
        )
    t = [r["ipopt_seconds"] for r in ref]
    return (
        "; ".join(parts)[0].upper()
        + "; ".join(parts)[1:]
        + f". The IPOPT surrogate took {min(t):.0f}–{max(t):.0f} s per row. So the DE on the selection set is in the "
        "default pipeline (`select_generations = 40`); the compass polish on the selection set, the training-set "
        "compass search and the IPOPT surrogate are not (`select_polish = 0`, `polish = false`, `refine = false`): "
        "each is one key away."
    )


def seeds_table(fid: dict[str, Any]) -> str:
    out = [
        "| problem | best design known: selection (training) | selection ROM of the returned design, per seed "
        "| largest shortfall (points) | global stage's training best, per seed | long run's training best |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in fid["seeds"]:
        b = r["best_known"]
        sel = [s["selection"] for s in r["seeds"]]
        gl = [s["global_training"] for s in r["seeds"]]
        seeds = " / ".join(str(s["seed"]) for s in r["seeds"])
        lg = max(x["long_training"] for x in r["long"])
        out.append(
            f"| {r['label']} | {b['selection']:.2f} ({r['best_known_training']:.2f}) "
            f"| {' / '.join(f'{x:.2f}' for x in sel)} (seeds {seeds}) | {b['selection'] - min(sel):.2f} "
            f"| {' / '.join(f'{x:.2f}' for x in gl)} | {lg:.2f} |"
        )
    return "\n".join(out)


def seeds_verdict(fid: dict[str, Any]) -> str:
    rows = fid["seeds"]
    short = [(r["best_known"]["selection"] - min(s["selection"] for s in r["seeds"]), r["label"]) for r in rows]
    over = [f"{lab} ({v:.2f})" for v, lab in short if v > 0.05 + 1e-9]
    gshort = [(r["best_known_training"] - min(s["global_training"] for s in r["seeds"]), r["label"]) for r in rows]
    gover = [f"{lab} ({v:.2f})" for v, lab in gshort if v > 0.05 + 1e-9]
    return (
        "On the selection set the returned design of every seed is within 0.05 points of the best design known on "
        + (
            f"all {len(rows)} rows."
            if not over
            else f"{len(rows) - len(over)} of {len(rows)} rows; further on " + "; ".join(over) + "."
        )
        + " On the training set the global stage's best of every seed is within 0.05 points of the best known on "
        + (
            f"all {len(rows)} rows."
            if not gover
            else f"{len(rows) - len(gover)} of {len(rows)} rows; further on " + "; ".join(gover) + "."
        )
    )


def fronts_table(fr: dict[str, Any]) -> str:
    out = [
        "| mode | ε | NSGA-II alone: best ROM at ε' ≥ ε | polished front: best ROM at ε' ≥ ε "
        "| single-objective run at ε | front − single run |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for mode, f in sorted(fr.items()):
        for r in f["rows"]:
            out.append(
                f"| {mode} | {r['eps']:g} | {_f(r['nsga2'])} | {_f(r['front'])} | {r['single']:.2f} "
                f"| {r['front'] - r['single']:+.2f} |"
            )
    foot = "; ".join(
        f"mode {m}: {f['n_points']} front points, "
        + ", ".join(f"{s['method']} {s['evaluations']:,} designs {s['seconds']:.0f} s" for s in f["stages"])
        + f", {f['seconds']:.0f} s in all (load average {f['load']:.1f})"
        for m, f in sorted(fr.items())
    )
    worst = min((r["front"] - r["single"], m, r["eps"]) for m, f in fr.items() for r in f["rows"])
    return (
        "\n".join(out)
        + f"\n\n{foot}. Smallest margin of the front over the single run: {worst[0]:+.2f} points (mode {worst[1]}, "
        f"ε = {worst[2]:g})."
    )


def timing_table(t: dict[str, Any]) -> str:
    out = ["| stage | designs evaluated | seconds |", "|---|---:|---:|"]
    for s in t["stages"]:
        out.append(f"| {s['method']} | {s['evaluations']:,} | {s['seconds']:.1f} |")
    out.append(f"| **whole run** (with building the sets and the report) | | **{t['seconds']:.1f}** |")
    return "\n".join(out) + (
        f"\n\n`{t['problem']}`, seed 0: ROM {t['rom_percent']:.2f} % (validation {t['validation_rom_percent']:.2f} %); "
        f"load average {t['load_1min']:.1f} (1 minute) and {t['load_5min']:.1f} (5 minutes) at the end of the run "
        "on the 2-core machine."
    )


def _ga_sentence(rows: list[dict[str, Any]]) -> str:
    """How Carmichael & Liu's GA (same pipeline, previous version) compares with DE on the training set."""
    lower = [r for r in rows if "exoopt_ga" in r and r["exoopt_ga"]["best"] < r["exoopt"]["best"] - 1e-9]
    higher = [r for r in rows if "exoopt_ga" in r and r["exoopt_ga"]["best"] > r["exoopt"]["best"] + 1e-9]
    d = [r["exoopt"]["best"] - r["exoopt_ga"]["best"] for r in lower]
    return (
        f"With Carmichael & Liu's GA (population 500 × 100) as the global stage instead of DE, the pipeline "
        f"ended lower on {len(lower)} of {len(rows)} rows"
        + (f" (by {min(d):.2f}–{max(d):.2f} points)" if d else "")
        + f" and higher on {len(higher)} (training set; measured with the pipeline before the selection stage)."
    )


def generated(res: dict[str, Any]) -> tuple[dict[str, str], dict[str, str]]:
    """``(sections, facts)`` of docs/optimisation.md: the tables by name and the figures its prose
    quotes, from one results file. The site's build writes them into the page (the markers
    ``<!-- generated: NAME -->`` and ``{{ opt.NAME }}``), so prose and tables cannot disagree."""
    sections: dict[str, str] = {}
    facts: dict[str, str] = {}
    rows = (res.get("table3") or []) + (res.get("tasks") or [])
    if rows:
        sections["rom-tables"] = rom_table(rows)
        sections["rom-verdict"] = rom_verdict(rows)
        facts.update(rom_facts(rows))
    t3 = res.get("table3")
    if "grid" in res:
        sections["grid-table"] = grid_table(res["grid"], t3)
    if "pareto" in res:
        sections["pareto-table"] = pareto_table(res["pareto"], t3)
    if "cable" in res:
        sections["cable-table"] = cable_table(res["cable"])
    if res.get("cable-front"):
        sections["cable-front-table"] = cable_front_table(res["cable-front"])
    if "hard" in res:
        sections["hard-tables"] = hard_table(res["hard"])
    fid = res.get("fidelity")
    if fid:
        sections["fidelity-table"] = fidelity_table(fid)
        sections["fidelity-verdict"] = fidelity_verdict(fid)
        sections["refinement-table"] = refinement_table(fid)
        sections["refinement-verdict"] = refinement_verdict(fid)
        if fid.get("seeds"):
            sections["seeds-table"] = seeds_table(fid)
            sections["seeds-verdict"] = seeds_verdict(fid)
    if rows:
        sections["ga-sentence"] = _ga_sentence(rows)
    if res.get("fronts"):
        sections["fronts-table"] = fronts_table(res["fronts"])
    if res.get("timing"):
        sections["timing-table"] = timing_table(res["timing"])
    if "seconds" in res:
        sections["seconds"] = ", ".join(f"{k} {v:,.0f} s" for k, v in sorted(res["seconds"].items()))
    if "machine" in res:
        m = res["machine"]
        facts.update({f"machine_{k}": str(v) for k, v in m.items() if not isinstance(v, dict | list)})
    return sections, facts


def fill(page: str, res: dict[str, Any]) -> str:
    """``page`` with its generated sections and figures filled in from ``res``; an unknown name is an error."""
    sections, facts = generated(res)

    def section(m: re.Match[str]) -> str:
        if m.group(1) not in sections:
            raise KeyError(f"<!-- generated: {m.group(1)} -->: no such section in the results ({', '.join(sections)})")
        return sections[m.group(1)]

    def fact(m: re.Match[str]) -> str:
        if m.group(1) not in facts:
            raise KeyError(f"{{{{ opt.{m.group(1)} }}}}: no such figure in the results ({', '.join(facts)})")
        return facts[m.group(1)]

    page = re.sub(r"<!-- generated: ([\w-]+) -->", section, page)
    return re.sub(r"\{\{ opt\.(\w+) \}\}", fact, page)


def markdown(res: dict[str, Any]) -> str:
    """Every generated section of the results file, titled by its marker name."""
    sections, _ = generated(res)
    return "\n\n".join(f"<!-- {name} -->\n{text}" for name, text in sections.items())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", default=",".join(SECTIONS), help=f"sections to run: {', '.join(SECTIONS)}")
    ap.add_argument("--print-only", action="store_true", help="print the tables of the results file only")
    ap.add_argument("--results", default=str(RESULTS), help="the JSON file to update")
    a = ap.parse_args(argv)
    path = Path(a.results)
    res: dict[str, Any] = json.loads(path.read_text()) if path.exists() else {}
    if not a.print_only:
        want = [s.strip() for s in a.rows.split(",") if s.strip()]
        bad = [s for s in want if s not in SECTIONS]
        if bad:
            ap.error(f"unknown section(s) {', '.join(bad)}")
        for s in want:
            t0 = time.perf_counter()
            res[s] = run_section(s)
            res.setdefault("seconds", {})[s] = round(time.perf_counter() - t0, 1)
            res["machine"] = _machine()
            # re-read so that concurrent invocations on other sections are kept
            cur = json.loads(path.read_text()) if path.exists() else {}
            cur.update({s: res[s], "machine": res["machine"]})
            cur.setdefault("seconds", {})[s] = res["seconds"][s]
            res = cur
            path.write_text(json.dumps(res, indent=1, sort_keys=True) + "\n")
    print(markdown(res))
    print("(docs/optimisation.md takes these tables from the results file when the site is built: "
          "nothing to paste)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

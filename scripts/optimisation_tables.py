"""Measure the tables of docs/optimisation.md: ``exoopt optimize`` against the papers and generic optimisers.

Sections (``--rows``, comma-separated; default all):

- ``table3``: the eight Table 3 problems of Carmichael & Liu; ``tasks``: its tasks A and B (Table 4).
  Each is run by :func:`exoopt.optimize.optimize` with the file's settings and ``seed=0``,
  then by scipy's differential evolution and by pymoo's GA with its default operators on the
  same model with the same number of design evaluations;
- ``grid``: the exhaustive 10 deg grid (``exoopt grid --step 10 --json``) of mode 1 and mode 2, eps 0;
- ``pareto``: the ROM-eps fronts (NSGA-II) of mode 1 and mode 2; copies ``pareto.png`` to docs/img/;
- ``cable``: Mustafa et al.'s 3-3 design optimisation (WMI) and the arm-weight problem (WFI);
- ``hard``: the hard-margin reaching problem (minimise a1 + a2, every sample reached).

Every run is seeded, so the figures are deterministic (the seconds are not). Each invocation
updates its sections of ``docs/optimisation-results.json`` (others are kept), then prints the
markdown tables of every section the file holds. ``--print-only`` prints them without running.

    python scripts/optimisation_tables.py --rows table3,tasks
    python scripts/optimisation_tables.py --rows grid,pareto,cable,hard
    python scripts/optimisation_tables.py --print-only
"""

from __future__ import annotations

import argparse
import json
import os
import platform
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
HARD = "seed000_hard_margin_reaching.toml"
SECTIONS = ("table3", "tasks", "grid", "pareto", "cable", "hard")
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
    from exoopt.optimize.stages import run_ga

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


def refinement_table(fid: dict[str, Any]) -> str:
    out = [
        "| problem | default: elite re-ranked (selection / validation) "
        "| + compass on the selection set (best 3) | + training-set compass | + IPOPT surrogate "
        "| seconds: IPOPT / training compass / selection polish |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in fid["refinement"]:

        def sv(k: str, r: dict[str, Any] = r) -> str:
            return f"{r[k]['selection']:.2f} / {r[k]['validation']:.2f}"

        out.append(
            f"| {r['label']} | {sv('default')} | {sv('select_polish')} | {sv('compass')} | {sv('ipopt')} "
            f"| {r['ipopt_seconds']:.1f} / {r['compass_seconds']:.1f} / {r['select_polish']['select_seconds']:.1f} |"
        )
    return "\n".join(out)


def refinement_verdict(fid: dict[str, Any]) -> str:
    ref = fid["refinement"]
    parts = []
    for k, name in (
        ("select_polish", "the compass search on the selection set"),
        ("compass", "the training-set compass search"),
        ("ipopt", "the IPOPT surrogate"),
    ):
        d = [r[k]["validation"] - r["default"]["validation"] for r in ref]
        ds = [r[k]["selection"] - r["default"]["selection"] for r in ref]
        se = [r["default"]["validation_se"] for r in ref]
        over = [r["label"] for r, x, e in zip(ref, d, se, strict=True) if x > e]
        parts.append(
            f"{name} changes the selection-set ROM by {min(ds):+.2f} to {max(ds):+.2f} points and the validation ROM "
            f"by {min(d):+.2f} to {max(d):+.2f} points (more than one validation standard error, "
            f"{min(se):.2f}–{max(se):.2f} points, on " + (", ".join(over) if over else "no row") + ")"
        )
    t = [r["ipopt_seconds"] for r in ref]
    return (
        "Against the default re-ranking: "
        + "; ".join(parts)
        + f". The IPOPT surrogate took {min(t):.0f}–{max(t):.0f} s per row. So neither the IPOPT surrogate nor "
        "a compass search is in the default pipeline (`refine = false`, `polish = false`, `select_polish = 0`); "
        "each is one key away."
    )


def seeds_table(fid: dict[str, Any]) -> str:
    out = [
        "| problem | best design known: selection (training) | seed 0 / 1 / 2: selection ROM of the returned design "
        "| largest shortfall (points) | global stage's training best, seed 0 / 1 / 2 | long runs' training best |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in fid["seeds"]:
        b = r["best_known"]
        sel = [s["selection"] for s in r["seeds"]]
        gl = [s["global_training"] for s in r["seeds"]]
        lg = max(x["long_training"] for x in r["long"])
        out.append(
            f"| {r['label']} | {b['selection']:.2f} ({r['best_known_training']:.2f}) "
            f"| {' / '.join(f'{x:.2f}' for x in sel)} | {b['selection'] - min(sel):.2f} "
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
        f"load average {t['load_before']:.1f} before and {t['load_after']:.1f} after the run on the 2-core machine."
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


def measured_section(res: dict[str, Any]) -> str:
    """The "Measured results" section of docs/optimisation.md, every figure from the results file."""
    m = res.get("machine", {})
    sec = res.get("seconds", {})
    rows = (res.get("table3") or []) + (res.get("tasks") or [])
    p: list[str] = [
        "## Measured results",
        "",
        "<!-- generated by scripts/optimisation_tables.py --write-docs from optimisation-results.json; "
        "edit the script, not this section -->",
        "",
        f"Measured on a shared machine with {m.get('cpus', 2)} cores ({m.get('processor', '')}; Python "
        f"{m.get('python', '')}, numpy {m.get('numpy', '')}, scipy {m.get('scipy', '')}, pymoo {m.get('pymoo', '')}); "
        "the raw numbers, designs and stages are in [`optimisation-results.json`](optimisation-results.json). "
        "Regenerate them with",
        "",
        "```",
        "python scripts/optimisation_tables.py --rows table3,tasks,grid,pareto,cable,hard   # generic optimisers",
        "python scripts/fidelity_study.py --cache .exoopt-study --rows fidelity,fronts,timing",
        "python scripts/optimisation_tables.py --print-only --write-docs   # this section from the JSON",
        "```",
        "",
        "The figures are deterministic (every run is seeded); the seconds are wall-clock times on a machine "
        "shared with other work. Wall time per section: "
        + ", ".join(f"{k} {v:,.0f} s" for k, v in sorted(sec.items()))
        + ".",
        "",
    ]
    fid = res.get("fidelity")
    if fid:
        p += [
            "### Carmichael & Liu's ROM problems on three sample sets (Table 3, Table 4)",
            "",
            "Each design's ROM on the problem's own 30,000-rotation set (*training*, where the global stage "
            "searches), on the *selection* set (150,000 random rotations, where the default pipeline chooses) "
            "and on the *validation* set (another 150,000, never used to choose), ± the binomial standard "
            "error. exoopt: the default pipeline, seed 0. scipy DE and pymoo GA: the generic optimisers with "
            "the same budget of design evaluations (their best on the training set; settings below); "
            "previous exoopt: the design of the pipeline before the selection stage (DE, IPOPT surrogate, "
            "compass search, chosen on the training set); the paper's design under the same model.",
            "",
            fidelity_table(fid),
            "",
            fidelity_verdict(fid),
            "",
            "The generic optimisers: **scipy DE** is `scipy.optimize.differential_evolution` on "
            "`-problem.evaluate(X).objective` over the bounds, `popsize=20`, `maxiter = round(budget / 100) − 1`, "
            "`vectorized=True, updating='deferred'`, `tol=0`, `polish=False`, `seed=0` (it stops early when every "
            "member has the same ROM); **pymoo GA** is pymoo's GA with its default operators, population 100, "
            "`budget // 100` generations.",
            "",
        ]
        if rows:
            p += [_ga_sentence(rows), ""]
        p += [
            "### What the refinements add once the selection set decides",
            "",
            "Selection and validation ROM of the returned design (seed 0): the default (the DE best, its "
            "elite of 20 and the file's design re-ranked on the selection set); the same with the best three "
            "polished by a compass search on the selection set; with the training-set compass search's design "
            "among the candidates; with the IPOPT surrogate's design too.",
            "",
            refinement_table(fid),
            "",
            refinement_verdict(fid),
            "",
        ]
    if fid and fid.get("seeds"):
        p += [
            "### Seeds 0, 1, 2 against the best design known",
            "",
            "The best design known for a problem is the best on the selection set of every design found: the "
            "three seeds' returned designs, the generic optimisers', the previous pipeline's and a long run "
            "(DE 100 × 1,500 = 150,000 designs on the training set from a Latin hypercube, seed 100, "
            "its best as it is and after the selection stage).",
            "",
            seeds_table(fid),
            "",
            seeds_verdict(fid),
            "",
        ]
    if res.get("fronts"):
        p += [
            "### Pareto fronts of ROM against ε",
            "",
            "`exoopt optimize problems/seed000_pareto_mode{1,2}.toml`, seed 0: NSGA-II (population 100, 100 "
            "generations) then the ε-constraint polish (DE 100 × 300 and a compass search at each of ε = 0, "
            "0.05, …, 0.3), then the non-dominated filter. Each row: the front's best ROM at ε' ≥ ε (training set), "
            "before and after the polish, beside the default global stage of the single-objective problem at "
            "that ε (DE 100 × 500, seed 0, training set).",
            "",
            fronts_table(res["fronts"]),
            "",
            "![ROM against ε, IK mode 2](img/pareto-mode2.png)",
            "",
            "The mode 1 front: [img/pareto-mode1.png](img/pareto-mode1.png). Squares: Table 3's designs under "
            "the same model; diamonds: the polish's single-objective optima.",
            "",
        ]
    if res.get("timing"):
        p += ["### Time of the default run", "", timing_table(res["timing"]), ""]
    t3 = res.get("table3")
    if "grid" in res:
        g = res["grid"]
        best = {r["problem"]: r["exoopt"]["best"] for r in t3 or []}
        diffs = ", ".join(
            f"{_label(x['problem'])}: {best[x['problem']] - x['best_rom']:.2f} points below"
            for x in g
            if x["problem"] in best
        )
        p += [
            "### The exhaustive 10° grid against the optimiser (Carmichael & Liu §4.1)",
            "",
            "`exoopt grid PROBLEM --step 10 --json`: every design of Table 2's bounds in 10° steps under the same "
            "model, beside the previous pipeline's best of the same problem on the training set. Carmichael & Liu "
            "report 83.7 % for their grid against 86.42 % for their GA (mode 2, ε = 0).",
            "",
            grid_table(g, t3),
            "",
            f"The grid's best against the optimiser's: {diffs}.",
            "",
        ]
    if "cable" in res:
        p += [
            "### Mustafa et al.: the 3-3 rehabilitator",
            "",
            "`exoopt optimize problems/seed001_3_3.toml`: Mustafa et al.'s modified complex method, four restarts, "
            "WMI first and GSCI between equal WMIs, then a compass search; beside Mustafa et al.'s design under "
            "the same model and its published indices (why they differ: [reproduction](reproduction.md)). "
            "`problems/seed001_3_3_arm_weight.toml` maximises the wrench-feasible share (WFI) under a 2 kg arm. "
            "For every layout's optimum see [cable configurations](cable-configurations.md).",
            "",
            cable_table(res["cable"]),
            "",
        ]
    if "hard" in res:
        p += [
            "### Hard margins: the smallest links that reach every recorded pose",
            "",
            "`exoopt optimize problems/seed000_hard_margin_reaching.toml`: minimise a1 + a2 such that every recorded "
            "reaching orientation is reached with 5° of clearance and σ_min ≥ 0.2 (IK mode 2): a GA 200 × 50, the "
            "IPOPT exchange method, a compass search. The minimum margins are after the clearance and ε are "
            "subtracted, so 0 means a constraint is active.",
            "",
            hard_table(res["hard"]),
            "",
        ]
    return "\n".join(p)


def write_docs(res: dict[str, Any], page: Path = ROOT / "docs" / "optimisation.md") -> None:
    """Replace the page's "## Measured results" section (to the end of the page) by :func:`measured_section`."""
    text = page.read_text()
    i = text.index("## Measured results")
    page.write_text(text[:i] + measured_section(res).rstrip() + "\n")


def markdown(res: dict[str, Any]) -> str:
    """The measured results as markdown (what ``--write-docs`` puts into docs/optimisation.md)."""
    return measured_section(res)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", default=",".join(SECTIONS), help=f"sections to run: {', '.join(SECTIONS)}")
    ap.add_argument("--print-only", action="store_true", help="print the tables of the results file only")
    ap.add_argument("--results", default=str(RESULTS), help="the JSON file to update")
    ap.add_argument("--write-docs", action="store_true", help="regenerate docs/optimisation.md's measured results")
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
    if a.write_docs:
        write_docs(res)
    print(markdown(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())

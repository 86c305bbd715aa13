"""Measure the results behind docs/optimisation.md: ``exoopt optimize`` against the papers and generic optimisers.

Runs the experiments of each section and writes them to the results store,
``docs/optimisation-results.json`` (``scripts/optimisation_store.py``); the tables and the
figures of the docs are rendered from that file by ``scripts/optimisation_tables.py``.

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
updates its sections of the store (the others are kept, also those another invocation writes
meanwhile), then prints the markdown tables of every section the store holds, as
``scripts/optimisation_tables.py`` does. The sections ``fidelity``, ``fronts`` and ``timing``
are measured by ``scripts/fidelity_study.py``.

    python scripts/optimisation_measure.py --rows table3,tasks
    python scripts/optimisation_measure.py --rows grid,pareto,cable,hard
    python scripts/optimisation_measure.py --rows cable-front
    python scripts/optimisation_tables.py            # the tables from the store, nothing run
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
from pathlib import Path
from typing import Any

import numpy as np

if str(Path(__file__).resolve().parent) not in sys.path:  # the store module beside this script
    sys.path.insert(0, str(Path(__file__).resolve().parent))

import optimisation_store as store
from optimisation_store import (
    CABLE,
    CABLE_FRONT,
    CABLE_FRONT_SEEDS,
    EPS_TARGETS,
    GRIDS,
    HARD,
    IMG,
    PARETO,
    PROBLEMS,
    RESULTS,
    ROOT,
    SECTIONS,
    TABLE3,
    TASKS,
)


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
    from exoopt.optimize.search.evolution import run_evolution

    t0 = time.perf_counter()
    st = run_evolution(problem, population=100, generations=max(1, budget // 100), seed=seed, defaults=True)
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
        print(
            f"cable front seed {seed}, gsci >= {g:g}: front {rows[-1]['front']:.4f}, single "
            f"{rows[-1]['single']['wmi']:.4f}",
            file=sys.stderr,
        )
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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", default=",".join(SECTIONS), help=f"sections to run: {', '.join(SECTIONS)}")
    ap.add_argument("--results", default=str(RESULTS), help="the JSON file to update")
    a = ap.parse_args(argv)
    path = Path(a.results)
    want = [s.strip() for s in a.rows.split(",") if s.strip()]
    bad = [s for s in want if s not in SECTIONS]
    if bad:
        ap.error(f"unknown section(s) {', '.join(bad)}")
    res = store.read(path)
    for s in want:
        t0 = time.perf_counter()
        value = run_section(s)
        res = store.update(path, s, value, round(time.perf_counter() - t0, 1), _machine())
    from optimisation_tables import markdown

    print(markdown(res))
    print(
        "(docs/optimisation.md takes these tables from the results file when the site is built: nothing to paste)",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

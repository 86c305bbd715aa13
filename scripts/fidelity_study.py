"""Measure the selection stage, the refinements, the seeds and the fronts for docs/optimisation.md.

Sections of ``docs/optimisation-results.json`` written here (``--rows``, comma-separated):

- ``stages``: per Table 3 / Table 4 problem and seed (0, 1, 2) the global stage (DE 100 x 500
  in three restarts, the best 100 distinct designs of each kept, as the default pipeline hands
  them on), and for seed 0
  also the IPOPT surrogate refinement and the training-set compass search; cached per problem
  and seed as ``.npz`` in ``--cache`` (never recomputed); not a section of the JSON itself, the input of the next ones;
- ``fidelity``: per problem the design of the default pipeline (the selection stage from the
  DE's elite: re-ranked, then a DE on the selection set), the previous pipeline's
  design, the paper's design and the generic optimisers' designs
  (scipy DE and pymoo GA, from the ``table3``/``tasks`` sections), each on the training,
  the selection and the validation set, with binomial standard errors;
- ``refinement``: per problem what the IPOPT surrogate and the compass searches add when the
  selection set decides (selection and validation ROM of each variant, seconds);
- ``seeds``: per problem and seed the global stage's best and the returned design on each set,
  against the best design known (long runs: DE 100 x 1500 on the training set, seed 100, then
  the selection stage, cached too; and a long selection stage, DE 100 x 150 on the selection
  set, from every design found);
- ``fronts``: per mode the polished ROM-eps front against single-objective runs at
  eps = 0, 0.05, ..., 0.3 (the default global stage at each eps, cached);
- ``timing``: one default run of ``problems/seed000_table3_mode2_eps0.toml`` with its seconds
  per stage and the load average.

    python scripts/fidelity_study.py --cache .exoopt-study --rows fidelity,refinement,seeds,fronts,timing
    python scripts/optimisation_tables.py      # prints the tables; the site's build fills docs/optimisation.md
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))

import optimisation_store as store  # noqa: E402
from optimisation_store import PROBLEMS, RESULTS, TABLE3, TASKS, _label  # noqa: E402

NAMES = [n.removesuffix(".toml") for n in TABLE3 + TASKS]
SEEDS = (0, 1, 2)
LONG_SEEDS = (100,)
#: Generations of the long search on the selection set behind the best design known.
LONG_SELECT_GENERATIONS = 150
FRONT_EPS = ("0", "0.05", "0.1", "0.15", "0.2", "0.25", "0.3")
N_ELITE = 100  # the default [optimizer] elite of a ROM problem
#: ``--cached-only``: the seeds section uses only the global stages already cached.
CACHED_ONLY = False


def _problem(name: str, cache: Path) -> Any:
    from exoopt.optimize import Problem

    f = PROBLEMS / f"{name}.toml"
    if not f.exists():  # a Table 3 problem at another eps: the eps 0 file with eps changed
        mode, eps = name.split("_mode")[1].split("_eps")
        text = (PROBLEMS / f"seed000_table3_mode{mode}_eps0.toml").read_text()
        f = cache / "problems" / f"{name}.toml"
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(text.replace("\neps = 0.0\n", f"\neps = {eps}\n"))
    return Problem.from_toml(f)


def stage_run(name: str, seed: int, cache: Path, refine: bool, elite: bool = True) -> dict[str, Any]:
    """The cached global stage (and for ``refine`` the IPOPT and compass stages) of one problem and seed
    (``elite=False``: a cached run with a smaller elite will do)."""
    from exoopt.optimize import optimize
    from exoopt.optimize.core.settings import settings_for
    from exoopt.optimize.search.evolution import run_restarts

    f = cache / "runs" / f"{name}_s{seed}.npz"
    old: dict[str, Any] = {}
    if f.exists():
        old = dict(np.load(f))
        if (not elite or len(old["elite"]) >= N_ELITE) and (not refine or "t_ref" in old):
            return old
    p = _problem(name, cache)
    s = settings_for(p, {"seed": seed, "elite": N_ELITE})
    t = time.perf_counter()
    glob = run_restarts(
        p,
        restarts=s.restarts,
        population=s.population,
        generations=s.generations,
        seed=seed,
        n_elite=N_ELITE,
        algorithm=s.method,
    )
    out: dict[str, Any] = {"elite": glob.elite, "x_glob": glob.x, "rom_glob": glob.objective}
    out["t_glob"] = time.perf_counter() - t
    if "t_ref" in old:  # the refinements of a cache with a smaller elite (the same DE run, deterministic)
        assert np.allclose(old["x_glob"], glob.x), "the cached global stage is not this one"
        out.update({k: old[k] for k in ("x_ref", "rom_ref", "x_pol", "rom_pol", "t_ref", "t_pol")})
    elif refine:  # the pipeline with the IPOPT surrogate and the training-set compass search, no selection
        r = optimize(p, seed=seed, refine=True, polish=True, selection_samples=0, validation_samples=0)
        ref, pol = r.stages[1], r.stages[2]
        assert np.allclose(r.stages[0].x, glob.x), "the pipeline's global stage is not this one"
        out.update({"x_ref": ref.x, "rom_ref": ref.objective, "x_pol": pol.x, "rom_pol": pol.objective})
        out.update({"t_ref": ref.seconds, "t_pol": pol.seconds})
    f.parent.mkdir(parents=True, exist_ok=True)
    np.savez(f, **out)
    print(f"{name} seed {seed}: DE {out['rom_glob']:.3f} ({out['t_glob']:.0f} s)", file=sys.stderr)
    return out


def long_run(name: str, seed: int, cache: Path) -> dict[str, Any]:
    """A long DE (100 x 1500 on the training set) of one problem, cached."""
    from exoopt.optimize.search.evolution import de_search

    f = cache / "long" / f"{name}_r{seed}.npz"
    if f.exists():
        return dict(np.load(f))
    p = _problem(name, cache)
    t = time.perf_counter()
    x, rom, n = de_search(p, np.zeros((0, p.n_free)), population=100, generations=1500, rng=np.random.default_rng(seed))
    out = {"x": x, "rom": rom, "n": n, "t": time.perf_counter() - t}
    f.parent.mkdir(parents=True, exist_ok=True)
    np.savez(f, **out)
    return out


class Sets:
    """The problem with its selection and validation sets (the default sizes), built once."""

    def __init__(self, name: str, cache: Path) -> None:
        from exoopt.optimize.exo.sample_sets import LARGE_SAMPLES, build_large_set

        self.problem = _problem(name, cache)
        self.sel = build_large_set(self.problem, "selection", LARGE_SAMPLES)
        self.val = build_large_set(self.problem, "validation", LARGE_SAMPLES)

    def figures(self, x: Any) -> dict[str, Any]:
        from exoopt.optimize.exo.sample_sets import binomial_se

        p = self.problem
        X = np.asarray(x, float)[None, :]
        out: dict[str, Any] = {"design": p.design_dict(X[0])}
        for role, model, n in (
            ("training", p.model, p.model.n_human),
            ("selection", self.sel.model, self.sel.n_human),
            ("validation", self.val.model, self.val.n_human),
        ):
            r = float(p.rom(X, model)[0])
            out[role] = r
            out[f"{role}_se"] = float(binomial_se(r, n))
        return out

    def select(self, candidates: Any, seed: int, **kw: Any) -> tuple[Any, float]:
        """The selection stage (`select_stage`, its defaults unless ``kw`` says otherwise) from ``candidates``."""
        from exoopt.optimize.exo.select import select_stage

        d = self.problem.default_settings()  # the default run's selection stage
        kw = {"generations": d.select_generations, "n_polish": d.select_polish, **kw}
        st = select_stage(self.problem, np.asarray(candidates, float), self.sel, seed=seed, **kw)
        return st.x, st.seconds

    def paired(self, x: Any, y: Any) -> tuple[float, float]:
        """Validation ROM of ``x`` minus that of ``y`` and its paired standard error (points)."""
        from exoopt.exo.design import Design

        p = self.problem
        a, b = (p.designs_rad(np.asarray(v, float)[None, :])[0][0] for v in (x, y))
        ca = self.val.model.classify(Design(*a))
        cb = self.val.model.classify(Design(*b))
        keep = ca >= 0
        ra, rb = ca[keep] == 0, cb[keep] == 0
        n = int(keep.sum())
        d = (int(np.sum(ra & ~rb)) - int(np.sum(~ra & rb))) / n
        se = float(np.sqrt(np.sum(ra != rb))) / n
        return 100.0 * d, 100.0 * se


def _x(problem: Any, design: dict[str, float]) -> Any:
    return np.array([design[n] for n in problem.free], float)


def _candidates(problem: Any, run: dict[str, Any], *extra: str) -> Any:
    """The default pipeline's candidates: the DE best and its whole elite, ``extra`` designs, the file's design."""
    rows = [run["x_glob"][None, :], run["elite"], *(run[k][None, :] for k in extra)]
    return np.vstack([*rows, problem.reference_x()[None, :]])


def fidelity_section(cache: Path, res: dict[str, Any]) -> dict[str, Any]:
    generic = {r["problem"]: r for r in res.get("table3", []) + res.get("tasks", [])}
    rows, refinement = [], []
    for name in NAMES:
        S = Sets(name, cache)
        p = S.problem
        run0 = stage_run(name, 0, cache, refine=True)
        x, t_sel = S.select(_candidates(p, run0), 0)
        row: dict[str, Any] = {"problem": f"problems/{name}.toml", "label": _label(f"problems/{name}.toml")}
        row["sets"] = {
            "training": {
                "method": p.spec.options.get("sampler", "repulsion"),
                "seed": 0,
                "n_samples": p.model.samples.n_samples,
                "n_human": p.model.n_human,
            },
            "selection": S.sel.info(),
            "validation": S.val.info(),
        }
        row["exoopt"] = {
            **S.figures(x),
            "select_seconds": round(t_sel, 2),
            "de_seconds": round(float(run0["t_glob"]), 2),
        }
        g = generic.get(f"problems/{name}.toml")
        if g is not None:
            row["exoopt_previous"] = S.figures(_x(p, g["exoopt"]["design"]))
            row["de"] = S.figures(_x(p, g["de"]["design"]))
            row["pymoo_ga"] = S.figures(_x(p, g["pymoo_ga"]["design"]))
        row["paper"] = S.figures(p.reference_x())
        row["paired"] = {
            k: dict(zip(("difference", "se"), S.paired(x, _x(p, row[k]["design"])), strict=True))
            for k in ("de", "pymoo_ga", "exoopt_previous", "paper")
            if k in row
        }
        rows.append(row)
        # what each refinement adds once the selection set decides
        variants = {
            "rerank": S.select(_candidates(p, run0), 0, generations=0, n_polish=0),
            "default": (x, t_sel),
            "select_polish": S.select(_candidates(p, run0), 0, n_polish=2),
            "compass": S.select(_candidates(p, run0, "x_pol"), 0),
            "ipopt": S.select(_candidates(p, run0, "x_ref", "x_pol"), 0),
        }
        refinement.append(
            {
                "problem": row["problem"],
                "label": row["label"],
                "ipopt_seconds": round(float(run0["t_ref"]), 2),
                "compass_seconds": round(float(run0["t_pol"]), 2),
                "training_de": float(run0["rom_glob"]),
                "training_ipopt": float(run0["rom_ref"]),
                "training_compass": float(run0["rom_pol"]),
                **{k: {**S.figures(v[0]), "select_seconds": round(v[1], 2)} for k, v in variants.items()},
            }
        )
        print(
            f"{name}: exoopt selection {row['exoopt']['selection']:.2f} validation {row['exoopt']['validation']:.2f}",
            file=sys.stderr,
        )
    return {"rows": rows, "refinement": refinement, "n_elite": N_ELITE}


def seeds_section(cache: Path, res: dict[str, Any]) -> list[dict[str, Any]]:
    """Seeds 0, 1, 2 of the default pipeline and the long runs against the best design known."""
    fid = {r["problem"]: r for r in res["fidelity"]["rows"]}
    seeds = []
    for name in NAMES:
        S = Sets(name, cache)
        p = S.problem
        row = fid[f"problems/{name}.toml"]
        x = _x(p, row["exoopt"]["design"])
        run0 = stage_run(name, 0, cache, refine=True)
        per_seed = []
        known: list[Any] = [x]
        for seed in SEEDS:
            if seed != 0 and CACHED_ONLY and not (cache / "runs" / f"{name}_s{seed}.npz").exists():
                continue  # not measured (yet): left out of the table, not computed here
            r = run0 if seed == 0 else stage_run(name, seed, cache, refine=False)
            xs = x if seed == 0 else S.select(_candidates(p, r), seed)[0]
            known += [xs, np.asarray(r["x_glob"])]
            per_seed.append({"seed": seed, "global_training": float(r["rom_glob"]), **S.figures(xs)})
        longs = []
        for ls in LONG_SEEDS:
            lr = long_run(name, ls, cache)
            xl = S.select(np.asarray(lr["x"])[None, :], ls)[0]
            known += [np.asarray(lr["x"]), xl]
            longs.append(
                {
                    "seed": ls,
                    "n_evaluations": int(lr["n"]),
                    "seconds": round(float(lr["t"]), 1),
                    "long_training": float(lr["rom"]),
                    **S.figures(xl),
                }
            )
        for k in ("de", "pymoo_ga", "exoopt_previous"):
            if k in row:
                known.append(_x(p, row[k]["design"]))
        # and a long search on the selection set from every design above (DE 100 x 150, 3 polished)
        xk, tk = S.select(np.array(known), LONG_SEEDS[0], generations=LONG_SELECT_GENERATIONS, n_polish=3)
        known.append(xk)
        K = np.array(known)
        sel_rom = p.rom(K, S.sel.model)
        tr_rom = p.rom(K)
        best = S.figures(K[int(np.argmax(sel_rom))])
        seeds.append(
            {
                "problem": row["problem"],
                "label": row["label"],
                "seeds": per_seed,
                "long": longs,
                "best_known": best,
                "best_known_training": float(tr_rom.max()),
                "long_select": {**S.figures(xk), "seconds": round(tk, 1)},
            }
        )
    return seeds


def fronts_section(cache: Path) -> dict[str, Any]:
    from exoopt.optimize import Problem, optimize

    out: dict[str, Any] = {}
    for mode in (1, 2):
        p = Problem.from_toml(PROBLEMS / f"seed000_pareto_mode{mode}.toml")
        f = cache / "fronts" / f"mode{mode}_s0.json"
        if f.exists():
            d = json.loads(f.read_text())
        else:
            t = time.perf_counter()
            r = optimize(p, seed=0)
            from exoopt.results import write_result_dir

            with tempfile.TemporaryDirectory() as tmp:
                write_result_dir(r, tmp)
                (ROOT / "docs" / "img").mkdir(parents=True, exist_ok=True)
                shutil.copyfile(Path(tmp) / "pareto.png", ROOT / "docs" / "img" / f"pareto-mode{mode}.png")
            d = {
                "front": r.pareto,
                "seconds": time.perf_counter() - t,
                "stages": [
                    {"method": s.method, "seconds": s.seconds, "evaluations": s.n_evaluations} for s in r.stages
                ],
                "nsga2_front": r.stages[0].extra["pareto_front"],
                "load": os.getloadavg()[0],
            }
            f.parent.mkdir(parents=True, exist_ok=True)
            f.write_text(json.dumps(d))
        F = np.array([[q["eps"], q["rom_percent"]] for q in d["front"]])
        N = np.array([[q["eps"], q["rom_percent"]] for q in d["nsga2_front"]])
        rows = []
        for e in FRONT_EPS:
            ev = float(e)
            single = float(
                stage_run(f"seed000_table3_mode{mode}_eps{e}", 0, cache, refine=False, elite=False)["rom_glob"]
            )
            at = F[F[:, 0] >= ev - 1e-12, 1]
            nat = N[N[:, 0] >= ev - 1e-12, 1]
            rows.append(
                {
                    "eps": ev,
                    "front": float(at.max()) if at.size else None,
                    "nsga2": float(nat.max()) if nat.size else None,
                    "single": single,
                }
            )
        out[str(mode)] = {
            "rows": rows,
            "seconds": round(d["seconds"], 1),
            "stages": d["stages"],
            "n_points": len(d["front"]),
            "load": d.get("load"),
        }
    return out


def timing_section() -> dict[str, Any]:
    from exoopt.optimize import Problem, optimize

    t = time.perf_counter()
    p = Problem.from_toml(PROBLEMS / "seed000_table3_mode2_eps0.toml")
    r = optimize(p, seed=0)
    total = time.perf_counter() - t
    one, five, _ = os.getloadavg()
    return {
        "problem": "problems/seed000_table3_mode2_eps0.toml",
        "seconds": round(total, 2),
        "stages": [
            {"method": s.method, "seconds": round(s.seconds, 2), "evaluations": s.n_evaluations} for s in r.stages
        ],
        "load_1min": one,
        "load_5min": five,
        "rom_percent": r.objective,
        "validation_rom_percent": r.validation_rom_percent,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", default=str(ROOT / ".exoopt-study"), help="folder of the cached stage results")
    ap.add_argument("--rows", default="fidelity,seeds,fronts,timing")
    ap.add_argument("--cached-only", action="store_true", help="seeds: leave out the runs not cached")
    a = ap.parse_args(argv)
    global CACHED_ONLY
    CACHED_ONLY = a.cached_only
    cache = Path(a.cache)
    res = store.read(RESULTS)
    for sec in a.rows.split(","):
        t = time.perf_counter()
        if sec == "fidelity":
            res["fidelity"] = {**res.get("fidelity", {}), **fidelity_section(cache, res)}
        elif sec == "seeds":
            res.setdefault("fidelity", {})["seeds"] = seeds_section(cache, res)
        elif sec == "fronts":
            res["fronts"] = fronts_section(cache)
        elif sec == "timing":
            res["timing"] = timing_section()
        else:
            ap.error(f"unknown section {sec!r}")
        res.setdefault("seconds", {})[sec] = round(time.perf_counter() - t, 1)
        store.write(RESULTS, res)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

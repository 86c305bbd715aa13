"""Fit the sphere-region collision model's four parameters to Carmichael & Liu's published results.

Evidence (docs/reproduction.md):
(i)  the ten published (design, ROM) pairs, Table 3's eight rows and Table 4's two;
(ii) the published optima: each Table 3 design was the GA's best for its mode and eps,
     and for mode 2, eps = 0 the exhaustive 10 deg grid's best was 83.7 %.

Loss = mean |ROM_model - ROM_paper| over (i)
       + |grid best - 83.7| (mode 2, eps 0)
       + sum over Table 3 settings of max(0, best rival - published ROM - 0.5)
where rivals are the grid designs plus 20,000 seeded random designs. Rival ROMs
are bounded above by the upper-arm-only model with the smallest admissible arm
radius (the torso region and a larger cap only remove samples), so only rivals
that could beat the published ROM under some model are kept: the maxima are
exact, not sampled. Run: ``python scripts/fit_collision.py [--maxiter N]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
from scipy.optimize import differential_evolution

from exoopt.exo.collision import CollisionModel, direction_from_angles
from exoopt.exo.design import BOUNDS_DEG, PARAMETER_NAMES
from exoopt.exo.evaluate import RomModel
from exoopt.published import seed000_cases
from exoopt.reproduction import case_roms, grid_designs, model_from_vector, published_grid_best, task_samples

#: Search box: arm radius, torso end a (azimuth, elevation), end b, torso radius (deg).
#: Torso ends are confined to the medial half (azimuth 90..270 deg), where a torso is.
BOUNDS = [(45.0, 56.0), (90.0, 270.0), (-90.0, 30.0), (90.0, 270.0), (-90.0, 30.0), (5.0, 45.0)]
SLACK = 0.5  # percent a rival may beat a published GA optimum before it is penalised


def rival_sets(seed: int = 0, n_random: int = 20_000) -> tuple[dict[tuple[int, float], np.ndarray], np.ndarray]:
    """Per Table 3 setting, the rivals (radians) that could beat the published ROM; and the grid rivals."""
    rng = np.random.default_rng(seed)
    lo = np.array([BOUNDS_DEG[n][0] for n in PARAMETER_NAMES])
    hi = np.array([BOUNDS_DEG[n][1] for n in PARAMETER_NAMES])
    grid = np.radians(grid_designs(10.0))
    rand = np.radians(lo + (hi - lo) * rng.random((n_random, 5)))
    pool = np.vstack([grid, rand])
    loose = CollisionModel(BOUNDS[0][0], direction_from_angles(180, -89), direction_from_angles(180, -88), 0.001)
    full = task_samples("full")
    rivals: dict[tuple[int, float], np.ndarray] = {}
    grid_rivals = np.empty((0, 5))
    for c in seed000_cases():
        if c["task"] != "full":
            continue
        ub = RomModel(full, mode=c["mode"], collision=loose).rom_of_designs(pool, c["eps"])
        rivals[(c["mode"], c["eps"])] = pool[ub > c["rom"] + SLACK]
        if c["mode"] == 2 and c["eps"] == 0.0:
            grid_rivals = grid[ub[: len(grid)] > published_grid_best() - 3.0]
        print(f"rivals mode {c['mode']} eps {c['eps']}: {int(np.sum(ub > c['rom'] + SLACK))}", file=sys.stderr)
    return rivals, grid_rivals


def evaluate_fit(p: np.ndarray, rivals, grid_rivals) -> dict[str, object]:
    """All residuals of one parameter vector."""
    m = model_from_vector(p)
    res = case_roms(m) - np.array([c["rom"] for c in seed000_cases()])
    full = task_samples("full")
    gbest = (
        float(np.max(RomModel(full, mode=2, collision=m).rom_of_designs(grid_rivals, 0.0)))
        if len(grid_rivals)
        else float("nan")
    )
    excess = {}
    for (mode, eps), R in rivals.items():
        pub = next(c["rom"] for c in seed000_cases() if c["task"] == "full" and c["mode"] == mode and c["eps"] == eps)
        best = float(np.max(RomModel(full, mode=mode, collision=m).rom_of_designs(R, eps))) if len(R) else -np.inf
        excess[f"mode {mode} eps {eps}"] = best - pub
    return {"residuals": res, "grid_best": gbest, "rival_excess": excess}


def loss(p: np.ndarray, rivals, grid_rivals) -> float:
    try:
        e = evaluate_fit(p, rivals, grid_rivals)
    except ValueError:
        return 1e3
    gb = e["grid_best"]
    lg = abs(gb - published_grid_best()) if np.isfinite(gb) else 10.0
    lr = sum(max(0.0, v - SLACK) for v in e["rival_excess"].values())
    return float(np.mean(np.abs(e["residuals"])) + lg + lr)


def _top(R: np.ndarray, m: CollisionModel, mode: int, eps: float, k: int) -> np.ndarray:
    """The ``k`` rivals with the highest ROM under model ``m``."""
    if len(R) <= k:
        return R
    r = RomModel(task_samples("full"), mode=mode, collision=m).rom_of_designs(R, eps)
    return R[np.argsort(-r)[:k]]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maxiter", type=int, default=40)
    ap.add_argument("--popsize", type=int, default=20)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--active", type=int, default=60, help="rivals per setting kept in each round")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--out", default=None, help="write the result as JSON here")
    a = ap.parse_args()
    t0 = time.time()
    rivals, grid_rivals = rival_sets()
    print(f"grid rivals: {len(grid_rivals)}; {time.time() - t0:.0f} s", file=sys.stderr)
    # Cutting planes: optimise against a small active set of rivals, then add the
    # strongest rivals of the full sets under the new optimum, and repeat.
    x = np.array([50.0, 180.0, -60.0, 180.0, -10.0, 20.0])
    m = model_from_vector(x)
    act = {key: _top(R, m, key[0], key[1], a.active) for key, R in rivals.items()}
    act_grid = _top(grid_rivals, m, 2, 0.0, 3 * a.active)
    for rnd in range(a.rounds):

        def cb(xk, convergence=0.0, rnd=rnd, act_grid=act_grid):
            f = loss(xk, act, act_grid)
            print(f"round {rnd} {time.time() - t0:7.0f} s  loss {f:.3f}  {np.round(xk, 2)}", file=sys.stderr)

        r = differential_evolution(
            loss,
            BOUNDS,
            args=(act, act_grid),
            maxiter=a.maxiter,
            popsize=a.popsize,
            seed=a.seed + rnd,
            polish=False,
            callback=cb,
            tol=1e-6,
            init="sobol",
            x0=x,
        )
        x = r.x
        m = model_from_vector(x)
        grown = 0
        for key, R in rivals.items():
            new = _top(R, m, key[0], key[1], a.active)
            merged = np.unique(np.vstack([act[key], new]), axis=0)
            grown += len(merged) - len(act[key])
            act[key] = merged
        merged = np.unique(np.vstack([act_grid, _top(grid_rivals, m, 2, 0.0, a.active)]), axis=0)
        grown += len(merged) - len(act_grid)
        act_grid = merged
        print(
            f"round {rnd}: loss {r.fun:.3f} on the active set, full-set loss "
            f"{loss(x, rivals, grid_rivals):.3f}; {grown} rivals added",
            file=sys.stderr,
        )
        if grown == 0:
            break
    e = evaluate_fit(x, rivals, grid_rivals)
    out = {
        "vector_deg": [float(v) for v in x],
        "model": m.to_dict(),
        "loss": loss(x, rivals, grid_rivals),
        "residuals": [float(v) for v in e["residuals"]],
        "grid_best_rivals": e["grid_best"],
        "rival_excess": e["rival_excess"],
        "seconds": time.time() - t0,
    }
    text = json.dumps(out, indent=2)
    print(text)
    if a.out:
        with open(a.out, "w") as fh:
            fh.write(text + "\n")


if __name__ == "__main__":
    main()

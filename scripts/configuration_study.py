"""Mustafa et al.'s configuration study: optimise every symmetric 4-6 cable layout, print a markdown table.

Each configuration of :func:`exoopt.cable.configurations.enumerate_configurations`
has its r1, r2, d1, d2 optimised within Mustafa et al.'s bounds (§4) by the
modified complex search (maximise WMI, GSCI between equal WMI), on the n-partition
of Mustafa et al.'s box workspace. The published 3-3 optimum (398, 103, 148, 96 mm) is
scored under the same model. Deterministic for ``--seed``.

With ``--interference`` WMI and GSCI count only interference-free poses (no cable through
the arm's capsule, 300 mm long and 40 mm in radius, no two cables that share no attachment
point closer than 5 mm; :mod:`exoopt.cable.interference`).

Run: ``python scripts/configuration_study.py [--n 25] [--seed 0] [--restarts 3]
[--max-iter 300] [--jobs 2] [--interference]``.
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor

import numba

from exoopt.cable.configurations import enumerate_configurations, mobility
from exoopt.cable.design_eval import evaluate_designs
from exoopt.cable.interference import Interference
from exoopt.optimize.cable.configurations import ConfigurationOptimum, optimise_configuration
from exoopt.published import seed001_design

PUBLISHED_3_3 = seed001_design("optimised_3_3")  # mm; paper: WMI 0.707, GSCI 0.294


def _run(args: tuple[str, int, int, int, int, bool]) -> ConfigurationOptimum:
    name, n, seed, restarts, max_iter, interference = args
    numba.set_num_threads(1)
    geo = Interference() if interference else None
    return optimise_configuration(name, n, seed=seed, restarts=restarts, max_iter=max_iter, interference=geo)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=25, help="partition resolution (4 n^3 poses)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--restarts", type=int, default=3, help="complex searches per configuration")
    ap.add_argument("--max-iter", type=int, default=300, help="iterations per complex search")
    ap.add_argument("--jobs", type=int, default=1, help="configurations optimised in parallel")
    ap.add_argument("--interference", action="store_true", help="count only interference-free poses (default geometry)")
    a = ap.parse_args()
    configs = enumerate_configurations()
    t0 = time.perf_counter()
    tasks = [(c.name, a.n, a.seed, a.restarts, a.max_iter, a.interference) for c in configs]
    if a.jobs > 1:
        with ProcessPoolExecutor(a.jobs) as pool:
            results = list(pool.map(_run, tasks))
    else:
        results = [_run(t) for t in tasks]
    geo = Interference() if a.interference else None
    pub = evaluate_designs("3-3", [PUBLISHED_3_3], n=a.n, interference=geo)
    order = sorted(results, key=lambda r: (-r.wmi, -r.gsci))
    rank = {r.name: i + 1 for i, r in enumerate(order)}
    print(
        f"n = {a.n} ({4 * a.n**3} poses), seed {a.seed}, {a.restarts} complex searches x at most "
        f"{a.max_iter} iterations per configuration, "
        f"{'interference-free poses only, ' if a.interference else ''}{time.perf_counter() - t0:.0f} s in all\n"
    )
    print(
        "| configuration | cables | per base / platform point | mobility F | r1 | r2 | d1 | d2 | WMI | GSCI "
        "| rank | evaluations | s | stop |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    by_name = {c.name: c for c in configs}
    for r in results:
        c = by_name[r.name]
        r1, r2, d1, d2 = r.design_mm
        print(
            f"| {r.name} | {r.m} | {c.cables_per_base} / {c.cables_per_platform} | {mobility(c).F} "
            f"| {r1:.1f} | {r2:.1f} | {d1:.1f} | {d2:.1f} | {r.wmi:.4f} | {r.gsci:.4f} | {rank[r.name]} "
            f"| {r.n_evaluations} | {r.seconds:.0f} | {', '.join(sorted(set(r.statuses)))} |"
        )
    r1, r2, d1, d2 = PUBLISHED_3_3
    print(
        f"| 3-3 published | 6 | 2 / 2 | 3 | {r1:.0f} | {r2:.0f} | {d1:.0f} | {d2:.0f} "
        f"| {pub.wmi[0]:.4f} | {pub.gsci[0]:.4f} | – | – | – | (paper: 0.707, 0.294) |"
    )
    best = order[0]
    print(f"\nBest under this model: {best.name} (WMI {best.wmi:.4f}, GSCI {best.gsci:.4f}).")


if __name__ == "__main__":
    main()

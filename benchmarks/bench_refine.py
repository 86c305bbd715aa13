"""IPOPT refinement on the symbolic margins (mode 2, eps = 0, default collision model).

- ``refine_hard`` of ``a1 + a2`` over 150 required samples (random samples that Table 3's
  mode-1, eps = 0 design reaches in mode 2), from that design; target <= 5 s. Also from 10
  initial active samples (the exchange adds the rest) and over all the samples it reaches.
- ``refine_rom`` over the full psi_H (~5,200 samples) from 5 elite starts: the five best of
  2,000 random designs in Table 2's bounds (a stand-in for a genetic algorithm's elite).

Prints the figures (times, rounds, active-set sizes, statuses, counts before and after).
Run: ``python benchmarks/bench_refine.py``.
"""

from __future__ import annotations

import time

import numba
import numpy as np

from exoopt.exo.collision import CollisionModel
from exoopt.exo.design import BOUNDS_DEG, PARAMETER_NAMES
from exoopt.exo.kernels import REACHED, classify_design, count_designs, design_vector, design_vectors
from exoopt.exo.margins import default_constraints, margins_function
from exoopt.exo.samples import SampleSet
from exoopt.optimize.exo.refine import refine_rom
from exoopt.optimize.exo.refine_hard import refine_hard

MODE, EPS = 2, 0.0
START = np.radians([32.6, 26.9, 45.8, 39.8, 0.0])


def main() -> None:
    numba.set_num_threads(1)
    cm = CollisionModel()
    samples = SampleSet.default()
    n = samples.cols.shape[1]
    margins = margins_function(MODE, EPS, cm)
    scales = np.array([c.scale for c in default_constraints(cm.enabled)])
    lower = np.radians([BOUNDS_DEG[p][0] for p in PARAMETER_NAMES])
    upper = np.radians([BOUNDS_DEG[p][1] for p in PARAMETER_NAMES])

    def count(X: np.ndarray) -> np.ndarray:
        return count_designs(design_vectors(X, MODE, EPS, cm), samples.cols)[:, REACHED]

    # ---- refine_hard, 150 required samples
    codes = classify_design(design_vector(START, MODE, EPS, cm), samples.cols)
    rng = np.random.default_rng(0)
    req = np.zeros(n, bool)
    req[rng.choice(np.flatnonzero(codes == REACHED), 150, replace=False)] = True
    times = []
    for _ in range(3):
        t = time.perf_counter()
        res = refine_hard(margins, scales, samples.cols, req, lower, upper, START[None, :], lambda x: x[2] + x[3])
        times.append(time.perf_counter() - t)
    st = res.starts[0]
    print("refine_hard, min a1 + a2 over 150 required samples (target <= 5 s)")
    print(f"  wall time best of 3: {min(times):.2f} s (all: {', '.join(f'{t:.2f}' for t in times)})")
    print(f"  a1 + a2: {np.degrees(st.objective0):.2f} -> {np.degrees(res.objective):.2f} deg; feasible {res.feasible}")
    print(f"  rounds {st.rounds}, active sets {st.active_sizes}, statuses {st.statuses}")
    print(f"  IPOPT seconds {[round(r.seconds, 2) for r in res.solves]}")
    print(f"  IPOPT iterations {[r.iterations for r in res.solves]}")
    t = time.perf_counter()
    res = refine_hard(
        margins, scales, samples.cols, req, lower, upper, START[None, :], lambda x: x[2] + x[3], initial_active=10
    )
    st = res.starts[0]
    print(f"  from 10 initial active samples: {time.perf_counter() - t:.2f} s, rounds {st.rounds},")
    print(f"    active sets {st.active_sizes}, a1 + a2 {np.degrees(res.objective):.2f} deg, feasible {res.feasible}")

    all_req = codes == REACHED
    t = time.perf_counter()
    res = refine_hard(margins, scales, samples.cols, all_req, lower, upper, START[None, :], lambda x: x[2] + x[3])
    st = res.starts[0]
    print(f"  all {all_req.sum()} samples the start reaches required: {time.perf_counter() - t:.2f} s,")
    print(f"    rounds {st.rounds}, active sets {st.active_sizes}, statuses {st.statuses},")
    print(f"    a1 + a2 {np.degrees(res.objective):.2f} deg, feasible {res.feasible}")

    # ---- refine_rom, 5 elite starts over psi_H
    pop = lower + np.random.default_rng(1).random((2000, 5)) * (upper - lower)
    elite = pop[np.argsort(-count(pop), kind="stable")[:5]]
    t = time.perf_counter()
    res = refine_rom(margins, scales, samples.cols, lower, upper, elite, count, seed=0)
    wall = time.perf_counter() - t
    print(f"refine_rom, 5 elite starts over psi_H ({n} samples), defaults")
    print(f"  wall time {wall:.1f} s, {res.n_solves} solves, IPOPT total {sum(r.seconds for r in res.solves):.1f} s")
    for k, st in enumerate(res.starts):
        print(
            f"  start {k}: {st.n_reached0} -> {st.n_reached} reached ({100 * st.n_reached0 / n:.2f} % -> "
            f"{100 * (st.n_reached or 0) / n:.2f} %), statuses {st.statuses}"
        )
    print(f"  best: {res.n_reached} ({100 * res.n_reached / n:.2f} %), design (deg) {np.round(np.degrees(res.x), 2)}")


if __name__ == "__main__":
    main()

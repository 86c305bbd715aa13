"""Complex search for Mustafa et al.'s 3-3 layout at n = 25 within the §4 bounds.

Target: one modified complex search (Deb 1998; 2N = 8 points, alpha 1.3) over
r1, r2, d1, d2, maximising WMI then GSCI on the n = 25 partition (62,500 poses,
36,100 inside the box workspace), in at most 60 s on the 2-core development
machine. Prints the design found, its WMI and GSCI, evaluations and seconds, and
the published optimum (398, 103, 148, 96 mm) scored under the same model.
Run: ``python benchmarks/bench_complex.py [--seed 0] [--max-iter 300]``.
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from exoopt.cable.design_eval import CableDesignProblem
from exoopt.optimize.search.complex import complex_search
from exoopt.published import seed001_design

PUBLISHED_3_3 = seed001_design("optimised_3_3")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-iter", type=int, default=300)
    ap.add_argument("--n", type=int, default=25)
    a = ap.parse_args()
    numba.set_num_threads(1)
    prob = CableDesignProblem("3-3", a.n)
    prob(np.array([PUBLISHED_3_3]))  # compile the kernel outside the timing
    t = time.perf_counter()
    prob(np.tile(PUBLISHED_3_3, (20, 1)))
    per_design = (time.perf_counter() - t) / 20
    t = time.perf_counter()
    r = complex_search(prob, prob.lower, prob.upper, seed=a.seed, max_iter=a.max_iter, x_tol=1e-3)
    sec = time.perf_counter() - t
    pub = prob.evaluate(np.array([PUBLISHED_3_3]))
    x = ", ".join(f"{v:.1f}" for v in r.x_best)
    print(f"3-3, n = {a.n} ({prob.n_poses} poses in the workspace), seed {a.seed}")
    print(f"one design: {per_design * 1e3:.1f} ms ({1 / per_design:.0f} designs/s)")
    print(f"complex search: ({x}) mm  WMI {-r.f_best[0]:.4f}  GSCI {-r.f_best[1]:.4f}")
    print(f"  {r.n_evaluations} evaluations, {r.n_iterations} iterations, {r.status}, {sec:.1f} s (target <= 60 s)")
    print(f"published (398, 103, 148, 96) mm: WMI {pub.wmi[0]:.4f}  GSCI {pub.gsci[0]:.4f}  (paper: 0.707, 0.294)")


if __name__ == "__main__":
    main()

"""Stiffness-optimal tensions: the SDP through cvxpy + clarabel per pose against the fast exact batch method.

Target (issue): max-stiffness tensions for 6 cables >= 2,000 poses/s, so that ``sfi`` at
n = 25 takes seconds. Poses: the n = 25 partition inside Mustafa et al.'s box workspace, the
optimised 3-3 design (398, 103, 148, 96 mm) holding a 2 kg arm (centre of mass 150 mm out)
with tensions of 5-300 N and cables of k' = 10 kN. Run: ``python benchmarks/bench_stiffness.py``.
"""

from __future__ import annotations

import json
import time

import numba
import numpy as np
from timing import best

from exoopt.cable.layout import layout_3_3
from exoopt.cable.pose import tilt_torsion_matrix
from exoopt.cable.statics import arm_moment, structure_matrix
from exoopt.cable.stiffness import MaxStiffnessSDP, max_stiffness_tensions, stiffness_terms
from exoopt.cable.workspace import WorkspaceLimits, arm_load, evaluate_workspace, partition


def main() -> None:
    numba.set_num_threads(1)
    lay = layout_3_3(398, 103, 148, 96)
    part = partition(25)
    ws = WorkspaceLimits().contains(part)
    R = tilt_torsion_matrix(part.phi[ws], part.theta[ws], part.sigma[ws])
    A, _ = structure_matrix(R, lay)
    w = arm_moment(R, 2.0, 150.0)
    K0, G = stiffness_terms(R, lay, 1e4)
    n = len(R)
    max_stiffness_tensions(A[:5], w[:5], K0[:5], G[:5], 5.0, 300.0, "fast")  # compile
    t_fast = best(lambda: max_stiffness_tensions(A, w, K0, G, 5.0, 300.0, "fast"), 3)
    res = max_stiffness_tensions(A, w, K0, G, 5.0, 300.0, "fast")
    t_thr = best(lambda: max_stiffness_tensions(A, w, K0, G, 5.0, 300.0, "fast", threshold=150.0), 3)
    t_terms = best(lambda: stiffness_terms(R, lay, 1e4), 3)
    idx = np.random.default_rng(0).choice(n, 200, replace=False)
    t0 = time.perf_counter()
    sdp = MaxStiffnessSDP(6)
    sdp(K0[idx[0]], G[idx[0]], A[idx[0]], w[idx[0]], 5.0, 300.0)
    t_first = time.perf_counter() - t0
    t_cl = best(lambda: [sdp(K0[i], G[i], A[i], w[i], 5.0, 300.0) for i in idx], 2) / len(idx)
    ref = [sdp(K0[i], G[i], A[i], w[i], 5.0, 300.0) for i in idx]
    ok = np.array([r.feasible for r in ref])
    lam_ref = np.array([r.lambda_min for r in ref])[ok]
    rel = np.abs(res.lambda_min[idx][ok] - lam_ref) / np.abs(lam_ref)
    load = arm_load(2.0, 150.0)
    t_sfi = best(
        lambda: evaluate_workspace(lay, 25, load=load, t_min=5.0, t_max=300.0, k_prime=1e4, min_stiffness=150.0), 2
    )
    out = {
        "n_poses": n,
        "n_feasible": int(res.feasible.sum()),
        "n_handed_to_clarabel": res.n_clarabel,
        "fast_poses_per_s": n / t_fast,
        "fast_threshold_150_poses_per_s": n / t_thr,
        "stiffness_terms_poses_per_s": n / t_terms,
        "clarabel_poses_per_s": 1.0 / t_cl,
        "clarabel_first_solve_s": t_first,
        "fast_vs_clarabel_max_rel_diff": float(rel.max()),
        "evaluate_workspace_n25_with_sfi_s": t_sfi,
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

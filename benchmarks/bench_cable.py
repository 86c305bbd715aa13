"""Cable-driven rehabilitator benchmarks, one core.

Targets (issue): force closure and SCI over the n = 25 partition >= 200,000 poses/s
(the best-known cable-robot toolbox: 6-31 ms per pose; a generic LP per pose about
1.5 ms); minimal tensions for 6 cables with the exact batch method >= 50,000
poses/s, with the clarabel-per-pose rate beside it. Run: ``python benchmarks/bench_cable.py``.
"""

from __future__ import annotations

import json

import numba
import numpy as np
from timing import best

from exoopt.cable.kernels.closure import fc_sci_batch
from exoopt.cable.kernels.min_tensions import min_tensions_batch, tension_faces
from exoopt.cable.layout import layout_3_3
from exoopt.cable.pose import tilt_torsion_matrix
from exoopt.cable.statics import arm_moment, structure_matrix
from exoopt.cable.tensions import ForceClosureLP, MinimalTensions
from exoopt.cable.workspace import partition


def main() -> None:
    numba.set_num_threads(1)
    lay = layout_3_3(398, 103, 148, 96)
    P, B = lay.cable_platform_points(), lay.cable_base_points()
    part = partition(25)
    fc_sci_batch(part.phi[:10], part.theta[:10], part.sigma[:10], P, B)
    n = part.phi.size
    t_fc = best(lambda: fc_sci_batch(part.phi, part.theta, part.sigma, P, B), 5)
    idx = np.random.default_rng(0).choice(n, 300, replace=False)
    R = tilt_torsion_matrix(part.phi, part.theta, part.sigma)
    A, _ = structure_matrix(R, lay)
    lp = ForceClosureLP(6)
    t_lp = best(lambda: [lp(A[i]) for i in idx], 2) / len(idx)
    w = arm_moment(R, 2.0, 150.0)
    out = {"n_poses": n, "fc_sci_poses_per_s": n / t_fc, "fc_lp_clarabel_ms_per_pose": 1e3 * t_lp}
    for norm in (1, 2):
        faces = tension_faces(6, norm)
        min_tensions_batch(A[:5], w[:5], 5.0, 300.0, faces, norm)
        t_fast = best(lambda f=faces, k=norm: min_tensions_batch(A, w, 5.0, 300.0, f, k), 3)
        prob = MinimalTensions(6, norm)
        t_cl = best(lambda p=prob: [p(A[i], w[i], 5.0, 300.0) for i in idx], 2) / len(idx)
        out[f"tensions_norm{norm}_fast_poses_per_s"] = n / t_fast
        out[f"tensions_norm{norm}_clarabel_poses_per_s"] = 1.0 / t_cl
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

"""WMI with and without cable interference, n = 25, 6 cables, one core.

Target (issue): the WMI of a 6-cable layout over the n = 25 partition with interference
(cable-arm and cable-cable margins of every pose, :mod:`exoopt.cable.interference`) within
3x the time without it. Both paths are timed as the optimisers run them
(:class:`exoopt.cable.design_eval.CableDesignProblem`, the 36,100 poses inside the
workspace) and as ``exoopt cable`` runs them (``evaluate_workspace``, all 62,500 poses), for
the published 3-3 design, the study's 3-2 and a 6-6 (15 pairs of cables to check).
Run: ``python benchmarks/bench_interference.py``.
"""

from __future__ import annotations

import json

import numba
from timing import best

from exoopt.cable.configurations import configuration
from exoopt.cable.design_eval import CableDesignProblem
from exoopt.cable.interference import Interference, disjoint_pairs
from exoopt.cable.workspace import evaluate_workspace

DESIGNS = {"3-3": (398.0, 103.0, 148.0, 96.0), "3-2": (400.0, 100.0, 0.3, 93.3), "6-6": (200.0, 100.0, 18.3, 300.0)}


def main() -> None:
    numba.set_num_threads(1)
    out = {}
    for name, d in DESIGNS.items():
        lay = configuration(name).build(*d)
        plain = CableDesignProblem(name, 25)
        interf = CableDesignProblem(name, 25, interference=Interference())
        plain.evaluate([d])
        interf.evaluate([d])  # compile
        t0 = best(lambda p=plain, x=d: p.evaluate([x]), 7)
        t1 = best(lambda p=interf, x=d: p.evaluate([x]), 7)
        w0 = best(lambda lo=lay: evaluate_workspace(lo, 25), 3)
        w1 = best(lambda lo=lay: evaluate_workspace(lo, 25, interference=Interference()), 3)
        out[name] = {
            "cables": lay.m,
            "pairs_checked": len(disjoint_pairs(lay.cables)),
            "design_eval_ms": 1e3 * t0,
            "design_eval_interference_ms": 1e3 * t1,
            "design_eval_ratio": t1 / t0,
            "evaluate_workspace_ms": 1e3 * w0,
            "evaluate_workspace_interference_ms": 1e3 * w1,
            "evaluate_workspace_ratio": w1 / w0,
            "target_ratio": 3.0,
        }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

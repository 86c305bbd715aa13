"""Speed of the optimisation layer (figures reported in notes, not asserted).

- the GA stage (population 500, 100 generations) on a Table 3 problem (target <= 10 s on 2 cores),
  and the default differential-evolution stage (population 100, 500 generations: the same 50,000 designs);
- a whole ``optimize`` run of a Table 3 problem: global stage, selection stage on 1,000,000 rotations,
  validation on another 1,000,000 (target <= 30 s; plots are written by the command line, timed
  separately here);
- a ROM-eps front: NSGA-II, then the eps-constraint polish at eps = 0, 0.05, ..., 0.3 (target <= 90 s);
- the hard-margin solve (IPOPT exchange method) over the 150 recorded orientations (target <= 5 s);
- Mustafa et al.'s complex search at n = 25 (target <= 60 s).

Run: ``python benchmarks/bench_optimize.py``.
"""

import os
import tempfile
import time
from pathlib import Path

from exoopt.optimize import Problem, optimize
from exoopt.optimize.exo.refine_stages import refine_hard_stage
from exoopt.optimize.search.evolution import run_evolution
from exoopt.optimize.search.sampling import sobol_points
from exoopt.results import write_result_dir

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"


def main() -> None:
    p = Problem.from_toml(PROBLEMS / "seed000_table3_mode2_eps0.toml")
    p.model.rom_of_designs(p.designs_rad(p.reference_x()[None, :])[0])  # compile the kernel
    t = time.perf_counter()
    ga = run_evolution(p, population=500, generations=100, seed=0)
    print(f"GA 500 x 100: {time.perf_counter() - t:.2f} s, {ga.n_evaluations:,} designs, best ROM {ga.objective:.2f} %")
    t = time.perf_counter()
    de = run_evolution(p, population=100, generations=500, seed=0, algorithm="de")
    print(f"DE 100 x 500: {time.perf_counter() - t:.2f} s, {de.n_evaluations:,} designs, best ROM {de.objective:.2f} %")

    t = time.perf_counter()
    r = optimize(p, seed=0)
    run_s = time.perf_counter() - t
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        write_result_dir(r, d)
        plot_s = time.perf_counter() - t
    stages = ", ".join(f"{s.method} {s.seconds:.1f} s" for s in r.stages)
    print(
        f"optimize (Table 3 mode 2 eps 0): {run_s:.1f} s ({stages}); files and plots {plot_s:.1f} s; "
        f"ROM {r.objective:.2f} %, selection {r.selection_rom_percent:.2f} %, "
        f"validation {r.validation_rom_percent:.2f} ± {r.validation_rom_se:.2f} %; "
        f"load average {os.getloadavg()[0]:.1f}"
    )

    f = Problem.from_toml(PROBLEMS / "seed000_pareto_mode1.toml")
    t = time.perf_counter()
    rf = optimize(f, seed=0)
    stages = ", ".join(f"{s.method} {s.seconds:.1f} s" for s in rf.stages)
    print(
        f"ROM-eps front, mode 1: {time.perf_counter() - t:.1f} s ({stages}); {len(rf.pareto)} points; "
        f"load average {os.getloadavg()[0]:.1f}"
    )

    h = Problem.from_toml(PROBLEMS / "seed000_hard_margin_reaching.toml")
    starts = sobol_points(h, 1, 0)
    starts[0] = h.reference_x()
    t = time.perf_counter()
    st = refine_hard_stage(h, starts)
    print(
        f"hard-margin solve over {h.model.n_human} required samples, one start: {time.perf_counter() - t:.2f} s "
        f"({st.status}); a1 + a2 = {st.objective:.2f} deg"
    )

    c = Problem.from_toml(PROBLEMS / "seed001_3_3.toml")
    t = time.perf_counter()
    rc = optimize(c, seed=0, starts=1, refine=False)
    m = rc.metrics()
    print(
        f"complex search, 3-3, n = 25, one start + polish: {time.perf_counter() - t:.1f} s, "
        f"{rc.n_evaluations} designs, WMI {m['wmi']:.4f}, GSCI {m['gsci']:.4f} "
        f"(published design under this model: WMI {rc.reference['wmi']:.4f}, GSCI {rc.reference['gsci']:.4f})"
    )


if __name__ == "__main__":
    main()

"""Cable design for a task of poses: solve, verify and write, with the time of each stage.

- the two shipped problems over the 60-pose exercise (``problems/seed001_exercise_smallest.toml``,
  minimise ``r1 + r2`` with 5-25 N; ``problems/seed001_exercise_motors.toml``, minimise the peak
  tension): the default pipeline (complex method on the exact per-pose LP, IPOPT with the
  exchange over poses from its best designs and Sobol starts, verification pose by pose) and the
  result folder with its pictures; target <= 20 s each on the 2-core machine;
- the same problems over a 1,002-pose version of the exercise (the same three movements sampled
  17 times more densely); target <= 60 s each.

Run: ``python benchmarks/bench_cable_task.py [--quick]`` (``--quick``: the 60-pose problems only).
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"


def exercise_file(folder: Path, n_each: int) -> Path:
    spec = importlib.util.spec_from_file_location("make_rehab_exercise", ROOT / "scripts" / "make_rehab_exercise.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = folder / f"exercise_{3 * n_each}.csv"
    mod.main(str(out)) if n_each == 20 else _write(mod.exercise(n_each), out)
    return out


def _write(poses, out: Path) -> None:
    out.write_text("phi,theta,sigma\n" + "".join(",".join(f"{v:.4f}" for v in p) + "\n" for p in poses))


def run_one(problem_file: Path, out: Path) -> dict[str, float]:
    from exoopt.optimize import Problem, optimize
    from exoopt.results import write_result_dir

    t0 = time.perf_counter()
    p = Problem.from_toml(problem_file)
    t_read = time.perf_counter() - t0
    r = optimize(p)
    t = time.perf_counter()
    write_result_dir(r, out)
    t_write = time.perf_counter() - t
    d = r.to_dict()
    stages = ", ".join(f"{s['method']} {s['seconds']:.2f} s" for s in d["stages"])
    design = ", ".join(f"{k} {v:.1f}" for k, v in d["design"].items())
    print(f"  {problem_file.name}: {d['status']}, objective {d['objective']:.4f}; design {design} mm")
    print(
        f"    peak tension {d['peak_tension']:.3f} N; poses held {d['poses_held']} of {d['poses_verified']}; "
        f"reference 398/103/148/96 mm: peak {d['reference']['peak_tension_all_poses']:.2f} N, "
        f"{d['reference']['held_percent']:.1f} % of the poses held"
    )
    total = time.perf_counter() - t0
    print(f"    total {total:.2f} s: read {t_read:.2f} s, {stages}, files and pictures {t_write:.2f} s")
    return {"total": total}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the 60-pose problems only")
    a = ap.parse_args()
    import numba

    print(f"numba threads: {numba.get_num_threads()}")
    # compile the kernels once (numba caches them on disk), outside the timings
    from exoopt.optimize import Problem

    Problem.from_toml(PROBLEMS / "seed001_exercise_motors.toml").evaluate(
        Problem.from_toml(PROBLEMS / "seed001_exercise_motors.toml").reference_x()[None]
    )
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        sizes = [20] if a.quick else [20, 334]
        for n_each in sizes:
            poses = exercise_file(folder, n_each)
            print(f"{3 * n_each} poses (target {'20' if n_each == 20 else '60'} s each):")
            for name in ("seed001_exercise_smallest", "seed001_exercise_motors"):
                text = (PROBLEMS / f"{name}.toml").read_text().replace('"rehab_exercise.csv"', f'"{poses.name}"')
                f = folder / f"{name}_{3 * n_each}.toml"
                f.write_text(text)
                run_one(f, folder / f"out_{name}_{n_each}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``exoopt grid``: exhaustive search over a grid of 3R designs (seed 000 §4.1)."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import numpy as np

from exoopt.cli.options import (
    add_collision_options,
    add_json_option,
    add_model_options,
    add_problem_option,
    add_task_options,
    check_output_path,
    clearance_from_args,
    collision_from_args,
    eps_from_args,
    mode_from_args,
    note,
    parse_floats,
    parse_int,
    task_from_args,
)
from exoopt.csvfiles import InputError, write_csv
from exoopt.exo.design import PARAMETER_NAMES
from exoopt.fileio import dumps_json

NAME = "grid"


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``exoopt grid`` to ``subparsers`` and return its parser."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        NAME, help="exhaustive search over a grid of designs (seed 000 §4.1)"
    )
    p.add_argument(
        "problem_file",
        nargs="?",
        metavar="PROBLEM.toml",
        help="search this problem's [bounds] exhaustively (its model and objective) instead of Table 2's",
    )
    p.add_argument(
        "--step",
        default=None,
        help="grid step (deg, or mm for cable problems); each variable from its lower bound up to its upper "
        "(default 10, or a problem's [optimizer] step)",
    )
    add_model_options(p)
    add_task_options(p)
    add_collision_options(p)
    p.add_argument("--top", default="10", help="how many of the best designs to report")
    p.add_argument("--out", help="write every design's ROM as CSV a0x,a0y,a1,a2,a3,rom_percent")
    add_json_option(p)
    add_problem_option(p)
    return p


def run(a: argparse.Namespace) -> int:
    """Evaluate every design of the grid over the built-in set and report the best; returns the exit status."""
    from exoopt.evaluate import SampleSet, rom_of_designs
    from exoopt.exo.design import design_grid
    from exoopt.sampling.so3 import rotation_set

    if a.problem_file is not None:
        return run_problem(a)
    mode = mode_from_args(a)
    eps = eps_from_args(a)
    clearance = clearance_from_args(a)
    step = parse_floats(a.step or "10", 1, "--step")[0]
    if not 1.0 <= step <= 180.0:
        raise InputError(f"--step {step:g} must be between 1 and 180 degrees")
    top = parse_int(a.top, "--top", 1)
    collision = collision_from_args(a)
    task = task_from_args(a)
    check_output_path(a.out, "--out")
    samples = SampleSet.from_quaternions(rotation_set(progress=note).quaternions, task)
    G = design_grid(step)
    rom = np.empty(len(G))
    chunk = 20_000
    t0 = time.time()
    for i in range(0, len(G), chunk):
        rom[i : i + chunk] = rom_of_designs(
            np.radians(G[i : i + chunk]), samples, mode, eps, collision, clearance_deg=clearance
        )
        note(f"grid: {min(i + chunk, len(G)):,}/{len(G):,} designs, {time.time() - t0:.0f} s")
    order = np.argsort(-rom, kind="stable")[:top]
    if a.out is not None:
        write_csv(
            a.out,
            [*PARAMETER_NAMES, "rom_percent"],
            [[*(f"{v:g}" for v in d), f"{r:.4f}"] for d, r in zip(G, rom, strict=True)],
        )
    best = [
        {"design": dict(zip(PARAMETER_NAMES, map(float, G[i]), strict=True)), "rom_percent": float(rom[i])}
        for i in order
    ]
    out = {
        "n_designs": len(G),
        "step_deg": step,
        "mode": mode,
        "eps": eps,
        "clearance": clearance,
        "task": task.name,
        "n_human": samples.n_human,
        "best": best,
        "collision": collision.to_dict(),
    }
    report = sys.stderr if a.out == "-" else sys.stdout  # the CSV on standard output: the report beside it
    if a.json:
        print(dumps_json(out), file=report)
    else:
        print(f"{len(G):,} designs, mode {mode}, eps {eps:g}, task {task.name}; best:", file=report)
        for i in order:
            print("  " + ",".join(f"{v:g}" for v in G[i]) + f"  ROM {rom[i]:.2f} %", file=report)
    return 0


def run_problem(a: argparse.Namespace) -> int:
    """``exoopt grid PROBLEM.toml``: every design of the problem's bounds on a grid, ranked."""
    from exoopt.optimize import Problem, ProblemError
    from exoopt.optimize.stages import grid_points, rank_order, run_sample

    top = parse_int(a.top, "--top", 1)
    check_output_path(a.out, "--out")
    try:
        problem = Problem.from_toml(a.problem_file)
    except (ProblemError, ValueError) as exc:
        raise InputError(str(exc).splitlines()[0]) from None
    step = (
        parse_floats(a.step, 1, "--step")[0]
        if a.step is not None
        else float(problem.spec.optimizer.get("step", 10.0 if problem.mechanism == "exo" else 25.0))
    )
    if not step > 0:
        raise InputError(f"--step {step:g} must be positive")
    G = grid_points(problem, step)
    if len(G) > 5_000_000:
        raise InputError(f"--step {step:g} gives {len(G):,} designs; use a larger step (at most 5,000,000 designs)")
    note(f"grid: {len(G):,} designs over {', '.join(problem.free)}")
    res = run_sample(problem, G, "grid", n_elite=top, progress=lambda s, g, b, r: note(f"grid: best {b:.4g}"))
    ev = problem.evaluate(res.elite)
    order = rank_order(ev)
    best: list[dict[str, Any]] = []
    for i in order:
        row: dict[str, Any] = {"design": problem.design_dict(res.elite[i]), "objective": float(ev.objective[i])}
        row.update({k: float(v[i]) for k, v in ev.metrics.items()})
        row["meets_requirements"] = bool(ev.violation[i] <= 0)
        best.append(row)
    if a.out is not None:
        full = problem.evaluate(G)
        cols = list(problem.free) + ["objective", *full.metrics]
        rows = [
            [*(f"{v:g}" for v in G[i]), f"{full.objective[i]:.6g}", *(f"{m[i]:.6g}" for m in full.metrics.values())]
            for i in range(len(G))
        ]
        write_csv(a.out, cols, rows)
    out: dict[str, Any] = {
        "problem": a.problem_file,
        "n_evaluated": int(res.n_evaluations),
        "step": step,
        "variables": list(problem.free),
        "objective": f"{problem.sense} {problem.terms if isinstance(problem.terms, str) else ', '.join(problem.terms)}",
        "best": best,
        "seconds": round(res.seconds, 3),
    }
    report = sys.stderr if a.out == "-" else sys.stdout
    if a.json:
        print(dumps_json(out), file=report)
    else:
        print(f"{len(G):,} designs evaluated ({', '.join(problem.free)} in {step:g} steps); best:", file=report)
        for b in best:
            d = ",".join(f"{b['design'][n]:g}" for n in problem.free)
            print(f"  {d}  {out['objective']}: {b['objective']:.6g}", file=report)
    return 0

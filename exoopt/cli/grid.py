"""``exoopt grid``: exhaustive search over a grid of 3R designs (Carmichael & Liu §4.1).

The built-in grid (Table 2's bounds) and a problem file's grid are both searched by the grid
stage's engine (`run_sample`): blocks of
`GRID_BLOCK` designs, the work items of ``--scheduler``/``--workers`` (`exoopt.parallel`);
``--checkpoint DIR`` saves every finished block and ``--resume DIR`` evaluates only the blocks
not yet done.
"""

from __future__ import annotations

import argparse
import os
import signal
import time
from typing import Any

import numpy as np

from exoopt.cli.exo_options import (
    add_collision_options,
    add_model_options,
    add_task_options,
    clearance_from_args,
    collision_from_args,
    eps_from_args,
    mode_from_args,
    task_from_args,
)
from exoopt.cli.parser import (
    add_json_option,
    add_parallel_options,
    add_problem_option,
    check_output_path,
    executor_from_args,
    ignored_options,
    parse_floats,
    parse_int,
    same_file,
)
from exoopt.cli.report import IterationBar, note, print_result, progress_bar
from exoopt.csvfiles import InputError, write_csv
from exoopt.exo.design import PARAMETER_NAMES
from exoopt.grids import MAX_GRID_POINTS

NAME = "grid"
#: ``--problem`` runs the whole problem (its model, objective, requirements and user constraints).
WHOLE_PROBLEM = True
#: Options naming files read, and files written: an output that is an input is refused.
INPUT_FILES = ("problem", "problem_file", "task_file")
OUTPUT_FILES = ("out",)
#: Designs per work item (and per checkpointed block) of a grid.
GRID_BLOCK = 20_000
#: The largest grid (designs), the built-in grid's and a problem's alike; counted before any allocation.
MAX_GRID_DESIGNS = MAX_GRID_POINTS
#: Off a terminal (no progress bar), a progress line at most this often (seconds).
PROGRESS_EVERY_S = 10.0


class ProgressLines:
    """A progress line ``exoopt: grid: N of M designs done …`` now and then, where no bar shows.

    Off a terminal the tqdm bar is silent; a long grid then says how far it is every
    `PROGRESS_EVERY_S` seconds. Nothing under ``--json`` (its stderr stays quiet) or on a
    terminal (the bar shows it).
    """

    def __init__(self, a: argparse.Namespace, total: int) -> None:
        import sys

        self.on = not getattr(a, "json", False) and not sys.stderr.isatty()
        self.total, self.last, self.t0 = total, time.monotonic(), time.monotonic()

    def __call__(self, done: int, best: float | None = None) -> None:
        now = time.monotonic()
        if not self.on or now - self.last < PROGRESS_EVERY_S or done >= self.total:
            return
        self.last = now
        extra = f", best so far {best:.4g}" if best is not None else ""
        note(
            f"grid: {done:,} of {self.total:,} designs done ({100.0 * done / self.total:.0f} %, "
            f"{now - self.t0:.0f} s){extra}"
        )


def check_grid_size(n: int, step: float, unit: str) -> None:
    """Refuse a grid of more than `MAX_GRID_DESIGNS` designs (``n`` counted, nothing built)."""
    if n > MAX_GRID_DESIGNS:
        raise InputError(
            f"--step {step:g} gives {n:,} designs; use a larger step (at most {MAX_GRID_DESIGNS:,} designs, "
            f"step in {unit})"
        )


#: Model options of the Table 2 grid; a problem file brings its own, so typing them with one is refused.
MODEL_OPTIONS = (
    "mode",
    "eps",
    "clearance",
    "task",
    "azimuth",
    "elevation",
    "task_file",
    "task_radius",
    "no_collision",
    "arm_radius",
    "torso_a",
    "torso_b",
    "torso_radius",
)


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``exoopt grid`` to ``subparsers`` and return its parser."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        NAME, help="exhaustive search over a grid of designs (Carmichael & Liu §4.1)"
    )
    p.add_argument(
        "problem_file",
        nargs="?",
        metavar="PROBLEM.toml",
        help="search this problem's [bounds] exhaustively (its model and objective) instead of Table 2's "
        "(default: none, Table 2's grid)",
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
    p.add_argument("--out", help="write every design's ROM as CSV a0x,a0y,a1,a2,a3,rom_percent (default: not written)")
    p.add_argument(
        "--checkpoint",
        metavar="DIR",
        help="save every finished block to DIR/checkpoint.json (SIGINT/SIGTERM stop there; default: none)",
    )
    p.add_argument(
        "--resume",
        metavar="DIR",
        help="continue the grid run checkpointed in DIR, block by block (default: none)",
    )
    add_parallel_options(p)
    add_json_option(p)
    add_problem_option(p)
    return p


def open_checkpoint(
    a: argparse.Namespace, settings: dict[str, Any], problem_file: str | None, inputs: dict[str, str] | None = None
) -> tuple[Any, str | None]:
    """The checkpoint of ``--checkpoint DIR`` or ``--resume DIR`` (None without either) and its folder.

    ``settings`` (with the problem file's content, if any) and ``inputs`` (the SHA-256 of each
    data file read, by name) identify the run: a checkpoint of other settings or data is
    refused with one line.
    """
    from exoopt.optimize.core.checkpoint import Checkpoint
    from exoopt.optimize.core.codec import CheckpointError

    folder = checkpoint_folder(a)
    if folder is None:
        return None, None
    try:
        return Checkpoint.open(folder, problem_file, settings, resume=a.resume is not None, inputs=inputs), folder
    except CheckpointError as exc:
        raise InputError(str(exc)) from None


def checkpoint_folder(a: argparse.Namespace) -> str | None:
    """The folder of ``--checkpoint DIR`` or ``--resume DIR`` (None without either), checked.

    Called before any work, so that a bad option never costs a sample set's construction.
    """
    folder = a.resume if a.resume is not None else a.checkpoint
    for option, value in (("--resume", a.resume), ("--checkpoint", a.checkpoint)):
        if value == "":
            raise InputError(f"{option} '' is empty: give a folder name")
    if a.resume is not None and a.checkpoint is not None and os.path.abspath(a.resume) != os.path.abspath(a.checkpoint):
        raise InputError(f"--resume {a.resume!r} continues that checkpoint; --checkpoint {a.checkpoint!r} is another")
    if folder is None:
        return None
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise InputError(f"--checkpoint {folder!r} exists and is not a folder")
    parent = os.path.dirname(os.path.abspath(folder))
    if not os.path.isdir(parent):
        raise InputError(f"--checkpoint {folder!r}: folder {parent!r} does not exist")
    if a.resume is not None and not os.path.isdir(folder):
        raise InputError(f"--resume {folder!r} is not a folder")
    if a.out is not None and a.out != "-" and same_file(a.out, folder):
        option = "--resume" if a.resume is not None else "--checkpoint"
        raise InputError(f"--out {a.out!r} is the {option} folder of this run; give the CSV another name")
    return folder


def check_resumed_blocks(a: argparse.Namespace, problem: Any, G: np.ndarray, ck: Any) -> dict[int, Any]:
    """The blocks a resumed checkpoint holds, each checked against its place in ``G``
    (`resumed_blocks`) before the grid's first progress line, so a refused block is the only
    line on stderr."""
    from exoopt.optimize.core.codec import CheckpointError
    from exoopt.optimize.search.sampling import resumed_blocks

    try:
        return resumed_blocks(problem, G, chunk=GRID_BLOCK, checkpoint=ck, keep=a.out is not None)
    except CheckpointError as exc:
        raise InputError(str(exc)) from None


def search_grid(
    a: argparse.Namespace,
    problem: Any,
    G: np.ndarray,
    top: int,
    executor: Any,
    ck: Any,
    folder: str | None,
    postfix: bool,
    resumed: dict[int, Any] | None = None,
) -> Any:
    """Every design of ``G`` through the grid stage's engine, with a progress bar and a clean stop;
    the stage result, or the exit status of a stop on a signal (after the checkpoint is written).
    ``resumed``: the checkpoint's blocks, checked (`resumed_blocks`)."""
    from exoopt.optimize.core.signals import Interrupted, stop_on_signals
    from exoopt.optimize.search.sampling import run_sample

    try:
        with executor, stop_on_signals(), progress_bar(a, "grid", len(G), "design") as bar:
            ticker = ProgressLines(a, len(G))

            def progress(stage: str, block: int, best: float, rate: float) -> None:
                bar.update(min(block * GRID_BLOCK, len(G)) - bar.n)
                if postfix:
                    bar.set_postfix_str(f"best {best:.4g}")
                ticker(bar.n, best)

            return run_sample(
                problem,
                G,
                "grid",
                n_elite=top,
                chunk=GRID_BLOCK,
                progress=progress,
                executor=executor,
                checkpoint=ck,
                keep=a.out is not None,
                resumed=resumed,
            )
    except Interrupted as stop:
        note(f"stopped by {signal.Signals(stop.signum).name}; checkpoint in {folder}; continue with --resume {folder}")
        return stop.exit_status


def run(a: argparse.Namespace) -> int:
    """Evaluate every design of the grid over the built-in set and report the best; returns the exit status.

    The Table 2 grid is a problem too (maximise the ROM over Table 2's bounds, the model of the
    options), searched by the grid stage's engine
    (`run_sample`) as a problem file's grid is.
    """
    from exoopt.cli.exo_options import model_options_from_args
    from exoopt.exo.design import BOUNDS_DEG, design_grid, design_grid_size
    from exoopt.optimize import ExoProblem
    from exoopt.optimize.core.keywords import spec_from_keywords
    from exoopt.parallel import SerialExecutor

    if a.problem is not None:
        if a.problem_file is not None and a.problem_file != a.problem:
            raise InputError(f"give one problem file, not {a.problem_file!r} and --problem {a.problem!r}")
        a.problem_file = a.problem
    if a.problem_file is not None:
        return run_problem(a)
    mode = mode_from_args(a)
    eps = eps_from_args(a)
    clearance = clearance_from_args(a)
    step = parse_floats(a.step or "10", 1, "--step")[0]
    if not 1.0 <= step <= 180.0:
        raise InputError(f"--step {step:g} must be between 1 and 180 degrees")
    check_grid_size(design_grid_size(step), step, "degrees")
    top = parse_int(a.top, "--top", 1)
    collision = collision_from_args(a)
    task = task_from_args(a)
    check_output_path(a.out, "--out")
    checkpoint_folder(a)
    executor = executor_from_args(a)
    opts = model_options_from_args(a)
    model = opts.build(None, progress=note, tick=IterationBar(a, "repulsion"))  # the built-in constraints
    assert model is not None  # built-in samples, never a file's
    samples = model.samples
    spec = spec_from_keywords(
        "exo", {"mode": mode, "eps": eps, "clearance": clearance, "objective": {"maximize": "rom"}}, BOUNDS_DEG
    )
    problem = ExoProblem.build(spec, model=model)
    G = design_grid(step)  # counted and checked above: at most MAX_GRID_DESIGNS
    t0 = time.time()
    if not executor.explicit:  # the default backend: the threaded kernel in this process beats worker processes
        executor = SerialExecutor()
    # the run's identity: a checkpoint of another grid, model or sample set is refused
    settings = {
        "command": "grid",
        "step": step,
        "top": top,
        "csv": a.out is not None,
        "model": {k: getattr(a, k, None) for k in MODEL_OPTIONS},
        "n_human": samples.n_human,
    }
    from exoopt.fileio import MAX_TABLE_BYTES, input_digest

    files = {k: getattr(a, k) for k in ("samples", "task_file") if getattr(a, k, None)}
    inputs = {f"{k} file {v!r}": input_digest(v, f"{k} file", MAX_TABLE_BYTES) for k, v in files.items()}
    ck, folder = open_checkpoint(a, settings, None, inputs)
    resumed = check_resumed_blocks(a, problem, G, ck)
    n_blocks = -(-len(G) // GRID_BLOCK)
    todo = n_blocks - len(resumed)
    note(f"grid: {len(G):,} designs in {n_blocks} blocks ({todo} to do) on {executor.describe()}")
    res = search_grid(a, problem, G, top, executor, ck, folder, postfix=False, resumed=resumed)
    if isinstance(res, int):
        return res
    note(f"grid: {len(G):,} designs in {time.time() - t0:.1f} s")
    if a.out is not None:
        rom = res.extra["evaluation"].objective
        write_csv(
            a.out,
            [*PARAMETER_NAMES, "rom_percent"],
            [[*(f"{v:g}" for v in d), f"{r:.4f}"] for d, r in zip(G, rom, strict=True)],
        )
    elite_rom = problem.evaluate(res.elite).objective
    best = [
        {"design": dict(zip(PARAMETER_NAMES, map(float, d), strict=True)), "rom_percent": float(r)}
        for d, r in zip(res.elite, elite_rom, strict=True)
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
    lines = [
        f"{len(G):,} designs, mode {mode}, eps {eps:g}, task {task.name}; best:",
        "  " + ",".join(PARAMETER_NAMES) + " (deg)  rom_percent",
        *("  " + ",".join(f"{v:g}" for v in d) + f"  ROM {r:.2f} %" for d, r in zip(res.elite, elite_rom, strict=True)),
    ]
    computed = {"rom_percent": float(elite_rom[0])}
    print_result(a, out, lines, computed, (a.out,), "the grid's best design")
    return 0


def run_problem(a: argparse.Namespace) -> int:
    """``exoopt grid PROBLEM.toml``: every design of the problem's bounds on a grid, ranked."""
    from exoopt.grids import grid_size
    from exoopt.optimize import Problem, ProblemError
    from exoopt.optimize.core.schema import load_problem
    from exoopt.optimize.core.stage_result import rank_order
    from exoopt.optimize.search.sampling import check_grid, grid_points

    typed = [d for d in MODEL_OPTIONS if d in getattr(a, "_cmdline", set())]
    ignored_options(a, typed, "with a problem file (the file's model is searched; edit the file to change it)")
    top = parse_int(a.top, "--top", 1)
    check_output_path(a.out, "--out")
    checkpoint_folder(a)
    try:
        spec = load_problem(a.problem_file)
        if not spec.bounds:
            other = "rom" if spec.mechanism == "exo" else "cable"
            raise InputError(
                f"problem file {a.problem_file!r} has no [bounds]: exoopt grid searches a problem's bounds "
                f"(exoopt {other} --problem {a.problem_file} evaluates its design)"
            )
        problem = Problem.from_spec(spec)
    except (ProblemError, ValueError) as exc:
        raise InputError(str(exc).splitlines()[0]) from None
    if not getattr(a, "_published", None):
        a._published = dict(problem.spec.published)
    step = (
        parse_floats(a.step, 1, "--step")[0]
        if a.step is not None
        else float(problem.spec.optimizer.get("step", 10.0 if problem.mechanism == "exo" else 25.0))
    )
    if not step > 0:
        raise InputError(f"--step {step:g} must be positive")
    check_grid_size(
        grid_size(problem.lower, problem.upper, step), step, "mm" if problem.mechanism == "cable" else "degrees"
    )
    try:
        check_grid(problem, step, "--step" if a.step is not None else "optimizer.step")
        G = grid_points(problem, step)
    except ProblemError as exc:
        raise InputError(str(exc)) from None
    settings = {"command": "grid", "step": step, "top": top, "csv": a.out is not None}
    try:
        inputs = problem.input_digests()
    except ProblemError as exc:
        raise InputError(str(exc)) from None
    ck, folder = open_checkpoint(a, settings, a.problem_file, inputs)
    resumed = check_resumed_blocks(a, problem, G, ck)
    executor = executor_from_args(a)
    n_blocks = -(-len(G) // GRID_BLOCK)
    note(f"grid: {len(G):,} designs over {', '.join(problem.free)}, {n_blocks} blocks on {executor.describe()}")

    res = search_grid(a, problem, G, top, executor, ck, folder, postfix=True, resumed=resumed)
    if isinstance(res, int):
        return res
    try:
        problem.check_objective_found(float(res.evaluation.objective[0]))
    except ProblemError as exc:
        raise InputError(str(exc)) from None
    note(f"grid: best {float(res.evaluation.objective[0]):.4g} after {res.n_evaluations:,} designs")
    ev = problem.evaluate(res.elite)
    order = rank_order(ev)
    best: list[dict[str, Any]] = []
    for i in order:
        row: dict[str, Any] = {"design": problem.design_dict(res.elite[i]), "objective": float(ev.objective[i])}
        row.update({k: float(v[i]) for k, v in ev.metrics.items()})
        row["meets_requirements"] = bool(ev.violation[i] <= 0)
        best.append(row)
    if a.out is not None:
        full = res.extra["evaluation"]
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
    first = best[0] if best else {}
    lines = [
        f"{len(G):,} designs evaluated ({', '.join(problem.free)} in {step:g} steps); best:",
        "  " + ",".join(problem.free) + f"  {out['objective']}",
        *(
            "  " + ",".join(f"{b['design'][n]:g}" for n in problem.free) + f"  {out['objective']}: {b['objective']:.6g}"
            for b in best
        ),
    ]
    computed = {k: v for k, v in first.items() if isinstance(v, float)}
    print_result(a, out, lines, computed, (a.out,), "the grid's best design")
    return 0

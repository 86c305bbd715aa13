"""``exoopt optimize PROBLEM.toml``: find the best design of a problem file.

Writes ``result.json``, ``history.csv``, ``convergence.png`` and the best design's ROM map
(exoskeleton) or workspace plot (cable) into ``--out``; ``pareto.csv``/``pareto.png`` for a
Pareto objective. Exit status 0 when a design meets every requirement, 1 when none was
found (the least-violating design is reported, with what it violates), 2 on bad input.
A fresh run first removes an earlier run's files (`exoopt.results.RESULT_FILES` and
the checkpoint) from the folder, once every input has passed its checks.

The run's state is saved atomically to ``checkpoint.json`` (data only: a JSON manifest and
``.npz`` arrays) in the folder after every generation, block and start; SIGINT or SIGTERM
stops the run there (exit status 130 or 143) and ``--resume DIR`` continues it to the result
an uninterrupted run gives.
``--scheduler``/``--workers`` choose where the work runs (`exoopt.parallel`).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from typing import Any

from exoopt.cli.parser import add_parallel_options, check_takes_files, executor_from_args, parse_int, same_file
from exoopt.cli.report import StageProgress, note, print_result, warn
from exoopt.csvfiles import InputError
from exoopt.fileio import dumps_json

NAME = "optimize"


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``exoopt optimize`` to ``subparsers`` and return its parser."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        NAME, help="find the best design of a problem file (DE, GA, multistart, complex method, IPOPT refinement)"
    )
    p.add_argument(
        "problem_file", metavar="PROBLEM.toml", help="the problem file (see problems/ and docs/optimisation.md)"
    )
    p.add_argument("--seed", help="seed of the search (overrides [optimizer] seed; default: the file's, else 0)")
    p.add_argument(
        "--out",
        help="folder for result.json, history.csv, the pictures and checkpoint.json (default: exoopt-result)",
    )
    p.add_argument(
        "--resume",
        metavar="DIR",
        help="continue the run whose checkpoint.json is in DIR (same problem file and options); results go to DIR",
    )
    p.add_argument("--json", action="store_true", help="print result.json on stdout and nothing else")
    p.add_argument("--method", help="de, ga, multistart, complex, grid or nsga2 (default: the file's [optimizer])")
    p.add_argument("--population", help="DE/GA/NSGA-II population (default: the file's [optimizer] population)")
    p.add_argument("--generations", help="DE/GA/NSGA-II generations (default: the file's [optimizer] generations)")
    p.add_argument("--starts", help="multistart starts / complex restarts (default: the file's [optimizer] starts)")
    p.add_argument(
        "--refine",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="IPOPT refinement on or off (default: the file's [optimizer] refine)",
    )
    p.add_argument(
        "--front-polish",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="a Pareto front's polish on or off (NSGA-II alone; default: the file's [optimizer] front_polish)",
    )
    p.add_argument("--no-plots", action="store_true", help="write result.json and history.csv only")
    add_parallel_options(p)
    return p


def _check_out(path: str) -> None:
    if path == "":
        raise InputError("--out '' is empty: give a folder name")
    if os.path.exists(path) and not os.path.isdir(path):
        raise InputError(f"--out {path!r} exists and is not a folder")
    parent = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent):
        raise InputError(f"--out {path!r}: folder {parent!r} does not exist")
    target = path if os.path.isdir(path) else parent
    if not os.access(target, os.W_OK):
        raise InputError(f"--out {path!r}: {target!r} is not writable")
    check_takes_files(target, "--out", path)


def run(a: argparse.Namespace) -> int:
    """Optimise the problem file; returns 0 (requirements met), 1 (none met) or 2 (bad input)."""
    from exoopt.optimize import Problem, ProblemError, optimize
    from exoopt.optimize.core.checkpoint import Checkpoint
    from exoopt.optimize.core.settings import OPTIMIZER_LIMITS as LIM
    from exoopt.optimize.core.settings import file_settings_unused, settings_for
    from exoopt.optimize.core.signals import Interrupted, stop_on_signals
    from exoopt.results import write_result_dir

    def count(text: str | None, key: str) -> int | None:
        return None if text is None else parse_int(text, f"--{key}", *LIM[key])

    over: dict[str, Any] = {
        "seed": count(a.seed, "seed"),
        "population": count(a.population, "population"),
        "generations": count(a.generations, "generations"),
        "starts": count(a.starts, "starts"),
        "method": a.method,
        "refine": a.refine,
        "front_polish": a.front_polish,
    }
    if a.resume is not None and a.out is not None and os.path.abspath(a.out) != os.path.abspath(a.resume):
        raise InputError(f"--resume {a.resume!r} writes its results there; --out {a.out!r} names another folder")
    if a.resume == "":
        raise InputError("--resume '' is empty: give the folder of the run to continue")
    out = a.resume if a.resume is not None else (a.out if a.out is not None else "exoopt-result")
    if a.resume is not None and not os.path.isdir(a.resume):
        raise InputError(f"--resume {a.resume!r} is not a folder")
    _check_out(out)
    from exoopt.optimize.core.checkpoint import FILE
    from exoopt.results import RESULT_FILES

    for name in (*RESULT_FILES, FILE):
        if os.path.isfile(a.problem_file) and same_file(a.problem_file, os.path.join(out, name)):
            raise InputError(
                f"problem file {a.problem_file!r} is {name} of --out {out!r}, which this run writes; move it elsewhere"
            )
    try:
        problem = Problem.from_toml(a.problem_file)
        settings = settings_for(problem, over, unused="refuse")
        if settings.method == "grid":  # refused before any file is touched
            from exoopt.optimize.search.sampling import check_grid

            check_grid(problem, float(settings.step))
        unused = file_settings_unused(problem, settings, over)
        if unused:
            warn(
                f"problem file {a.problem_file!r}: [optimizer] {', '.join(unused)} not used by this run "
                f"(method {settings.method}, refine {'on' if settings.refine else 'off'}: the options given change "
                "the file's run)"
            )
        ck = Checkpoint.open(
            out, a.problem_file, dict(settings), resume=a.resume is not None, inputs=problem.input_digests()
        )
        ck.check_problem(problem)  # before the executor starts or any stage's setup
    except (ProblemError, ValueError) as exc:
        raise InputError(str(exc).splitlines()[0]) from None
    executor = executor_from_args(a)
    if a.resume is None:  # a fresh run: no result of another run stays beside this one's files
        from exoopt.results import remove_earlier_results

        removed = remove_earlier_results(out)
        if os.path.isfile(os.path.join(out, FILE)):
            os.remove(os.path.join(out, FILE))
            removed.append(FILE)
        if removed:
            note(f"--out {out!r}: removed the files of an earlier run ({', '.join(removed)})")
    progress = StageProgress(not a.json and sys.stderr.isatty())
    try:
        with executor, stop_on_signals():
            result = optimize(problem, **over, progress=progress, executor=executor, checkpoint=ck)
    except Interrupted as stop:
        progress.close()
        name = signal.Signals(stop.signum).name
        note(f"stopped by {name}; checkpoint in {ck.path}; continue with --resume {out}")
        return stop.exit_status
    except (ProblemError, ValueError) as exc:
        raise InputError(str(exc).splitlines()[0]) from None
    finally:
        progress.close()
    write_result_dir(result, out, plots=not a.no_plots)
    d = result.to_dict()
    print_result(a, d, [summary(d, out)], {})  # result.json carries the file's published figures itself
    return result.exit_status


def summary(d: dict[str, Any], out: str) -> str:
    """The text report of a result (one paragraph)."""
    design = ", ".join(f"{k} {v:g}" for k, v in d["design"].items())
    lines = [f"{d['status']}: {d['objective_name']} = {d['objective']:.6g}; design {design}"]
    ref = d["reference"]
    if "training" in d.get("population", {}):  # an exoskeleton population (a cable one has loads)
        pop = d["population"]
        val = pop.get("validation", pop["training"])
        where = "validation set" if "validation" in pop else "training set"
        ref_pop = ref.get("population", {}).get("validation" if "validation" in pop else "training", {})
        lines.append(
            f"over {pop['n_wearers']} wearers ({pop['source']}), {where}: mean {val['rom_mean']:.2f} %, "
            f"10 % quantile {val['rom_quantiles']['0.1']:.2f} %, min {val['rom_min']:.2f} %"
            + (
                f"; reference design mean {ref_pop['rom_mean']:.2f} %, 10 % quantile "
                f"{ref_pop['rom_quantiles']['0.1']:.2f} %, min {ref_pop['rom_min']:.2f} %"
                if ref_pop
                else ""
            )
        )
    elif "rom_percent" in d:
        v, se, sel = d.get("validation_rom_percent"), d.get("validation_rom_se"), d.get("selection_rom_percent")
        lines.append(
            f"ROM {d['rom_percent']:.2f} %"
            + (f", selection set {sel:.2f} %" if sel is not None else "")
            + (f" (independent validation set: {v:.2f} %" if v is not None else "")
            + (f" ± {se:.2f}" if v is not None and se is not None else "")
            + (")" if v is not None else "")
            + f"; reference design {ref['rom_percent']:.2f} %"
        )
    elif "poses_verified" in d:
        pk = d.get("peak_tension")
        slack = d.get("smallest_tension_slack")
        lines.append(
            f"{d['poses_held']} of {d['poses_verified']} poses verified to hold the load (exact LP"
            + (", SDP" if "lambda_min_smallest" in d else "")
            + f"); peak tension {pk:.4g} N"
            + (f", smallest slack to tmax {slack:.4g} N" if slack is not None else "")
            + "; reference design: "
            + (
                f"peak {ref['peak_tension_all_poses']:.4g} N over every pose"
                if ref.get("peak_tension_all_poses") is not None
                else "some pose cannot be held by any tensions"
            )
            + f", {ref['held_percent']:.1f} % of the poses held"
            if pk is not None
            else f"no pose holds the load; reference design holds {ref['held_percent']:.1f} % of the poses"
        )
        if d.get("population"):
            pop = d["population"]
            lo, hi = pop["load_range_kgm"]
            ends = " and ".join(
                f"wearer {e['index']} ({e['load_kgm']:.3g} kg m"
                + (f", peak {e['peak_tension_all_poses']:.4g} N" if e.get("peak_tension_all_poses") is not None else "")
                + ")"
                for e in pop["extremes"]
            )
            lines.append(
                f"population: {pop['n_kept']} of {pop['n_wearers']} wearers ({pop['source']}; "
                f"{pop['arm_segments']} arm), arm loads {lo:.3g} to {hi:.3g} kg m held through the extremes {ends}"
            )
    else:
        extra = "".join(f", {k} {d[k]:.3f}" for k in ("wfi", "sfi") if d.get(k) is not None)
        lines.append(
            f"WMI {d['wmi']:.3f}, GSCI {d['gsci']:.3f}{extra}; reference WMI {ref['wmi']:.3f}, GSCI {ref['gsci']:.3f}"
        )
        if d.get("n_unresolved_poses"):
            print(
                f"warning: the best design's WFI counts {d['n_unresolved_poses']:.0f} poses as not wrench-feasible "
                "that no tension solve settled (clarabel stopped without an answer after its retries)",
                file=sys.stderr,
            )
    if d.get("published"):
        pub = ", ".join(f"{k} {v:g}" for k, v in d["published"].items())
        lines.append(f"published for the reference design: {pub} (why they differ: docs/reproduction.md)")
    if d.get("violations"):
        lines.append(f"violates: {dumps_json(d['violations'])}")
    lines.append(f"{d['n_evaluations']:,} evaluations in {d['seconds']:.1f} s; files in {out}/")
    return "\n".join(lines)

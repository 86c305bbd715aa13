"""``exoopt certify``: certified bounds on a 3R design's ROM by interval analysis (Carmichael & Liu's model).

SO(3) is paved by bisection and every cell classed for every rotation in it (``reached``,
``unreached``, ``not_human``, ``undecided``) from interval enclosures of the same margins
``exoopt rom`` counts at samples (docs/certify.md).
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from exoopt.cli.exo_options import (
    DEFAULT_DESIGN,
    add_collision_options,
    add_human_options,
    add_model_options,
    add_sample_options,
    add_task_options,
    collision_from_args,
    design_from_text,
    limits_from_args,
    model_options_from_args,
    quaternions_from_args,
    task_from_args,
)
from exoopt.cli.parser import (
    add_json_option,
    add_problem_option,
    check_html_path,
    check_output_path,
    check_png_path,
    parse_floats,
    parse_int,
)
from exoopt.cli.report import print_result, progress_bar
from exoopt.csvfiles import InputError, write_csv

NAME = "certify"
PROBLEM_KEYS = ("constraints",)
INPUT_FILES = ("problem", "samples", "task_file")
OUTPUT_FILES = ("cells", "counterexamples", "plot", "html")
MECHANISM = "exo"

#: Defaults of the paving: the target width of the bounds (points) and the time budget (s).
DEFAULT_WIDTH = 1.0
DEFAULT_TIME = 60.0
#: Counterexamples written at most (one per unreached or undecided cell, largest cells first).
DEFAULT_COUNTEREXAMPLES = 20


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``exoopt certify`` to ``subparsers`` and return its parser."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        NAME, help="certified bounds on a 3R design's ROM by interval analysis (every rotation, not samples)"
    )
    p.add_argument("--design", default=DEFAULT_DESIGN, help="a0x,a0y,a1,a2,a3 in degrees (Table 2 order)")
    add_model_options(p)
    add_task_options(p)
    add_sample_options(p)
    add_collision_options(p)
    add_human_options(p)
    p.add_argument(
        "--width", help=f"stop when the bounds are this close, in percentage points (default {DEFAULT_WIDTH:g})"
    )
    p.add_argument("--time", help=f"stop after this many seconds of paving (default {DEFAULT_TIME:g})")
    p.add_argument(
        "--tolerance",
        help="degrees on every design angle: the bounds hold for every design within +-T (default 0)",
    )
    p.add_argument(
        "--chart",
        choices=("humerus-angles", "rotation-vector"),
        help="coordinates SO(3) is paved in: the humerus angles of appendix solution 1 (default) or the "
        "rotation vector of R_H",
    )
    p.add_argument(
        "--form",
        choices=("natural", "mean-value"),
        help="interval form: the natural extension (default), or the mean-value form on the cells it leaves open",
    )
    p.add_argument(
        "--cells",
        help="write one CSV row per cell: the chart's three coordinates' lo,hi (radians) and status (default: none)",
    )
    p.add_argument(
        "--counterexamples",
        help="write a CSV of failing rotations, one per unreached or undecided cell (largest first, at most "
        "--n-counterexamples): humerus angles (deg) and the constraint that fails (default: none)",
    )
    p.add_argument("--n-counterexamples", help=f"how many at most (default {DEFAULT_COUNTEREXAMPLES})")
    p.add_argument("--plot", help="draw the cells on the disc of elbow directions to this PNG (default: none)")
    p.add_argument(
        "--html",
        help="write the cells on the sphere of elbow directions as an interactive 3-D page (HTML, plotly inline, "
        "opens offline), coloured by class, each cell's bounds on hover (default: none)",
    )
    add_json_option(p)
    add_problem_option(p)
    return p


def _number(text: str | None, option: str, default: float, lo: float, hi: float) -> float:
    if text is None:
        return default
    v = parse_floats(text, 1, option)[0]
    if not (lo <= v <= hi):
        raise InputError(f"{option} {text!r} must be between {lo:g} and {hi:g}")
    return v


def run(a: argparse.Namespace) -> int:
    """Pave, print the bounds and write the files asked for; returns the exit status."""
    from exoopt.cli.rom import problem_constraints
    from exoopt.exo.certify import CHARTS, STATUS_NAMES, RomCertifier, certify_rom
    from exoopt.exo.samples import SampleSet
    from exoopt.human.rom import humerus_angles

    opts = model_options_from_args(a)
    design = design_from_text(a.design)
    collision_from_args(a)
    limits = limits_from_args(a)
    task = task_from_args(a)
    width = _number(a.width, "--width", DEFAULT_WIDTH, 0.0, 100.0)
    seconds = _number(a.time, "--time", DEFAULT_TIME, 0.0, 7 * 24 * 3600.0)
    tolerance = _number(a.tolerance, "--tolerance", 0.0, 0.0, 10.0)
    n_ce = parse_int(a.n_counterexamples, "--n-counterexamples", 1, 100_000) if a.n_counterexamples else None
    if n_ce is not None and a.counterexamples is None:
        raise InputError("--n-counterexamples takes --counterexamples FILE")
    n_ce = DEFAULT_COUNTEREXAMPLES if n_ce is None else n_ce
    for path, option in ((a.cells, "--cells"), (a.counterexamples, "--counterexamples")):
        check_output_path(path, option)
    check_png_path(a.plot, "--plot")
    check_html_path(a.html, "--html")
    if [a.cells, a.counterexamples, a.plot, a.html].count("-") > 1:
        raise InputError("only one of --cells, --counterexamples, --plot and --html can be standard output (-)")
    torso = opts.torso_model()
    samples = SampleSet.from_quaternions(quaternions_from_args(a), task, limits, torso)
    try:
        constraints = problem_constraints(a, opts.no_collision)
        model = opts.rom_model(samples, constraints)
        if constraints is not None:
            model.margins(design.as_array())
        cert = RomCertifier(
            model, limits, torso, task, form=a.form or "natural", chart=CHARTS[a.chart or "humerus-angles"]
        )
    except NotImplementedError as exc:  # a user constraint with an operation that has no interval form
        raise InputError(f"--problem {a.problem!r}: {str(exc).splitlines()[0]}") from None
    except ValueError as exc:
        raise InputError(str(exc).splitlines()[0]) from None
    estimate = model.evaluate(design)

    with progress_bar(a, "certify", None, "round") as bar:

        def progress(rounds: int, n_cells: int, b: Any) -> None:
            bar.set_postfix_str(f"{n_cells:,} cells, ROM in [{100 * b.lower:.2f}, {100 * b.upper:.2f}] %")
            bar.update(1)

        try:
            res = certify_rom(
                cert,
                design.as_array(),
                width_points=width,
                time_limit=seconds,
                tolerance_deg=tolerance,
                progress=progress,
            )
        except ValueError as exc:
            raise InputError(str(exc).splitlines()[0]) from None
    pv = res.paving
    vols = res.class_volumes()
    out = {
        "design": design.as_dict_deg(),
        "mode": model.mode,
        "eps": model.eps,
        "clearance_deg": model.clearance_deg,
        "task": samples.task_name,
        "tolerance_deg": tolerance,
        "chart": cert.chart.name,
        "form": cert.form,
        "rom_lower": res.rom_lower,
        "rom_upper": res.rom_upper,
        "rom_samples": estimate.rom_percent,
        "n_samples": samples.n_samples,
        "n_human_samples": estimate.n_human,
        "volumes": vols,
        "n_cells": pv.n_cells,
        "n_cells_by_class": {s: int(np.count_nonzero(pv.status == k)) for k, s in enumerate(STATUS_NAMES)},
        "rounds": pv.rounds,
        "stopped": pv.stopped,
        "seconds": pv.seconds,
    }
    names = cert.chart.coordinates
    if a.cells is not None:
        header = [f"{c}_{e}" for c in names for e in ("lo", "hi")] + ["status"]
        rows = (
            [*(f"{x:.17g}" for pair in zip(lo, hi, strict=True) for x in pair), STATUS_NAMES[s]]
            for lo, hi, s in zip(pv.lo, pv.hi, pv.status, strict=True)
        )
        write_csv(a.cells, header, list(rows))
    if a.counterexamples is not None:
        rng = np.random.default_rng(0)
        idx = np.flatnonzero(np.isin(pv.status, (1, 3)))
        idx = idx[np.argsort(-pv.volume[idx], kind="stable")]
        found: list[list[str]] = []
        for i in idx:
            if len(found) >= n_ce:
                break
            ce = cert.counterexample(design.as_array(), pv.lo[i], pv.hi[i], rng)
            if ce is not None:
                ang = np.degrees(humerus_angles(np.array(ce["R"])[None])[0][:, 0])
                found.append(
                    [*(f"{x:.6f}" for x in ang), ce["constraint"], f"{ce['margin']:.6g}", STATUS_NAMES[pv.status[i]]]
                )
        write_csv(a.counterexamples, ["phi_a", "phi_f", "phi_r", "constraint", "margin", "cell_status"], found)
        out["n_counterexamples"] = len(found)
    if a.plot is not None:
        from exoopt.plotting.certify import plot_certified_rom

        title = (
            f"certified ROM in [{res.rom_lower:.2f}, {res.rom_upper:.2f}] % (samples: {estimate.rom_percent:.2f} %)\n"
            f"design {','.join(f'{v:g}' for v in design.degrees())} deg, mode {model.mode}, eps {model.eps:g}"
            + (f", tolerance +-{tolerance:g} deg" if tolerance else "")
        )
        plot_certified_rom(res, cert.chart, title, a.plot)
    if a.html is not None:
        from exoopt.cli.rom import options_text
        from exoopt.plotting.certify_html import certify_page
        from exoopt.plotting.html import write_page

        page, _ = certify_page(res, cert.chart, out, design, model.collision, options_text(opts))
        write_page(page, a.html)
    tol = f" for every design within +-{tolerance:g} deg" if tolerance else ""
    line = (
        f"certified ROM in [{res.rom_lower:.2f}, {res.rom_upper:.2f}] %{tol} (samples: {estimate.rom_percent:.2f} % "
        f"of {estimate.n_human} human-feasible); {pv.n_cells:,} cells in {pv.seconds:.1f} s, stopped: {pv.stopped}; "
        f"reached {100 * vols['reached']:.3f} %, unreached {100 * vols['unreached']:.3f} %, "
        f"undecided {100 * vols['undecided']:.3f} % of SO(3); design "
        f"{','.join(f'{v:g}' for v in design.degrees())} deg, mode {model.mode}, eps {model.eps:g}, "
        f"task {samples.task_name}"
    )
    print_result(a, out, [line], {"rom_percent": estimate.rom_percent}, (a.cells, a.counterexamples, a.plot, a.html))
    return 0

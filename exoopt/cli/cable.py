"""``exoopt cable``: force closure, stiffness, WMI and GSCI of a cable-driven shoulder mechanism (Mustafa et al.).

Lengths in mm, angles in degrees, moments in N m, tensions in N at the surface.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

import numpy as np

from exoopt.cli.cable_options import (
    add_arm_options,
    add_interference_options,
    add_layout_options,
    add_poses_options,
    add_tension_options,
    arm_from_args,
    interference_from_args,
    layout_from_args,
    poses_from_file,
    tension_bounds_from_args,
)
from exoopt.cli.parser import (
    add_json_option,
    add_problem_option,
    check_html_path,
    check_output_path,
    check_png_path,
    ignored_options,
    parse_floats,
    parse_int,
)
from exoopt.cli.report import print_result, progress_bar
from exoopt.csvfiles import InputError, read_table, refuse_repeats, write_csv

NAME = "cable"
#: Options naming files read, and files written: an output that is an input is refused.
INPUT_FILES = ("problem", "layout", "poses", "profile")
OUTPUT_FILES = ("per_pose", "plot", "html", "cells")
#: The mechanism a ``--problem`` file must describe.
MECHANISM = "cable"


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``exoopt cable`` to ``subparsers`` and return its parser."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        NAME, help="force closure, stiffness, WMI and GSCI of a cable-driven shoulder mechanism (Mustafa et al.)"
    )
    add_layout_options(p)
    add_poses_options(p)
    add_interference_options(p, "WMI, GSCI, WFI and SFI count only interference-free poses")
    add_json_option(p)
    add_problem_option(p)
    p.add_argument("--n", default="25", help="partition resolution (4 n^3 elements)")
    p.add_argument("--theta-max", default="140", help="workspace limit on tilt theta (deg)")
    p.add_argument(
        "--profile", help="CSV phi,theta_max (deg): irregular workspace boundary (default: none, --theta-max)"
    )
    p.add_argument(
        "--plot",
        help="draw the cylindrical workspace plot (with --poses: the given poses) to this PNG (default: no plot)",
    )
    p.add_argument(
        "--html",
        help="write an interactive 3-D page (HTML, plotly inline, opens offline): the layout at a pose beside the "
        "poses (the workspace, or the --poses with a slider) by force closure, SCI on hover (default: none)",
    )
    add_arm_options(p, "also report the wrench-feasible workspace under the arm's weight (kg) (default: none, no load)")
    add_tension_options(p, "with --arm-mass or --tension-stiffness")
    p.add_argument(
        "--tension-stiffness",
        action="store_true",
        help="SCI with the tension-induced term that eq. (3) drops (tensions within --tmin/--tmax)",
    )
    p.add_argument(
        "--k-prime",
        default="10000",
        help="cables' axial stiffness k' (N), with --tension-stiffness or --min-stiffness",
    )
    p.add_argument(
        "--min-stiffness",
        help="with --arm-mass: also report sfi, the share of the workspace where tensions within "
        "--tmin/--tmax hold the arm with lambda_min of sym K(T) >= this (N m/rad)",
    )
    p.add_argument(
        "--certify",
        action="store_true",
        help="also bound the WMI for every pose, not the partition's points: pave the workspace box and prove "
        "force closure (or its absence) on each cell by interval analysis (docs/certify.md)",
    )
    p.add_argument("--width", help="with --certify: stop when the WMI bounds are this close (default 0.02)")
    p.add_argument("--time", help="with --certify: stop after this many seconds of paving (default 60)")
    p.add_argument(
        "--cells",
        help="with --certify: write one CSV row per cell, phi_lo,phi_hi,theta_lo,theta_hi,sigma_lo,sigma_hi "
        "(deg) and status (inside, outside, undecided) (default: none)",
    )
    return p


#: Options that --certify does not take (it bounds the force-closed share of the workspace box).
NOT_CERTIFIED = (
    "poses", "profile", "arm_mass", "arm_com", "tmin", "tmax", "tension_stiffness", "min_stiffness", "k_prime",
    "per_pose", "plot", "html",
)  # fmt: skip


def run_certify(a: argparse.Namespace, layout: Any, n: int, tmax: float) -> int:
    """``exoopt cable --certify``: certified bounds on the WMI of force closure over the workspace box."""
    from exoopt.cable.certify import STATUS_NAMES, certify_workspace
    from exoopt.cable.workspace import WorkspaceLimits, evaluate_workspace
    from exoopt.cli.parser import given

    for dest in NOT_CERTIFIED:
        if given(a, dest):
            flag = "--" + dest.replace("_", "-")
            raise InputError(
                f"{flag} is not taken with --certify (it bounds the force-closed share of the box theta <= "
                "--theta-max, sigma in [-90, 90]; loads, profiles and given poses are not certified yet)"
            )
    if interference_from_args(a) is not None:
        raise InputError("the interference options are not taken with --certify (force closure only)")
    width = parse_floats(a.width, 1, "--width")[0] if a.width is not None else 0.02
    if not 0.0 <= width <= 1.0:
        raise InputError(f"--width {a.width!r} must be a share between 0 and 1")
    seconds = parse_floats(a.time, 1, "--time")[0] if a.time is not None else 60.0
    if not 0.0 <= seconds <= 7 * 24 * 3600.0:
        raise InputError(f"--time {a.time!r} must be between 0 and {7 * 24 * 3600} seconds")
    check_output_path(a.cells, "--cells")
    estimate = evaluate_workspace(layout, n, WorkspaceLimits(theta_max_deg=tmax))
    with progress_bar(a, "certify", None, "round") as bar:

        def progress(rounds: int, n_cells: int, b: Any) -> None:
            bar.set_postfix_str(f"{n_cells:,} cells, WMI in [{b.lower:.4f}, {b.upper:.4f}]")
            bar.update(1)

        res = certify_workspace(layout, theta_max_deg=tmax, width=width, time_limit=seconds, progress=progress)
    pv = res.paving
    if a.cells is not None:
        rows = [
            [*(f"{x:.12g}" for pair in zip(np.degrees(lo), np.degrees(hi), strict=True) for x in pair), STATUS_NAMES[s]]
            for lo, hi, s in zip(pv.lo, pv.hi, pv.status, strict=True)
        ]
        header = ["phi_lo", "phi_hi", "theta_lo", "theta_hi", "sigma_lo", "sigma_hi", "status"]
        write_csv(a.cells, header, rows)
    vols = res.class_volumes()
    out: dict[str, Any] = {
        "wmi_lower": res.wmi_lower,
        "wmi_upper": res.wmi_upper,
        "wmi": estimate.wmi,
        "n": n,
        "theta_max_deg": tmax,
        "volumes": vols,
        "n_cells": pv.n_cells,
        "n_cells_by_class": {STATUS_NAMES[k]: int(np.count_nonzero(pv.status == k)) for k in (0, 1, 3)},
        "rounds": pv.rounds,
        "stopped": pv.stopped,
        "seconds": pv.seconds,
        "layout": layout.name,
        "cables": layout.to_json(),
    }
    line = (
        f"certified WMI in [{res.wmi_lower:.4f}, {res.wmi_upper:.4f}] (partition n = {n}: {estimate.wmi:.4f}); "
        f"{pv.n_cells:,} cells in {pv.seconds:.1f} s, stopped: {pv.stopped}; inside {100 * vols['inside']:.2f} %, "
        f"outside {100 * vols['outside']:.2f} %, undecided {100 * vols['undecided']:.2f} % of the workspace "
        f"({layout.name}, {layout.m} cables)"
    )
    print_result(a, out, [line], {"wmi": estimate.wmi}, (a.cells,))
    return 0


def run(a: argparse.Namespace) -> int:
    """Evaluate the layout over the shoulder workspace and print its indices; returns the exit status."""
    from exoopt.cable.kernels.closure import fc_sci_batch
    from exoopt.cable.workspace import WorkspaceLimits, evaluate_workspace

    layout = layout_from_args(a)
    n = parse_int(a.n, "--n", 1)
    if n > 80:
        raise InputError(f"--n {n} is too fine (4 n^3 = {4 * n**3} poses); use at most 80")
    tmax = parse_floats(a.theta_max, 1, "--theta-max")[0]
    if not 0.0 < tmax <= 180.0:
        raise InputError(f"--theta-max {tmax:g} must be in (0, 180] degrees")
    if tmax <= math.pi:
        raise InputError(f"--theta-max {tmax:g} deg: it looks like radians; give degrees ({math.degrees(tmax):.4g})")
    if a.certify:
        return run_certify(a, layout, n, tmax)
    ignored_options(a, ["width", "time", "cells"], "without --certify")
    if a.arm_mass is None:
        ignored_options(a, ["arm_com"], "without --arm-mass")
        if not a.tension_stiffness:
            ignored_options(a, ["tmin", "tmax"], "without --arm-mass or --tension-stiffness")
    if not a.tension_stiffness and a.min_stiffness is None:
        ignored_options(a, ["k_prime"], "without --tension-stiffness or --min-stiffness")
    interference = interference_from_args(a)
    profile = None
    if a.profile is not None:
        ignored_options(a, ["theta_max"], "with --profile (the profile gives the limit at every phi)")
        prof = read_table(a.profile, ("phi", "theta_max"), "profile")
        refuse_repeats(prof, 0, "phi", a.profile, "profile")
        bad = (prof[:, 1] <= 0) | (prof[:, 1] > 180)
        if np.any(bad):
            row = int(np.flatnonzero(bad)[0])
            raise InputError(
                f"profile file {a.profile!r} line {row + 2}: theta_max {prof[row, 1]:g} must be in (0, 180] degrees"
            )
        if np.all(np.abs(prof) <= math.pi):
            raise InputError(
                f"profile file {a.profile!r}: every angle lies within +-pi: it looks like radians; give degrees"
            )
        profile = (tuple(prof[:, 0]), tuple(prof[:, 1]))
    check_output_path(a.per_pose, "--per-pose")
    check_png_path(a.plot, "--plot")
    check_html_path(a.html, "--html")
    if [a.per_pose, a.plot, a.html].count("-") > 1:
        raise InputError("only one of --per-pose, --plot and --html can be standard output (-)")
    poses = poses_from_file(a.poses) if a.poses is not None else None
    limits = WorkspaceLimits(theta_max_deg=tmax, theta_max_profile=profile)
    load_kw: dict[str, Any] = {}
    if a.arm_mass is not None or a.tension_stiffness:
        lo, hi = tension_bounds_from_args(a)
        load_kw.update(t_min=lo, t_max=hi)
    if a.tension_stiffness or a.min_stiffness is not None:
        kp = parse_floats(a.k_prime, 1, "--k-prime")[0]
        if kp <= 0:
            raise InputError(f"--k-prime {kp:g} N must be positive")
        load_kw.update(k_prime=kp)
    if a.tension_stiffness:
        if load_kw["t_max"] <= 0:
            raise InputError(f"--tmax {load_kw['t_max']:g} N must be positive with --tension-stiffness")
        load_kw.update(tension_stiffness=True)
    if a.min_stiffness is not None:
        if a.arm_mass is None:
            raise InputError("--min-stiffness needs the arm's load: give --arm-mass (and --arm-com, --tmin, --tmax)")
        load_kw["min_stiffness"] = parse_floats(a.min_stiffness, 1, "--min-stiffness")[0]
    if a.arm_mass is not None:
        from exoopt.cable.workspace import arm_load

        load_kw["load"] = arm_load(*arm_from_args(a))
    res = evaluate_workspace(layout, n, limits, interference=interference, **load_kw)
    arm_m = cab_m = None
    if poses is not None:
        P, B = layout.cable_platform_points(), layout.cable_base_points()
        phi, theta, sigma = (np.ascontiguousarray(poses[:, i]) for i in range(3))
        fc, sci = fc_sci_batch(phi, theta, sigma, P, B)
        if interference is not None:
            from exoopt.cable.interference import margins_batch

            arm_m, cab_m = margins_batch(phi, theta, sigma, layout, interference)
        if a.tension_stiffness and np.any(fc):
            from exoopt.cable.pose import tilt_torsion_matrix
            from exoopt.cable.workspace import tension_sci

            i = np.flatnonzero(fc)
            Rp = tilt_torsion_matrix(phi[i], theta[i], sigma[i])
            full, ok, n_unres = tension_sci(
                Rp,
                layout,
                load_kw.get("load"),
                load_kw["t_min"],
                load_kw["t_max"],
                load_kw["k_prime"],
                with_unresolved=True,
            )
            res.n_unresolved += n_unres
            sci[i[ok]] = full[ok]
        table = np.degrees(poses)
    else:
        ws = res.in_workspace
        fc, sci = res.force_closure[ws], res.sci[ws]
        if res.arm_margin is not None and res.cable_margin is not None:
            arm_m, cab_m = res.arm_margin[ws], res.cable_margin[ws]
        part = res.partition
        table = np.degrees(np.stack([part.phi[ws], part.theta[ws], part.sigma[ws]], 1))
    free = None if arm_m is None or cab_m is None else (arm_m >= 0.0) & (cab_m >= 0.0)
    if a.per_pose is not None:
        rows: list[list[Any]] = [
            [f"{r[0]:.10g}", f"{r[1]:.10g}", f"{r[2]:.10g}", int(f), f"{s:.10g}"]
            for r, f, s in zip(table, fc, sci, strict=True)
        ]
        header = ["phi", "theta", "sigma", "force_closure", "sci"]
        if free is not None and arm_m is not None and cab_m is not None:
            header += ["interference_free", "arm_margin", "cable_margin"]
            for cells, fr, am, cm in zip(rows, free, arm_m, cab_m, strict=True):
                cells += [int(fr), f"{am:.10g}", f"{cm:.10g}" if np.isfinite(cm) else ""]
        write_csv(a.per_pose, header, rows)
    if a.plot is not None:
        if poses is not None:
            from exoopt.plotting import plot_cable_poses

            plot_cable_poses(
                table, fc, sci, a.plot, title=f"{layout.name} layout, {len(fc)} poses of {a.poses}", free=free
            )
        else:
            from exoopt.plotting import plot_cable_workspace

            plot_cable_workspace(res, a.plot, layout=layout, limits=limits)
    if a.html is not None:
        from exoopt.plotting import layout_dimensions
        from exoopt.plotting.cable_html import cable_page
        from exoopt.plotting.html import write_page

        where = (
            f"the {len(fc)} poses of {a.poses}" if poses is not None else f"the workspace (n = {n}, {len(fc)} poses)"
        )
        about = [
            layout_dimensions(layout),
            f"WMI {res.wmi:.4f}, GSCI {res.gsci:.4f} (n = {n}, θ ≤ "
            + (f"{tmax:g}°" if profile is None else f"the profile of {a.profile}")
            + ")"
            + ("; SCI with the tension-induced term" if a.tension_stiffness else "; SCI of eq. (3)")
            + (f"; interference: {interference.to_json()}" if interference is not None else ""),
            f"poses drawn: {where}",
        ]
        title = f"Cable layout {layout.name}: force closure and SCI"
        page, _ = cable_page(layout, table, fc, sci, title, about, slider=poses is not None, free=free)
        write_page(page, a.html)
    out: dict[str, Any] = {
        "wmi": res.wmi,
        "gsci": res.gsci,
        "n": n,
        "n_poses": len(fc),
        "n_force_closure": int(np.count_nonzero(fc)),
        "layout": layout.name,
        "cables": layout.to_json(),
    }
    if res.interference_free_share is not None and free is not None and interference is not None:
        out["interference_free"] = res.interference_free_share
        out["n_interference_free"] = int(np.count_nonzero(free))
        out["n_force_closure_interference_free"] = int(np.count_nonzero(fc & free))
        out["interference"] = interference.to_json()
    if res.wfi is not None:
        out["wfi"] = res.wfi
    if res.wfi is not None or res.n_sci_eq3_fallback:
        out["n_unresolved"] = res.n_unresolved
    if res.n_unresolved:
        print(
            f"warning: {res.n_unresolved} poses unresolved: clarabel settled no minimal tensions there after its "
            "retries; they count as not wrench-feasible (WFI) / eq. (3) SCI, but are not known to be infeasible",
            file=sys.stderr,
        )
    if res.sfi is not None:
        out["sfi"] = res.sfi
        out["min_stiffness"] = res.min_stiffness
        out["k_prime"] = load_kw["k_prime"]
    computed: dict[str, float] = {k: float(out[k]) for k in ("wmi", "gsci", "wfi", "sfi") if k in out}
    wfi = f", WFI {res.wfi:.3f} (wrench-feasible under the arm)" if res.wfi is not None else ""
    where = f"the {out['n_poses']} given" if poses is not None else f"{out['n_poses']} workspace"
    if res.sfi is not None:
        wfi += f", sfi {res.sfi:.3f} (lambda_min >= {res.min_stiffness:g} N m/rad)"
    line = (
        f"WMI {res.wmi:.3f}, GSCI {res.gsci:.3f}{wfi} ({layout.name}, {layout.m} cables, n = {n}); "
        f"force closure at {out['n_force_closure']} of {where} poses"
    )
    if free is not None and res.interference_free_share is not None:
        line += (
            f"; interference-free at {int(np.count_nonzero(free))} of them"
            + (f" ({100 * res.interference_free_share:.1f} % of the workspace by volume)" if poses is None else "")
            + ", and only those count"
        )
    print_result(a, out, [line], computed, (a.per_pose, a.plot, a.html))
    return 0

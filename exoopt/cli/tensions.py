"""``exoopt tensions``: minimal cable tensions per pose under a load (seed 001).

Lengths in mm, angles in degrees, moments in N m, tensions in N at the surface.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from exoopt.cli.options import (
    add_arm_options,
    add_json_option,
    add_layout_options,
    add_poses_options,
    add_problem_option,
    arm_from_args,
    check_output_path,
    ignored_options,
    layout_from_args,
    parse_floats,
    poses_from_file,
    published_text,
    tension_bounds_from_args,
)
from exoopt.csvfiles import InputError, write_csv
from exoopt.fileio import dumps_json

NAME = "tensions"
#: The mechanism a ``--problem`` file must describe.
MECHANISM = "cable"


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``exoopt tensions`` to ``subparsers`` and return its parser."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        NAME, help="minimal cable tensions per pose under a load (seed 001)"
    )
    add_layout_options(p)
    add_poses_options(p)
    add_json_option(p)
    add_problem_option(p)
    p.add_argument(
        "--moment",
        help="external moment MX,MY,MZ about the shoulder (N m, base frame) (default: none; give it or --arm-mass)",
    )
    add_arm_options(
        p, "load: the arm's weight, mass (kg); gravity along -y of the base frame (default: none; give it or --moment)"
    )
    p.add_argument("--tmin", default="0", help="lower tension bound (N)")
    p.add_argument("--tmax", default="1000", help="upper tension bound (N)")
    p.add_argument("--norm", default="1", help="1: minimise sum T (LP); 2: minimise |T|_2 (QP)")
    p.add_argument("--solver", default="fast", help="fast (exact enumeration; clarabel beyond 10 cables) or clarabel")
    return p


def run(a: argparse.Namespace) -> int:
    """Solve for the minimal tensions at every pose and print the feasible count; returns the exit status."""
    from exoopt.cable.pose import tilt_torsion_matrix
    from exoopt.cable.statics import arm_moment, structure_matrix
    from exoopt.cable.tensions import minimal_tensions

    layout = layout_from_args(a)
    if a.poses is None:
        raise InputError("tensions needs --poses FILE (CSV phi,theta,sigma in degrees)")
    t_min, t_max = tension_bounds_from_args(a)
    if a.norm not in ("1", "2"):
        raise InputError(f"--norm {a.norm!r} must be 1 or 2")
    norm = int(a.norm)
    if a.solver not in ("fast", "clarabel"):
        raise InputError(f"--solver {a.solver!r} must be fast or clarabel")
    if a.moment is not None and a.arm_mass is not None:
        cmdline = getattr(a, "_cmdline", {"moment", "arm_mass"})
        if "moment" in cmdline and "arm_mass" in cmdline:
            raise InputError("give either --moment or --arm-mass (with --arm-com), not both")
        if "moment" in cmdline:  # the command line's load replaces the problem file's arm
            ignored_options(a, ["arm_mass", "arm_com"], "with --moment")
            a.arm_mass = None
        else:
            ignored_options(a, ["moment"], "with --arm-mass")
            a.moment = None
    if a.moment is None and a.arm_mass is None:
        raise InputError("give a load: --moment MX,MY,MZ or --arm-mass KG (with --arm-com MM, default 150)")
    if a.moment is not None:
        ignored_options(a, ["arm_com"], "with --moment (it is for --arm-mass)")
    check_output_path(a.per_pose, "--per-pose")
    poses = poses_from_file(a.poses)
    R = tilt_torsion_matrix(poses[:, 0], poses[:, 1], poses[:, 2])
    if a.moment is not None:
        w = np.broadcast_to(np.array(parse_floats(a.moment, 3, "--moment")), (len(R), 3)).copy()
    else:
        w = arm_moment(R, *arm_from_args(a))
    A, _ = structure_matrix(R, layout)
    feas, T = minimal_tensions(A, w, t_min, t_max, norm, "auto" if a.solver == "fast" else "clarabel")
    deg = np.degrees(poses)
    if a.per_pose is not None:
        header = ["phi", "theta", "sigma", "feasible", "total"] + [f"t{i + 1}" for i in range(layout.m)]
        rows = []
        for p, f, t in zip(deg, feas, T, strict=True):
            rows.append(
                [
                    *(f"{v:.10g}" for v in p),
                    int(f),
                    f"{np.sum(t):.10g}" if f else "nan",
                    *(f"{v:.10g}" if f else "nan" for v in t),
                ]
            )
        write_csv(a.per_pose, header, rows)
    out: dict[str, Any] = {
        "n_poses": len(R),
        "n_feasible": int(np.count_nonzero(feas)),
        "norm": norm,
        "t_min": t_min,
        "t_max": t_max,
        "layout": layout.name,
        "cables": layout.to_json(),
    }
    if a.per_pose is not None:
        out["per_pose_file"] = a.per_pose
    else:
        out["poses"] = [
            {
                "phi": float(p[0]),
                "theta": float(p[1]),
                "sigma": float(p[2]),
                "feasible": bool(f),
                "total": float(np.sum(t)) if f else None,
                "tensions": [float(v) for v in t] if f else None,
            }
            for p, f, t in zip(deg, feas, T, strict=True)
        ]
    pub = published_text(a, {})
    if a.json:
        if pub is not None:
            out["published"] = getattr(a, "_published", {})
        print(dumps_json(out))
    else:
        tot = np.sum(T[feas], axis=1)
        extra = f"; total tension {tot.min():.1f}-{tot.max():.1f} N" if tot.size else ""
        print(f"minimal tensions exist at {out['n_feasible']} of {out['n_poses']} poses{extra}")
        if pub is not None:
            print(pub)
    return 0

"""``exoopt show``: a picture of a design -- a 3R exoskeleton (Carmichael & Liu) on the shoulder sphere at
one arm orientation, or a cable layout (Mustafa et al.) at one pose.

Angles in degrees, lengths in mm at the surface.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

import numpy as np

from exoopt.cli.options import (
    INTERFERENCE_OPTIONS,
    Parser,
    add_interference_options,
    add_layout_options,
    check_png_path,
    design_from_text,
    ignored_options,
    interference_from_args,
    layout_from_args,
    mode_from_args,
    parse_floats,
)
from exoopt.csvfiles import InputError

NAME = "show"
#: Options naming files read, and files written: an output that is an input is refused.
INPUT_FILES = ("layout",)
OUTPUT_FILES = ("out",)

#: The default arm orientation of a 3R design: elbow azimuth, elevation, humeral rotation (deg).
DEFAULT_EXO_POSE = "90,-20,0"
#: The default pose of a cable layout: phi, theta, sigma (deg).
DEFAULT_CABLE_POSE = "0,30,0"


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``exoopt show`` to ``subparsers`` and return its parser."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        NAME, help="draw a 3R exoskeleton design or a cable layout at one pose (PNG)"
    )
    p.add_argument(
        "--design", help="a0x,a0y,a1,a2,a3 in degrees: draw this 3R exoskeleton design (default: none; or --layout)"
    )
    p.add_argument("--mode", default="2", help="with --design: IK mode, 1 or 2")
    add_layout_options(p)
    # --layout chooses the cable picture (as --design chooses the exoskeleton's), so here it has no default
    for action in p._actions:
        if action.dest == "layout":
            action.default = None
            action.help = (
                "3-3, N-N (N >= 4), a configuration of the study (3-2, ...) or a JSON file of points and cables: "
                "draw this layout, a cable that crosses the arm or another cable in red (default: none)"
            )
    if isinstance(p, Parser):
        p._option_defaults["layout"] = None
    add_interference_options(p, "", flag=False)
    p.add_argument(
        "--pose",
        help=(
            "with --design: w,x,y,z (quaternion of R_H, torso frame) or elbow azimuth,elevation,humeral rotation "
            f"(deg; default {DEFAULT_EXO_POSE}); with --layout: phi,theta,sigma (deg; default {DEFAULT_CABLE_POSE})"
        ),
    )
    p.add_argument("--out", required=True, help="PNG file written (required, no default)")
    return p


def exo_pose_from_text(text: str) -> tuple[np.ndarray, str]:
    """``(R_H, description)`` from ``w,x,y,z`` or ``azimuth,elevation,rotation`` (deg)."""
    from exoopt.render import humerus_from_angles
    from exoopt.rotations import matrix_from_quaternion, normalize_quaternions

    v = parse_floats(text, None, "--pose")
    if len(v) == 4:
        if max(abs(c) for c in v) > 1e100:
            raise InputError(f"--pose {text!r}: quaternion components must be finite numbers of moderate size")
        try:
            q, _ = normalize_quaternions(np.array(v))
        except ValueError as exc:
            raise InputError(f"--pose {text!r}: {exc}") from None
        return matrix_from_quaternion(q), "R_H quaternion " + ", ".join(f"{c:.4g}" for c in q)
    if len(v) == 3:
        az, el, rot = v
        if not -180.0 <= az <= 360.0:
            raise InputError(f"--pose azimuth {az:g} deg must be in [-180, 360]")
        if not -90.0 <= el <= 90.0:
            raise InputError(f"--pose elevation {el:g} deg must be in [-90, 90]")
        if not -180.0 <= rot <= 180.0:
            raise InputError(f"--pose humeral rotation {rot:g} deg must be in [-180, 180]")
        return humerus_from_angles(az, el, rot), f"elbow azimuth {az:g}°, elevation {el:g}°, humeral rotation {rot:g}°"
    raise InputError(
        f"--pose needs 4 numbers w,x,y,z or 3 numbers azimuth,elevation,rotation (deg), got {len(v)}: {text!r}"
    )


def cable_pose_from_text(text: str) -> tuple[float, float, float]:
    """``(phi, theta, sigma)`` in radians from ``phi,theta,sigma`` in degrees."""
    phi, theta, sigma = parse_floats(text, 3, "--pose")
    if not -180.0 <= phi <= 360.0:
        raise InputError(f"--pose phi {phi:g} deg must be in [-180, 360]")
    if not 0.0 <= theta <= 180.0:
        raise InputError(f"--pose theta {theta:g} deg must be in [0, 180]")
    if not -180.0 <= sigma <= 180.0:
        raise InputError(f"--pose sigma {sigma:g} deg must be in [-180, 180]")
    return math.radians(phi), math.radians(theta), math.radians(sigma)


def run(a: argparse.Namespace) -> int:
    """Draw the design or layout to ``--out`` and print one line describing the pose; returns 0."""
    if (a.design is None) == (a.layout is None):
        raise InputError("give either --design (a 3R exoskeleton) or --layout (a cable layout)")
    check_png_path(a.out, "--out")
    from exoopt.fileio import atomic_write
    from exoopt.render import cable_figure, cable_scene, exo_figure, exo_scene, interference_text

    if a.design is not None:
        ignored_options(
            a,
            ["r1", "r2", "d1", "d2", "twist", *INTERFERENCE_OPTIONS],
            "with --design (ring sizes and the interference geometry are for a --layout)",
        )
        design = design_from_text(a.design)
        mode = mode_from_args(a)
        R, text = exo_pose_from_text(a.pose if a.pose is not None else DEFAULT_EXO_POSE)
        fig = exo_figure(design, R, mode, text)
        sc = exo_scene(design, R, mode)
        if sc.reachable:
            th = np.degrees(sc.theta)
            line = (
                f"{text}: reachable in mode {mode}, joint angles {th[0]:.2f}, {th[1]:.2f}, {th[2]:.2f} deg, "
                f"sigma_min {sc.sigma_min:.4f}"
            )
        else:
            line = f"{text}: not reachable in mode {mode}"
    else:
        from exoopt.plotting import _layout_dimensions

        ignored_options(a, ["mode"], "with --layout (the IK mode is the exoskeleton's)")
        layout = layout_from_args(a)
        phi, theta, sigma = cable_pose_from_text(a.pose if a.pose is not None else DEFAULT_CABLE_POSE)
        geo = interference_from_args(a)
        fig = cable_figure(layout, phi, theta, sigma, _layout_dimensions(layout), geo)
        cs = cable_scene(layout, phi, theta, sigma, geo)
        state = f"force-closed, SCI {cs.sci:.4f}" if cs.force_closed else "not force-closed"
        state += f"; {interference_text(cs)}"
        if np.any(cs.interfering):
            state += " (drawn red)"
        line = (
            f"{layout.name} layout, {layout.m} cables, pose phi,theta,sigma {a.pose or DEFAULT_CABLE_POSE} deg: {state}"
        )
    import matplotlib.pyplot as plt

    with atomic_write(a.out, "wb") as fh:
        fig.savefig(fh, format="png")
    plt.close(fig)
    print(f"{line}; wrote {a.out}", file=sys.stderr if a.out == "-" else sys.stdout)
    return 0

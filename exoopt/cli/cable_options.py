"""Options of the cable rehabilitator's commands and their converters: layout, ring dimensions, poses,
tension bounds, the arm's load and interference (mm, N, kg, degrees at the surface).

Each option group is declared once here and added to every command that takes it.
"""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from exoopt.csvfiles import InputError, read_table

if TYPE_CHECKING:
    from exoopt.cable.layout import CableLayout
from exoopt.cable.layout import RING_DIMENSIONS
from exoopt.cli.parser import given, ignored_options, option_flag, parse_floats
from exoopt.cli.report import warn
from exoopt.published import seed001_design

# ---------------------------------------------------------------- cable-driven rehabilitator


def add_layout_options(p: argparse.ArgumentParser) -> None:
    """``--layout``, ``--r1``, ``--r2``, ``--d1``, ``--d2`` and ``--twist``: the cable layout (mm, deg)."""
    p.add_argument(
        "--layout",
        default="3-3",
        help="3-3, N-N (N >= 4), a configuration of the study (2-2, 2-4, 4-2, 2-3, 3-2, 2-6, 6-2, 3-6, 6-3, "
        "...) or a JSON file of points and cables",
    )
    r1, r2, d1, d2 = (f"{v:g}" for v in seed001_design("initial_3_3"))  # Mustafa et al.'s initial design
    p.add_argument("--r1", default=r1, help="base ring radius (mm)")
    p.add_argument("--r2", default=r2, help="platform ring radius (mm)")
    p.add_argument("--d1", default=d1, help="base ring offset below the shoulder along -z (mm)")
    p.add_argument("--d2", default=d2, help="platform ring offset along the humerus (mm)")
    p.add_argument("--twist", help="N-N layouts: platform ring twist (deg; default 180/N)")


#: The ring dimensions, in the order the layout options list them.
RING_OPTIONS = RING_DIMENSIONS


def layout_from_args(a: argparse.Namespace) -> CableLayout:
    """The `CableLayout` of ``--layout`` (a JSON file, ``3-3`` or ``N-N``) and the ring dimensions.

    Ring dimensions or ``--twist`` with a JSON layout, and ``--twist`` on a 3-3 layout, are
    refused (see `ignored_options()`); a built-in layout with some of ``--r1 --r2 --d1
    --d2`` not given names the defaults it used in a warning.
    """
    from exoopt.cable.layout import build_layout, layout_n_n, n_n_count, read_layout_json

    if a.layout.lower().endswith(".json"):
        ignored_options(a, [*RING_OPTIONS, "twist"], "with a JSON layout (the file gives every point)")
        try:
            return read_layout_json(a.layout)
        except ValueError as exc:
            raise InputError(str(exc)) from None
    dims = {k: parse_floats(getattr(a, k), 1, f"--{k}")[0] for k in RING_OPTIONS}
    missing = [k for k in RING_OPTIONS if not given(a, k)]
    if missing:
        used = " ".join(f"--{k} {dims[k]:g}" for k in missing)
        warn(f"ring dimensions not given, using the defaults {used} mm")
    check_ring_dimensions(dims)
    name = a.layout
    n = n_n_count(name)
    if n is not None and name not in ("2-2", "3-3"):
        if n < 4:
            raise InputError(
                f"layout {name!r} has {n} cables: three rotational freedoms cannot be force-closed by fewer than four"
            )
        twist = parse_floats(a.twist, 1, "--twist")[0] if a.twist is not None else None
        return layout_n_n(n, dims["r1"], dims["r2"], dims["d1"], dims["d2"], twist)
    ignored_options(a, ["twist"], f"by the {name} layout (its points are fixed; --twist is for N-N)")
    try:
        if name == "3-3":
            return build_layout(name, dims["r1"], dims["r2"], dims["d1"], dims["d2"])
        from exoopt.cable.configurations import configuration

        return configuration(name).build(dims["r1"], dims["r2"], dims["d1"], dims["d2"])
    except ValueError as exc:
        raise InputError(f"--layout {name!r}: {exc}, N-N or a JSON file") from None


def check_ring_dimensions(dims: dict[str, float]) -> None:
    """Refuse ring dimensions outside what a problem file accepts, warn about likely metres.

    ``r1, r2`` must lie in [1, 2000] mm and ``d1, d2`` in [-2000, 2000] mm (the valid ranges
    of problem files, `exoopt.cable.layout.VALID_RANGES_MM`). A value of
    magnitude below 1 mm that lies outside the design bounds the optimiser uses
    (`exoopt.cable.layout.DESIGN_BOUNDS_MM`) is named in a warning as likely metres;
    one inside them (``d1 = 0.3``) is taken silently.

    Raises
    ------
    InputError
        A value outside the valid range, naming the option.
    """
    from exoopt.cable.layout import DESIGN_BOUNDS_MM, VALID_RANGES_MM

    for k in RING_OPTIONS:
        v = dims[k]
        lo, hi = VALID_RANGES_MM[k]
        if not lo <= v <= hi:
            what = "radius " if k in ("r1", "r2") else ""
            hint = f": it looks like metres; give millimetres ({v * 1000:g})" if 0 < v < 1 else ""
            raise InputError(f"{what}--{k} {v:g} mm is outside [{lo:g}, {hi:g}] mm{hint}")
        blo, bhi = DESIGN_BOUNDS_MM[k]
        if 0 < abs(v) < 1 and not blo <= v <= bhi:
            warn(f"--{k} {v:g} mm is below 1 mm: it looks like metres; millimetres would be {v * 1000:g}")


def add_interference_options(p: argparse.ArgumentParser, what: str, flag: bool = True) -> None:
    """``--interference``, ``--humerus-length``, ``--humerus-radius``, ``--cable-clearance`` (mm).

    Without ``flag`` the check is always on (``exoopt show``) and only the geometry options are added.
    """
    from exoopt.cable.interference import CABLE_CLEARANCE_MM, HUMERUS_LENGTH_MM, HUMERUS_RADIUS_MM

    if flag:
        p.add_argument(
            "--interference",
            action="store_true",
            help=f"check cable-arm and cable-cable interference per pose: {what} (default: off)",
        )
    w = "with --interference: " if flag else ""
    p.add_argument(
        "--humerus-length",
        default=f"{HUMERUS_LENGTH_MM:g}",
        help=f"{w}length of the arm's capsule from the shoulder centre along the humerus (mm)",
    )
    p.add_argument("--humerus-radius", default=f"{HUMERUS_RADIUS_MM:g}", help=f"{w}radius of the arm's capsule (mm)")
    p.add_argument(
        "--cable-clearance",
        default=f"{CABLE_CLEARANCE_MM:g}",
        help=f"{w}smallest distance between two cables that share no attachment point (mm)",
    )


#: The interference geometry options.
INTERFERENCE_OPTIONS = ("humerus_length", "humerus_radius", "cable_clearance")


def interference_from_args(a: argparse.Namespace) -> Any:
    """The [`Interference`][exoopt.cable.interference.Interference] of ``--interference`` and its
    geometry options, or None without ``--interference`` (the geometry options are then refused)."""
    from exoopt.cable.interference import Interference

    if not getattr(a, "interference", True):
        ignored_options(a, list(INTERFERENCE_OPTIONS), "without --interference")
        return None
    vals = {k: parse_floats(getattr(a, k), 1, option_flag(k))[0] for k in INTERFERENCE_OPTIONS}
    try:
        return Interference(**vals)
    except ValueError as exc:
        k = str(exc).split()[0]
        raise InputError(f"{option_flag(k)}: {exc}") from None


def add_poses_options(p: argparse.ArgumentParser) -> None:
    """``--poses`` and ``--per-pose``: poses read and the per-pose table written."""
    p.add_argument("--poses", help="CSV phi,theta,sigma (deg, tilt-and-torsion) (default: none)")
    p.add_argument("--per-pose", help="write one CSV row per pose here (default: not written)")


def poses_from_file(path: str) -> np.ndarray:
    """Poses ``(n, 3)`` in radians from a CSV ``phi,theta,sigma`` in degrees.

    Raises
    ------
    InputError
        A tilt theta outside [0, 180] or a torsion sigma outside [-180, 180] degrees (the row
        is named); a file whose values all lie within +-pi is named in a warning as likely
        radians.
    """
    deg = read_table(path, ("phi", "theta", "sigma"), "poses")
    for col, name, lo, hi in ((1, "theta", 0.0, 180.0), (2, "sigma", -180.0, 180.0)):
        bad = np.flatnonzero((deg[:, col] < lo) | (deg[:, col] > hi))
        if bad.size:
            i = int(bad[0])
            raise InputError(
                f"poses file {path!r} line {i + 2}: {name} {deg[i, col]:g} deg is outside [{lo:g}, {hi:g}] degrees"
            )
    if deg.size and np.all(np.abs(deg) <= math.pi) and np.any(deg != 0):
        warn(f"poses file {path!r}: every angle lies within +-pi: the file looks like radians, poses are degrees")
    return np.radians(deg)


def add_tension_options(p: argparse.ArgumentParser, when: str = "") -> None:
    """``--tmin`` and ``--tmax``: the cable tension bounds (N), declared alike on every command.

    ``when`` (e.g. ``"with --arm-mass"``) prefixes their help when the bounds apply only then.
    """
    w = f"{when}: " if when else ""
    p.add_argument("--tmin", default="0", help=f"{w}lower tension bound (N)")
    p.add_argument("--tmax", default="1000", help=f"{w}upper tension bound (N)")


def tension_bounds_from_args(a: argparse.Namespace) -> tuple[float, float]:
    """``(t_min, t_max)`` in N from ``--tmin`` and ``--tmax``, with ``t_min <= t_max``."""
    lo = parse_floats(a.tmin, 1, "--tmin")[0]
    hi = parse_floats(a.tmax, 1, "--tmax")[0]
    if lo < 0:
        raise InputError(f"--tmin {lo:g} N must not be negative: a cable can only pull")
    if hi <= 0:
        raise InputError(f"--tmax {hi:g} N must be positive: a cable can only pull")
    if lo > hi:
        raise InputError(f"--tmin {lo:g} N exceeds --tmax {hi:g} N")
    return lo, hi


def add_arm_options(p: argparse.ArgumentParser, mass_help: str) -> None:
    """``--arm-mass`` and ``--arm-com``, declared alike on ``exoopt cable`` and ``exoopt tensions``."""
    p.add_argument("--arm-mass", help=mass_help)
    p.add_argument(
        "--arm-com", default="150", help="with --arm-mass: centre of mass along the humerus from the shoulder (mm)"
    )


def arm_from_args(a: argparse.Namespace) -> tuple[float, float]:
    """``(mass_kg, com_mm)`` from ``--arm-mass`` and ``--arm-com``, both non-negative.

    A centre of mass between 0 and 1 mm is refused as a likely unit mistake (metres).
    """
    mass = parse_floats(a.arm_mass, 1, "--arm-mass")[0]
    com = parse_floats(a.arm_com, 1, "--arm-com")[0]
    if mass < 0:
        raise InputError(f"--arm-mass {mass:g} kg must not be negative")
    if com < 0:
        raise InputError(f"--arm-com {com:g} mm must not be negative")
    if 0 < com < 1:
        raise InputError(f"--arm-com {com:g} mm is below 1 mm: it looks like metres; give millimetres ({com * 1000:g})")
    return mass, com

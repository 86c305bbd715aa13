"""Options shared by several commands, declared once, and the converters from their text to model objects.

Each ``add_*_options(p)`` adds a group of options to a sub-command's parser; the matching
``*_from_args(a)`` turns the parsed text into the model object, raising :class:`InputError`
with a one-line message that names the value. Degrees at the surface, radians inside.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np

from exoopt.csvfiles import InputError, parse_number, read_quaternions, read_table
from exoopt.exo.collision import CollisionModel
from exoopt.exo.design import Design
from exoopt.human.rom import ShoulderLimits

if TYPE_CHECKING:
    from exoopt.cable.layout import CableLayout
    from exoopt.parallel import Executor
    from exoopt.tasks import DirectionRegion, RecordedRegion

#: Seed 000's best design (Table 3, mode 2, eps 0): the default of ``exoopt rom``.
DEFAULT_DESIGN = "71.5,32.3,63.8,71.1,-25.7"


class Parser(argparse.ArgumentParser):
    """Argument parser whose errors are :class:`InputError` (one line, exit status 2), which reads
    values such as ``-45,0,90,90,0`` or ``-1,0,0`` as values, not options, and whose help shows
    every option's default.

    An option's help text gets ``(default: …)`` appended when the option has a default other
    than ``None``, ``False`` or ``SUPPRESS`` and its text does not already mention ``%(default)s``;
    an option without a default says in its help what its absence means.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self._option_defaults: dict[str, Any] = {}
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d")

    def add_argument(self, *args: Any, **kwargs: Any) -> argparse.Action:
        """:meth:`argparse.ArgumentParser.add_argument`, with the default shown in the help text and recorded."""
        default = kwargs.get("default")
        help_ = kwargs.get("help")
        shown = default is not None and default is not False and default is not argparse.SUPPRESS
        if shown and help_ is not None and "%(default)" not in help_:
            kwargs["help"] = f"{help_} (default: %(default)s)"
        action = super().add_argument(*args, **kwargs)
        if action.default is not argparse.SUPPRESS:
            self._option_defaults[action.dest] = action.default
        return action

    @property
    def option_defaults(self) -> dict[str, Any]:
        """``{destination: default}`` of every argument added (``--help`` and ``--version`` aside)."""
        return dict(self._option_defaults)

    def error(self, message: str) -> NoReturn:
        raise InputError(message)


# ---------------------------------------------------------------- values


def parse_floats(text: str, n: int | None, what: str) -> list[float]:
    """``n`` comma-separated finite numbers (any number if ``n`` is None) from ``text``.

    Parameters
    ----------
    text : str
        The option's value, e.g. ``"-1,0,0"``.
    n : int or None
        The number of values required.
    what : str
        The option's name, for the error message.

    Returns
    -------
    list of float

    Raises
    ------
    InputError
        The wrong count, a non-numeric, NaN or infinite value.
    """
    parts = [p.strip() for p in text.split(",")]
    if n is not None and len(parts) != n:
        raise InputError(f"{what} needs {n} comma-separated numbers, got {len(parts)}: {text!r}")
    return [parse_number(p, what) for p in parts]


def parse_int(text: str, what: str, lo: int) -> int:
    """An integer at least ``lo`` from ``text``; else :class:`InputError` naming ``what``."""
    try:
        v = int(text)
    except ValueError:
        raise InputError(f"{what} {text!r} is not an integer") from None
    if v < lo:
        raise InputError(f"{what} {v} must be at least {lo}")
    return v


def check_output_path(path: str | None, option: str) -> None:
    """An output file must be ``-`` (standard output), an existing device or FIFO, or a file name
    in an existing, writable directory (checked before any work; see :mod:`exoopt.fileio`).

    Parameters
    ----------
    path : str or None
        The file name given, or None when the option is absent (nothing to check).
    option : str
        The option's name, for the error message.

    Raises
    ------
    InputError
        ``path`` is a directory, a read-only file, or its directory is missing or not writable.
    """
    from exoopt.fileio import is_stdout, resolve_output

    if path is None or is_stdout(path):
        return
    if os.path.isdir(path):
        raise InputError(f"{option} {path!r} is a directory, not a file name")
    target = resolve_output(path)
    if target.exists() and not target.is_file():
        if not os.access(target, os.W_OK):
            raise InputError(f"{option} {path!r} is not writable")
        return
    if target.is_file() and not target.stat().st_mode & 0o222:
        raise InputError(f"{option} {path!r} is read-only")
    d = os.path.dirname(os.path.abspath(target))
    if not os.path.isdir(d):
        raise InputError(f"{option} {path!r}: directory {d!r} does not exist")
    if not os.access(d, os.W_OK):
        raise InputError(f"{option} {path!r}: directory {d!r} is not writable")


def check_png_path(path: str | None, option: str) -> None:
    """:func:`check_output_path`, and the name must end in ``.png``."""
    check_output_path(path, option)
    if path is not None and path != "-" and not path.lower().endswith(".png"):
        raise InputError(f"{option} {path!r} must name a .png file")


def note(message: str) -> None:
    """Print ``exoopt: message`` on stderr (progress and notices; stdout carries the result)."""
    print(f"exoopt: {message}", file=sys.stderr, flush=True)


def progress(done: int, total: int) -> None:
    """Report ``done`` of ``total`` designs evaluated on stderr."""
    note(f"evaluated {done}/{total} designs")


# ---------------------------------------------------------------- 3R exoskeleton


def add_model_options(p: argparse.ArgumentParser) -> None:
    """``--mode`` and ``--eps``: the IK branch and the singularity threshold."""
    p.add_argument("--mode", default="2", help="IK mode: 1 (theta2 in (0,180)) or 2 (theta2 in (-180,0))")
    p.add_argument("--eps", default="0", help="singularity threshold on sigma_min(J)")
    p.add_argument(
        "--clearance",
        default="0",
        help="required room (deg) on every collision margin for a sample to count as reached",
    )


def mode_from_args(a: argparse.Namespace) -> int:
    """The IK mode, 1 or 2, from ``--mode``."""
    if a.mode.strip() not in ("1", "2"):
        raise InputError(f"mode {a.mode!r} must be 1 or 2")
    return int(a.mode)


def clearance_from_args(a: argparse.Namespace) -> float:
    """The collision clearance (deg) from ``--clearance``: finite, in [0, 90)."""
    v = parse_floats(a.clearance, 1, "--clearance")[0]
    if not 0.0 <= v < 90.0:
        raise InputError(f"--clearance {v:g} must be in [0, 90) degrees")
    return v


def eps_from_args(a: argparse.Namespace) -> float:
    """The singularity threshold, a finite number >= 0, from ``--eps``."""
    try:
        v = float(a.eps)
    except ValueError:
        raise InputError(f"eps {a.eps!r} is not a number") from None
    if not math.isfinite(v) or v < 0.0:
        raise InputError(f"eps {a.eps!r} must be a finite number >= 0")
    return v


def design_from_text(text: str) -> Design:
    """A :class:`Design` from ``a0x,a0y,a1,a2,a3`` in degrees (Table 2 order and bounds)."""
    parts = [p.strip() for p in text.split(",")]
    try:
        return Design.from_degrees(parts)
    except ValueError as exc:
        raise InputError(str(exc)) from None


def add_task_options(p: argparse.ArgumentParser) -> None:
    """``--task``, ``--azimuth``, ``--elevation``, ``--task-file`` and ``--task-radius``."""
    p.add_argument(
        "--task",
        default="full",
        help="full, A (elbow azimuth 0-70 deg), B (70-180 deg) or custom with --azimuth/--elevation",
    )
    p.add_argument(
        "--azimuth",
        help="custom task: elbow azimuth range LO,HI (deg, from lateral towards anterior; default -180,180)",
    )
    p.add_argument("--elevation", help="custom task: elbow elevation range LO,HI (deg; default -90,90)")
    p.add_argument("--task-file", help="custom task: CSV w,x,y,z of recorded orientations")
    p.add_argument(
        "--task-radius", default="10", help="with --task-file: radius around each recorded orientation (deg)"
    )


def task_from_args(a: argparse.Namespace) -> DirectionRegion | RecordedRegion:
    """The task region: a ``--task-file`` region, a custom ``--azimuth/--elevation`` box or a named ``--task``."""
    from exoopt.tasks import TASKS, DirectionRegion, RecordedRegion

    if a.task_file is not None:
        radius = parse_floats(a.task_radius, 1, "--task-radius")[0]
        if not 0.0 < radius <= 180.0:
            raise InputError(f"--task-radius {radius:g} must be in (0, 180] degrees")
        q = read_quaternions(a.task_file, "task")
        return RecordedRegion("file", q / np.linalg.norm(q, axis=1, keepdims=True), radius)
    if a.azimuth is not None or a.elevation is not None:
        az = tuple(parse_floats(a.azimuth, 2, "--azimuth")) if a.azimuth else (-180.0, 180.0)
        el = tuple(parse_floats(a.elevation, 2, "--elevation")) if a.elevation else (-90.0, 90.0)
        try:
            return DirectionRegion("custom", az, el)  # type: ignore[arg-type]
        except ValueError as exc:
            raise InputError(str(exc)) from None
    if a.task not in TASKS:
        raise InputError(f"task {a.task!r} must be one of full, A, B (or give --azimuth/--elevation/--task-file)")
    return TASKS[a.task]


def add_collision_options(p: argparse.ArgumentParser) -> None:
    """``--no-collision``, ``--arm-radius``, ``--torso-a``, ``--torso-b`` and ``--torso-radius``.

    The help texts show the fitted collision parameters used when an option is absent.
    """
    base = CollisionModel()
    p.add_argument("--no-collision", action="store_true", help="switch the exoskeleton-wearer collision check off")
    p.add_argument("--arm-radius", help=f"upper-arm cap radius (deg; default: fitted, {base.arm_radius_deg:.4g})")
    p.add_argument(
        "--torso-a", help=f"torso arc end a, x,y,z in the torso frame (default: fitted, {_vec(base.torso_a)})"
    )
    p.add_argument(
        "--torso-b", help=f"torso arc end b, x,y,z in the torso frame (default: fitted, {_vec(base.torso_b)})"
    )
    p.add_argument("--torso-radius", help=f"torso band half-width (deg; default: fitted, {base.torso_radius_deg:.4g})")


def _vec(v: Sequence[float]) -> str:
    return ",".join(f"{float(x):.4g}" for x in v)


def collision_from_args(a: argparse.Namespace) -> CollisionModel:
    """The :class:`CollisionModel`: the fitted defaults, with the options given replacing them."""
    base = CollisionModel()
    kw: dict[str, Any] = {}
    if a.arm_radius is not None:
        kw["arm_radius_deg"] = parse_floats(a.arm_radius, 1, "--arm-radius")[0]
    if a.torso_radius is not None:
        kw["torso_radius_deg"] = parse_floats(a.torso_radius, 1, "--torso-radius")[0]
    if a.torso_a is not None:
        kw["torso_a"] = tuple(parse_floats(a.torso_a, 3, "--torso-a"))
    if a.torso_b is not None:
        kw["torso_b"] = tuple(parse_floats(a.torso_b, 3, "--torso-b"))
    try:
        return CollisionModel(
            arm_radius_deg=kw.get("arm_radius_deg", base.arm_radius_deg),
            torso_a=kw.get("torso_a", base.torso_a),
            torso_b=kw.get("torso_b", base.torso_b),
            torso_radius_deg=kw.get("torso_radius_deg", base.torso_radius_deg),
            enabled=not a.no_collision,
        )
    except ValueError as exc:
        raise InputError(str(exc)) from None


def add_sample_options(p: argparse.ArgumentParser) -> None:
    """``--samples``, ``--sampler``, ``--n-samples`` and ``--seed``: the rotation set evaluated."""
    p.add_argument("--samples", help="CSV w,x,y,z of R_H in the torso frame, replacing the built-in set")
    p.add_argument("--sampler", default="repulsion", help="built-in set: repulsion, super-fibonacci or random")
    p.add_argument("--n-samples", default="30000", help="size of the built-in set")
    p.add_argument("--seed", default="0", help="seed of the built-in set")


def quaternions_from_args(a: argparse.Namespace) -> np.ndarray:
    """The quaternions ``(n, 4)`` of ``--samples``, or of the built-in set ``--sampler/--n-samples/--seed``."""
    from exoopt.sampling.so3 import METHODS, rotation_set

    if a.samples is not None:
        return read_quaternions(a.samples)
    if a.sampler not in METHODS:
        raise InputError(f"sampler {a.sampler!r} must be one of {', '.join(METHODS)}")
    n = parse_int(a.n_samples, "--n-samples", 2)
    seed = parse_int(a.seed, "--seed", 0)
    return rotation_set(a.sampler, n, seed, progress=note).quaternions


def add_human_options(p: argparse.ArgumentParser) -> None:
    """``--no-human-torso`` and ``--limits``: the human model's humerus-torso check and eq. (1) constants."""
    p.add_argument(
        "--no-human-torso", action="store_true", help="switch the humerus-torso check of the human model off"
    )
    lim = ShoulderLimits()
    values = (lim.phi_Am_deg, lim.phi_AM_deg, lim.phi_Fm_deg, lim.phi_FM_deg, lim.phi_Rm_deg, lim.phi_RM_deg)
    p.add_argument(
        "--limits",
        help=f"eq. (1) constants phi_Am,phi_AM,phi_Fm,phi_FM,phi_Rm,phi_RM (deg; default: Table 1, {_vec(values)})",
    )


def limits_from_args(a: argparse.Namespace) -> ShoulderLimits:
    """The :class:`ShoulderLimits` of ``--limits``, or the defaults."""
    if a.limits is None:
        return ShoulderLimits()
    v = parse_floats(a.limits, 6, "--limits")
    try:
        return ShoulderLimits(*v)
    except ValueError as exc:
        raise InputError(str(exc)) from None


# ---------------------------------------------------------------- cable-driven rehabilitator


def add_layout_options(p: argparse.ArgumentParser) -> None:
    """``--layout``, ``--r1``, ``--r2``, ``--d1``, ``--d2`` and ``--twist``: the cable layout (mm, deg)."""
    p.add_argument("--layout", default="3-3", help="3-3, N-N (N >= 4) or a JSON file of points and cables")
    p.add_argument("--r1", default="200", help="base ring radius (mm)")
    p.add_argument("--r2", default="100", help="platform ring radius (mm)")
    p.add_argument("--d1", default="100", help="base ring offset below the shoulder along -z (mm)")
    p.add_argument("--d2", default="200", help="platform ring offset along the humerus (mm)")
    p.add_argument("--twist", help="N-N layouts: platform ring twist (deg; default 180/N)")


def layout_from_args(a: argparse.Namespace) -> CableLayout:
    """The :class:`CableLayout` of ``--layout`` (a JSON file, ``3-3`` or ``N-N``) and the ring dimensions."""
    from exoopt.cable.layout import CableLayout, build_layout, layout_n_n

    if a.layout.lower().endswith(".json"):
        try:
            with open(a.layout, encoding="utf-8") as fh:
                spec = json.load(fh)
        except (OSError, ValueError) as exc:
            raise InputError(f"cannot read layout file {a.layout!r}: {exc}") from None
        try:
            return CableLayout(np.array(spec["base"], float), np.array(spec["platform"], float), spec["cables"])
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"layout file {a.layout!r}: {exc}") from None
    dims = {k: parse_floats(getattr(a, k), 1, f"--{k}")[0] for k in ("r1", "r2", "d1", "d2")}
    for k in ("r1", "r2"):
        if dims[k] <= 0:
            raise InputError(f"radius --{k}={dims[k]:g} mm must be positive")
    name = a.layout
    parts = name.split("-")
    if len(parts) == 2 and parts[0] == parts[1] and parts[0].isdigit() and name != "3-3":
        n = int(parts[0])
        if n < 4:
            raise InputError(
                f"layout {name!r} has {n} cables: three rotational freedoms cannot be force-closed by fewer than four"
            )
        twist = parse_floats(a.twist, 1, "--twist")[0] if a.twist is not None else None
        return layout_n_n(n, dims["r1"], dims["r2"], dims["d1"], dims["d2"], twist)
    try:
        return build_layout(name, dims["r1"], dims["r2"], dims["d1"], dims["d2"])
    except ValueError as exc:
        raise InputError(str(exc)) from None


def add_poses_options(p: argparse.ArgumentParser) -> None:
    """``--poses`` and ``--per-pose``: poses read and the per-pose table written."""
    p.add_argument("--poses", help="CSV phi,theta,sigma (deg, tilt-and-torsion)")
    p.add_argument("--per-pose", help="write one CSV row per pose here")


def poses_from_file(path: str) -> np.ndarray:
    """Poses ``(n, 3)`` in radians from a CSV ``phi,theta,sigma`` in degrees."""
    return np.radians(read_table(path, ("phi", "theta", "sigma"), "poses"))


def tension_bounds_from_args(a: argparse.Namespace) -> tuple[float, float]:
    """``(t_min, t_max)`` in N from ``--tmin`` and ``--tmax``, with ``t_min <= t_max``."""
    lo = parse_floats(a.tmin, 1, "--tmin")[0]
    hi = parse_floats(a.tmax, 1, "--tmax")[0]
    if lo > hi:
        raise InputError(f"--tmin {lo:g} N exceeds --tmax {hi:g} N")
    return lo, hi


def arm_from_args(a: argparse.Namespace) -> tuple[float, float]:
    """``(mass_kg, com_mm)`` from ``--arm-mass`` and ``--arm-com``, both non-negative."""
    mass = parse_floats(a.arm_mass, 1, "--arm-mass")[0]
    com = parse_floats(a.arm_com, 1, "--arm-com")[0]
    if mass < 0:
        raise InputError(f"--arm-mass {mass:g} kg must not be negative")
    if com < 0:
        raise InputError(f"--arm-com {com:g} mm must not be negative")
    return mass, com


# ---------------------------------------------------------------- output


def add_json_option(p: argparse.ArgumentParser) -> None:
    """``--json``: print the result as JSON."""
    p.add_argument("--json", action="store_true", help="print JSON")


def add_problem_option(p: argparse.ArgumentParser) -> None:
    """``--problem``: a TOML problem file giving defaults for the command's options."""
    p.add_argument("--problem", help="TOML problem file giving defaults for these options (see problems/)")


def add_parallel_options(p: argparse.ArgumentParser) -> None:
    """``--scheduler`` and ``--workers``: where the work runs (:mod:`exoopt.parallel`)."""
    p.add_argument(
        "--scheduler",
        help="where the work runs: processes (local processes over this machine's cores; the default), serial "
        "(this process), dask (a local Dask cluster) or tcp://HOST:PORT (a running Dask scheduler)",
    )
    p.add_argument(
        "--workers",
        help="start a local Dask cluster of this many workers (with --scheduler processes: this many local "
        "processes; default: the cores)",
    )


def executor_from_args(a: argparse.Namespace) -> Executor:
    """The :class:`~exoopt.parallel.Executor` of ``--scheduler``/``--workers`` (one-line error if unreachable)."""
    from exoopt.parallel import SchedulerError, make_executor

    workers = parse_int(a.workers, "--workers", 1) if a.workers is not None else None
    try:
        return make_executor(a.scheduler, workers)
    except (ValueError, SchedulerError) as exc:
        raise InputError(str(exc)) from None

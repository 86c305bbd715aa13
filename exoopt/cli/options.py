"""Options shared by several commands, declared once, and the converters from their text to model objects.

Each ``add_*_options(p)`` adds a group of options to a sub-command's parser; the matching
``*_from_args(a)`` turns the parsed text into the model object, raising `InputError`
with a one-line message that names the value. Degrees at the surface, radians inside.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np

from exoopt.csvfiles import InputError, parse_number, read_table
from exoopt.exo.collision import CollisionModel
from exoopt.exo.design import Design
from exoopt.human.rom import ShoulderLimits
from exoopt.model_options import table1_limits

if TYPE_CHECKING:
    from exoopt.cable.layout import CableLayout
    from exoopt.model_options import ModelOptions
    from exoopt.parallel import Executor
    from exoopt.tasks import Region

#: Carmichael & Liu's best design (Table 3, mode 2, eps 0): the default of ``exoopt rom``.
DEFAULT_DESIGN = "71.5,32.3,63.8,71.1,-25.7"


class Parser(argparse.ArgumentParser):
    """Argument parser whose errors are `InputError` (one line, exit status 2), which reads
    values such as ``-45,0,90,90,0`` or ``-1,0,0`` as values, not options, and whose help shows
    every option's default.

    An option's help text gets ``(default: …)`` appended when the option has a default other
    than ``None``, ``False`` or ``SUPPRESS`` and its text does not already mention ``%(default)s``;
    a flag gets ``(default: off)``; an option without a default says in its help what its
    absence means (``default: …``), else ``(default: none)`` is appended.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self._option_defaults: dict[str, Any] = {}
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d")

    def add_argument(self, *args: Any, **kwargs: Any) -> argparse.Action:
        """`argparse.ArgumentParser.add_argument()`, with the default shown in the help text and recorded."""
        default = kwargs.get("default")
        help_ = kwargs.get("help")
        shown = default is not None and default is not False and default is not argparse.SUPPRESS
        if shown and help_ is not None and "%(default)" not in help_:
            kwargs["help"] = f"{help_} (default: %(default)s)"
        elif (
            help_ is not None
            and help_ is not argparse.SUPPRESS
            and default is not argparse.SUPPRESS
            and kwargs.get("action") not in ("help", "version")
            and "default" not in help_
        ):
            flag = kwargs.get("action") in ("store_true", "store_false", argparse.BooleanOptionalAction)
            kwargs["help"] = f"{help_} (default: {'off' if flag else 'none'})"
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


def parse_int(text: str, what: str, lo: int, hi: int | None = None) -> int:
    """An integer in ``[lo, hi]`` (``hi`` None: no upper bound) from ``text``; else an `InputError`
    naming ``what``."""
    try:
        if "_" in text:  # Python's digit separators: 1_0 is a typo, not 10
            raise ValueError(text)
        v = int(text)
    except ValueError:
        raise InputError(f"{what} {text!r} is not an integer") from None
    if v < lo:
        raise InputError(f"{what} {v} must be at least {lo}")
    if hi is not None and v > hi:
        raise InputError(f"{what} {v} must be at most {hi:,}")
    return v


def check_output_path(path: str | None, option: str) -> None:
    """An output file must be ``-`` (standard output), an existing device or FIFO, or a file name
    in an existing, writable directory (checked before any work; see `exoopt.fileio`).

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

    if path == "":
        raise InputError(f"{option} '' is empty: give a file name (or - for standard output)")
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


def same_file(first: str, second: str) -> bool:
    """Whether two names reach the same file (links and hard links followed; a name not yet
    there is compared by its real path)."""
    try:
        return os.path.samefile(first, second)
    except OSError:
        return os.path.realpath(first) == os.path.realpath(second)


def refuse_overwriting_inputs(a: argparse.Namespace, inputs: Sequence[str], outputs: Sequence[str]) -> None:
    """Refuse an output file that is an input of the same run, or two outputs naming one file.

    Checked before any work, so ``tensions --poses P.csv --per-pose P.csv`` never replaces
    its own poses.

    Parameters
    ----------
    a : Namespace
        The parsed options.
    inputs : sequence of str
        Destinations of the options naming files read (``layout`` counts only as a ``.json``
        name); an input that does not exist is left to the command (it cannot be overwritten
        before it is read, since reading it fails first).
    outputs : sequence of str
        Destinations of the options naming files written; ``-`` (standard output), a device
        and a named pipe are never replaced, so they are not compared.

    Raises
    ------
    InputError
        One line naming both options and the file.
    """
    import stat

    def written(path: str) -> bool:
        if path == "-":
            return False
        try:
            return stat.S_ISREG(os.stat(path).st_mode)
        except OSError:
            return True  # a new file

    outs = [(d, getattr(a, d)) for d in outputs if isinstance(getattr(a, d, None), str) and getattr(a, d)]
    outs = [(d, v) for d, v in outs if written(v)]
    ins = [(d, getattr(a, d)) for d in inputs if isinstance(getattr(a, d, None), str) and getattr(a, d)]
    ins = [(d, v) for d, v in ins if os.path.isfile(v) and (d != "layout" or v.lower().endswith(".json"))]
    for i, (d_out, out) in enumerate(outs):
        for d_in, inp in ins:
            if same_file(out, inp):
                what = "the problem file" if d_in in ("problem", "problem_file") else f"the {_flag(d_in)} file"
                raise InputError(
                    f"{_flag(d_out)} {out!r} is {what} of this run: writing it would destroy an input; write elsewhere"
                )
        for d_other, other in outs[i + 1 :]:
            if same_file(out, other):
                raise InputError(f"{_flag(d_out)} and {_flag(d_other)} name the same file {out!r}; give two names")


def check_png_path(path: str | None, option: str) -> None:
    """`check_output_path()`, and the name must end in ``.png``."""
    check_output_path(path, option)
    if path is None or path == "-":
        return
    import stat

    try:  # a device or a named pipe is written directly, whatever its name
        if not stat.S_ISREG(os.stat(path).st_mode):
            return
    except OSError:
        pass
    if not path.lower().endswith(".png"):
        raise InputError(f"{option} {path!r} must name a .png file")


def note(message: str) -> None:
    """Print ``exoopt: message`` on stderr (progress and notices; stdout carries the result)."""
    flush_warnings()
    print(f"exoopt: {message}", file=sys.stderr, flush=True)


_PENDING: list[str] = []


def warn(message: str) -> None:
    """Queue ``exoopt: warning: message`` for stderr (the command goes on).

    Warnings are printed once the command's input has passed every check (before the first
    progress line, or at the end): input that is refused gets its one error line only.
    """
    if message not in _PENDING:
        _PENDING.append(message)


def flush_warnings() -> None:
    """Print the queued warnings on stderr."""
    while _PENDING:
        print(f"exoopt: warning: {_PENDING.pop(0)}", file=sys.stderr, flush=True)


def drop_warnings() -> None:
    """Forget the queued warnings (the input was refused)."""
    _PENDING.clear()


def quiet(a: argparse.Namespace) -> bool:
    """Whether progress bars stay silent: under ``--json`` or when stderr is not a terminal."""
    return bool(getattr(a, "json", False)) or not sys.stderr.isatty()


def progress_bar(a: argparse.Namespace, desc: str, total: int | None, unit: str) -> Any:
    """A tqdm progress bar on stderr (``exoopt: desc``), disabled when `quiet()`.

    Parameters
    ----------
    a : Namespace
        The parsed options (for ``--json``).
    desc : str
        What is being done, e.g. ``"grid"``.
    total : int or None
        The number of units, or None when unknown (a counter is shown).
    unit : str
        The unit counted, e.g. ``"design"``.
    """
    import shutil

    from tqdm import tqdm

    flush_warnings()
    return tqdm(
        total=total,
        desc=f"exoopt: {desc}",
        unit=unit,
        file=sys.stderr,
        disable=quiet(a),
        leave=False,
        smoothing=0.1,
        ncols=shutil.get_terminal_size().columns,  # 80 where a terminal reports no width
    )


class IterationBar:
    """``tick(done, total)`` callback drawing a `progress_bar()`, opened on the first tick.

    Given to [`rotation_set()`][exoopt.sampling.rotation_set], it shows the repulsion iterations of a
    set that is being built (a cached set never ticks, so no bar appears).
    """

    def __init__(self, a: argparse.Namespace, desc: str, unit: str = "iteration") -> None:
        self.a, self.desc, self.unit = a, desc, unit
        self.bar: Any = None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            self.bar = progress_bar(self.a, self.desc, total, self.unit)
        self.bar.update(done - self.bar.n)
        if done >= total:
            self.close()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


# ---------------------------------------------------------------- options given, options ignored


def given(a: argparse.Namespace, dest: str) -> bool:
    """Whether the option ``dest`` was given, on the command line or by the ``--problem`` file.

    `exoopt.cli.main()` records both (``a._cmdline``, ``a._given``); a namespace built
    another way counts every option whose value is not ``None`` as given.
    """
    g = getattr(a, "_given", None)
    if g is None:
        return getattr(a, dest, None) is not None
    return dest in g


def _flag(dest: str) -> str:
    return "--" + dest.replace("_", "-")


def ignored_options(a: argparse.Namespace, dests: Sequence[str], reason: str, warn_only: bool = False) -> None:
    """Refuse options that would be ignored, or name them in a warning.

    An option of ``dests`` that was given on the command line is an error (the user typed
    something that would have no effect), unless ``warn_only``; one that comes only from the
    ``--problem`` file is named in a warning, since combining a file with a command-line
    option is legitimate.

    Parameters
    ----------
    a : Namespace
        The parsed options.
    dests : sequence of str
        Destinations of the options ignored in this combination.
    reason : str
        Why they are ignored, e.g. ``"with --samples"``; ends the message.
    warn_only : bool
        Warn even for command-line options.

    Raises
    ------
    InputError
        ``--x is ignored with ...`` for the first offending command-line option.
    """
    cmdline = getattr(a, "_cmdline", None)
    for d in dests:
        if not given(a, d):
            continue
        on_cmdline = cmdline is None or d in cmdline
        if on_cmdline and not warn_only:
            raise InputError(f"{_flag(d)} is ignored {reason}; leave it out")
        where = "" if on_cmdline else " (from the problem file)"
        warn(f"{_flag(d)}{where} is ignored {reason}")


def published(a: argparse.Namespace) -> dict[str, float]:
    """The ``[published]`` table of the ``--problem`` file (empty without one)."""
    return dict(getattr(a, "_published", None) or {})


def published_text(a: argparse.Namespace, computed: dict[str, float], label: str = "computed here") -> str | None:
    """One line setting the problem file's published figures beside the computed ones, or None.

    Parameters
    ----------
    a : Namespace
        The parsed options (``a._published`` from `exoopt.cli.problem.apply_problem()`).
    computed : dict of str to float
        The command's figures under the names a ``[published]`` table uses
        (``rom_percent``, ``wmi``, ``gsci``, ...).
    label : str
        What the computed figures are (``"computed here"`` for the file's own design).
    """
    pub = published(a)
    if not pub:
        return None
    parts = []
    for k, v in pub.items():
        here = f" ({label} {computed[k]:.4g})" if k in computed else ""
        parts.append(f"{k} {v:g}{here}" if isinstance(v, int | float) else f"{k} {v}")
    if not any(k in computed for k in pub):
        parts[-1] += " (figures of another command, not computed here)"
    return f"published by the paper: {', '.join(parts)}; why the figures differ: docs/reproduction.md"


def print_result(
    a: argparse.Namespace,
    out: dict[str, Any],
    lines: Sequence[str],
    computed: dict[str, float],
    outputs: Sequence[str | None] = (),
    label: str = "computed here",
) -> None:
    """Print a command's result: ``out`` as JSON under ``--json``, else the text ``lines``.

    The problem file's published figures go beside the computed ones (`published_text()`;
    in the JSON as ``published``). When one of ``outputs`` (the command's output files) is
    ``-``, standard output carries that file and the result goes to standard error.
    """
    from exoopt.fileio import dumps_json

    stream = sys.stderr if "-" in outputs else sys.stdout
    pub = published_text(a, computed, label)
    if a.json:
        print(dumps_json({**out, "published": published(a)} if pub is not None else out), file=stream)
        return
    for line in lines:
        print(line, file=stream)
    if pub is not None:
        print(pub, file=stream)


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
    """The singularity threshold, a finite number in [0, 1], from ``--eps``.

    Above 1 is refused: sigma_min of the unit columns of J never exceeds 1, so no sample
    would count as reached.
    """
    try:
        if "_" in a.eps:
            raise ValueError(a.eps)
        v = float(a.eps)
    except ValueError:
        raise InputError(f"eps {a.eps!r} is not a number") from None
    if not math.isfinite(v) or v < 0.0:
        raise InputError(f"eps {a.eps!r} must be a finite number >= 0")
    if v > 1.0:
        raise InputError(
            f"--eps {v:g} is above 1: sigma_min of J's unit columns never exceeds 1, so no sample would be reached"
            " (eps is unitless, not degrees)"
        )
    return v


def design_from_text(text: str) -> Design:
    """A [`Design`][exoopt.exo.Design] from ``a0x,a0y,a1,a2,a3`` in degrees (Table 2 order and bounds)."""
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
        help="full, A (elbow azimuth 0-70 deg), B (70-180 deg) or custom (with --azimuth/--elevation)",
    )
    p.add_argument(
        "--azimuth",
        help="custom task: elbow azimuth range LO,HI (deg, from lateral towards anterior; default -180,180)",
    )
    p.add_argument("--elevation", help="custom task: elbow elevation range LO,HI (deg; default -90,90)")
    p.add_argument("--task-file", help="custom task: CSV w,x,y,z of recorded orientations (default: none, --task)")
    p.add_argument(
        "--task-radius", default="10", help="with --task-file: radius around each recorded orientation (deg)"
    )


def model_options_from_args(a: argparse.Namespace) -> ModelOptions:
    """The `exoopt.model_options.ModelOptions` of the parsed text (degrees), for the shared builder.

    Options a command does not declare take the builder's defaults. Numbers are parsed here
    (a one-line `InputError` naming the option); everything else is checked by the
    builder, the same code that reads problem files.
    """
    from exoopt.model_options import ModelOptions, flag_name

    def floats(dest: str, n: int) -> tuple[float, ...] | None:
        v = getattr(a, dest, None)
        return None if v is None else tuple(parse_floats(v, n, flag_name(dest)))

    def one(dest: str) -> float | None:
        v = floats(dest, 1)
        return None if v is None else v[0]

    radius = one("task_radius")
    return ModelOptions(
        mode=mode_from_args(a) if hasattr(a, "mode") else 2,
        eps=eps_from_args(a) if hasattr(a, "eps") else 0.0,
        clearance=clearance_from_args(a) if hasattr(a, "clearance") else 0.0,
        task=getattr(a, "task", "full"),
        azimuth=floats("azimuth", 2),  # type: ignore[arg-type]
        elevation=floats("elevation", 2),  # type: ignore[arg-type]
        task_file=getattr(a, "task_file", None),
        task_radius=10.0 if radius is None else radius,
        limits=floats("limits", 6),
        no_human_torso=bool(getattr(a, "no_human_torso", False)),
        no_collision=bool(getattr(a, "no_collision", False)),
        arm_radius=one("arm_radius"),
        torso_a=floats("torso_a", 3),  # type: ignore[arg-type]
        torso_b=floats("torso_b", 3),  # type: ignore[arg-type]
        torso_radius=one("torso_radius"),
        samples=getattr(a, "samples", None),
        sampler=getattr(a, "sampler", "repulsion"),
        n_samples=_n_samples(a),
        seed=parse_int(a.seed, "--seed", 0) if hasattr(a, "seed") else 0,
        name=flag_name,
    )


#: The largest built-in sample set (``--n-samples``).
MAX_N_SAMPLES = 2_000_000


def _n_samples(a: argparse.Namespace) -> int:
    if not hasattr(a, "n_samples"):
        return 30_000
    n = parse_int(a.n_samples, "--n-samples", 2)
    if n > MAX_N_SAMPLES:
        raise InputError(f"--n-samples {n:,} is too many rotations for one set (at most {MAX_N_SAMPLES:,})")
    return n


def _built(make: Callable[[], Any]) -> Any:
    """``make()``, its `ValueError` turned into an `InputError` (one line, exit 2)."""
    try:
        return make()
    except InputError:
        raise
    except ValueError as exc:
        raise InputError(str(exc).splitlines()[0]) from None


def task_from_args(a: argparse.Namespace) -> Region:
    """The task region: a ``--task-file`` region, a custom ``--azimuth/--elevation`` box or a named ``--task``.

    Options the chosen region ignores are refused (see `ignored_options()`): ``--task``
    and ``--azimuth/--elevation`` with ``--task-file``, ``--task`` other than ``custom`` with
    ``--azimuth/--elevation``, ``--task-radius`` without ``--task-file``.
    """
    if a.task_file is not None:
        ignored_options(
            a, ["task", "azimuth", "elevation"], "with --task-file (the recorded orientations are the task)"
        )
    elif a.azimuth is not None or a.elevation is not None:
        if a.task != "custom":
            ignored_options(a, ["task"], "with --azimuth/--elevation (they define a custom task)")
    if a.task_file is None:
        ignored_options(a, ["task_radius"], "without --task-file")
    opts = model_options_from_args(a)
    if a.task_file is not None and 0 < opts.task_radius <= math.pi:
        r = opts.task_radius
        warn(f"--task-radius {r:g} deg is a tiny radius: if radians were meant, give degrees ({math.degrees(r):.4g})")
    return _built(opts.task_region)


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
    """The [`CollisionModel`][exoopt.exo.CollisionModel]: the fitted defaults, with the options given replacing them.

    Collision parameters given with ``--no-collision`` are named in a warning (they are kept
    in the model but not checked).
    """
    if a.no_collision:
        ignored_options(a, ["arm_radius", "torso_a", "torso_b", "torso_radius"], "with --no-collision", warn_only=True)
    model = _built(model_options_from_args(a).collision_model)
    for dest, v in (("arm_radius", model.arm_radius_deg), ("torso_radius", model.torso_radius_deg)):
        if given(a, dest) and 0 < v <= math.pi:
            warn(
                f"{_flag(dest)} {v:g} deg is a tiny radius: if radians were meant, give degrees ({math.degrees(v):.4g})"
            )
    return model  # type: ignore[no-any-return]


def add_sample_options(p: argparse.ArgumentParser) -> None:
    """``--samples``, ``--sampler``, ``--n-samples`` and ``--seed``: the rotation set evaluated."""
    p.add_argument(
        "--samples",
        help="CSV w,x,y,z of R_H in the torso frame, replacing the built-in set (default: the built-in set)",
    )
    p.add_argument("--sampler", default="repulsion", help="built-in set: repulsion, super-fibonacci or random")
    p.add_argument("--n-samples", default="30000", help="size of the built-in set")
    p.add_argument("--seed", default="0", help="seed of the built-in set")


def quaternions_from_args(a: argparse.Namespace) -> np.ndarray:
    """The quaternions ``(n, 4)`` of ``--samples``, or of the built-in set ``--sampler/--n-samples/--seed``.

    ``--sampler``, ``--n-samples`` or ``--seed`` given with ``--samples`` is refused (they build
    the set that ``--samples`` replaces).
    """
    if a.samples is not None:
        ignored_options(a, ["sampler", "n_samples", "seed"], "with --samples (they build the built-in set it replaces)")
    opts = model_options_from_args(a)
    return _built(lambda: opts.quaternions(progress=note, tick=IterationBar(a, "repulsion")))  # type: ignore[no-any-return]


def add_human_options(p: argparse.ArgumentParser) -> None:
    """``--no-human-torso`` and ``--limits``: the human model's humerus-torso check and eq. (1) constants."""
    p.add_argument(
        "--no-human-torso", action="store_true", help="switch the humerus-torso check of the human model off"
    )
    p.add_argument(
        "--limits",
        help="eq. (1) constants phi_Am,phi_AM,phi_Fm,phi_FM,phi_Rm,phi_RM "
        f"(deg; default: Table 1, {_vec(table1_limits())})",
    )


def limits_from_args(a: argparse.Namespace) -> ShoulderLimits:
    """The [`ShoulderLimits`][exoopt.human.ShoulderLimits] of ``--limits``, or Table 1's (six values all within +-pi are
    refused as radians: no human joint range is that narrow in degrees)."""
    return _built(model_options_from_args(a).shoulder_limits)  # type: ignore[no-any-return]


# ---------------------------------------------------------------- cable-driven rehabilitator


def add_layout_options(p: argparse.ArgumentParser) -> None:
    """``--layout``, ``--r1``, ``--r2``, ``--d1``, ``--d2`` and ``--twist``: the cable layout (mm, deg)."""
    p.add_argument(
        "--layout",
        default="3-3",
        help="3-3, N-N (N >= 4), a configuration of the study (2-2, 2-4, 4-2, 2-3, 3-2, 2-6, 6-2, 3-6, 6-3, "
        "...) or a JSON file of points and cables",
    )
    p.add_argument("--r1", default="200", help="base ring radius (mm)")
    p.add_argument("--r2", default="100", help="platform ring radius (mm)")
    p.add_argument("--d1", default="100", help="base ring offset below the shoulder along -z (mm)")
    p.add_argument("--d2", default="200", help="platform ring offset along the humerus (mm)")
    p.add_argument("--twist", help="N-N layouts: platform ring twist (deg; default 180/N)")


#: The ring dimensions, in the order the layout options list them.
RING_OPTIONS = ("r1", "r2", "d1", "d2")


def layout_from_args(a: argparse.Namespace) -> CableLayout:
    """The `CableLayout` of ``--layout`` (a JSON file, ``3-3`` or ``N-N``) and the ring dimensions.

    Ring dimensions or ``--twist`` with a JSON layout, and ``--twist`` on a 3-3 layout, are
    refused (see `ignored_options()`); a built-in layout with some of ``--r1 --r2 --d1
    --d2`` not given names the defaults it used in a warning.
    """
    from exoopt.cable.layout import CableLayout, build_layout, layout_n_n

    if a.layout.lower().endswith(".json"):
        ignored_options(a, [*RING_OPTIONS, "twist"], "with a JSON layout (the file gives every point)")
        if os.path.isdir(a.layout):
            raise InputError(f"layout file {a.layout!r} is a folder")
        try:
            with open(a.layout, encoding="utf-8-sig") as fh:
                spec = json.load(fh)
        except OSError as exc:
            raise InputError(f"cannot read layout file {a.layout!r}: {exc.strerror or exc}") from None
        except ValueError as exc:
            raise InputError(f"layout file {a.layout!r} is not valid JSON: {exc}") from None
        form = '{"base": [[x, y, z], ...], "platform": [[x, y, z], ...], "cables": [[base index, platform index], ...]}'
        if not isinstance(spec, dict) or not {"base", "platform", "cables"} <= set(spec):
            raise InputError(f"layout file {a.layout!r} must be a JSON object {form} (mm)")
        pts = {}
        for key in ("base", "platform"):
            try:
                pts[key] = np.array(spec[key], float)
            except (TypeError, ValueError):
                pts[key] = np.zeros((0, 0))
            if pts[key].ndim != 2 or pts[key].shape[1] != 3:
                raise InputError(f"layout file {a.layout!r}: {key!r} must be a list of [x, y, z] points in mm")
        cables = spec["cables"]
        if not isinstance(cables, list) or not all(
            isinstance(c, list) and len(c) == 2 and all(isinstance(i, int) and not isinstance(i, bool) for i in c)
            for c in cables
        ):
            raise InputError(f"layout file {a.layout!r}: 'cables' must be a list of [base index, platform index] pairs")
        check_layout_points(a.layout, pts["base"], pts["platform"])
        try:
            return CableLayout(pts["base"], pts["platform"], tuple((int(b), int(p)) for b, p in cables))
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise InputError(f"layout file {a.layout!r}: {exc}") from None
    dims = {k: parse_floats(getattr(a, k), 1, f"--{k}")[0] for k in RING_OPTIONS}
    missing = [k for k in RING_OPTIONS if not given(a, k)]
    if missing:
        used = " ".join(f"--{k} {dims[k]:g}" for k in missing)
        warn(f"ring dimensions not given, using the defaults {used} mm")
    check_ring_dimensions(dims)
    name = a.layout
    parts = name.split("-")
    if len(parts) == 2 and parts[0] == parts[1] and parts[0].isdigit() and name not in ("2-2", "3-3"):
        n = int(parts[0])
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
    of problem files, `CABLE_VARIABLES`). A value of
    magnitude below 1 mm that lies outside the design bounds the optimiser uses
    (`exoopt.cable.layout.DESIGN_BOUNDS_MM`) is named in a warning as likely metres;
    one inside them (``d1 = 0.3``) is taken silently.

    Raises
    ------
    InputError
        A value outside the valid range, naming the option.
    """
    from exoopt.cable.layout import DESIGN_BOUNDS_MM
    from exoopt.optimize.schema import CABLE_VARIABLES

    for k in RING_OPTIONS:
        v = dims[k]
        lo, hi = CABLE_VARIABLES[k]
        if not lo <= v <= hi:
            what = "radius " if k in ("r1", "r2") else ""
            hint = f": it looks like metres; give millimetres ({v * 1000:g})" if 0 < v < 1 else ""
            raise InputError(f"{what}--{k} {v:g} mm is outside [{lo:g}, {hi:g}] mm{hint}")
        blo, bhi = DESIGN_BOUNDS_MM[k]
        if 0 < abs(v) < 1 and not blo <= v <= bhi:
            warn(f"--{k} {v:g} mm is below 1 mm: it looks like metres; millimetres would be {v * 1000:g}")


#: Largest coordinate of a layout file's attachment points (mm), as for the ring dimensions.
LAYOUT_COORDINATE_LIMIT_MM = 2000.0


def check_layout_points(path: str, base: np.ndarray, platform: np.ndarray) -> None:
    """Refuse a layout file whose points are beyond 2000 mm or all at the shoulder centre."""
    for key, pts in (("base", base), ("platform", platform)):
        if pts.size and not np.all(np.isfinite(pts)):
            raise InputError(f"layout file {path!r}: {key!r} points must be finite numbers (mm)")
        big = np.abs(pts) > LAYOUT_COORDINATE_LIMIT_MM
        if np.any(big):
            i = int(np.flatnonzero(np.any(big, axis=1))[0])
            raise InputError(
                f"layout file {path!r}: {key} point {i} {pts[i].tolist()} has a coordinate beyond "
                f"{LAYOUT_COORDINATE_LIMIT_MM:g} mm"
            )
    if platform.size and not np.any(platform):
        raise InputError(
            f"layout file {path!r}: every platform point is at the shoulder centre (0, 0, 0): no cable can "
            "exert a moment about it"
        )
    if base.size and not np.any(base) and not np.any(platform):
        raise InputError(f"layout file {path!r}: every point is at the origin")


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
    vals = {k: parse_floats(getattr(a, k), 1, _flag(k))[0] for k in INTERFERENCE_OPTIONS}
    try:
        return Interference(**vals)
    except ValueError as exc:
        k = str(exc).split()[0]
        raise InputError(f"{_flag(k)}: {exc}") from None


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


# ---------------------------------------------------------------- output


def add_json_option(p: argparse.ArgumentParser) -> None:
    """``--json``: print the result as JSON."""
    p.add_argument("--json", action="store_true", help="print JSON")


def add_problem_option(p: argparse.ArgumentParser) -> None:
    """``--problem``: a TOML problem file giving defaults for the command's options."""
    p.add_argument(
        "--problem", help="TOML problem file whose keys give these options' values (see problems/); typed options win"
    )


def add_parallel_options(p: argparse.ArgumentParser) -> None:
    """``--scheduler`` and ``--workers``: where the work runs (`exoopt.parallel`)."""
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


#: Local workers (``--workers``) allowed per core: each is a process with its own copy of the problem.
MAX_WORKERS_PER_CORE = 4


def executor_from_args(a: argparse.Namespace) -> Executor:
    """The `exoopt.parallel.Executor` of ``--scheduler``/``--workers`` (one-line error if unreachable).

    Local workers (no ``tcp://`` address) beyond `MAX_WORKERS_PER_CORE` per core are refused
    before any starts; more than the cores is named in one warning.
    """
    from exoopt.parallel import SchedulerError, make_executor

    workers = parse_int(a.workers, "--workers", 1) if a.workers is not None else None
    local = a.scheduler in (None, "processes", "dask")  # workers started on this machine
    if workers is not None and local:
        cores = os.cpu_count() or 1
        bound = MAX_WORKERS_PER_CORE * cores
        if workers > bound:
            raise InputError(
                f"--workers {workers:,} is too many for this machine's {cores} core{'s' * (cores > 1)}: each worker "
                f"is a process; use at most {bound} ({MAX_WORKERS_PER_CORE} per core)"
            )
        if workers > cores:
            warn(
                f"--workers {workers} is more than this machine's {cores} core{'s' * (cores > 1)}: the workers share "
                f"them, so the run is no faster than with {cores}"
            )
    try:
        executor = make_executor(a.scheduler, workers)
    except (ValueError, SchedulerError) as exc:
        raise InputError(str(exc)) from None
    flush_warnings()  # the input has passed its checks: a warning about the workers is shown as they start
    return executor

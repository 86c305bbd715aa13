"""The command line's parser, its value parsers, output-path checks and the options every command shares.

`Parser` turns argparse's errors into one-line `InputError`s; `parse_floats()` and
`parse_int()` read option values; `check_output_path()` and `refuse_overwriting_inputs()`
check files before any work; `given()` and `ignored_options()` tell which options were given
and refuse those a combination would ignore; ``--json``, ``--problem``, ``--scheduler`` and
``--workers`` are declared here once for every command.
"""

from __future__ import annotations

import argparse
import os
import re
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NoReturn

from exoopt.csvfiles import InputError, parse_number

if TYPE_CHECKING:
    from exoopt.parallel import Executor
from exoopt.cli.report import flush_warnings, warn


class _Once:
    """Mix-in of an option's action: an option given twice (``--eps 0.1 --eps 0.3``, ``--refine
    --no-refine``) is an `InputError` naming it, never the last one silently winning."""

    dest: str
    _owner: Parser

    def __call__(self, parser: Any, namespace: Any, values: Any, option_string: str | None = None) -> None:
        seen = self._owner._seen
        if self.dest in seen:
            first = seen[self.dest]
            again = "again" if first == option_string else f"after {first}"
            raise InputError(f"{option_string} is given {again}: give each option once")
        seen[self.dest] = option_string or self.dest
        super().__call__(parser, namespace, values, option_string)  # type: ignore[misc]


class _StoreOnce(_Once, argparse._StoreAction):
    pass


class _StoreTrueOnce(_Once, argparse._StoreTrueAction):
    pass


class _StoreFalseOnce(_Once, argparse._StoreFalseAction):
    pass


class _BooleanOnce(_Once, argparse.BooleanOptionalAction):
    pass


class Parser(argparse.ArgumentParser):
    """Argument parser whose errors are `InputError` (one line, exit status 2), which reads
    values such as ``-45,0,90,90,0`` or ``-1,0,0`` as values, not options, whose help shows
    every option's default, and which refuses an option given twice (the two spellings of a
    ``--x/--no-x`` pair count as one option).

    An option's help text gets ``(default: …)`` appended when the option has a default other
    than ``None``, ``False`` or ``SUPPRESS`` and its text does not already mention ``%(default)s``;
    a flag gets ``(default: off)``; an option without a default says in its help what its
    absence means (``default: …``), else ``(default: none)`` is appended.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self._option_defaults: dict[str, Any] = {}
        self._seen: dict[str, str] = {}
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d")
        for name, cls in ((None, _StoreOnce), ("store", _StoreOnce), ("store_true", _StoreTrueOnce)):
            self.register("action", name, cls)
        self.register("action", "store_false", _StoreFalseOnce)

    def parse_known_args(self, args: Any = None, namespace: Any = None) -> Any:  # type: ignore[override]
        """`argparse.ArgumentParser.parse_known_args()`, counting each option's occurrences afresh."""
        self._seen = {}
        return super().parse_known_args(args, namespace)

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
        if kwargs.get("action") is argparse.BooleanOptionalAction:
            kwargs["action"] = _BooleanOnce
        action = super().add_argument(*args, **kwargs)
        action._owner = self  # type: ignore[attr-defined]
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
        if "_" in text or not text.isascii():  # digit separators (1_0) and other scripts' digits (١٢)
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
        ``path`` is a directory, a read-only file, or its directory is missing, not writable
        or takes no new file (a probe file is made and removed at once).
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
        check_device_takes_bytes(target, option, path)
        return
    if target.is_file() and not target.stat().st_mode & 0o222:
        raise InputError(f"{option} {path!r} is read-only")
    d = os.path.dirname(os.path.abspath(target))
    if not os.path.isdir(d):
        raise InputError(f"{option} {path!r}: directory {d!r} does not exist")
    if not os.access(d, os.W_OK):
        raise InputError(f"{option} {path!r}: directory {d!r} is not writable")
    check_takes_files(d, option, path)


def check_device_takes_bytes(target: os.PathLike[str] | str, option: str, path: str) -> None:
    """Refuse a character device that takes no bytes (``/dev/full``) before any work: an empty
    write is made to it, which writes nothing to any device and fails as a real write would.
    Other files (a FIFO, which no probe may open without a reader) are left to the write."""
    import stat

    try:
        st = os.stat(target)
    except OSError:
        return
    if not stat.S_ISCHR(st.st_mode):
        return
    try:
        fd = os.open(target, os.O_WRONLY | os.O_NONBLOCK | os.O_NOCTTY)
    except OSError as exc:
        raise InputError(f"{option} {path!r} cannot be written: {exc.strerror or exc}") from None
    try:
        os.write(fd, b"")
    except BlockingIOError:
        pass
    except OSError as exc:
        raise InputError(f"{option} {path!r} cannot be written: {exc.strerror or exc}") from None
    finally:
        os.close(fd)


def check_takes_files(folder: str, option: str, path: str) -> None:
    """Refuse (`InputError` naming ``option`` and ``path``) a folder that takes no new file
    whatever its permissions say (``/proc``, a read-only mount): a probe file is made and removed."""
    import tempfile

    try:
        fd, probe = tempfile.mkstemp(prefix=".exoopt-probe.", dir=folder)
    except OSError as exc:
        raise InputError(f"{option} {path!r}: directory {folder!r} takes no new file ({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)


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
                what = "the problem file" if d_in in ("problem", "problem_file") else f"the {option_flag(d_in)} file"
                raise InputError(
                    f"{option_flag(d_out)} {out!r} is {what} of this run: writing it would destroy an input; "
                    "write elsewhere"
                )
        for d_other, other in outs[i + 1 :]:
            if same_file(out, other):
                raise InputError(
                    f"{option_flag(d_out)} and {option_flag(d_other)} name the same file {out!r}; give two names"
                )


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


def check_html_path(path: str | None, option: str) -> None:
    """`check_output_path()`, the name must end in ``.html`` (or ``.htm``), and plotly must be
    installed (the pages are drawn with it; see `exoopt.plotting.html`)."""
    check_output_path(path, option)
    if path is None:
        return
    import stat

    regular = True
    try:  # a device or a named pipe is written directly, whatever its name
        regular = stat.S_ISREG(os.stat(path).st_mode)
    except OSError:
        pass
    if path != "-" and regular and not path.lower().endswith((".html", ".htm")):
        raise InputError(f"{option} {path!r} must name a .html file")
    from exoopt.plotting.html import PlotlyMissingError, require_plotly

    try:
        require_plotly()
    except PlotlyMissingError as exc:
        raise InputError(f"{option} {path!r}: {exc}") from None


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


def option_flag(dest: str) -> str:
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
            raise InputError(f"{option_flag(d)} is ignored {reason}; leave it out")
        where = "" if on_cmdline else " (from the problem file)"
        warn(f"{option_flag(d)}{where} is ignored {reason}")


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

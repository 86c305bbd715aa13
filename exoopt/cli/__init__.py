"""Command line: ``exoopt <command> [options]``.

Degrees at the surface, radians inside. Bad input ends with one line ``exoopt: error: …`` on
stderr naming the value, exit status 2, and no output file written; a closed stdout
(``exoopt rom | head``) ends with status 1.

Package layout
--------------
- `exoopt.cli.parser` -- the parser, value parsers, output-path checks, options given and
  ignored, and the options every command shares (``--json``, ``--problem``, ``--scheduler``,
  ``--workers``);
- `exoopt.cli.report` -- what a command prints: notices, warnings, progress bars and the
  result (``print_result``, text or JSON), the same for every command;
- `exoopt.cli.exo_options` -- the exoskeleton's option groups (``add_model_options``,
  ``add_task_options``, ``add_collision_options``, ``add_sample_options``, ...) and their
  converters (``design_from_text``, ``task_from_args``, ``collision_from_args``, ...); the
  model's options go through `exoopt.model_options.ModelOptions`, the builder problem files
  use too (``model_options_from_args``);
- `exoopt.cli.cable_options` -- the cable rehabilitator's option groups (layout, poses,
  tension bounds, the arm's load, interference), each declared once;
- `exoopt.cli.options` -- every name of these four, gathered;
- `exoopt.cli.problem` -- ``--problem`` TOML files giving option defaults;
- one module per command: `exoopt.cli.rom`, `exoopt.cli.samples`,
  `exoopt.cli.grid`, `exoopt.cli.cable`, `exoopt.cli.tensions`.

Adding a command
----------------
Write ``exoopt/cli/<name>.py`` defining

- ``NAME = "<name>"``;
- optionally ``MECHANISM = "exo"`` or ``"cable"``: a ``--problem`` file describing the other
  mechanism is refused;
- optionally ``PROBLEM_KEYS``, the problem-file keys that are not options but that the command
  applies itself (``("constraints",)`` for ``rom``); every other key of a ``--problem`` file
  that is not one of its options is named in a warning (the command does not apply it), unless
  ``WHOLE_PROBLEM = True`` (the command runs the whole problem, as ``grid``);
- optionally ``INPUT_FILES`` and ``OUTPUT_FILES``, tuples of the destinations of the options
  naming files read and written: an output that is an input of the same run, or two outputs
  naming one file, is refused before the command runs;
- ``add_parser(subparsers) -> ArgumentParser``: ``p = subparsers.add_parser(NAME, help=…)``,
  then the shared option groups (`exoopt.cli.parser`, `exoopt.cli.exo_options`,
  `exoopt.cli.cable_options`) and the command's own options
  (give every option a help text: its default is shown after it), and ``return p``;
- ``run(args) -> int``: check every value first (raise `exoopt.csvfiles.InputError`),
  then work, print the result on stdout and return the exit status;

then import the module below and add it to `COMMANDS`. That is all: parsing,
``--problem`` files, error messages and exit statuses are handled here.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence
from typing import Any, Protocol

from exoopt import __version__
from exoopt.cli import cable, certify, grid, optimize, rom, samples, show, tensions
from exoopt.cli.parser import Parser, refuse_overwriting_inputs
from exoopt.cli.problem import apply_problem
from exoopt.cli.report import drop_warnings, flush_warnings
from exoopt.csvfiles import InputError
from exoopt.fileio import ReadError, forget_pipes


class Command(Protocol):
    """What a command module provides (see the package docstring)."""

    NAME: str

    def add_parser(self, subparsers: Any) -> argparse.ArgumentParser: ...

    def run(self, args: argparse.Namespace) -> int: ...


#: The commands, in the order ``exoopt --help`` lists them. A new command is one module and one entry here.
COMMANDS: tuple[Command, ...] = (rom, certify, samples, grid, optimize, cable, tensions, show)

#: The command run by a bare ``exoopt``.
DEFAULT_COMMAND = "rom"


def _build() -> tuple[Parser, dict[str, argparse.ArgumentParser]]:
    p = Parser(prog="exoopt", description="Optimal design of wearable shoulder robots.")
    p.add_argument("--version", action="version", version=f"exoopt {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=Parser)
    return p, {c.NAME: c.add_parser(sub) for c in COMMANDS}


def build_parser() -> argparse.ArgumentParser:
    """The ``exoopt`` argument parser with every command of `COMMANDS`."""
    return _build()[0]


def given_on_command_line(subparser: argparse.ArgumentParser, args: Sequence[str]) -> set[str]:
    """Destinations of the options present in ``args`` (a command's arguments, already parsed once).

    Parses ``args`` again with every default suppressed, so only what was typed remains.
    """
    saved = [(act, act.default) for act in subparser._actions]
    saved_defaults = dict(subparser._defaults)
    try:
        for act, _ in saved:
            act.default = argparse.SUPPRESS
        subparser._defaults.clear()
        ns = subparser.parse_args(list(args))
    finally:
        for act, default in saved:
            act.default = default
        subparser._defaults.update(saved_defaults)
    return set(vars(ns))


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``exoopt``; returns the exit status (2 on bad input, 1 on a closed stdout).

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after the program name; ``sys.argv[1:]`` by default, and
        ``[DEFAULT_COMMAND]`` when empty. ``--help`` and ``--version`` print and raise
        `SystemExit` (status 0), as argparse does.
    """
    parser, subparsers = _build()
    runs = {c.NAME: c.run for c in COMMANDS}
    args_list = list(sys.argv[1:] if argv is None else argv)
    drop_warnings()
    forget_pipes()
    if sys.stdout is None or sys.stdout.closed:  # started with stdout closed: the answer would be lost
        print("exoopt: error: standard output is closed: the result would be lost", file=sys.stderr)
        return 1
    try:
        if not args_list:
            args_list = [DEFAULT_COMMAND]
        a = parser.parse_args(args_list)
        cmdline = given_on_command_line(subparsers[a.command], args_list[1:]) if a.command in subparsers else set()
        from_file: set[str] = set()
        if getattr(a, "problem", None):
            known = {d for sp in subparsers.values() if isinstance(sp, Parser) for d in sp.option_defaults}
            mechanism = getattr(next(c for c in COMMANDS if c.NAME == a.command), "MECHANISM", None)
            module = next(c for c in COMMANDS if c.NAME == a.command)
            a, from_file = apply_problem(
                parser,
                subparsers[a.command],
                args_list,
                a.problem,
                known,
                mechanism,
                report_unused=not getattr(module, "WHOLE_PROBLEM", False),
                applied=frozenset(getattr(module, "PROBLEM_KEYS", ())),
            )
        a._cmdline = cmdline
        a._given = cmdline | from_file
        if a.command in runs:
            command = next(c for c in COMMANDS if c.NAME == a.command)
            refuse_overwriting_inputs(a, getattr(command, "INPUT_FILES", ()), getattr(command, "OUTPUT_FILES", ()))
            status = runs[a.command](a)
            flush_warnings()
            return status
        parser.print_help()
        return 2
    except (InputError, ReadError) as exc:
        drop_warnings()
        print(f"exoopt: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # a second SIGINT/SIGTERM (or one outside a checkpointed run)
        drop_warnings()
        signum = int(getattr(exc, "signum", signal.SIGINT))
        print(f"exoopt: stopped at once by {signal.Signals(signum).name}", file=sys.stderr)
        return 128 + signum
    except ValueError as exc:  # a damaged checkpoint or a bad user constraint found while working: one line
        from exoopt.optimize.core.codec import CheckpointError
        from exoopt.optimize.core.schema import ProblemError

        if not isinstance(exc, CheckpointError | ProblemError):
            raise
        drop_warnings()
        print(f"exoopt: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        if isinstance(exc, BrokenPipeError):
            return 1
        where = f" {exc.filename!r}" if exc.filename else ""
        print(f"exoopt: error: cannot write{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2


__all__ = ["COMMANDS", "Command", "build_parser", "main"]

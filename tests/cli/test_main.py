"""The ``exoopt`` entry point: default command, exit statuses, ``--version`` and ``--help``."""

import re
import subprocess
import sys

import pytest

from exoopt.cli import COMMANDS, build_parser, main
from exoopt.cli.parser import Parser
from tests.cli.helpers import run


def test_default_main_job(capsys):
    rc, out, _ = run([], capsys)
    assert rc == 0 and out.startswith("ROM ")


def test_subprocess_exit_status_and_no_traceback(tmp_path):
    out = tmp_path / "per.csv"
    p = subprocess.run(
        [sys.executable, "-m", "exoopt", "rom", "--design=0,0,0,0,0", "--per-sample", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert p.returncode == 2
    assert (
        p.stderr.strip().startswith("exoopt: error:") and "a1=0" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    )
    assert not out.exists()


def test_version(capsys):
    from exoopt import __version__

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out == f"exoopt {__version__}\n"
    p = subprocess.run([sys.executable, "-m", "exoopt.cli", "--version"], capture_output=True, text=True, check=False)
    assert p.returncode == 0 and p.stdout == f"exoopt {__version__}\n"


def command_parser(command):
    """A fresh parser of one command module, as ``exoopt`` builds it."""
    sub = Parser(prog="exoopt").add_subparsers(dest="command", parser_class=Parser)
    return command.add_parser(sub)


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: c.NAME)
def test_help_shows_defaults(command, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "1000")
    with pytest.raises(SystemExit) as exc:
        main([command.NAME, "--help"])
    text = capsys.readouterr().out
    assert exc.value.code == 0
    shown = {k: v for k, v in command_parser(command).option_defaults.items() if isinstance(v, str)}
    entries = [" ".join(e.split()) for e in re.split(r"\n(?=  -)", text)]  # one per option
    for dest, value in shown.items():
        entry = next(e for e in entries if e.startswith("--" + dest.replace("_", "-") + " "))
        assert f"(default: {value})" in entry


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: c.NAME)
def test_help_every_option_names_its_default(command):
    import argparse

    for act in command_parser(command)._actions:
        if isinstance(act, argparse._HelpAction):
            continue
        assert "default" in (act.help or ""), f"exoopt {command.NAME} {act.option_strings or act.dest}: {act.help!r}"


def test_every_command_registered():
    listed = build_parser().format_help()
    for c in COMMANDS:
        p = command_parser(c)
        assert p.prog.endswith(" " + c.NAME) and c.NAME in listed and callable(c.run)


def test_broken_pipe_exit_status(monkeypatch, capsys):
    from exoopt.cli import samples

    def closed(_args):
        raise BrokenPipeError

    monkeypatch.setattr(samples, "run", closed)
    assert main(["samples"]) == 1

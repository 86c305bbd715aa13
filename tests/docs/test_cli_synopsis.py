"""Every command synopsis in the docs lists every option of the command (the parser is the source)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from exoopt.cli import build_parser

ROOT = Path(__file__).resolve().parents[2]


def _subparsers():
    parser = build_parser()
    action = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return action.choices


def _synopses() -> list[tuple[str, str, str]]:
    """``(page, command, text)`` of each text code block that starts ``exoopt COMMAND``."""
    out = []
    for page in sorted((ROOT / "docs").rglob("*.md")):
        text = page.read_text(encoding="utf-8")
        for block in re.findall(r"^```(?:text)?\n(exoopt .*?)^```", text, flags=re.M | re.S):
            command = block.split()[1]
            if "[--" in block:  # a synopsis (examples are commands without brackets)
                out.append((str(page.relative_to(ROOT)), command, block))
    return out


def test_synopses_are_found():
    commands = {c for _, c, _ in _synopses()}
    assert {"rom", "certify", "grid", "optimize", "cable", "tensions", "show"} <= commands


@pytest.mark.parametrize("page, command, text", _synopses(), ids=lambda v: str(v).split("\n")[0][:40])
def test_synopsis_lists_every_option(page, command, text):
    sub = _subparsers()[command]
    options = {s for a in sub._actions for s in a.option_strings if s.startswith("--") and s != "--help"}
    # one synopsis may cover one form of a command (with or without a problem file): the union must be complete
    blocks = [t for p, c, t in _synopses() if p == page and c == command]
    missing = sorted(o for o in options if not any(re.search(re.escape(o) + r"(?![\w-])", t) for t in blocks))
    assert not missing, f"{page}: the synopsis of exoopt {command} leaves out {missing}"

"""Text a user reads names the papers by their authors, never by project shorthand or a local path."""

from __future__ import annotations

import ast
import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: "seed 000", "Seed 001", "seed-000": the shorthand (file names such as seed000_task_A.toml may stay).
SHORTHAND = re.compile(r"\bseeds?[ -]00[01]\b|/work/shared|shared/seeds", re.IGNORECASE)


def _user_texts() -> list[tuple[str, str]]:
    texts = [(str(p.relative_to(ROOT)), p.read_text(encoding="utf-8")) for p in sorted((ROOT / "docs").rglob("*.md"))]
    texts.append(("README.md", (ROOT / "README.md").read_text(encoding="utf-8")))
    for p in sorted((ROOT / "problems").glob("*.toml")):
        texts.append((str(p.relative_to(ROOT)), tomllib.loads(p.read_text(encoding="utf-8")).get("description", "")))
    for p in sorted((ROOT / "exoopt").rglob("*.py")):  # docstrings (the API reference) and string literals (output)
        tree = ast.parse(p.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                texts.append((f"{p.relative_to(ROOT)}:{node.lineno}", node.value))
    return texts


def test_the_shorthand_detector_finds_the_shorthand():
    assert SHORTHAND.search("as in seed 000's GA") and SHORTHAND.search("(Seed-001)")
    assert not SHORTHAND.search("problems/seed000_task_A.toml, --seed 0, seed=001")


def test_no_shorthand_for_the_papers():
    found = [
        f"{where}: {text[max(0, m.start() - 40) : m.end() + 40]!r}"
        for where, text in _user_texts()
        for m in SHORTHAND.finditer(text)
    ]
    assert not found, "\n".join(found)


def test_cli_help_names_the_papers_by_authors():
    from exoopt.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    helps = [" ".join(p.format_help().split()) for p in [parser, *sub.choices.values()]]
    for text in helps:
        assert SHORTHAND.search(text) is None, text
    assert any("Carmichael & Liu" in t for t in helps) and any("Mustafa et al." in t for t in helps)

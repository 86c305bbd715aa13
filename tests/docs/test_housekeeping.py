"""The version a user sees is one: pyproject, `exoopt --version`, CHANGELOG.md, CITATION.cff."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

from exoopt import __version__
from exoopt.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_version_everywhere(capsys):
    version = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["version"]
    assert __version__ == version
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0 and capsys.readouterr().out.strip() == f"exoopt {version}"
    newest = re.search(r"^## (\S+)", (ROOT / "CHANGELOG.md").read_text(encoding="utf-8"), flags=re.M)
    assert newest is not None and newest.group(1) == version
    cff = re.search(r'^version: "([^"]+)"', (ROOT / "CITATION.cff").read_text(encoding="utf-8"), flags=re.M)
    assert cff is not None and cff.group(1) == version


def test_licence_file_matches_the_package_metadata():
    licence = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["license"]
    assert licence == "MIT" and (ROOT / "LICENSE").read_text(encoding="utf-8").startswith("MIT License")

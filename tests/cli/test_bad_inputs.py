"""The bad-input corpus: every refused input of the command line, run by one parametrised test.

Each case must end with exit status 2, exactly one line on stderr that starts with
``exoopt: error:`` and names the offending file or option, no traceback (an exception leaving
:func:`exoopt.cli.main` fails the case), and no file changed, created or removed: every file
of the case's folder, and of the repository's ``problems/`` and ``examples/`` folders, is
checksummed before and after.

Format
------
The cases are the ``[[case]]`` tables of ``tests/cli/bad_inputs/cases.toml``, one per
defect, in any order::

    [[case]]
    id = "rom-binary-problem"                      # unique, shown by pytest
    args = ["rom", "--problem", "binary.toml"]     # the command line after ``exoopt``
    names = "'binary.toml' is a binary file"       # text the one error line must contain

Optional keys:

- ``setup``: a table ``{path = "text"}`` of files written into the case's folder before the
  run (to make folders, e.g. an ``--out`` holding another run's results:
  ``setup = {"old/result.json" = "{}"}``);
- ``skip``: a reason; the case is listed but not run (for a defect whose fix has not landed).

Every case runs in a fresh copy of ``tests/cli/bad_inputs/files/`` as the current folder,
so ``args`` name its files by relative paths. ``{problems}`` and ``{examples}`` in an
argument become the repository's folders of those names. To add a case: put any input
files it needs into ``files/`` (binary files too) and append a ``[[case]]`` table.
"""

from __future__ import annotations

import hashlib
import shutil
import tomllib
from pathlib import Path

import pytest

from exoopt.cli import main

HERE = Path(__file__).parent / "bad_inputs"
REPO = Path(__file__).parents[2]
CASES = tomllib.loads((HERE / "cases.toml").read_text(encoding="utf-8"))["case"]
WATCHED = (REPO / "problems", REPO / "examples")


def _snapshot(*folders: Path) -> dict[str, str]:
    """``{path: sha256}`` of every file below ``folders`` (``"folder"`` for a folder)."""
    out = {}
    for folder in folders:
        for p in sorted(folder.rglob("*")):
            if "__pycache__" in p.parts:
                continue
            out[str(p)] = hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "folder"
    return out


def test_corpus_is_well_formed():
    ids = [c["id"] for c in CASES]
    assert len(ids) == len(set(ids)), "duplicate case ids"
    for c in CASES:
        assert set(c) <= {"id", "args", "names", "setup", "skip"}, c["id"]
        assert isinstance(c["args"], list) and all(isinstance(x, str) for x in c["args"]), c["id"]
        assert isinstance(c["names"], str) and c["names"], c["id"]


@pytest.mark.parametrize("case", CASES, ids=[c["id"] for c in CASES])
def test_bad_input_is_refused(case, tmp_path, monkeypatch, capsys):
    if "skip" in case:
        pytest.skip(case["skip"])
    work = tmp_path / "case"
    shutil.copytree(HERE / "files", work)
    for rel, text in case.get("setup", {}).items():
        target = work / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text)
    monkeypatch.chdir(work)
    args = [
        x.replace("{problems}", str(REPO / "problems")).replace("{examples}", str(REPO / "examples"))
        for x in case["args"]
    ]
    before = _snapshot(work, *WATCHED)
    rc = main(args)
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert rc == 2, f"exit status {rc}; stderr: {err}"
    assert len(lines) == 1, f"stderr is not one line: {err}"
    assert lines[0].startswith("exoopt: error: "), lines[0]
    assert case["names"] in lines[0], f"{case['names']!r} not in {lines[0]!r}"
    assert "Traceback" not in err
    assert _snapshot(work, *WATCHED) == before, "a file was changed, created or removed"

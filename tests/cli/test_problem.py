"""``--problem`` files."""

import json
from pathlib import Path

import pytest

from exoopt.cli import main

PROBLEMS = Path(__file__).parents[2] / "problems"


@pytest.mark.parametrize("path", sorted(PROBLEMS.glob("*.toml")), ids=lambda p: p.name)
def test_problem_files_run(path, capsys):
    command = "cable" if path.name.startswith("seed001") else "rom"
    extra = ["--n", "6"] if command == "cable" else []
    assert main([command, "--problem", str(path), "--json", *extra]) == 0
    out = json.loads(capsys.readouterr().out)
    assert ("rom_percent" in out) if command == "rom" else ("wmi" in out)


def test_problem_values_and_override(capsys):
    path = str(PROBLEMS / "seed000_task_A.toml")
    main(["rom", "--problem", path, "--json"])
    d = json.loads(capsys.readouterr().out)
    assert d["task"] == "A" and d["eps"] == 0.3 and d["design"]["a0x"] == 90.0
    main(["rom", "--problem", path, "--eps", "0.1", "--json"])
    assert json.loads(capsys.readouterr().out)["eps"] == 0.1


def test_bad_problem_file(tmp_path, capsys):
    f = tmp_path / "p.toml"
    f.write_text('colour = "red"\n')
    assert main(["rom", "--problem", str(f)]) == 2
    assert "unknown key 'colour'" in capsys.readouterr().err
    f.write_text("design = [1, 2\n")
    assert main(["rom", "--problem", str(f)]) == 2
    assert "not valid TOML" in capsys.readouterr().err


EXO_TABLES = """
[bounds]
a0x = [0, 90]
a2 = [20, 160]

[objective]
maximize = "rom"

[require]
reached_percent = 90

[optimizer]
method = "ga"
"""

CABLE_TABLES = """
[bounds]
r1 = [200, 400]

[objective]
maximize = "wmi"

[optimizer]
method = "complex"
"""


def test_optimisation_tables_skipped_by_rom(tmp_path, capsys):
    f = tmp_path / "opt.toml"
    f.write_text('description = "task A"\ndesign = [90.0, 31.2, 59.6, 63.4, -39.8]\ntask = "A"\n' + EXO_TABLES)
    assert main(["rom", "--problem", str(f), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["task"] == "A" and d["design"]["a0x"] == 90.0


def test_optimisation_tables_skipped_by_cable(tmp_path, capsys):
    f = tmp_path / "opt.toml"
    f.write_text('layout = "3-3"\nr1 = 398.0\n' + CABLE_TABLES)
    assert main(["cable", "--problem", str(f), "--n", "6", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["cables"][0]["base"][0] == 398.0


@pytest.mark.parametrize("command, tables", [("rom", EXO_TABLES), ("cable", "layout = '3-3'\n" + CABLE_TABLES)])
def test_unknown_key_beside_optimisation_tables(tmp_path, command, tables, capsys):
    f = tmp_path / "opt.toml"
    f.write_text("colour = 'red'\n" + tables)
    assert main([command, "--problem", str(f)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(f) in err and "unknown key 'colour'" in err


def test_invalid_optimisation_table_refused_by_rom(tmp_path, capsys):
    f = tmp_path / "opt.toml"
    f.write_text("[objective]\nmaximise = 'rom'\n")
    assert main(["rom", "--problem", str(f)]) == 2
    assert "objective.maximise: unknown key" in capsys.readouterr().err

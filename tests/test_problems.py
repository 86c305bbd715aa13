import json
from pathlib import Path

import pytest

from exoopt.cli import main

PROBLEMS = Path(__file__).parent.parent / "problems"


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
    assert "unknown option 'colour'" in capsys.readouterr().err
    f.write_text("design = [1, 2\n")
    assert main(["rom", "--problem", str(f)]) == 2
    assert "not valid TOML" in capsys.readouterr().err

"""``exoopt grid``."""

import csv
import json

import pytest

from tests.cli.helpers import run


def test_grid_command(tmp_path, capsys):
    out = tmp_path / "grid.csv"
    rc, text, err = run(["grid", "--step", "30", "--top", "3", "--json", "--out", str(out)], capsys)
    d = json.loads(text)
    assert rc == 0 and "grid:" in err
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == d["n_designs"] == 5 * 2 * 5 * 5 * 3
    roms = sorted((float(r["rom_percent"]) for r in rows), reverse=True)
    assert [b["rom_percent"] for b in d["best"]] == pytest.approx(roms[:3], abs=1e-4)
    b = d["best"][0]["design"]
    _, single, _ = run(["rom", "--design=" + ",".join(str(v) for v in b.values()), "--json"], capsys)
    assert json.loads(single)["rom_percent"] == pytest.approx(d["best"][0]["rom_percent"])
    rc, _, err = run(["grid", "--step", "0.5"], capsys)
    assert rc == 2 and "--step 0.5" in err


def test_grid_honours_clearance(capsys):
    import json

    from tests.cli.helpers import run as run_cli

    _, out0, _ = run_cli(["grid", "--step", "45", "--json"], capsys)
    _, out5, _ = run_cli(["grid", "--step", "45", "--clearance", "5", "--json"], capsys)
    a, b = json.loads(out0), json.loads(out5)
    assert b["clearance"] == 5.0 and b["best"][0]["rom_percent"] < a["best"][0]["rom_percent"]


def test_grid_text_has_column_names(capsys):
    rc, text, _ = run(["grid", "--step", "45", "--top", "2"], capsys)
    lines = text.splitlines()
    assert rc == 0 and lines[1].split() == ["a0x,a0y,a1,a2,a3", "(deg)", "rom_percent"]
    assert len(lines[2].split()[0].split(",")) == 5


def test_grid_progress_bar_on_a_terminal(capsys, monkeypatch):
    import sys

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    rc, _, err = run(["grid", "--step", "45"], capsys)
    assert rc == 0 and "/256 [" in err and "design/s" in err
    rc, _, err = run(["grid", "--step", "45", "--json"], capsys)
    assert rc == 0 and "/256 [" not in err and "exoopt: grid: 256 designs" in err


def test_grid_problem_checkpoint_and_resume(tmp_path, capsys):
    from tests.test_parallel import small_problem

    f = str(small_problem(tmp_path))
    base = ["grid", f, "--step", "45", "--top", "2", "--json", "--scheduler", "serial"]
    rc, plain, _ = run(base, capsys)
    rc2, first, _ = run([*base, "--checkpoint", str(tmp_path / "ck"), "--out", str(tmp_path / "a.csv")], capsys)
    assert rc == rc2 == 0 and (tmp_path / "ck" / "checkpoint.json").is_file()
    rc, again, _ = run([*base, "--resume", str(tmp_path / "ck"), "--out", str(tmp_path / "b.csv")], capsys)
    assert rc == 0 and json.loads(again)["best"] == json.loads(first)["best"] == json.loads(plain)["best"]
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()
    rc, _, err = run([*base, "--resume", str(tmp_path / "ck")], capsys)  # without --out: other settings
    assert rc == 2 and "csv is True in the checkpoint, False here" in err and err.count("\n") == 1


def test_builtin_grid_stops_and_resumes_by_block(tmp_path, capsys, monkeypatch):
    import signal

    import exoopt.cli.grid as grid
    from exoopt.optimize.checkpoint import request_stop

    monkeypatch.setattr(grid, "GRID_BLOCK", 50)  # the 256 designs of the 45 deg grid in 6 blocks
    real, calls = grid.grid_block, []

    def block(model, G):
        calls.append(len(G))
        if len(calls) == 2:
            request_stop(signal.SIGINT)  # as Ctrl-C after the second block
        return real(model, G)

    base = ["grid", "--step", "45", "--top", "3", "--json"]
    rc, plain, _ = run(base, capsys)
    ck = str(tmp_path / "ck")
    monkeypatch.setattr(grid, "grid_block", block)
    rc, out, err = run([*base, "--checkpoint", ck], capsys)
    assert rc == 130 and out == "" and f"continue with --resume {ck}" in err and len(calls) == 2
    monkeypatch.setattr(grid, "grid_block", lambda model, G: calls.append(len(G)) or real(model, G))
    rc, again, _ = run([*base, "--resume", ck], capsys)
    assert rc == 0 and json.loads(again)["best"] == json.loads(plain)["best"]
    assert len(calls) == 6 and sum(calls) == 256  # the remaining four blocks only, none twice
    rc, _, err = run([*base, "--resume", ck, "--eps", "0.1"], capsys)
    assert rc == 2 and "in the checkpoint" in err and err.count("\n") == 1

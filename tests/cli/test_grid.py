"""``exoopt grid``."""

import csv
import json

import numpy as np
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
    import exoopt.optimize.search.sampling as sampling
    from exoopt.optimize.core.signals import request_stop

    monkeypatch.setattr(grid, "GRID_BLOCK", 50)  # the 256 designs of the 45 deg grid in 6 blocks
    real, calls = sampling._sample_block, []  # the grid stage's work item: one block

    def block(problem, item):
        calls.append(len(item[0]))
        if len(calls) == 2:
            request_stop(signal.SIGINT)  # as Ctrl-C after the second block
        return real(problem, item)

    base = ["grid", "--step", "45", "--top", "3", "--json"]
    rc, plain, _ = run(base, capsys)
    ck = str(tmp_path / "ck")
    monkeypatch.setattr(sampling, "_sample_block", block)
    rc, out, err = run([*base, "--checkpoint", ck], capsys)
    assert rc == 130 and out == "" and f"continue with --resume {ck}" in err and len(calls) == 2
    monkeypatch.setattr(
        sampling, "_sample_block", lambda problem, item: calls.append(len(item[0])) or real(problem, item)
    )
    rc, again, _ = run([*base, "--resume", ck], capsys)
    assert rc == 0 and json.loads(again)["best"] == json.loads(plain)["best"]
    assert len(calls) == 6 and sum(calls) == 256  # the remaining four blocks only, none twice
    rc, _, err = run([*base, "--resume", ck, "--eps", "0.1"], capsys)
    assert rc == 2 and "in the checkpoint" in err and err.count("\n") == 1


def test_grid_sizes_counted_without_building(tmp_path):
    """The size check counts a grid's designs from its bounds and step (no allocation): the count
    is the length of the grid built, for the built-in grid and a problem's alike."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from exoopt.exo.design import design_grid, design_grid_size
    from exoopt.grids import grid_size
    from exoopt.optimize.search.sampling import grid_points

    class P:  # a problem's bounds are all grid_points reads
        def __init__(self, lower, upper):
            self.lower, self.upper, self.n_free = np.array(lower), np.array(upper), len(lower)

    @settings(max_examples=60, deadline=None)
    @given(
        st.lists(
            st.tuples(st.floats(-200, 200, allow_nan=False), st.floats(0, 50, allow_nan=False)), min_size=1, max_size=3
        ),
        st.floats(0.5, 60, allow_nan=False),
    )
    def check(bounds, step):
        p = P([lo for lo, _ in bounds], [lo + w for lo, w in bounds])
        G = grid_points(p, step)
        assert grid_size(p.lower, p.upper, step) == len(G)
        assert G.shape == (len(G), p.n_free)
        assert np.all(G >= p.lower - 1e-12) and np.all(G <= p.upper + 1e-9)

    check()
    for step in (10.0, 15.0, 30.0, 45.0, 7.5):
        assert design_grid_size(step) == len(design_grid(step))
    assert design_grid_size(10.0) == 110_250


def test_grid_order_is_itertools_product():
    """The grid lists designs as nested loops (the last variable fastest), as Carmichael & Liu's exhaustive search."""
    import itertools

    from exoopt.exo.design import BOUNDS_DEG, PARAMETER_NAMES, design_grid

    axes = [np.arange(BOUNDS_DEG[n][0], BOUNDS_DEG[n][1] + 1e-9, 30.0) for n in PARAMETER_NAMES]
    assert np.array_equal(design_grid(30.0), np.array(list(itertools.product(*axes)), float))


def test_long_grid_reports_progress_off_a_terminal(capsys, monkeypatch):
    """Off a terminal (no bar), a grid longer than a few seconds prints a progress line now and then."""
    import exoopt.cli.grid as grid

    monkeypatch.setattr(grid, "PROGRESS_EVERY_S", 0.0)
    monkeypatch.setattr(grid, "GRID_BLOCK", 50)
    rc, _, err = run(["grid", "--step", "45", "--top", "1"], capsys)
    lines = [x for x in err.splitlines() if "designs done" in x]
    assert rc == 0 and len(lines) >= 3 and lines[-1].startswith("exoopt: grid: ")
    rc, _, err = run(["grid", "--step", "45", "--top", "1", "--json"], capsys)
    assert rc == 0 and "designs done" not in err


def test_problem_grid_crosses_its_real_block_size(tmp_path, capsys):
    """GRID_BLOCK (20,000 designs) at its real value: a 21,904-design grid is two blocks whose rows
    are those of evaluating every design one block-free call at a time, in the grid's order."""
    from exoopt.cli.grid import GRID_BLOCK
    from exoopt.optimize import Problem
    from exoopt.optimize.search.sampling import grid_points

    f = tmp_path / "p.toml"
    f.write_text(
        'design = [71.5, 32.3, 63.8, 71.1, -25.7]\nmode = 2\nn_samples = 300\nsampler = "random"\n'
        "[bounds]\na1 = [20.0, 160.0]\na2 = [20.0, 160.0]\n[objective]\nmaximize = 'rom'\n"
    )
    out = tmp_path / "all.csv"
    rc, text, _ = run(["grid", str(f), "--step", "0.95", "--out", str(out), "--json", "--top", "3"], capsys)
    p = Problem.from_toml(f)
    G = grid_points(p, 0.95)
    assert GRID_BLOCK == 20_000 and len(G) == 148 * 148 > GRID_BLOCK  # two blocks
    rows = list(csv.DictReader(out.open()))
    assert rc == 0 and json.loads(text)["n_evaluated"] == len(rows) == len(G)
    ref = np.concatenate([p.evaluate(G[i : i + 500]).objective for i in range(0, len(G), 500)])
    got = np.array([[float(r["a1"]), float(r["a2"]), float(r["objective"])] for r in rows])
    np.testing.assert_allclose(got[:, :2], G, rtol=0, atol=5e-7)  # in the grid's order
    np.testing.assert_allclose(got[:, 2], ref, rtol=1e-6)  # the CSV's 6 significant digits

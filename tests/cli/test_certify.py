"""``exoopt certify``: the JSON contract, the files it writes and its refusals."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from exoopt.exo.certify import STATUS_NAMES
from exoopt.human.rom import human_feasibility, humerus_matrix
from tests.cli.helpers import run
from tests.pictures import assert_picture

FAST = ["--time", "3", "--n-samples", "3000"]


def test_json_contract_and_bounds(capsys):
    rc, out, _ = run(["certify", *FAST, "--eps", "0.1", "--json"], capsys)
    assert rc == 0
    d = json.loads(out)
    assert 0 <= d["rom_lower"] < d["rom_upper"] <= 100
    assert d["stopped"] in ("time", "width")
    assert sum(d["volumes"].values()) == pytest.approx(1.0, abs=1e-9)  # the humerus-angle chart's volumes are exact
    assert set(d["volumes"]) == set(STATUS_NAMES) == set(d["n_cells_by_class"])
    assert sum(d["n_cells_by_class"].values()) == d["n_cells"]
    assert d["chart"] == "humerus-angles" and d["form"] == "natural" and d["eps"] == 0.1


def test_cells_counterexamples_and_plot(tmp_path, capsys):
    cells, ce, png = tmp_path / "cells.csv", tmp_path / "ce.csv", tmp_path / "cells.png"
    args = ["certify", *FAST, "--cells", str(cells), "--counterexamples", str(ce), "--n-counterexamples", "5"]
    rc, out, _ = run([*args, "--plot", str(png), "--json"], capsys)
    assert rc == 0
    d = json.loads(out)
    rows = list(csv.DictReader(cells.open()))
    assert len(rows) == d["n_cells"]
    assert list(rows[0]) == ["phi_a_lo", "phi_a_hi", "phi_f_lo", "phi_f_hi", "phi_r_lo", "phi_r_hi", "status"]
    assert {r["status"] for r in rows} <= set(STATUS_NAMES)
    lo = np.array([[float(r[f"{c}_lo"]) for c in ("phi_a", "phi_f", "phi_r")] for r in rows])
    hi = np.array([[float(r[f"{c}_hi"]) for c in ("phi_a", "phi_f", "phi_r")] for r in rows])
    # the cells tile the chart: their exact Haar measures sum to 1
    vol = (np.sin(hi[:, 1]) - np.sin(lo[:, 1])) * (hi[:, 0] - lo[:, 0]) * (hi[:, 2] - lo[:, 2]) / (8 * np.pi**2)
    assert vol.sum() == pytest.approx(1.0, abs=1e-12)
    # not_human cells: no rotation at their centres is human-feasible
    nh = np.array([r["status"] == "not_human" for r in rows])
    c = (lo[nh] + hi[nh]) / 2
    assert not human_feasibility(humerus_matrix(c[:, 0], c[:, 1], c[:, 2])).feasible.any()
    found = list(csv.DictReader(ce.open()))
    assert 1 <= len(found) == d["n_counterexamples"] <= 5
    for r in found:
        R = humerus_matrix(*np.radians([float(r["phi_a"]), float(r["phi_f"]), float(r["phi_r"])]))
        assert human_feasibility(R[None]).feasible[0]
        assert float(r["margin"]) <= 0 and r["cell_status"] in ("unreached", "undecided")
    assert_picture(png)


def test_rotation_vector_chart_writes_v_columns(tmp_path, capsys):
    cells = tmp_path / "cells.csv"
    rc, _, _ = run(["certify", "--time", "1", "--chart", "rotation-vector", "--cells", str(cells)], capsys)
    assert rc == 0
    assert next(csv.reader(cells.open()))[:6] == ["v1_lo", "v1_hi", "v2_lo", "v2_hi", "v3_lo", "v3_hi"]


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--width", "-1"], "--width '-1'"),
        (["--width", "nan"], "--width"),
        (["--time", "inf"], "--time"),
        (["--tolerance", "11"], "--tolerance '11'"),
        (["--n-counterexamples", "3"], "--n-counterexamples takes --counterexamples"),
        (["--chart", "euler"], "--chart"),
        (["--plot", "x.jpg"], "--plot"),
    ],
)
def test_bad_options_are_one_line(args, names, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, _, err = run(["certify", "--n-samples", "3000", *args], capsys)
    assert rc == 2
    err = err.strip().splitlines()
    assert len(err) == 1 and names in err[0]
    assert list(tmp_path.iterdir()) == []

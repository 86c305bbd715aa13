"""``exoopt cable --certify``: certified WMI bounds, the cells file and the refusals."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from exoopt.cable.certify import closure_at
from exoopt.cable.layout import layout_3_3
from tests.cli.helpers import run

RINGS = ["--layout", "3-3", "--r1", "398", "--r2", "103", "--d1", "148", "--d2", "96"]


def test_json_and_cells(tmp_path, capsys):
    cells = tmp_path / "cells.csv"
    rc, out, _ = run(["cable", *RINGS, "--certify", "--time", "6", "--cells", str(cells), "--json"], capsys)
    assert rc == 0
    d = json.loads(out)
    assert 0.0 <= d["wmi_lower"] <= d["wmi_upper"] <= 1.0
    assert d["wmi_lower"] - 0.01 <= d["wmi"] <= d["wmi_upper"] + 0.01  # the partition's estimate
    assert sum(d["volumes"].values()) == pytest.approx(1.0)
    rows = list(csv.DictReader(cells.open()))
    assert len(rows) == d["n_cells"] == sum(d["n_cells_by_class"].values())
    lo = np.radians([[float(r[f"{c}_lo"]) for c in ("phi", "theta", "sigma")] for r in rows])
    hi = np.radians([[float(r[f"{c}_hi"]) for c in ("phi", "theta", "sigma")] for r in rows])
    # degrees, tiling the box phi in [-180, 180], theta in [0, 140], sigma in [-90, 90] (eq. 6's volume)
    vol = (np.cos(lo[:, 1]) - np.cos(hi[:, 1])) * (hi[:, 0] - lo[:, 0]) * (hi[:, 2] - lo[:, 2])
    assert vol.sum() == pytest.approx((1 - np.cos(np.radians(140))) * 2 * np.pi * np.pi, rel=1e-9)
    status = np.array([r["status"] for r in rows])
    layout = layout_3_3(398, 103, 148, 96)
    decided = 0
    for name, closed in (("inside", True), ("outside", False)):
        idx = np.flatnonzero(status == name)
        decided += len(idx)
        mid = (lo[idx] + hi[idx]) / 2
        assert np.all(closure_at(layout, mid) == closed)
    assert decided > 0
    assert len(d["cables"]) == 6


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--certify", "--arm-mass", "2"], "--arm-mass is not taken with --certify"),
        (["--certify", "--poses", "p.csv"], "--poses is not taken with --certify"),
        (["--certify", "--width", "2"], "--width '2'"),
        (["--certify", "--time", "-1"], "--time '-1'"),
        (["--width", "0.1"], "--width is ignored without --certify"),
        (["--cells", "c.csv"], "--cells is ignored without --certify"),
    ],
)
def test_refusals_are_one_line(args, names, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.csv").write_text("phi,theta,sigma\n0,0,0\n")
    rc, _, err = run(["cable", *RINGS, *args], capsys)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and names in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.csv"]

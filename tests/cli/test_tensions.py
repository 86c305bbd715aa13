"""``exoopt tensions``."""

import csv
import json

import pytest

from tests.cli.helpers import run


def test_tensions(tmp_path, poses_csv, capsys):
    per = tmp_path / "t.csv"
    args = [
        "tensions",
        "--layout",
        "3-3",
        "--r1",
        "398",
        "--r2",
        "103",
        "--d1",
        "148",
        "--d2",
        "96",
        "--poses",
        poses_csv,
    ]
    load = ["--arm-mass", "2", "--arm-com", "150", "--tmin", "5", "--tmax", "300"]
    rc, out, _ = run(
        [
            *args,
            *load,
            "--per-pose",
            str(per),
            "--json",
        ],
        capsys,
    )
    d = json.loads(out)
    rows = list(csv.DictReader(per.open()))
    assert rc == 0 and d["n_poses"] == 30 and list(rows[0])[:6] == ["phi", "theta", "sigma", "feasible", "total", "t1"]
    assert len(rows[0]) == 11 and "poses" not in d and d["per_pose_file"] == str(per)
    assert sum(int(r["feasible"]) for r in rows) == d["n_feasible"]
    for r in rows:
        if int(r["feasible"]):
            t = [float(r[f"t{i}"]) for i in range(1, 7)]
            assert float(r["total"]) == pytest.approx(sum(t)) and min(t) >= 5 - 1e-9
    rc, out2, _ = run(
        [
            *args,
            *load,
            "--solver",
            "clarabel",
            "--json",
        ],
        capsys,
    )
    d2 = json.loads(out2)
    assert d2["n_feasible"] == d["n_feasible"] and len(d2["poses"]) == 30
    for r, p in zip(rows, d2["poses"], strict=True):
        assert float(r["phi"]) == pytest.approx(p["phi"]) and float(r["sigma"]) == pytest.approx(p["sigma"])
        assert bool(int(r["feasible"])) == p["feasible"]
        if p["feasible"]:
            assert sum(p["tensions"]) == pytest.approx(p["total"], rel=1e-6)
            assert p["total"] == pytest.approx(float(r["total"]), rel=1e-4)
    rc, out3, _ = run([*args, "--moment", "0,0,0", "--tmin", "1", "--tmax", "1000", "--norm", "2", "--json"], capsys)
    assert rc == 0 and json.loads(out3)["n_poses"] == 30


@pytest.mark.parametrize(
    ("text", "needle"), [("phi,theta\n1,2\n", "no column 'sigma'"), ("phi,theta,sigma\n1,nan,2\n", "not finite")]
)
def test_bad_poses_file(tmp_path, text, needle, capsys):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    per = tmp_path / "out.csv"
    rc, _, err = run(["tensions", "--poses", str(f), "--moment", "0,0,0", "--per-pose", str(per)], capsys)
    assert rc == 2 and needle in err and not per.exists()

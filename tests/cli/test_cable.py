"""``exoopt cable`` (and the layout options shared with ``exoopt tensions``)."""

import csv
import json

import numpy as np
import pytest

from tests.cli.helpers import run


def test_cable_json_contract(capsys):
    rc, out, _ = run(
        ["cable", "--layout", "3-3", "--r1", "398", "--r2", "103", "--d1", "148", "--d2", "96", "--n", "10", "--json"],
        capsys,
    )
    d = json.loads(out)
    assert rc == 0
    assert {"wmi", "gsci", "n_poses", "n_force_closure", "cables"} <= set(d)
    assert len(d["cables"]) == 6 and d["cables"][0]["base"] == [398.0, 0.0, -148.0]
    assert 0 < d["n_force_closure"] <= d["n_poses"]


def test_cable_wrench_feasible(capsys):
    base = ["cable", "--r1", "398", "--r2", "103", "--d1", "148", "--d2", "96", "--n", "8", "--json"]
    rc, out, _ = run([*base, "--arm-mass", "2", "--arm-com", "150", "--tmin", "1", "--tmax", "300"], capsys)
    d = json.loads(out)
    assert rc == 0 and 0 < d["wfi"] <= 1
    rc, _, err = run([*base, "--arm-mass", "2", "--tmin", "5", "--tmax", "1"], capsys)
    assert rc == 2 and "--tmin 5 N exceeds --tmax 1 N" in err


def test_cable_per_pose_and_plot(tmp_path, poses_csv, capsys):
    per = tmp_path / "pp.csv"
    png = tmp_path / "ws.png"
    rc, out, _ = run(
        ["cable", "--poses", poses_csv, "--per-pose", str(per), "--plot", str(png), "--n", "8", "--json"], capsys
    )
    assert rc == 0
    rows = list(csv.DictReader(per.open()))
    assert list(rows[0]) == ["phi", "theta", "sigma", "force_closure", "sci"] and len(rows) == 30
    assert sum(int(r["force_closure"]) for r in rows) == json.loads(out)["n_force_closure"]
    assert png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["cable", "--r1", "0"], "--r1=0"),
        (["cable", "--r2", "-5"], "--r2=-5"),
        (["cable", "--layout", "7-3"], "unknown layout '7-3'"),
        (["cable", "--layout", "3-3x"], "unknown layout"),
        (["cable", "--layout", "2-2"], "fewer than four"),
        (
            ["tensions", "--poses", "P", "--moment", "0,0,0", "--tmin", "10", "--tmax", "5"],
            "--tmin 10 N exceeds --tmax 5 N",
        ),
        (["tensions", "--poses", "P", "--arm-mass", "-1", "--arm-com", "100"], "--arm-mass -1"),
        (["tensions", "--poses", "P", "--moment", "0,0"], "--moment needs 3"),
    ],
)
def test_bad_cable_input(args, needle, poses_csv, capsys):
    args = [poses_csv if a == "P" else a for a in args]
    rc, out, err = run(args, capsys)
    assert rc == 2 and needle in err and err.count("\n") == 1 and out == ""


def test_user_layout_file(tmp_path, capsys):
    base = [[300 * np.cos(a), 300 * np.sin(a), -100] for a in np.radians([0, 90, 180, 270])]
    plat = [[100 * np.cos(a), 100 * np.sin(a), 150] for a in np.radians([45, 135, 225, 315])]
    f = tmp_path / "lay.json"
    f.write_text(json.dumps({"base": base, "platform": plat, "cables": [[0, 0], [1, 1], [2, 2], [3, 3]]}))
    rc, out, _ = run(["cable", "--layout", str(f), "--n", "6", "--json"], capsys)
    d = json.loads(out)
    assert rc == 0 and len(d["cables"]) == 4 and d["cables"][1]["platform"][2] == 150
    f.write_text(json.dumps({"base": base, "platform": plat, "cables": [[0, 0], [1, 1], [2, 2]]}))
    rc, _, err = run(["cable", "--layout", str(f)], capsys)
    assert rc == 2 and "3 cables cannot force-close" in err
    rc, _, err = run(["cable", "--layout", str(tmp_path / "missing.json")], capsys)
    assert rc == 2 and "cannot read layout file" in err


def test_cable_stiffness_feasible(tmp_path, capsys):
    base = ["cable", "--r1", "398", "--r2", "103", "--d1", "148", "--d2", "96", "--n", "8"]
    load = ["--arm-mass", "2", "--arm-com", "150", "--tmin", "5", "--tmax", "300"]
    png = tmp_path / "ws.png"
    rc, out, _ = run([*base, *load, "--min-stiffness", "150", "--plot", str(png), "--json"], capsys)
    d = json.loads(out)
    assert rc == 0 and 0 < d["sfi"] < d["wfi"] <= 1 and d["min_stiffness"] == 150 and d["k_prime"] == 10000
    assert png.stat().st_size > 10_000
    # a stiffer requirement holds on less of the workspace; softer cables hold less too
    rc, out, _ = run([*base, *load, "--min-stiffness", "300", "--json"], capsys)
    assert json.loads(out)["sfi"] < d["sfi"]
    rc, out, _ = run([*base, *load, "--min-stiffness", "150", "--k-prime", "5000", "--json"], capsys)
    assert json.loads(out)["sfi"] < d["sfi"]
    rc, out, _ = run([*base, *load, "--min-stiffness", "150"], capsys)
    assert rc == 0 and "sfi" in out and "WFI" in out
    rc, out, err = run([*base, "--min-stiffness", "150"], capsys)
    assert rc == 2 and "--min-stiffness needs the arm's load" in err and out == ""
    rc, _, err = run([*base, *load, "--min-stiffness", "x"], capsys)
    assert rc == 2 and "--min-stiffness" in err


def test_cable_text_line_shows_wfi(capsys):
    base = ["cable", "--r1", "398", "--r2", "103", "--d1", "148", "--d2", "96", "--n", "6"]
    rc, out, _ = run([*base, "--arm-mass", "2", "--tmin", "1", "--tmax", "300"], capsys)
    _, js, _ = run([*base, "--arm-mass", "2", "--tmin", "1", "--tmax", "300", "--json"], capsys)
    assert rc == 0 and f"WFI {json.loads(js)['wfi']:.3f}" in out
    _, out, _ = run(base, capsys)
    assert "WFI" not in out


def test_cable_poses_plot_draws_the_poses(tmp_path, poses_csv, capsys, monkeypatch):
    import exoopt.plotting as plotting

    seen = {}

    def spy(poses_deg, fc, sci, path, title=""):
        seen.update(poses=np.array(poses_deg), fc=np.array(fc))
        real(poses_deg, fc, sci, path, title)

    real = plotting.plot_cable_poses
    monkeypatch.setattr(plotting, "plot_cable_poses", spy)
    png = tmp_path / "poses.png"
    rc, out, _ = run(["cable", "--poses", poses_csv, "--plot", str(png), "--n", "6", "--json"], capsys)
    given = np.loadtxt(poses_csv, delimiter=",", skiprows=1)
    assert rc == 0 and png.read_bytes()[:4] == b"\x89PNG"
    assert np.allclose(seen["poses"], given) and int(seen["fc"].sum()) == json.loads(out)["n_force_closure"]

import csv
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from exoopt.cli import main
from exoopt.sampling import random_rotations


def run(args, capsys):
    rc = main(args)
    out = capsys.readouterr()
    return rc, out.out, out.err


def write(path, text):
    path.write_text(text)
    return str(path)


@pytest.fixture
def samples_csv(tmp_path):
    q = random_rotations(400, seed=3)
    q[5] *= 2.0
    lines = ["w,x,y,z"] + [",".join(f"{v:.17g}" for v in r) for r in q]
    return write(tmp_path / "s.csv", "\n".join(lines) + "\n")


def test_default_main_job(capsys):
    rc, out, _ = run([], capsys)
    assert rc == 0 and out.startswith("ROM ")


def test_json_contract(capsys):
    rc, out, _ = run(["rom", "--design=71.5,32.3,63.8,71.1,-25.7", "--mode", "2", "--eps", "0", "--json"], capsys)
    assert rc == 0
    d = json.loads(out)
    for k in (
        "rom_percent",
        "n_samples",
        "n_human",
        "n_reached",
        "n_unreachable",
        "n_collision",
        "n_singular",
        "design",
        "mode",
        "eps",
        "collision",
    ):
        assert k in d
    assert d["n_samples"] == 30000
    assert set(d["collision"]) >= {"arm_radius_deg", "torso_a", "torso_b", "torso_radius_deg"}
    assert d["n_reached"] + d["n_unreachable"] + d["n_collision"] + d["n_singular"] == d["n_human"]
    assert d["design"] == {"a0x": 71.5, "a0y": 32.3, "a1": 63.8, "a2": 71.1, "a3": -25.7}


def test_samples_file_and_per_sample(tmp_path, samples_csv, capsys):
    out_csv = tmp_path / "per.csv"
    rc, out, _ = run(["rom", "--samples", samples_csv, "--per-sample", str(out_csv), "--json", "--eps", "0.1"], capsys)
    assert rc == 0
    d = json.loads(out)
    assert d["n_samples"] == 400 and d["n_normalised"] == 1
    rows = list(csv.DictReader(out_csv.open()))
    assert len(rows) == 400
    assert list(rows[0]) == ["human_feasible", "reachable", "collision_free", "nonsingular", "reached", "sigma_min"]
    reached = [int(r["reached"]) for r in rows]
    assert sum(reached) == d["n_reached"]
    assert sum(int(r["human_feasible"]) for r in rows) == d["n_human"]
    for r in rows:
        all_ok = int(r["human_feasible"]) & int(r["reachable"]) & int(r["collision_free"]) & int(r["nonsingular"])
        assert int(r["reached"]) == all_ok
        if int(r["reachable"]):
            assert (float(r["sigma_min"]) > 0.1) == bool(int(r["nonsingular"]))


def test_designs_file(tmp_path, capsys):
    f = write(tmp_path / "d.csv", "a0x,a0y,a1,a2,a3\n71.5,32.3,63.8,71.1,-25.7\n32.6,26.9,45.8,39.8,0\n")
    rc, out, _ = run(["rom", "--designs", f, "--json", "--mode", "1"], capsys)
    assert rc == 0
    lst = json.loads(out)
    assert [x["design"]["a0x"] for x in lst] == [71.5, 32.6]
    rc, single, _ = run(["rom", "--design=32.6,26.9,45.8,39.8,0", "--json", "--mode", "1"], capsys)
    assert json.loads(single)["n_reached"] == lst[1]["n_reached"]


def test_no_collision_and_tasks(capsys):
    _, a, _ = run(["rom", "--json"], capsys)
    _, b, _ = run(["rom", "--json", "--no-collision"], capsys)
    assert json.loads(b)["rom_percent"] > json.loads(a)["rom_percent"]
    assert json.loads(b)["n_collision"] == 0
    _, t, _ = run(["rom", "--json", "--task", "A", "--eps", "0.3"], capsys)
    assert json.loads(t)["task"] == "A" and json.loads(t)["n_human"] < json.loads(a)["n_human"]


def test_plot(tmp_path, capsys):
    png = tmp_path / "map.png"
    rc, _, _ = run(["rom", "--plot", str(png)], capsys)
    assert rc == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_samples_command(capsys):
    rc, out, _ = run(["samples", "--method", "super-fibonacci", "--n", "3000", "--json"], capsys)
    d = json.loads(out)
    assert rc == 0 and d["n"] == 3000 and 0 < d["mean_nearest_neighbour_deg"] < d["covering_radius_deg"]


BAD = [
    (["rom", "--design=100,0,90,90,0"], "a0x=100"),
    (["rom", "--design=1,2,3"], "five angles"),
    (["rom", "--design=0,0,nan,90,0"], "a1=nan"),
    (["rom", "--design=0,0,inf,90,0"], "a1=inf"),
    (["rom", "--mode", "3"], "mode '3'"),
    (["rom", "--eps", "-0.1"], "eps '-0.1'"),
    (["rom", "--eps", "abc"], "eps 'abc'"),
    (["rom", "--task", "C"], "task 'C'"),
    (["rom", "--samples", "/nonexistent/file.csv"], "/nonexistent/file.csv"),
    (["rom", "--bogus"], "--bogus"),
]


@pytest.mark.parametrize(("args", "needle"), BAD)
def test_bad_input_one_line(args, needle, capsys):
    rc, out, err = run(args, capsys)
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("w,x,y\n1,0,0\n", "no column 'z'"),
        ("w,x,y,z\n1,0,zero,0\n", "y='zero'"),
        ("w,x,y,z\n0,0,0,0\n", "zero quaternion"),
        ("", "is empty"),
        ("w,x,y,z\n", "no rows"),
        ("w,x,y,z\n1,nan,0,0\n", "not finite"),
    ],
)
def test_bad_samples_file(tmp_path, text, needle, capsys):
    f = write(tmp_path / "bad.csv", text)
    per = tmp_path / "per.csv"
    rc, _out, err = run(["rom", "--samples", f, "--per-sample", str(per)], capsys)
    assert rc == 2 and needle in err and err.count("\n") == 1
    assert not per.exists() and not [p for p in os.listdir(tmp_path) if p.startswith(".per")]


def test_bad_designs_file(tmp_path, capsys):
    f = write(tmp_path / "d.csv", "a0x,a0y,a1,a2,a3\n0,0,90,90,0\n0,0,90,170,0\n")
    rc, _, err = run(["rom", "--designs", f], capsys)
    assert rc == 2 and "line 3" in err and "a2=170" in err


def test_subprocess_exit_status_and_no_traceback(tmp_path):
    out = tmp_path / "per.csv"
    p = subprocess.run(
        [sys.executable, "-m", "exoopt", "rom", "--design=0,0,0,0,0", "--per-sample", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert p.returncode == 2
    assert (
        p.stderr.strip().startswith("exoopt: error:") and "a1=0" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    )
    assert not out.exists()


def test_per_sample_order_matches_input(tmp_path, capsys):
    # identity first (human-feasible), then a rotation of 180 deg about x (arm pointing up-backwards, infeasible)
    f = write(tmp_path / "s.csv", "w,x,y,z\n1,0,0,0\n0,1,0,0\n")
    per = tmp_path / "p.csv"
    rc, _, _ = run(["rom", "--samples", f, "--per-sample", str(per)], capsys)
    rows = list(csv.DictReader(per.open()))
    assert rc == 0 and [r["human_feasible"] for r in rows] == ["1", "0"]
    assert np.isfinite(float(rows[0]["sigma_min"]))


def test_custom_task_and_model_options(tmp_path, capsys):
    _, full, _ = run(["rom", "--json"], capsys)
    full = json.loads(full)
    _, up, _ = run(["rom", "--json", "--elevation", "0,90"], capsys)
    up = json.loads(up)
    assert up["task"] == "custom" and 0 < up["n_human"] < full["n_human"]
    rec = tmp_path / "rec.csv"
    rec.write_text("w,x,y,z\n1,0,0,0\n")
    _, r, _ = run(["rom", "--json", "--task-file", str(rec), "--task-radius", "40"], capsys)
    r = json.loads(r)
    assert r["task"] == "file" and 0 < r["n_human"] < full["n_human"]
    _, c, _ = run(
        ["rom", "--json", "--arm-radius", "30", "--torso-a", "-1,0,0", "--torso-b", "0,0,-1", "--torso-radius", "20"],
        capsys,
    )
    c = json.loads(c)
    assert c["collision"]["arm_radius_deg"] == 30 and c["collision"]["torso_a"] == [-1.0, 0.0, 0.0]
    _, lim, _ = run(["rom", "--json", "--limits", "-10,90,-60,90,-90,60"], capsys)
    assert json.loads(lim)["n_human"] < full["n_human"]
    _, nt, _ = run(["rom", "--json", "--no-human-torso"], capsys)
    nt = json.loads(nt)
    assert nt["n_human"] == full["n_human"] + full["n_human_torso_collision"] and nt["n_human_torso_collision"] == 0


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--torso-a", "0,0,0"], "zero vector"),
        (["--torso-a", "1,0,0", "--torso-b=-1,0,0"], "antipodal"),
        (["--arm-radius", "95"], "arm_radius_deg=95"),
        (["--limits", "10,5,-60,170,-90,60"], "phi_Am_deg=10"),
        (["--azimuth", "50,10"], "azimuth range"),
        (["--sampler", "hopf"], "sampler 'hopf'"),
        (["--n-samples", "1"], "--n-samples 1"),
    ],
)
def test_bad_model_options(args, needle, capsys):
    rc, _, err = run(["rom", *args], capsys)
    assert rc == 2 and needle in err and err.count("\n") == 1


def test_samples_out(tmp_path, capsys):
    out = tmp_path / "set.csv"
    rc, _, _ = run(["samples", "--method", "random", "--n", "50", "--seed", "3", "--out", str(out)], capsys)
    rows = list(csv.DictReader(out.open()))
    assert rc == 0 and len(rows) == 50 and list(rows[0]) == ["w", "x", "y", "z"]
    q = np.array([[float(r[k]) for k in "wxyz"] for r in rows])
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0)
    np.testing.assert_allclose(q, random_rotations(50, seed=3), atol=1e-15)


def test_no_feasible_sample_gives_null_rom(tmp_path, capsys):
    f = tmp_path / "s.csv"
    f.write_text("w,x,y,z\n0,1,0,0\n")  # 180 deg about x: the elbow points up and back, not human-feasible
    rc, out, _ = run(["rom", "--samples", str(f), "--json"], capsys)
    d = json.loads(out)
    assert rc == 0 and d["n_human"] == 0 and d["rom_percent"] is None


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


@pytest.mark.parametrize("option", ["--per-sample", "--plot"])
def test_output_path_checked_before_work(tmp_path, option, capsys):
    rc, _, err = run(["rom", option, str(tmp_path)], capsys)
    assert rc == 2 and "is a directory" in err
    rc, _, err = run(["rom", option, str(tmp_path / "missing" / "f.png")], capsys)
    assert rc == 2 and "does not exist" in err

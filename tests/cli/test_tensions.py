"""``exoopt tensions``."""

import csv
import json

import numpy as np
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
    assert rc == 0 and d["n_poses"] == 30 and d["objective"] == "min-sum" and len(rows[0]) == 14
    assert list(rows[0])[:8] == ["phi", "theta", "sigma", "feasible", "total", "lambda_min", "sci", "t1"]
    assert list(rows[0])[-1] == "status" and {r["status"] for r in rows} <= {"optimal", "infeasible"}
    assert "poses" not in d and d["per_pose_file"] == str(per)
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


ARGS = ["tensions", "--r1", "398", "--r2", "103", "--d1", "148", "--d2", "96"]
LOAD = ["--arm-mass", "2", "--arm-com", "150", "--tmin", "5", "--tmax", "300"]


def test_objectives_per_pose_rows(tmp_path, poses_csv, capsys):
    rows, summary = {}, {}
    for objective in ("min-sum", "min-norm", "max-stiffness"):
        per = tmp_path / f"{objective}.csv"
        rc, out, _ = run(
            [*ARGS, "--poses", poses_csv, *LOAD, "--objective", objective, "--per-pose", str(per), "--json"], capsys
        )
        assert rc == 0
        summary[objective] = json.loads(out)
        rows[objective] = list(csv.DictReader(per.open()))
    poses = list(csv.DictReader(open(poses_csv)))
    n = summary["min-sum"]["n_feasible"]
    assert 0 < n < 30
    for objective, rr in rows.items():
        d = summary[objective]
        assert d["objective"] == objective and d["n_feasible"] == n and d["k_prime"] == 10000
        lam = [float(r["lambda_min"]) for r in rr if r["feasible"] == "1"]
        assert d["lambda_min_smallest"] == pytest.approx(min(lam)) and d["lambda_min_median"] == pytest.approx(
            sorted(lam)[len(lam) // 2]
            if len(lam) % 2
            else 0.5 * sum(sorted(lam)[len(lam) // 2 - 1 : len(lam) // 2 + 1])
        )
        for r, p in zip(rr, poses, strict=True):
            assert float(r["phi"]) == pytest.approx(float(p["phi"]))
            if r["feasible"] == "0":  # infeasible: status only, no numbers
                assert all(r[k] == "" for k in ("total", "lambda_min", "sci", *(f"t{i}" for i in range(1, 7))))
            else:
                t = [float(r[f"t{i}"]) for i in range(1, 7)]
                assert min(t) >= 5 - 1e-6 and max(t) <= 300 + 1e-6 and 0 <= float(r["sci"]) <= 1
    for a, b, c in zip(rows["min-sum"], rows["min-norm"], rows["max-stiffness"], strict=True):
        if c["feasible"] == "1":
            assert float(c["lambda_min"]) >= max(float(a["lambda_min"]), float(b["lambda_min"])) - 1e-6
    assert summary["max-stiffness"]["lambda_min_smallest"] > summary["min-sum"]["lambda_min_smallest"]
    rc, out, _ = run(
        [*ARGS, "--poses", poses_csv, *LOAD, "--objective", "max-stiffness", "--solver", "clarabel", "--json"], capsys
    )
    assert rc == 0
    assert json.loads(out)["lambda_min_median"] == pytest.approx(
        summary["max-stiffness"]["lambda_min_median"], rel=1e-5
    )


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--objective", "max-sum"], "--objective 'max-sum' must be one of min-sum, min-norm, max-stiffness"),
        (["--objective", "max-stiffness", "--norm", "1"], "--norm 1 contradicts --objective max-stiffness"),
        (["--norm", "3"], "--norm '3' must be 1 or 2"),
        (["--objective", "max-stiffness", "--k-prime", "0"], "--k-prime 0 N must be positive"),
        (["--objective", "max-stiffness", "--tmax", "inf"], "--tmax"),
    ],
)
def test_objective_errors(tmp_path, poses_csv, extra, needle, capsys):
    per = tmp_path / "out.csv"
    rc, out, err = run([*ARGS, "--poses", poses_csv, *LOAD, *extra, "--per-pose", str(per)], capsys)
    assert rc == 2 and needle in err and err.count("\n") == 1 and out == "" and not per.exists()


def test_tensions_report_interference_margins(tmp_path, capsys):
    import csv
    import json

    from exoopt.cable.configurations import configuration
    from exoopt.cable.interference import pose_margins
    from exoopt.cable.pose import tilt_torsion_matrix

    poses = tmp_path / "p.csv"
    rng = np.random.default_rng(4)
    deg = np.stack([rng.uniform(-180, 180, 40), rng.uniform(0, 140, 40), rng.uniform(-90, 90, 40)], 1)
    poses.write_text("phi,theta,sigma\n" + "".join(f"{a:.6f},{b:.6f},{c:.6f}\n" for a, b, c in deg))
    ring = ["--layout", "3-2", "--r1", "400", "--r2", "100", "--d1", "0.3", "--d2", "93.3"]
    base = ["tensions", *ring, "--poses", str(poses), "--arm-mass", "2", "--interference"]
    rc, out, err = run([*base, "--json"], capsys)
    assert rc == 0, err
    d = json.loads(out)
    P = np.radians(np.loadtxt(poses, delimiter=",", skiprows=1))
    arm, cab = pose_margins(tilt_torsion_matrix(*P.T), configuration("3-2").build(400, 100, 0.3, 93.3))
    got = np.array([[p["arm_margin"], p["cable_margin"]] for p in d["poses"]])
    np.testing.assert_allclose(got, np.stack([arm.min(1), cab.min(1)], 1), atol=1e-9)
    free = (arm.min(1) >= 0) & (cab.min(1) >= 0)
    assert [p["interference_free"] for p in d["poses"]] == free.tolist()
    assert d["n_interference_free"] == int(free.sum()) and 0 < free.sum() < 40
    per = tmp_path / "pp.csv"
    rc, _, _ = run([*base, "--per-pose", str(per)], capsys)
    rows = list(csv.DictReader(per.open()))
    assert list(rows[0])[-5:] == ["interference_free", "arm_margin", "cable_margin", "tension_feasible", "reason"]
    np.testing.assert_allclose([float(r["arm_margin"]) for r in rows], arm.min(1), atol=1e-6)
    rc, out, _ = run([*base[:-1], "--json"], capsys)
    assert "n_interference_free" not in json.loads(out) and "arm_margin" not in json.loads(out)["poses"][0]


def _tensions_json(args, capsys):
    rc, out, err = run([*args, "--json"], capsys)
    assert rc == 0, err
    return json.loads(out)


def test_an_interfering_pose_is_infeasible(tmp_path, capsys):
    # margins from the numpy reference pose_margins (the command uses the numba kernel); tensions
    # of 10-30 N: at some poses none exist, interference-free or not
    from exoopt.cable.configurations import configuration
    from exoopt.cable.interference import pose_margins
    from exoopt.cable.pose import tilt_torsion_matrix

    poses = tmp_path / "p.csv"
    rng = np.random.default_rng(4)
    deg = np.stack([rng.uniform(-180, 180, 40), rng.uniform(0, 140, 40), rng.uniform(-90, 90, 40)], 1)
    poses.write_text("phi,theta,sigma\n" + "".join(f"{a:.6f},{b:.6f},{c:.6f}\n" for a, b, c in deg))
    ring = ["--layout", "3-2", "--r1", "400", "--r2", "100", "--d1", "0.3", "--d2", "93.3"]
    base = ["tensions", *ring, "--poses", str(poses), "--arm-mass", "2", "--tmin", "10", "--tmax", "30"]
    arm, cab = pose_margins(
        tilt_torsion_matrix(*np.radians(np.loadtxt(poses, delimiter=",", skiprows=1)).T),
        configuration("3-2").build(400, 100, 0.3, 93.3),
    )
    free = (arm.min(1) >= 0) & (cab.min(1) >= 0)
    plain = _tensions_json(base, capsys)
    tens = np.array([p["feasible"] for p in plain["poses"]])
    # every kind of pose is there: held and free, held but interfering, not held (free or not)
    assert all(np.any(tens == t & (free == f)) for t in (True, False) for f in (True, False))
    assert plain["n_feasible"] == tens.sum() and "reason" not in plain["poses"][0]
    d = _tensions_json([*base, "--interference"], capsys)
    got = np.array([p["feasible"] for p in d["poses"]])
    np.testing.assert_array_equal(got, tens & free)
    assert [p["tension_feasible"] for p in d["poses"]] == tens.tolist()
    assert [p["reason"] for p in d["poses"]] == [
        {(True, True): None, (True, False): "interference", (False, True): "tensions"}.get(
            (t, f), "tensions+interference"
        )
        for t, f in zip(tens, free, strict=True)
    ]
    assert d["n_feasible"] == d["n_feasible_interference_free"] == (tens & free).sum()
    assert d["n_tension_feasible"] == tens.sum() and d["n_tension_feasible_interfering"] == (tens & ~free).sum()
    for p, q in zip(d["poses"], plain["poses"], strict=True):  # the tensions stay, also where a cable interferes
        assert p["total"] == q["total"] and p["tensions"] == q["tensions"]
    lam = [p["lambda_min"] for p in d["poses"] if p["feasible"]]
    assert d["lambda_min_smallest"] == min(lam)
    per = tmp_path / "pp.csv"
    rc, out, _ = run([*base, "--interference", "--per-pose", str(per)], capsys)
    rows = list(csv.DictReader(per.open()))
    assert rc == 0 and [r["feasible"] for r in rows] == [str(int(v)) for v in tens & free]
    assert [r["tension_feasible"] for r in rows] == [str(int(v)) for v in tens]
    assert [r["reason"] for r in rows] == [p["reason"] or "" for p in d["poses"]]
    assert f"feasible (tensions and no interference) at {(tens & free).sum()} of 40 poses" in out
    assert f"{(tens & ~free).sum()} with tensions interfere" in out


def test_a_humerus_wider_than_the_platform_ring_interferes_everywhere(poses_csv, capsys):
    # every platform point is r2 = 103 mm from the humerus axis (the ring z' = 96 mm lies within
    # the 300 mm humerus), so every cable comes within 103 mm of the axis: a 110 mm humerus
    # radius leaves every cable-arm margin at most -7 mm, at every pose
    base = [*ARGS, "--poses", poses_csv, *LOAD]
    plain = _tensions_json(base, capsys)
    assert 0 < plain["n_feasible"] < 30
    d = _tensions_json([*base, "--interference", "--humerus-radius", "110"], capsys)
    assert d["n_feasible"] == 0 and d["n_interference_free"] == 0 and d["n_tension_feasible"] == plain["n_feasible"]
    for p, q in zip(d["poses"], plain["poses"], strict=True):
        assert p["arm_margin"] <= 103 - 110 + 1e-9 and p["feasible"] is False
        assert p["tension_feasible"] == q["feasible"] and p["total"] == q["total"]
        assert p["reason"] == ("interference" if q["feasible"] else "tensions+interference")
    assert d["lambda_min_smallest"] is None


def test_clarabel_stopping_early_is_not_an_infeasible_pose(tmp_path, capsys, monkeypatch):
    # clarabel stops on user_limit at this pose (min-norm, default 3-3, 2 kg arm); the exact
    # method finds tensions: the pose is feasible, whichever solver is asked
    poses = tmp_path / "p.csv"
    poses.write_text("phi,theta,sigma\n83.8174,76.9041,-6.6403\n")
    base = ["tensions", "--poses", str(poses), "--arm-mass", "2", "--objective", "min-norm", "--json"]
    for solver in ("clarabel", "fast"):
        rc, out, err = run([*base, "--solver", solver], capsys)
        d = json.loads(out)
        assert rc == 0 and d["n_feasible"] == 1 and d["n_unresolved"] == 0 and d["poses"][0]["status"] == "optimal"
    # a pose that no retry settles is reported as unresolved, with its status, never as infeasible
    from exoopt.cable import tensions as mod

    stuck = mod.TensionResult(False, [float("nan")] * 6, "user_limit", resolved=False)
    monkeypatch.setattr(mod.MinimalTensions, "solve_once", lambda *a, **k: stuck)
    monkeypatch.setattr(mod, "_exact_one", lambda *a, **k: None)
    per = tmp_path / "per.csv"
    rc, out, err = run([*base, "--solver", "clarabel"], capsys)
    d = json.loads(out)
    assert rc == 0 and d["n_feasible"] == 0 and d["n_unresolved"] == 1
    assert d["poses"][0]["status"] == "unresolved: user_limit" and d["poses"][0]["feasible"] is None
    assert "1 of 1 poses unresolved" in err and "not counted as infeasible" in err
    rc, _, _ = run([*base[:-1], "--solver", "clarabel", "--per-pose", str(per)], capsys)
    row = next(csv.DictReader(per.open()))
    assert row["feasible"] == "" and row["status"] == "unresolved: user_limit"
    # a pose whose tensions are unresolved but where a cable crosses the arm is infeasible all the same
    # (a 200 mm humerus radius: wider than the platform ring, as above)
    rc, out, err = run([*base, "--solver", "clarabel", "--interference", "--humerus-radius", "200"], capsys)
    p = json.loads(out)["poses"][0]
    assert p["feasible"] is False and p["tension_feasible"] is None and p["reason"] == "interference"
    assert "not counted as infeasible unless they interfere" in err

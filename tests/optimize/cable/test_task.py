"""Cable tasks of poses: the problem file, the pipeline, the result folder, checkpoint and resume."""

import csv
import json
import re
import signal
from pathlib import Path

import numpy as np
import pytest

from exoopt.optimize import Problem, ProblemError, optimize
from exoopt.optimize.cable.task import CableTaskProblem
from exoopt.optimize.core.checkpoint import Checkpoint
from exoopt.optimize.core.settings import settings_for
from exoopt.optimize.core.signals import Interrupted, request_stop, stop_on_signals
from exoopt.results import write_result_dir
from tests.cli.helpers import run
from tests.optimize.cable.test_nlp import task_file

PROBLEMS = Path(__file__).parents[3] / "problems"
#: A reduced budget (CI): a short complex search, then IPOPT from its best designs and one Sobol start.
SMALL = {"population": 8, "generations": 3, "starts": 1}


@pytest.mark.parametrize("name", ["seed001_exercise_smallest", "seed001_exercise_motors"])
def test_shipped_problems_run_and_verify_every_pose(name, tmp_path):
    p = Problem.from_toml(PROBLEMS / f"{name}.toml")
    assert isinstance(p, CableTaskProblem) and p.n_poses == 60 and p.n_required == 60
    r = optimize(p, **SMALL)
    d = r.to_dict()
    assert r.exit_status == 0 and d["status"] in ("optimal", "feasible")
    assert [s["method"] for s in d["stages"]] == ["complex", "ipopt-exchange", "verify"]
    assert d["poses_verified"] == 60 and d["poses_held"] == 60 and "failing_poses" not in d
    assert d["peak_tension"] <= p.t_max * (1 + 1e-9)
    v = p.verify(r.x)
    assert v["n_held"] == 60 and d["peak_tension"] == pytest.approx(v["peak_tension"], rel=1e-12)
    # the reference (the published design) under the same model
    assert d["reference"]["design"] == {"r1": 398.0, "r2": 103.0, "d1": 148.0, "d2": 96.0}
    if name.endswith("smallest"):
        assert d["objective"] == pytest.approx(r.design["r1"] + r.design["r2"])
        assert d["reference"]["meets_requirements"] is False  # 42 N needed somewhere, above 25 N
        assert d["objective"] < 501.0
    else:
        assert d["objective"] == pytest.approx(d["peak_tension"], rel=1e-12)
        assert d["objective"] < d["reference"]["peak_tension_all_poses"]
    files = write_result_dir(r, tmp_path / "out")
    assert {f.name for f in files} >= {"result.json", "tensions.csv", "tensions.png", "history.csv"}
    rows = list(csv.DictReader(open(tmp_path / "out" / "tensions.csv")))
    assert len(rows) == 60 and all(row["held"] == "1" for row in rows)
    for row, t in zip(rows, v["T"], strict=True):
        got = np.array([float(row[f"t{i}"]) for i in range(1, 7)])
        np.testing.assert_allclose(got, t, rtol=1e-9)
        assert float(row["slack_tmax"]) == pytest.approx(p.t_max - t.max(), rel=1e-9, abs=1e-9)
        assert float(row["slack_tmin"]) == pytest.approx(t.min() - p.t_min, rel=1e-9, abs=1e-9)
    slack = d["smallest_tension_slack"]
    assert slack == pytest.approx(min(float(row["slack_tmax"]) for row in rows), rel=1e-9, abs=1e-9)


def test_same_seed_same_result(tmp_path):
    p = Problem.from_toml(task_file(tmp_path, n=20, objective='"peak_tension"', tmax=300.0))
    a, b = optimize(p, **SMALL, seed=3), optimize(p, **SMALL, seed=3)
    assert np.array_equal(a.x, b.x) and a.history == b.history and a.status == b.status


def test_an_infeasible_task_reports_the_least_violating_design_and_its_failing_poses(tmp_path, capsys):
    f = task_file(tmp_path, n=20, tmax=12.0)  # 12 N cannot hold the raised arm
    p = Problem.from_toml(f)
    r = optimize(p)  # the default budget
    d = r.to_dict()
    assert d["status"] == "infeasible" and r.exit_status == 1
    v = p.verify(r.x)
    assert d["poses_held"] == v["n_held"] < 20
    fail = d["violations"]["failing_poses"]
    assert [q["index"] for q in fail] == v["failing"] and all(q["peak"] is None or q["peak"] > 12.0 for q in fail)
    # no design of a random sample fails fewer poses than the one reported
    rng = np.random.default_rng(0)
    X = rng.uniform(p.lower, p.upper, (500, 4))
    held = p.task_scores(X).held.sum(axis=1)
    assert held.max() <= v["n_held"]
    rc, out, _err = run(
        [
            "optimize",
            str(f),
            "--out",
            str(tmp_path / "o"),
            "--no-plots",
            "--population",
            "8",
            "--generations",
            "3",
            "--starts",
            "1",
        ],
        capsys,
    )
    assert rc == 1 and out.startswith("infeasible")


def test_min_stiffness_designs_pass_the_sdp_at_every_pose(tmp_path):
    f = task_file(tmp_path, n=12, tmax=60.0, require="[require]\nmin_stiffness = 150.0\n")
    p = Problem.from_toml(f)
    assert p.min_stiffness == 150.0
    r = optimize(p, **SMALL)
    d = r.to_dict()
    assert r.exit_status == 0 and d["lambda_min_smallest"] >= 150.0 * (1 - 1e-7)
    from exoopt.cable.statics import structure_matrix
    from exoopt.cable.stiffness import MaxStiffnessSDP, stiffness_terms

    lay = p.build_layout(*p.designs_mm(r.x[None])[0])
    A, _ = structure_matrix(p.R, lay)
    K0, G = stiffness_terms(p.R, lay, p.k_prime)
    sdp = MaxStiffnessSDP(6)
    assert min(sdp(K0[j], G[j], A[j], p.w[j], p.t_min, p.t_max).lambda_min for j in range(p.n_poses)) >= 150.0 - 1e-5
    # the stiffness floor costs size: the smallest design without it is smaller
    q = Problem.from_toml(task_file(tmp_path, n=12, tmax=60.0))
    assert optimize(q, **SMALL).objective <= r.objective + 1e-6


def test_interference_margins_are_constraints_of_every_required_pose(tmp_path):
    f = task_file(
        tmp_path, n=15, objective='"peak_tension"', tmax=300.0, extra="interference = true\nhumerus-radius = 60.0"
    )
    p = Problem.from_toml(f)
    assert p.interference is not None and p.interference.humerus_radius == 60.0
    r = optimize(p, **SMALL)
    assert r.exit_status == 0
    arm, cab = p.interference_margins(r.x, np.arange(p.n_poses))
    assert arm.min() >= -1e-6 and cab.min() >= -1e-6
    plain = optimize(Problem.from_toml(task_file(tmp_path, n=15, objective='"peak_tension"', tmax=300.0)), **SMALL)
    arm0, cab0 = p.interference_margins(plain.x, np.arange(p.n_poses))
    assert min(arm0.min(), cab0.min()) < 0  # without the constraints the best design interferes
    assert r.objective >= plain.objective - 1e-6


def test_resume_after_an_nlp_start_gives_the_uninterrupted_result(tmp_path):
    f = task_file(tmp_path, n=20, objective='"peak_tension"', tmax=300.0)
    p = Problem.from_toml(f)
    kw = {**SMALL, "starts": 2, "seed": 1}
    ref = optimize(p, **kw)
    s = settings_for(p, kw)

    class StopAfterFirstStart(Checkpoint):
        def step(self, current):
            if current["kind"] == "cable-nlp" and len(current["done"]) == 1:
                request_stop(signal.SIGTERM)
            super().step(current)

    ck = StopAfterFirstStart(tmp_path / "ck", Checkpoint.open(tmp_path / "ck", f, s, resume=False).identity)
    with stop_on_signals(), pytest.raises(Interrupted):
        optimize(p, **kw, checkpoint=ck)
    assert "pickle" not in (tmp_path / "ck" / "checkpoint.json").read_text()
    again = Checkpoint.open(tmp_path / "ck", f, s, resume=True)
    assert again.current["kind"] == "cable-nlp" and len(again.current["done"]) == 1 and len(again.stages) == 1
    got = optimize(p, **kw, checkpoint=again)
    assert np.array_equal(got.x, ref.x) and got.history == ref.history and got.status == ref.status
    assert [s.method for s in got.stages] == [s.method for s in ref.stages]


TASK = """layout = "3-3"
poses = "ex.csv"
arm-mass = 2.0
tmin = 5.0
tmax = 25.0
{top}
[bounds]
r1 = [200.0, 400.0]
[objective]
minimize = {objective}
{tables}
"""


@pytest.mark.parametrize(
    ("top", "objective", "tables", "needle"),
    [
        ("n = 5", '"r1"', "", "n describes the workspace partition"),
        ("moment = [0.0, 1.0, 0.0]", '"r1"', "", "not both"),
        ("", '"r1"', "[require]\nwrench_feasible_percent = 120", "must be in (0, 100]"),
        ("", '"r1"', "[require]\nmin_stiffness = -3", "must be positive"),
        ("", '"r1"', "[require]\nwfi = 0.5", "scores the workspace partition"),
        ("", '"peak_tension"', "[require]\nmin_stiffness = 50", "not supported"),
        ("", '"r1 + tension"', "", "objective.minimize"),
        ("k-prime = 5000.0", '"r1"', "", "k_prime applies with [require] min_stiffness only"),
        ("humerus-radius = 30.0", '"r1"', "", "apply only with interference = true"),
        ("tmin = -1.0", '"r1"', "", None),
    ],
)
def test_task_schema_errors_name_the_file_and_key(tmp_path, top, objective, tables, needle):
    (tmp_path / "ex.csv").write_text("phi,theta,sigma\n0,90,0\n30,80,10\n")
    text = TASK.format(top=top, objective=objective, tables=tables)
    if top.startswith("tmin"):
        text = text.replace("tmin = 5.0\n", "")
        needle = "must not be negative"
    f = tmp_path / "p.toml"
    f.write_text(text)
    with pytest.raises(ProblemError, match=re.escape(needle)) as e:
        Problem.from_toml(f)
    assert str(f) in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize(
    ("csv_text", "needle"),
    [
        (None, "cannot read poses file"),
        ("phi,theta\n0,90\n", "no column 'sigma'"),
        ("phi,theta,sigma\n0,nan,0\n", "not finite"),
        ("phi,theta,sigma\n0,200,0\n", "theta 200 deg is outside"),
        ("phi,theta,sigma\n", "no rows"),
    ],
)
def test_a_bad_poses_file_is_one_line_and_exit_2(tmp_path, capsys, csv_text, needle):
    if csv_text is not None:
        (tmp_path / "ex.csv").write_text(csv_text)
    f = tmp_path / "p.toml"
    f.write_text(TASK.format(top="", objective='"r1"', tables=""))
    out = tmp_path / "out"
    rc, _so, se = run(["optimize", str(f), "--out", str(out)], capsys)
    assert rc == 2 and needle in se and len(se.strip().splitlines()) == 1 and "Traceback" not in se
    assert not (out / "result.json").exists()


def test_workspace_requirements_and_task_keys_do_not_mix(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('layout = "3-3"\narm-mass = 2.0\n[bounds]\nr1 = [200, 400]\n[require]\nwrench_feasible_percent = 90\n')
    with pytest.raises(ProblemError, match="needs a task of poses"):
        Problem.from_toml(f)
    f.write_text('layout = "3-3"\n[bounds]\nr1 = [200, 400]\n[objective]\nminimize = "peak_tension"\n')
    with pytest.raises(ProblemError, match="needs a task"):
        Problem.from_toml(f)


def test_a_partial_requirement_holds_that_share_of_the_poses(tmp_path):
    f = task_file(tmp_path, n=20, tmax=20.0, require="[require]\nwrench_feasible_percent = 80\n")
    p = Problem.from_toml(f)
    assert p.n_required == 16
    r = optimize(p, **SMALL)
    d = r.to_dict()
    assert r.exit_status == 0 and d["poses_held"] >= 16 and json.dumps(d)

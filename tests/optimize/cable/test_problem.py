"""Cable problems: the stiffness-feasible share ``sfi`` as objective and requirement."""

from pathlib import Path

import numpy as np
import pytest

from exoopt.cable.layout import build_layout
from exoopt.cable.workspace import arm_load, evaluate_workspace
from exoopt.optimize import Problem, ProblemError

PROBLEMS = Path(__file__).parents[3] / "problems"


def test_sfi_problem_scores_the_stiffness_feasible_share(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text((PROBLEMS / "seed001_3_3_stiff.toml").read_text().replace("n = 10 ", "n = 5 "))
    p = Problem.from_toml(f)
    assert p.terms == ["sfi"] and p.n == 5
    X = np.array([[398.0, 103.0, 148.0, 96.0], [250.0, 120.0, 60.0, 200.0]])
    ev = p.evaluate(X)
    for i, d in enumerate(X):
        r = evaluate_workspace(
            build_layout("3-3", *d),
            5,
            load=arm_load(2.0, 150.0),
            t_min=5.0,
            t_max=300.0,
            k_prime=1e4,
            min_stiffness=150.0,
        )
        assert ev.metrics["sfi"][i] == pytest.approx(r.sfi, abs=1e-12)
    # sfi first, then WMI, then GSCI (all maximised)
    np.testing.assert_allclose(ev.keys[:, 0], -ev.metrics["sfi"])
    np.testing.assert_allclose(ev.keys[:, 1], -ev.metrics["wmi"])
    load = p.model_dict()["load"]
    assert load["min_stiffness"] == 150.0 and load["k_prime"] == 1e4


@pytest.mark.parametrize(
    ("top", "tables", "needle"),
    [
        ("arm-mass = 2.0", "[objective]\nmaximize = 'sfi'", "sfi needs the arm's load"),
        ("", "[objective]\nmaximize = 'sfi'", "sfi needs the arm's load"),
        ("min-stiffness = 10.0", "", "min_stiffness needs the arm's load"),
        ("arm-mass = 2.0\nk-prime = 5000.0", "", "k_prime is an evaluation option"),
        ("arm-mass = 2.0\nmin-stiffness = 10.0\nk-prime = -1.0", "", "k_prime = -1 N must be positive"),
        ("arm-mass = 2.0\nmin-stiffness = 10.0", "[require]\nsfi = 0.5", None),
    ],
)
def test_sfi_problem_errors(tmp_path, top, tables, needle):
    f = tmp_path / "p.toml"
    f.write_text(f"layout = '3-3'\nn = 3\n{top}\n[bounds]\nr1 = [200, 400]\n{tables}\n")
    if needle is None:
        assert Problem.from_toml(f).spec.require == {"sfi": 0.5}
        return
    with pytest.raises(ProblemError, match=needle):
        Problem.from_toml(f)


def test_interference_problem_counts_only_interference_free_poses(tmp_path):
    from exoopt.cable.configurations import configuration
    from exoopt.cable.interference import Interference

    body = (
        'layout = "3-2"\nn = 6\nr1 = 400\nr2 = 100\nd1 = 0.3\nd2 = 93.3\n'
        "[bounds]\nr1 = [200, 400]\nd1 = [0, 200]\n[require]\nwmi = 0.9\n"
    )
    plain = Problem.from_toml(_write(tmp_path / "a.toml", body))
    interf = Problem.from_toml(_write(tmp_path / "b.toml", "interference = true\nhumerus_radius = 35\n" + body))
    X = np.array([[400.0, 0.3], [300.0, 100.0]])
    e0, e1 = plain.evaluate(X), interf.evaluate(X)
    for i, (r1, d1) in enumerate(X):
        lay = configuration("3-2").build(r1, 100.0, d1, 93.3)
        r = evaluate_workspace(lay, 6, interference=Interference(humerus_radius=35.0))
        assert e1.metrics["wmi"][i] == pytest.approx(r.wmi, abs=1e-12)
        assert e1.metrics["interference_free"][i] == pytest.approx(r.interference_free_share, abs=1e-12)
        assert e0.metrics["wmi"][i] == pytest.approx(evaluate_workspace(lay, 6).wmi, abs=1e-12)
    assert "interference_free" not in e0.metrics
    # the requirement wmi >= 0.9 holds at (400, 0.3) without interference, not with it
    assert e0.violation[0] == 0.0 and e1.violation[0] == pytest.approx(0.9 - e1.metrics["wmi"][0])
    assert interf.model_dict()["interference"]["humerus_radius_mm"] == 35.0
    assert plain.model_dict()["interference"] is None


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        ("humerus_radius = 30\n", "apply only with interference = true"),
        ("interference = true\nhumerus_length = 0\n", "humerus_length = 0 mm must be positive"),
        ("interference = true\ncable_clearance = -2\n", "cable_clearance = -2 mm must be >= 0"),
    ],
)
def test_interference_keys_checked(tmp_path, extra, needle):
    body = 'layout = "3-3"\nn = 4\n[bounds]\nr1 = [200, 400]\n'
    with pytest.raises(ProblemError, match=needle):
        Problem.from_toml(_write(tmp_path / "c.toml", extra + body))


def _write(path, text):
    path.write_text(text)
    return path

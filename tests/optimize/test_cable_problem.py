"""Cable problems: the stiffness-feasible share ``sfi`` as objective and requirement."""

from pathlib import Path

import numpy as np
import pytest

from exoopt.cable.layout import build_layout
from exoopt.cable.workspace import arm_load, evaluate_workspace
from exoopt.optimize import Problem, ProblemError

PROBLEMS = Path(__file__).parent.parent.parent / "problems"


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

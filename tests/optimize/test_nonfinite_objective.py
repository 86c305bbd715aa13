"""Objectives that are not numbers: refused at the file's design, infeasible elsewhere, never a number."""

import json
import textwrap

import numpy as np
import pytest

from exoopt.optimize import Problem, ProblemError
from tests.cli.helpers import run


def problem(tmp_path, minimize, bounds="a1 = [20.0, 160.0]"):
    f = tmp_path / "p.toml"
    f.write_text(
        textwrap.dedent(
            f"""\
            design = [71.5, 32.3, 63.8, 71.1, -25.7]
            mode = 2
            n_samples = 400
            sampler = "random"

            [bounds]
            {bounds}

            [objective]
            minimize = {json.dumps(minimize)}

            [optimizer]
            population = 6
            generations = 2
            refine = false
            """
        )
    )
    return f


AT_REFERENCE = {
    "sqrt(-a1)": "nan",
    "a1 ** 1000": "inf",
    "a1 / (a1 - a1)": "inf",  # 63.8 / 0
    "(a1 - a1) / (a1 - a1)": "nan",
    "a1 * 1e308 * 10": "inf",
    "-a1 * 1e308 * 10": "-inf",
}


@pytest.mark.parametrize("expr", sorted(AT_REFERENCE))
@pytest.mark.parametrize("command", ["optimize", "grid"])
def test_non_finite_at_the_file_design_is_exit_2_naming_the_expression(tmp_path, capsys, expr, command):
    f = problem(tmp_path, expr)
    extra = ["--out", str(tmp_path / "o"), "--no-plots"] if command == "optimize" else ["--step", "20"]
    rc, out, err = run([command, str(f), *extra], capsys)
    assert rc == 2 and out == "" and err.count("\n") == 1 and "Traceback" not in err, err
    assert f"objective {expr!r} is {AT_REFERENCE[expr]} at the file's design" in err and str(f) in err
    assert not (tmp_path / "o" / "result.json").exists()


@pytest.mark.parametrize(
    ("expr", "needle"),
    [("1/0", "divides by zero"), ("a1 + 9**9**9", "overflows"), (" + ".join(["a1"] * 20_000), "too long")],
)
@pytest.mark.parametrize("command", ["optimize", "grid"])
def test_constant_overflow_and_huge_expressions_are_refused_when_read(tmp_path, capsys, expr, needle, command):
    f = problem(tmp_path, expr)
    extra = ["--out", str(tmp_path / "o"), "--no-plots"] if command == "optimize" else ["--step", "20"]
    rc, out, err = run([command, str(f), *extra], capsys)
    assert rc == 2 and out == "" and err.count("\n") == 1 and "Traceback" not in err, err
    assert needle in err and str(f) in err


def test_a_non_finite_value_at_a_design_is_infeasible_never_the_best(tmp_path, capsys):
    # -1/(a1 - 50) over a1 = 20, 30, ..., 160: -inf at a1 = 50 (as a number it would be the
    # smallest); the finite values are -1/(a1 - 50), smallest -0.1 at a1 = 60
    f = problem(tmp_path, "-1/(a1 - 50)")
    p = Problem.from_toml(f)
    ev = p.evaluate(np.array([[50.0], [60.0]]))
    assert ev.objective[0] == -np.inf and ev.violation[0] == np.inf and ev.violation[1] == 0.0
    rc, out, _ = run(["grid", str(f), "--step", "10", "--json", "--top", "15"], capsys)
    d = json.loads(out)
    assert rc == 0 and d["best"][0]["design"]["a1"] == 60.0 and d["best"][0]["objective"] == pytest.approx(-0.1)
    at50 = [b for b in d["best"] if b["design"]["a1"] == 50.0]
    assert at50 == [] or (at50[0]["objective"] is None and at50[0]["meets_requirements"] is False)
    assert d["best"][-1]["design"]["a1"] == 50.0 and d["best"][-1]["objective"] is None  # ranked last
    rc, out, _ = run(
        ["optimize", str(f), "--method", "grid", "--json", "--out", str(tmp_path / "o"), "--no-plots"], capsys
    )
    r = json.loads(out)
    # the grid's best (a1 = 60) polished by the compass search towards the pole from above,
    # never onto it: a finite objective at a1 > 50
    a1 = r["design"]["a1"]
    assert rc == 0 and 50.0 < a1 <= 60.0 and r["objective"] == pytest.approx(-1 / (a1 - 50)) and r["objective"] <= -0.1


def test_a_search_that_finds_no_number_is_an_error(tmp_path):
    # finite at the file's design (a1 = 63.8, outside the bounds), NaN at every design in the bounds
    f = problem(tmp_path, "sqrt(a1 - 60)", bounds="a1 = [20.0, 40.0]")
    p = Problem.from_toml(f)
    from exoopt.optimize import optimize

    with pytest.raises(ProblemError, match="objective 'sqrt\\(a1 - 60\\)' is not a number at any design"):
        optimize(p, method="grid")

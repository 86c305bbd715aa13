"""User constraint modules: where they are looked for, and what a bad one gives (one line, exit 2)."""

import os
import textwrap

import numpy as np
import pytest

from exoopt.optimize import Problem, ProblemError
from tests.cli.helpers import run

HEAD = textwrap.dedent(
    """\
    design = [71.5, 32.3, 63.8, 71.1, -25.7]
    mode = 2
    n_samples = 600
    sampler = "random"
    constraints = [{ref!r}]

    [bounds]
    a1 = [50.0, 70.0]

    [objective]
    maximize = "rom"

    [optimizer]
    population = 6
    generations = 1
    refine = false
    """
)


def problem_with(tmp_path, ref, module_text=None, module="mine"):
    """A small problem file in ``tmp_path`` with ``constraints = [ref]`` and a module beside it."""
    if module_text is not None:
        path = tmp_path / (module.replace(".", "/") + ".py")
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(module_text))
    f = tmp_path / "p.toml"
    f.write_text(HEAD.replace("{ref!r}", '"' + ref + '"'))
    return f


@pytest.mark.parametrize(
    "ref",
    [".tmp.fuzz_outside.evil:f", "..evil:f", "a/b:f", "a..b:f", "mine.:f", "mine:f.g", "mine:1f", "mine-x:f", " :f"],
)
def test_only_plain_dotted_names_below_the_folder(tmp_path, capsys, ref):
    outside = tmp_path / "tmp" / "fuzz_outside"
    outside.mkdir(parents=True)
    mark = tmp_path / "ran"
    (outside / "evil.py").write_text(f"open({str(mark)!r}, 'w').close()\ndef f(g, ops): return 1.0\n")
    folder = tmp_path / "tmp" / "fuzz_outside" / "inner"
    folder.mkdir()
    f = problem_with(folder, ref)
    rc, out, err = run(["optimize", str(f), "--out", str(tmp_path / "o"), "--no-plots"], capsys)
    assert rc == 2 and out == "" and err.count("\n") == 1 and str(f) in err and "Traceback" not in err, err
    assert "plain dotted name" in err or "must read" in err
    assert not mark.exists()


def test_a_link_out_of_the_folder_is_refused(tmp_path, capsys):
    outside = tmp_path / "outside"
    outside.mkdir()
    mark = tmp_path / "ran"
    (outside / "evil.py").write_text(f"open({str(mark)!r}, 'w').close()\ndef f(g, ops): return 1.0\n")
    inner = tmp_path / "inner"
    inner.mkdir()
    os.symlink(outside, inner / "pkg")
    f = problem_with(inner, "pkg.evil:f")
    with pytest.raises(ProblemError, match="outside the problem file's folder"):
        Problem.from_toml(f)
    assert not mark.exists()


def test_a_dotted_name_below_the_folder_is_found(tmp_path):
    f = problem_with(tmp_path, "sub.mod:cap", "def cap(g, ops):\n    return ops.comp(g.z1, 2) + 2.0\n", "sub.mod")
    p = Problem.from_toml(f)
    assert "cap" in p.model.constraints.names


@pytest.mark.parametrize("body", ["import sys\nsys.exit()\n", "raise SystemExit(3)\n", "import sys\nsys.exit('bye')\n"])
def test_a_module_that_exits_when_imported_is_an_error(tmp_path, capsys, body):
    f = problem_with(tmp_path, "mine:f", body + "def f(g, ops):\n    return 1.0\n")
    rc, out, err = run(["optimize", str(f), "--out", str(tmp_path / "o"), "--no-plots"], capsys)
    assert rc == 2 and out == "" and err.count("\n") == 1, err
    assert "'mine:f'" in err and "exits when imported" in err and str(tmp_path / "mine.py") in err


BAD = {
    "nan": ("def f(g, ops):\n    m = ops.comp(g.z1, 2)\n    m[::3] = float('nan')\n    return m\n", "returned NaN at"),
    "shape": ("import numpy as np\ndef f(g, ops):\n    return np.zeros((2, 2))\n", "returned an array of shape (2, 2)"),
    "text": ("def f(g, ops):\n    return 'abc'\n", "returned a str, not numbers"),
    "raises": ("def f(g, ops):\n    return 1 / 0\n", "raised ZeroDivisionError: division by zero"),
    "exits": ("import sys\ndef f(g, ops):\n    sys.exit(1)\n", "raised SystemExit"),
    "args": ("def f(g):\n    return g.z1[2]\n", "must take two arguments (geometry, ops)"),
    "none": ("def f(g, ops):\n    pass\n", "returned a NoneType, not numbers"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_constraint_is_one_line_naming_file_module_and_function(tmp_path, capsys, case):
    text, needle = BAD[case]
    f = problem_with(tmp_path, "mine:f", text)
    rc, out, err = run(["optimize", str(f), "--out", str(tmp_path / "o"), "--no-plots"], capsys)
    assert rc == 2 and out == "" and err.count("\n") == 1 and "Traceback" not in err, err
    assert needle in err and str(f) in err and "'mine:f'" in err and str(tmp_path / "mine.py") in err, err
    assert not (tmp_path / "o" / "result.json").exists()


def test_the_nan_count_is_the_number_of_nan_samples(tmp_path):
    f = problem_with(tmp_path, "mine:f", BAD["nan"][0])
    with pytest.raises(ProblemError) as e:  # refused when the file is read: NaN at the file's design
        Problem.from_toml(f)
    n = int(str(e.value).rsplit(" of ", 1)[1].split()[0])
    assert f"returned NaN at {len(range(0, n, 3))} of {n} samples" in str(e.value) and n > 50


def test_nan_at_a_later_design_stops_the_run_with_the_count(tmp_path):
    # finite at the file's design (the first call), NaN at 10 samples of every later design
    text = (
        "CALLS = []\n"
        "def f(g, ops):\n"
        "    m = ops.comp(g.z1, 2) + 2.0\n"
        "    if CALLS:\n"
        "        m[:10] = float('nan')\n"
        "    CALLS.append(1)\n"
        "    return m\n"
    )
    f = problem_with(tmp_path, "mine:f", text)
    p = Problem.from_toml(f)
    n = p.model.samples.n_human  # a constraint runs over the active (human-feasible) samples
    with pytest.raises(ProblemError, match=f"constraint 'mine:f' .* returned NaN at 10 of {n} samples"):
        p.evaluate(np.array([[60.0]]))

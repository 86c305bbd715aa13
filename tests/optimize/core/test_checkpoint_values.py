"""A checkpoint's values checked as if a user had typed them, and its identity covering the bytes
of every input: crafted checkpoints (with their hashes updated) and changed data are refused."""

import copy
import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from exoopt.optimize import Problem
from exoopt.optimize.core.checkpoint import Checkpoint
from exoopt.optimize.core.codec import CheckpointError
from exoopt.optimize.core.signals import Interrupted, request_stop, stop_on_signals
from exoopt.optimize.search.sampling import grid_points, run_sample
from tests.test_parallel import small_problem

SETTINGS = {"command": "grid", "step": 30.0}


@pytest.fixture
def stopped_grid(tmp_path):
    """A grid of 750 designs in blocks of 100, stopped after its third block."""
    f = small_problem(tmp_path, n_samples=600)
    p = Problem.from_toml(f)
    G = grid_points(p, 30.0)
    ck = Checkpoint.open(tmp_path / "g", f, SETTINGS, resume=False)
    stop = lambda *a: a[1] == 3 and request_stop(signal.SIGINT)  # noqa: E731
    with stop_on_signals(), pytest.raises(Interrupted):
        run_sample(p, G, "grid", n_elite=3, chunk=100, checkpoint=ck, progress=stop)
    return f, p, G, tmp_path / "g"


def _crafted(folder, f, change):
    """The checkpoint in ``folder`` with ``change(ck)`` applied and saved (its hashes right)."""
    ck = Checkpoint.open(folder, f, SETTINGS, resume=True)
    change(ck)
    ck.save()
    return folder


def _resume(f, p, G, folder):
    ck = Checkpoint.open(folder, f, SETTINGS, resume=True)
    return run_sample(p, G, "grid", n_elite=3, chunk=100, checkpoint=ck)


def test_an_untouched_checkpoint_resumes(stopped_grid):
    f, p, G, folder = stopped_grid
    assert _resume(f, p, G, folder).n_evaluations == len(G)


def _swap(ck):
    d = ck.current["done"]
    d[0], d[1] = d[1], d[0]


def _set(key, value):
    def change(ck):
        ck.current["done"][1][key] = value

    return change


def _nan_objective(ck):
    cand = copy.deepcopy(ck.current["done"][2]["cand"])
    cand.objective[:] = np.nan
    ck.current["done"][2]["cand"] = cand


def _other_objective(ck):
    cand = copy.deepcopy(ck.current["done"][2]["cand"])
    cand.objective[:] = cand.objective + 1.0
    ck.current["done"][2]["cand"] = cand


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (_swap, "block 0: its best designs are not among the designs of its place in the grid"),
        (_set("n", -5), "block 1 counts -5 designs, not the 100 of its place in the grid"),
        (_set("x", np.zeros(3)), "block 1: its best designs are not among the designs"),
        (_nan_objective, "a Evaluation whose objective is NaN at a design that meets its requirements"),
        (_other_objective, "block 2: its best design's objective"),
    ],
)
def test_a_crafted_block_is_refused_naming_the_folder(stopped_grid, change, message):
    f, p, G, folder = stopped_grid
    _crafted(folder, f, change)
    with pytest.raises(CheckpointError, match=f"--resume '{folder}'") as e:
        _resume(f, p, G, folder)
    assert message in str(e.value) and "\n" not in str(e.value)


def test_a_crafted_numpy_random_state_is_refused(stopped_grid):
    f, _, _, folder = stopped_grid
    manifest = json.loads((folder / "checkpoint.json").read_text())
    manifest["numpy_random"] = "not a state"  # the manifest itself carries no hash
    (folder / "checkpoint.json").write_text(json.dumps(manifest))
    with pytest.raises(CheckpointError, match="field 'numpy_random' is not numpy's random state"):
        Checkpoint.open(folder, f, SETTINGS, resume=True)


def test_a_changed_data_file_is_refused_naming_it(tmp_path):
    q = tmp_path / "q.csv"
    q.write_text("w,x,y,z\n1,0,0,0\n0.5,0.5,0.5,0.5\n")
    f = tmp_path / "p.toml"
    f.write_text('samples = "q.csv"\n[bounds]\na1 = [20.0, 160.0]\n[objective]\nmaximize = "rom"\n')
    p = Problem.from_toml(f)
    inputs = p.input_digests()
    assert list(inputs) == [f"samples file {str(q)!r}"]
    Checkpoint.open(tmp_path / "ck", f, SETTINGS, resume=False, inputs=inputs).save()
    Checkpoint.open(tmp_path / "ck", f, SETTINGS, resume=True, inputs=p.input_digests())  # unchanged: resumes
    q.write_text("w,x,y,z\n1,0,0,0\n0.5,0.5,0.5,-0.5\n")
    with pytest.raises(CheckpointError, match=r"the samples file '.*q.csv' has changed since the checkpoint"):
        Checkpoint.open(tmp_path / "ck", f, SETTINGS, resume=True, inputs=Problem.from_toml(f).input_digests())
    with pytest.raises(CheckpointError, match="the checkpoint's run read the samples file"):
        Checkpoint.open(tmp_path / "ck", f, SETTINGS, resume=True, inputs={})


MARGIN = (
    'def tilt(g, ops):\n    """A margin always met."""\n    return ops.comp(g.z1, 2) * 0 + {}\n\n\n'
    "def lean(g, ops):\n    return tilt(g, ops)\n"
)


def test_a_changed_constraint_module_is_refused_naming_it(tmp_path):
    (tmp_path / "mymod.py").write_text(MARGIN.format(1.0))
    f = tmp_path / "p.toml"
    f.write_text(
        'n_samples = 300\nconstraints = ["mymod:tilt", "mymod:lean"]\n[bounds]\na1 = [20.0, 160.0]\n'
        '[objective]\nmaximize = "rom"\n'
    )
    p = Problem.from_toml(f)
    inputs = p.input_digests()
    assert list(inputs) == [f"constraint module {str(tmp_path / 'mymod.py')!r}"]  # each module once
    Checkpoint.open(tmp_path / "ck", f, SETTINGS, resume=False, inputs=inputs).save()
    Checkpoint.open(tmp_path / "ck", f, SETTINGS, resume=True, inputs=p.input_digests())  # unchanged: resumes
    (tmp_path / "mymod.py").write_text(MARGIN.format(2.0))
    with pytest.raises(CheckpointError, match=r"the constraint module '.*mymod.py' has changed since the checkpoint"):
        Checkpoint.open(tmp_path / "ck", f, SETTINGS, resume=True, inputs=Problem.from_toml(f).input_digests())


def test_grid_resume_after_its_constraint_module_changed_is_refused(tmp_path, monkeypatch, capsys):
    from exoopt.cli import main

    monkeypatch.chdir(tmp_path)
    (tmp_path / "mymod.py").write_text(MARGIN.format(1.0))
    (tmp_path / "p.toml").write_text(
        'n_samples = 300\nconstraints = ["mymod:tilt"]\n[bounds]\na1 = [20.0, 160.0]\n[objective]\nmaximize = "rom"\n'
    )
    assert main(["grid", "p.toml", "--step", "30", "--checkpoint", "ck"]) == 0
    (tmp_path / "mymod.py").write_text(MARGIN.format(2.0))
    capsys.readouterr()
    before = (tmp_path / "ck" / "checkpoint.json").read_bytes()
    assert main(["grid", "p.toml", "--step", "30", "--resume", "ck"]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "exoopt: error: --resume 'ck': the constraint module 'mymod.py' has changed since the checkpoint was "
        "written; restore it, or start again without --resume"
    ]
    assert (tmp_path / "ck" / "checkpoint.json").read_bytes() == before


def test_a_problem_from_stdin_is_hashed_on_the_bytes_read(tmp_path):
    """``cat a.toml | exoopt grid /dev/stdin``, then another problem through stdin: refused."""
    a = 'mode = 2\nn_samples = 300\nsampler = "random"\n[bounds]\na1 = [20.0, 160.0]\na2 = [20.0, 160.0]\n'
    a += '[objective]\nmaximize = "rom"\n[optimizer]\nstep = 70\n'
    b = a.replace("mode = 2", "mode = 1")
    env = {**os.environ, "PYTHONPATH": os.getcwd()}
    exo = [sys.executable, "-m", "exoopt", "grid", "/dev/stdin", "--scheduler", "serial"]

    def grid(text, *args):
        return subprocess.run([*exo, *args], input=text, capture_output=True, text=True, env=env, timeout=300)

    first = grid(a, "--checkpoint", str(tmp_path / "ck"))
    assert first.returncode == 0, first.stderr
    again = grid(a, "--resume", str(tmp_path / "ck"))
    assert again.returncode == 0 and again.stdout == first.stdout
    other = grid(b, "--resume", str(tmp_path / "ck"))
    assert other.returncode == 2 and other.stdout == "" and other.stderr.count("\n") == 1
    assert "the problem file '/dev/stdin' has changed since the checkpoint was written" in other.stderr


def test_the_saved_evolution_state_is_checked_when_the_command_line_opens_it():
    """The check of a saved DE, GA or NSGA-II state is registered before a resume reads one (it
    was registered only when a stage first ran, so ``state.n = -5`` resumed unchecked)."""
    code = (
        "import exoopt.cli.optimize, exoopt.optimize.search.global_stages\n"
        "from exoopt.optimize.core.checkpoint import STATE_CHECKS\n"
        "print(sorted(k for k in ('ga', 'nsga2') if k in STATE_CHECKS))\n"
    )
    env = {**os.environ, "PYTHONPATH": os.getcwd()}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert out.stdout.strip() == "['ga', 'nsga2']", out.stderr


def test_a_running_stage_of_a_kind_without_a_check_is_refused():
    from exoopt.optimize.core.checkpoint import check_current

    with pytest.raises(CheckpointError, match="the running stage's kind 'nope' is not one whose state exoopt checks"):
        check_current({"index": 0, "kind": "nope"})


@pytest.fixture
def stopped_kept_grid(tmp_path):
    """A grid of 750 designs in blocks of 100 with every design's figures kept, stopped after its third block."""
    f = small_problem(tmp_path, n_samples=600)
    p = Problem.from_toml(f)
    G = grid_points(p, 30.0)
    ck = Checkpoint.open(tmp_path / "g", f, SETTINGS, resume=False)
    stop = lambda *a: a[1] == 3 and request_stop(signal.SIGINT)  # noqa: E731
    with stop_on_signals(), pytest.raises(Interrupted):
        run_sample(p, G, "grid", n_elite=3, chunk=100, checkpoint=ck, progress=stop, keep=True)
    return f, p, G, tmp_path / "g"


def _swap_block_files(ck):
    a, b = ck.block_path(0), ck.block_path(1)
    ra, rb = a.read_bytes(), b.read_bytes()
    a.write_bytes(rb)
    b.write_bytes(ra)
    ck.blocks[0], ck.blocks[1] = ck.blocks[1], ck.blocks[0]  # the hashes follow the files


def _edit_block_file(ck):
    from exoopt.optimize.core.codec import dump_data, load_data, sha256_hex

    ev = load_data(ck.block_path(1).read_bytes())
    ev.objective[:] = ev.objective + 1.0
    raw = dump_data(ev)
    ck.block_path(1).write_bytes(raw)
    ck.blocks[1] = sha256_hex(raw)


@pytest.mark.parametrize(("change", "block"), [(_swap_block_files, 0), (_edit_block_file, 1)])
def test_a_kept_block_file_swapped_or_edited_is_refused(stopped_kept_grid, change, block):
    f, p, G, folder = stopped_kept_grid
    ck = Checkpoint.open(folder, f, SETTINGS, resume=True)
    whole = run_sample(p, G, "grid", n_elite=3, chunk=100, checkpoint=ck, keep=True)  # untouched: resumes
    assert len(whole.extra["evaluation"].objective) == len(G)
    ck = Checkpoint.open(folder, f, SETTINGS, resume=True)
    change(ck)
    ck.save()
    with pytest.raises(CheckpointError, match=f"--resume '{folder}'") as e:
        run_sample(
            p, G, "grid", n_elite=3, chunk=100, checkpoint=Checkpoint.open(folder, f, SETTINGS, resume=True), keep=True
        )
    assert f"block {block}: its file does not hold the figures of its designs" in str(e.value)


def _reopened(folder, change):
    """The checkpoint in ``folder`` reopened with its own identity, ``change(ck)`` applied and
    saved (its hashes right), as a folder edited with care would be."""
    from exoopt.optimize.core.codec import decode, read_npz

    manifest = json.loads((folder / "checkpoint.json").read_text())
    arrays = read_npz((folder / manifest["arrays"]["file"]).read_bytes())
    ident = decode(manifest["identity"], arrays)
    ck = Checkpoint.open(folder, ident["problem"], ident["settings"], True, ident["problem_sha256"], ident["inputs"])
    change(ck)
    ck.save()


SMALL_DE = (
    'mode = 2\neps = 0.3\nn_samples = 300\nsampler = "random"\ndesign = [90.0, 31.2, 59.6, 63.4, -39.8]\n'
    "[bounds]\na0x = [-45.0, 90.0]\na0y = [0.0, 45.0]\na1 = [20.0, 160.0]\na2 = [20.0, 160.0]\n"
    'a3 = [-60.0, 0.0]\n[objective]\nmaximize = "rom"\n[optimizer]\nmethod = "de"\npopulation = 10\n'
    "generations = {generations}\nrestarts = {restarts}\nrefine = false\nseed = 0\nselection_samples = 0\n"
    "validation_samples = 0\n"
)


@pytest.fixture
def finished_de(tmp_path, monkeypatch, capsys):
    """``exoopt optimize`` of a small DE run, finished: its folder holds one finished stage."""
    from exoopt.cli import main

    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.toml").write_text(SMALL_DE.format(generations=3, restarts=1))
    assert main(["optimize", "p.toml", "--out", "o", "--no-plots", "--scheduler", "serial"]) == 0
    capsys.readouterr()
    return tmp_path / "o"


def _nan_stage_objective_and_keys(ck):
    ev = ck.stages[0].evaluation
    ev.objective[:] = np.nan
    ev.keys[:] = np.nan


def _short_stage_x(ck):
    ck.stages[0].x = ck.stages[0].x[:3]


def _short_stage_elite(ck):
    ck.stages[0].elite = ck.stages[0].elite[:, :3]


def _wide_stage_keys(ck):
    ev = ck.stages[0].evaluation
    ev.keys = np.hstack([ev.keys, ev.keys])


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (_wide_stage_keys, "finished stage 0 ('de'): its evaluation has 2 keys, not the objective's 1"),
        (
            _nan_stage_objective_and_keys,
            "checkpoint.json is damaged: finished stage 0: a Evaluation whose objective is NaN at a design that "
            "meets its requirements",
        ),
        (_short_stage_x, "finished stage 0 ('de'): its x has 3 values, not the problem's 5"),
        (_short_stage_elite, "finished stage 0 ('de'): its elite designs have 3 values, not the problem's 5"),
    ],
)
def test_a_finished_stage_crafted_is_refused_in_one_line(finished_de, change, message, capsys):
    """A finished stage's NaN objective at a feasible design (its keys NaN too) resumed with exit
    0 and ``maximize rom = nan``; an ``x`` of 3 values for 5 variables was an IndexError."""
    from exoopt.cli import main

    _reopened(finished_de, change)
    assert main(["optimize", "p.toml", "--resume", "o", "--no-plots", "--scheduler", "serial"]) == 2
    out = capsys.readouterr()
    assert out.out == "" and out.err.splitlines() == [f"exoopt: error: --resume 'o': {message}"]


@pytest.mark.parametrize(
    ("violation", "objective", "keys", "bad"),
    [
        (0.0, np.nan, np.nan, "objective is NaN at a design that meets its requirements"),
        (0.0, np.nan, np.inf, "objective is NaN at a design that meets its requirements"),
        (0.0, np.inf, np.inf, "objective is inf at a design that meets its requirements"),
        (1.5, np.nan, 2.0, "objective is NaN at a design ranked by its figures"),
        (np.inf, np.nan, np.inf, None),  # an objective expression that is not a number there: infeasible
        (1.5, np.nan, np.inf, None),
        (0.0, 3.0, -3.0, None),
    ],
)
def test_a_feasible_design_has_a_finite_objective_whatever_its_keys(violation, objective, keys, bad):
    from exoopt.optimize.core.problem import Evaluation

    ev = Evaluation(np.array([[keys]]), np.array([violation]), np.array([objective]))
    problem = ev.checkpoint_check()
    assert problem == bad if bad is None else problem is not None and problem.startswith(bad)


def test_a_resumed_evolution_of_another_length_is_refused_before_any_evaluation(tmp_path, monkeypatch):
    """A DE state of its second run (of three restarts) with an incumbent of 3 values: refused
    before the first run is recomputed (it was refused after it, about 9 s on the full sets)."""
    from exoopt.optimize import optimize

    f = tmp_path / "p.toml"
    f.write_text(SMALL_DE.format(generations=6, restarts=3))
    p = Problem.from_toml(f)
    stop = lambda stage, gen, *a: gen >= 3 and request_stop(signal.SIGINT)  # noqa: E731
    with stop_on_signals(), pytest.raises(Interrupted):
        optimize(p, progress=stop, checkpoint=tmp_path / "ck", resume=False)

    def short(ck):
        assert ck.current["state"]["restart"] == 1
        ck.current["state"]["bestx"] = ck.current["state"]["bestx"][:3]

    _reopened(tmp_path / "ck", short)
    calls = []
    real = type(p).evaluate
    monkeypatch.setattr(type(p), "evaluate", lambda self, X: calls.append(len(X)) or real(self, X))
    with pytest.raises(CheckpointError) as e:
        optimize(Problem.from_toml(f), checkpoint=tmp_path / "ck", resume=True)
    assert calls == [], "work before the refusal"
    assert str(e.value) == f"--resume '{tmp_path / 'ck'}': the ga stage's state.bestx has 3 values, not the problem's 5"


def test_a_refused_grid_block_is_the_only_line(tmp_path, monkeypatch, capsys):
    """``exoopt grid --resume`` printed ``grid: N designs over … blocks`` before refusing a block."""
    from exoopt.cli import main

    monkeypatch.chdir(tmp_path)
    (tmp_path / "g.toml").write_text(SMALL_DE.format(generations=3, restarts=1).split("[optimizer]")[0])
    assert (
        main(["grid", "g.toml", "--step", "12", "--scheduler", "serial", "--checkpoint", "ck"]) == 0
    )  # 41,472 designs: 3 blocks
    capsys.readouterr()

    def minus_five(ck):
        ck.current["done"][1]["n"] = -5

    _reopened(tmp_path / "ck", minus_five)
    assert main(["grid", "g.toml", "--step", "12", "--scheduler", "serial", "--resume", "ck"]) == 2
    out = capsys.readouterr()
    assert out.out == "" and out.err.splitlines() == [
        "exoopt: error: --resume 'ck': block 1 counts -5 designs, not the 20000 of its place in the grid"
    ]


@pytest.fixture
def stopped_front(tmp_path):
    """An NSGA-II front stopped after its second generation: the problem file and the folder."""
    from pathlib import Path

    from exoopt.optimize import optimize

    text = (Path(__file__).parents[3] / "problems" / "seed000_pareto_mode2.toml").read_text()
    f = tmp_path / "front.toml"
    f.write_text('n_samples = 300\nsampler = "random"\n' + text)
    stop = lambda stage, gen, *a: gen >= 1 and request_stop(signal.SIGINT)  # noqa: E731
    with stop_on_signals(), pytest.raises(Interrupted):
        optimize(Problem.from_toml(f), population=8, generations=4, progress=stop, checkpoint=tmp_path / "ck")
    return f, tmp_path / "ck"


def _narrow_seen(key, cols):
    def change(ck):
        assert ck.current["kind"] == "nsga2"
        ck.current["state"][key][0] = ck.current["state"][key][0][:, :cols]

    return change


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (_narrow_seen("X", 3), "the nsga2 stage's state.X[0] has 3 variables, not the problem's 6"),
        (_narrow_seen("F", 1), "the nsga2 stage's state.F[0] has 1 objectives, not the stage's 2"),
    ],
)
def test_the_designs_an_nsga2_stage_saw_are_of_the_problem(stopped_front, monkeypatch, change, message):
    """The designs, objectives and violations NSGA-II keeps for its front: refused as the folder
    is opened when of another width (they were stacked with the new ones, a ValueError)."""
    from exoopt.optimize import optimize

    f, folder = stopped_front
    _reopened(folder, change)
    p = Problem.from_toml(f)
    calls = []
    real = type(p).evaluate
    monkeypatch.setattr(type(p), "evaluate", lambda self, X: calls.append(len(X)) or real(self, X))
    with pytest.raises(CheckpointError) as e:
        optimize(p, population=8, generations=4, checkpoint=folder, resume=True)
    assert calls == [], "work before the refusal"
    assert str(e.value) == f"--resume '{folder}': {message}"


@pytest.mark.parametrize(("restarts", "tag"), [(3, 3), (3, 7), (1, 1)])
def test_a_saved_restart_out_of_range_is_refused_before_any_evaluation(tmp_path, monkeypatch, restarts, tag):
    """A DE state saved in run ``tag`` of a stage of ``restarts`` runs: it was taken for a fresh
    stage (its saved generations dropped without a word)."""
    from exoopt.optimize import optimize

    f = tmp_path / "p.toml"
    f.write_text(SMALL_DE.format(generations=6, restarts=restarts))
    stop = lambda stage, gen, *a: gen >= 1 and request_stop(signal.SIGINT)  # noqa: E731
    with stop_on_signals(), pytest.raises(Interrupted):
        optimize(Problem.from_toml(f), progress=stop, checkpoint=tmp_path / "ck", resume=False)
    _reopened(tmp_path / "ck", lambda ck: ck.current["state"].update(restart=tag))
    p = Problem.from_toml(f)
    calls = []
    real = type(p).evaluate
    monkeypatch.setattr(type(p), "evaluate", lambda self, X: calls.append(len(X)) or real(self, X))
    with pytest.raises(CheckpointError) as e:
        optimize(p, checkpoint=tmp_path / "ck", resume=True)
    assert calls == [], "work before the refusal"
    want = f"the ga stage's state.restart {tag} is not one of the {restarts} restarts of the run's settings"
    assert str(e.value) == f"--resume '{tmp_path / 'ck'}': {want}"


@pytest.mark.parametrize(
    "name",
    [
        "seed000_hard_margin_reaching",
        "seed000_pareto_mode2",
        "seed000_table3_mode2_eps0.3",
        "seed001_3_3_pareto",
        "seed001_3_3_arm_weight",
        "seed001_exercise_smallest",
        "seed001_exercise_motors",
    ],
)
def test_a_problems_key_count_is_that_of_its_evaluation(name):
    """``key_count()`` (what a finished stage's keys are checked against) is the number of
    columns `Problem.evaluate` gives, for each kind of problem and objective."""
    from pathlib import Path

    p = Problem.from_toml(Path(__file__).parents[3] / "problems" / f"{name}.toml")
    assert p.key_count() == p.evaluate(p.lower[None, :]).keys.shape[1]

"""The selection and validation sets, the selection stage and the validation figures of a ROM run."""

import json
import math
import signal
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from exoopt.optimize import Problem, optimize
from exoopt.optimize.core.checkpoint import Checkpoint
from exoopt.optimize.core.schema import ProblemError
from exoopt.optimize.core.settings import settings_for
from exoopt.optimize.core.signals import Interrupted, request_stop, stop_on_signals
from exoopt.optimize.exo.sample_sets import SEED_BASE, binomial_se, build_large_set, large_set_seed
from exoopt.optimize.exo.select import distinct, select_stage
from exoopt.results import write_result_dir

ROOT = Path(__file__).parents[3]
PROBLEMS = ROOT / "problems"


def _problem(tmp_path, name="seed000_table3_mode2_eps0.1.toml", top=""):
    text = (PROBLEMS / name).read_text()
    f = tmp_path / "p.toml"
    f.write_text(top + text)
    return Problem.from_toml(f)


def _min_distance(qa, qb):
    """Smallest chord between the rotations of two sets (q and -q one rotation)."""
    d, _ = cKDTree(np.vstack([qb, -qb])).query(qa, k=1)
    return float(d.min())


@pytest.mark.parametrize(
    "top", ['n_samples = 3000\nsampler = "random"\n', 'n_samples = 3000\nsampler = "random"\nseed = 7\n']
)
def test_large_sets_share_no_rotation_with_the_training_set_and_each_other(tmp_path, top):
    p = _problem(tmp_path, top=top)
    sel = build_large_set(p, "selection", 20_000)
    val = build_large_set(p, "validation", 20_000)
    qt = p.model.samples.quaternions
    qs, qv = sel.model.samples.quaternions, val.model.samples.quaternions
    assert qs.shape == qv.shape == (20_000, 4)
    for a, b in ((qs, qt), (qv, qt), (qs, qv)):
        assert _min_distance(a, b) > 1e-9
    seed = p.spec.options.get("seed", 0)
    assert sel.seed == SEED_BASE["selection"] + seed and val.seed == SEED_BASE["validation"] + seed
    assert sel.info() == {
        "method": "super-fibonacci-rotated",
        "seed": sel.seed,
        "n_samples": 20_000,
        "n_human": sel.n_human,
    }
    assert val.info()["method"] == "random"
    # the problem's model otherwise: mode, eps, clearance, collision, constraints
    assert (sel.model.mode, sel.model.eps, sel.model.clearance_deg) == (
        p.model.mode,
        p.model.eps,
        p.model.clearance_deg,
    )
    assert sel.model.collision == p.model.collision


def test_large_sets_are_deterministic_for_a_seed_and_change_with_it(tmp_path):
    p = _problem(tmp_path, top='n_samples = 2000\nsampler = "random"\n')
    a = build_large_set(p, "selection", 5000).model.samples.quaternions
    b = build_large_set(p, "selection", 5000).model.samples.quaternions
    assert np.array_equal(a, b)
    q = _problem(tmp_path, top='n_samples = 2000\nsampler = "random"\nseed = 3\n')
    c = build_large_set(q, "selection", 5000).model.samples.quaternions
    assert _min_distance(a, c) > 1e-9
    assert large_set_seed("validation", 3) == SEED_BASE["validation"] + 3
    with pytest.raises(ValueError, match="role"):
        large_set_seed("training", 0)
    with pytest.raises(ValueError, match="selection_samples 1"):
        build_large_set(p, "selection", 1)
    assert build_large_set(p, "selection", 0) is None


def test_a_task_problem_samples_its_own_region_at_the_same_density(tmp_path):
    p = _problem(tmp_path, "seed000_task_A.toml", top='n_samples = 20000\nsampler = "random"\n')
    sel = build_large_set(p, "selection", 60_000)
    s = sel.model.samples
    # every counted sample lies in task A and is human-feasible
    assert np.all(s.in_task[s.active]) and np.all(s.human.feasible[s.active])
    # the same share of the space as the training set's (binomial tolerance, 5 sigma)
    f_train = p.model.n_human / p.model.samples.n_samples
    f_sel = sel.n_human / sel.n_samples
    sigma = math.sqrt(f_train * (1 - f_train) / p.model.samples.n_samples)
    assert abs(f_sel - f_train) < 5 * sigma


def test_file_samples_have_no_large_sets():
    p = Problem.from_toml(PROBLEMS / "seed000_hard_margin_reaching.toml")
    assert build_large_set(p, "validation", 10_000) is None


def test_binomial_standard_error_by_hand():
    assert binomial_se(80.0, 10_000) == pytest.approx(0.4, abs=1e-12)  # 100 sqrt(0.8 * 0.2 / 1e4)
    assert binomial_se(50.0, 2500) == pytest.approx(1.0, abs=1e-12)
    assert binomial_se(100.0, 7) == 0.0
    np.testing.assert_allclose(binomial_se(np.array([80.0, 50.0]), 2500), [0.8, 1.0])
    with pytest.raises(ValueError, match="n_human"):
        binomial_se(50.0, 0)


def test_distinct_keeps_first_of_repeats():
    X = np.array([[1.0, 2.0], [1.0, 2.0 + 1e-12], [3.0, 4.0], [1.0, 2.0]])
    np.testing.assert_array_equal(distinct(X), [[1.0, 2.0], [3.0, 4.0]])


def test_selection_stage_returns_the_best_candidate_on_the_selection_set(tmp_path):
    p = _problem(tmp_path, top='n_samples = 3000\nsampler = "random"\n')
    sel = build_large_set(p, "selection", 30_000)
    rng = np.random.default_rng(11)
    C = rng.uniform(p.lower, p.upper, (12, p.n_free))
    C[3] = [70.0, 33.0, 64.0, 70.0, -26.0]  # a good design among random ones
    st = select_stage(p, np.vstack([C, C[:2]]), sel, n_polish=0, generations=40, polish=False)
    roms = p.rom(C, sel.model)
    assert st.extra["n_candidates"] == 12
    assert st.objective == pytest.approx(roms.max(), abs=1e-12)
    assert np.array_equal(st.x, C[int(np.argmax(roms))])
    assert st.extra["selection_rom"] == sorted(st.extra["selection_rom"], reverse=True)
    # polished: at least the best candidate, and the best of every design it ranked
    st2 = select_stage(p, C, sel, n_polish=2, generations=40)
    assert st2.objective >= roms.max()
    ranked = p.rom(st2.elite, sel.model)
    assert st2.objective == pytest.approx(ranked.max(), abs=1e-12)
    assert float(p.rom(st2.x[None, :], sel.model)[0]) == pytest.approx(st2.objective, abs=1e-12)
    assert p.on_model(sel.model).model is sel.model and p.model is not sel.model


def test_selection_search_is_deterministic_stays_in_bounds_and_never_loses_to_a_candidate(tmp_path):
    p = _problem(tmp_path, top='n_samples = 3000\nsampler = "random"\n')
    sel = build_large_set(p, "selection", 30_000)
    C = np.random.default_rng(5).uniform(p.lower, p.upper, (30, p.n_free))
    roms = p.rom(C, sel.model)
    a = select_stage(p, C, sel, generations=6, n_polish=1, seed=4)
    b = select_stage(p, C, sel, generations=6, n_polish=1, seed=4)
    np.testing.assert_array_equal(a.x, b.x)
    assert a.n_evaluations == b.n_evaluations > 30 + 100 * 7  # the ranking, the DE's 7 populations, the polish
    assert np.all(a.elite >= p.lower) and np.all(a.elite <= p.upper)
    # better than the best candidate (random designs leave room), and the best of all it ranked
    assert a.objective > roms.max()
    assert a.objective == pytest.approx(float(p.rom(a.elite, sel.model).max()), abs=1e-12)
    assert a.extra["rerank_best"] == pytest.approx(roms.max(), abs=1e-12)
    # the DE alone (no polish) and the re-ranking alone: each never below the re-ranking
    de = select_stage(p, C, sel, generations=6, n_polish=0, seed=4)
    assert roms.max() <= de.objective <= a.objective + 1e-12
    other = select_stage(p, C, sel, generations=6, n_polish=0, seed=5)
    assert not np.array_equal(other.x, de.x)  # the seed drives the search


def test_rom_run_returns_the_selection_best_and_records_every_set(tmp_path):
    p = _problem(tmp_path, top='n_samples = 3000\nsampler = "random"\n')
    kw = {"seed": 2, "population": 20, "generations": 4, "refine": False, "polish": True}
    r = optimize(p, **kw, selection_samples=20_000, validation_samples=25_000)
    assert [s.method for s in r.stages] == ["de", "pattern", "select"]
    sel = build_large_set(p, "selection", 20_000)
    val = build_large_set(p, "validation", 25_000)
    # the answer: the best on the selection set of every design the stages ranked
    cand = np.vstack([r.stages[0].elite, r.stages[0].x, r.stages[1].x])
    assert r.selection_rom_percent >= p.rom(cand, sel.model).max() - 1e-12
    assert r.selection_rom_percent == pytest.approx(float(p.rom(r.x[None, :], sel.model)[0]), abs=1e-12)
    # rom_percent stays the training set's; validation from the third set with its binomial SE
    assert r.objective == pytest.approx(float(p.rom(r.x[None, :])[0]), abs=1e-12)
    v = float(p.rom(r.x[None, :], val.model)[0])
    assert r.validation_rom_percent == pytest.approx(v, abs=1e-12)
    assert r.validation_rom_se == pytest.approx(100 * math.sqrt(v / 100 * (1 - v / 100) / val.n_human), rel=1e-12)
    d = json.loads(json.dumps(r.to_dict()))
    sets = d["sample_sets"]
    assert sets["training"] == {
        "method": "random",
        "seed": 0,
        "n_samples": 3000,
        "n_human": p.model.n_human,
        "rom_percent": r.objective,
        "rom_se": pytest.approx(binomial_se(r.objective, p.model.n_human)),
    }
    assert sets["selection"]["n_samples"] == 20_000 and sets["selection"]["n_human"] == sel.n_human
    assert sets["validation"]["seed"] == val.seed and sets["validation"]["rom_percent"] == r.validation_rom_percent
    assert d["validation_rom_se"] == r.validation_rom_se
    assert "selection_rom_percent" in d["reference"] and "validation_rom_percent" in d["reference"]
    write_result_dir(r, tmp_path / "out", plots=False)
    assert json.loads((tmp_path / "out" / "result.json").read_text())["sample_sets"] == sets


def test_default_rom_pipeline_is_de_then_selection(tmp_path):
    p = _problem(tmp_path, top='n_samples = 3000\nsampler = "random"\n')
    r = optimize(p, seed=2, population=20, generations=4, selection_samples=20_000)
    assert [s.method for s in r.stages] == ["de", "select"]
    assert r.settings["refine"] is False and r.settings["polish"] is False and r.settings["elite"] == 100
    assert r.settings["select_generations"] == 40 and r.settings["select_polish"] == 0
    assert r.settings["selection_samples"] == 20_000 and r.settings["validation_samples"] == 1_000_000
    # the search on the selection set counts its designs
    assert r.stages[1].n_evaluations >= 100 * 41


def test_selection_off_keeps_the_training_best(tmp_path):
    p = _problem(tmp_path, top='n_samples = 3000\nsampler = "random"\n')
    r = optimize(p, seed=2, population=20, generations=4, polish=True, selection_samples=0, validation_samples=0)
    assert [s.method for s in r.stages] == ["de", "pattern"]
    assert r.objective >= max(s.objective for s in r.stages) - 1e-12
    assert r.validation_rom_percent is None and set(r.sample_sets) == {"training"}


def test_optimizer_keys_of_the_large_sets_are_checked(tmp_path):
    text = (PROBLEMS / "seed000_table3_mode2_eps0.toml").read_text()
    for bad, msg in (("selection_samples = 1", "0 \\(off\\) or at least 2"), ("select_polish = -1", "at least 0")):
        f = tmp_path / "bad.toml"
        f.write_text(text + bad + "\n")
        with pytest.raises(ProblemError, match=msg):
            Problem.from_toml(f)
    f = tmp_path / "ok.toml"
    f.write_text(text + "selection_samples = 0\nvalidation_samples = 40000\nselect_polish = 0\npolish = false\n")
    assert Problem.from_toml(f).spec.optimizer["selection_samples"] == 0


@pytest.mark.parametrize("after", ["de", "select"])
def test_resumed_run_equals_the_uninterrupted_one_with_the_selection_stage(tmp_path, after):
    f = tmp_path / "p.toml"
    f.write_text('n_samples = 3000\nsampler = "random"\n' + (PROBLEMS / "seed000_task_B.toml").read_text())
    p = Problem.from_toml(f)
    kw = {"seed": 1, "population": 12, "generations": 3, "refine": False, "selection_samples": 20_000}
    ref = optimize(p, **kw)
    s = settings_for(p, kw)

    class StopAfter(Checkpoint):
        def stage_done(self, stage):
            if stage.method == after:
                request_stop(signal.SIGTERM)
            super().stage_done(stage)

    ck = StopAfter(tmp_path / "ck", Checkpoint.open(tmp_path / "ck", f, s, resume=False).identity)
    with stop_on_signals(announce=False), pytest.raises(Interrupted):
        optimize(p, **kw, checkpoint=ck)
    again = Checkpoint.open(tmp_path / "ck", f, s, resume=True)
    assert again.stages[-1].method == after
    got = optimize(p, **kw, checkpoint=again)
    assert np.array_equal(got.x, ref.x) and got.history == ref.history and got.n_evaluations == ref.n_evaluations
    assert got.stages[-1].extra == ref.stages[-1].extra and np.array_equal(got.stages[-1].elite, ref.stages[-1].elite)
    assert got.to_dict()["sample_sets"] == ref.to_dict()["sample_sets"]

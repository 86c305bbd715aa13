"""optimize(): stages never make the answer worse, same seed same result, hard margins verified independently."""

import itertools
from pathlib import Path

import numpy as np
import pytest

from exoopt.exo.margins import default_constraints, exo_geometry
from exoopt.optimize import Problem, ProblemError, optimize
from exoopt.optimize.core.schema import validate
from exoopt.results import write_result_dir

ROOT = Path(__file__).parent.parent.parent
PROBLEMS = ROOT / "problems"


def sel_model(p):
    from exoopt.optimize.exo.sample_sets import LARGE_SAMPLES, build_large_set

    return build_large_set(p, "selection", LARGE_SAMPLES).model


def test_rom_problem_stages_and_reference():
    p = Problem.from_toml(PROBLEMS / "seed000_table3_mode1_eps0.1.toml")
    r = optimize(p, seed=3, population=40, generations=6, refine=True, polish=True)
    glob, *_rest = r.stages
    assert glob.method == "de" and glob.n_evaluations == 40 * 6
    assert [s.method for s in r.stages] == ["de", "ipopt-surrogate", "pattern", "select"]
    # on the selection set, the answer is never worse than any training-set stage's best design
    sel = r.stages[-1].extra["selection_rom_percent"]
    assert r.selection_rom_percent == pytest.approx(sel, abs=1e-12)
    assert sel >= max(float(p.rom(s.x[None, :], sel_model(p))[0]) for s in r.stages[:-1]) - 1e-12
    # the stage's own figures are on the problem's sample set, like every stage's
    assert r.stages[-1].objective == pytest.approx(r.objective, abs=1e-12)
    assert r.objective == pytest.approx(r.metrics()["rom_percent"])
    # the reported ROM is the kernel's count of the reported design
    d = r.design
    rom = p.model.rom_of_designs(np.radians([[d[n] for n in ("a0x", "a0y", "a1", "a2", "a3")]]))[0]
    assert rom == pytest.approx(r.objective, abs=1e-9)
    assert 0 < r.validation_rom_percent <= 100
    assert r.reference["design"]["a0x"] == 27.2 and r.reference["in_bounds"]
    assert r.status in ("feasible", "optimal") and r.exit_status == 0


@pytest.mark.parametrize("method", ["ga", "de"])
def test_global_stages_stay_in_bounds_and_spend_their_budget(method):
    p = Problem.from_toml(PROBLEMS / "seed000_table3_mode2_eps0.2.toml")
    r = optimize(p, seed=1, population=30, generations=5, method=method, refine=False)
    glob = r.stages[0]
    assert glob.method == method and glob.n_evaluations == 30 * 5
    assert [h["generation"] for h in glob.history] == list(range(1, 6))
    # the best ever seen is monotone over the generations
    best = [h["best"] for h in glob.history]
    assert all(b2 >= b1 for b1, b2 in itertools.pairwise(best))
    x = np.array([r.design[n] for n in p.free])
    assert np.all(x >= p.lower - 1e-12) and np.all(x <= p.upper + 1e-12)


def test_same_seed_same_result_and_history():
    p = Problem.from_toml(PROBLEMS / "seed000_task_B.toml")
    a = optimize(p, seed=5, population=30, generations=4, refine=False)
    b = optimize(p, seed=5, population=30, generations=4, refine=False)
    assert a.design == b.design and a.objective == b.objective
    assert a.history == b.history
    c = optimize(p, seed=6, population=30, generations=4, refine=False)
    assert c.history != a.history


def test_hard_margins_hold_on_every_required_sample():
    p = Problem.from_toml(PROBLEMS / "seed000_hard_margin_reaching.toml")
    r = optimize(p, seed=0, population=60, generations=10, starts=2)
    assert r.status in ("optimal", "feasible")
    assert r.objective <= p.reference["a1"] + p.reference["a2"]
    # independent check with the numpy definitions: every margin, clearance and eps included
    m = p.model
    d = np.radians([r.design[n] for n in ("a0x", "a0y", "a1", "a2", "a3")])
    R = m.samples.R[m.samples.active]
    geo = exo_geometry(d, R[:, :, 0].T, R[:, :, 2].T, m.mode, 0.2, m.collision)
    g = default_constraints().margins(geo)
    clear = np.radians(5.0)
    for name, v in g.items():
        v = np.asarray(v)
        if "clearance" in name:
            assert v.min() >= clear - 1e-7, name
        else:
            assert v.min() > -1e-9, name
    assert all(v >= -1e-6 for v in r.min_margins.values())


def test_unreachable_requirement_is_infeasible_with_a_report(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text(
        (PROBLEMS / "seed000_hard_margin_reaching.toml")
        .read_text()
        .replace("a1 = [20.0, 160.0]", "a1 = [20.0, 21.0]")
        .replace("a2 = [20.0, 160.0]", "a2 = [20.0, 21.0]")
        .replace("recorded_reaching.csv", str(PROBLEMS / "recorded_reaching.csv"))
    )
    p = Problem.from_toml(f)
    r = optimize(p, seed=0, population=20, generations=3, starts=1)
    assert r.status == "infeasible" and r.exit_status == 1
    v = r.violations["reached_percent"]
    assert v["required"] == 100 and v["achieved"] < 100
    assert sum(r.violations["failures_by_constraint"].values()) > 0


def test_pareto_front_is_nondominated(tmp_path):
    p = Problem.from_toml(PROBLEMS / "seed000_pareto_mode2.toml")
    r = optimize(p, seed=1, population=24, generations=5)
    front = r.pareto
    assert len(front) >= 2
    eps = np.array([row["eps"] for row in front])
    rom = np.array([row["rom_percent"] for row in front])
    assert np.all(np.diff(eps) > 0) and np.all(np.diff(rom) < 0)  # more margin, less ROM
    assert np.all((eps >= 0) & (eps <= 0.3))
    # each point's ROM is the kernel's count at its own eps
    row = front[len(front) // 2]
    d = np.radians([[row[n] for n in ("a0x", "a0y", "a1", "a2", "a3")]])
    assert p.model.rom_of_designs(d, eps=np.array([row["eps"]]))[0] == pytest.approx(row["rom_percent"])
    files = {q.name for q in write_result_dir(r, tmp_path)}
    assert {"pareto.csv", "pareto.png", "result.json", "history.csv", "convergence.png"} <= files
    assert (tmp_path / "pareto.csv").read_text().splitlines()[0].startswith("eps,rom_percent,a0x")


def test_cable_complex_search_improves_on_a_poor_reference(tmp_path):
    text = (PROBLEMS / "seed001_3_3.toml").read_text().replace("n = 25", "n = 6")
    text = text.replace("r1 = 398.0", "r1 = 200.0").replace("d2 = 96.0", "d2 = 300.0")
    f = tmp_path / "c.toml"
    f.write_text(text)
    p = Problem.from_toml(f)
    r = optimize(p, seed=2, population=8, generations=10, starts=1)
    assert r.stages[0].method == "complex"
    assert r.metrics()["wmi"] >= r.reference["wmi"]
    assert set(r.design) == {"r1", "r2", "d1", "d2"}
    for n, (lo, hi) in p.spec.bounds.items():
        assert lo <= r.design[n] <= hi
    # the history records the objective (WMI) of each iteration, not the feasibility penalty
    rows = [h for h in r.history if h["stage"] == "complex"]
    best = np.array([h["best"] for h in rows])
    assert np.all((best > 0) & (best <= 1)) and best[-1] == pytest.approx(r.stages[0].evaluation.metrics["wmi"][0])
    n_eval = [h["n_evaluations"] for h in rows]
    assert n_eval == sorted(n_eval) and n_eval[0] < n_eval[-1]


def test_user_constraint_acts_in_the_optimiser():
    p = Problem.from_toml(ROOT / "examples" / "custom_constraint.toml")
    r = optimize(p, seed=0, population=30, generations=4)
    assert "joint2_below_cap" in r.min_margins and r.min_margins["joint2_below_cap"] >= 0
    plain = p.model.replace(constraints=None)
    d = np.radians([[r.design[n] for n in ("a0x", "a0y", "a1", "a2", "a3")]])
    assert plain.rom_of_designs(d)[0] >= r.objective  # the extra constraint only removes samples


def test_nothing_to_optimise_and_missing_module(tmp_path):
    with pytest.raises(ProblemError, match="names no variable"):
        Problem.from_spec(validate({"design": [71.5, 32.3, 63.8, 71.1, -25.7]}, tmp_path / "x.toml"))
    f = tmp_path / "p.toml"
    f.write_text('constraints = ["nowhere:fn"]\n[bounds]\na1 = [20, 160]\n')
    with pytest.raises(ProblemError, match="no module"):
        Problem.from_toml(f)


def test_status_from_the_kinds_best_value_and_the_certified_flag():
    """``optimal`` exactly when the objective is at its best possible value (every sample reached)
    or a recorded stage certified this very design; ``infeasible`` when a requirement is missed."""
    from exoopt.optimize import ExoProblem
    from exoopt.optimize.core.problem import Evaluation
    from exoopt.optimize.core.stage_result import StageResult
    from exoopt.optimize.run import _status
    from exoopt.optimize.search.ipopt import certifies

    p = ExoProblem(mode=2, n_samples=2000)
    x = np.array([71.5, 32.3, 63.8, 71.1, -25.7])

    def ev(rom, violation=0.0):
        return Evaluation(np.array([[-rom]]), np.array([violation]), np.array([rom]), {"rom_percent": np.array([rom])})

    assert _status(p, x, ev(100.0), []) == "optimal"
    assert _status(p, x, ev(99.99), []) == "feasible"
    assert _status(p, x, ev(100.0, violation=0.5), []) == "infeasible"
    cert = StageResult("ipopt-exchange", x.copy(), ev(90.0), 1, 0.0, certified=True)
    other = StageResult("ipopt-exchange", x + 1e-6, ev(90.0), 1, 0.0, certified=True)
    plain = StageResult("ipopt-exchange", x.copy(), ev(90.0), 1, 0.0)
    assert _status(p, x, ev(90.0), [plain, cert]) == "optimal"
    assert _status(p, x, ev(90.0), [plain, other]) == "feasible"  # a certificate of another design
    assert _status(p, x, ev(90.0), [plain]) == "feasible"
    # the certificate: a feasible design and a solve IPOPT reports as succeeded, not only acceptable
    assert certifies(["Infeasible_Problem_Detected", "Solve_Succeeded"], True)
    assert not certifies(["Solved_To_Acceptable_Level"], True)
    assert not certifies(["Solve_Succeeded"], False)
    # a minimising problem has no best possible value: a ROM of 100 is not a certificate there
    m = ExoProblem(mode=2, n_samples=2000, objective={"minimize": "a1 + a2"}, require={"reached_percent": 50})
    assert _status(m, x, ev(100.0), []) == "feasible"

"""ε-constraint polishing of ROM-ε fronts: targets, the fixed-ε problem, DE, the merged front, resume."""

import signal
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from exoopt.optimize import Problem, optimize
from exoopt.optimize.core.checkpoint import Checkpoint
from exoopt.optimize.core.settings import settings_for
from exoopt.optimize.core.signals import Interrupted, request_stop, stop_on_signals
from exoopt.optimize.exo.front import eps_targets, fixed_eps_problem
from exoopt.optimize.exo.sample_sets import build_large_set
from exoopt.optimize.search.evolution import de_search
from exoopt.optimize.search.nsga2 import nondominated
from exoopt.optimize.search.targets import merged_front
from exoopt.results import write_result_dir

ROOT = Path(__file__).parents[3]
KW = {"seed": 3, "population": 12, "generations": 3}
SMALL = {"front_population": 8, "front_generations": 3}


def _front_problem(tmp_path, n=1500, extra=""):
    text = (ROOT / "problems" / "seed000_pareto_mode2.toml").read_text()
    f = tmp_path / "front.toml"
    f.write_text(f'n_samples = {n}\nsampler = "random"\n' + text + extra)
    return f, Problem.from_toml(f)


def _small(tmp_path):
    extra = "".join(f"{k} = {v}\n" for k, v in {**SMALL, "selection_samples": 6000}.items())
    return _front_problem(tmp_path, extra=extra)


def test_eps_targets():
    np.testing.assert_allclose(eps_targets(0.0, 0.3), [0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3])
    np.testing.assert_allclose(eps_targets(0.0, 0.12), [0, 0.05, 0.1, 0.12])
    np.testing.assert_allclose(eps_targets(0.1, 0.1), [0.1])


def test_fixed_eps_problem_counts_as_the_front_problem_at_that_eps(tmp_path):
    _, p = _front_problem(tmp_path)
    sub = fixed_eps_problem(p, 0.15)
    assert sub.free == ("a0x", "a0y", "a1", "a2", "a3") and not sub.is_pareto
    X = np.random.default_rng(2).uniform(sub.lower, sub.upper, (20, 5))
    np.testing.assert_array_equal(sub.evaluate(X).objective, p.rom(np.column_stack([X, np.full(20, 0.15)])))
    assert p.model.eps == 0.0 and p.free[-1] == "eps"  # the front problem itself is unchanged


def test_de_search_is_seeded_stays_in_bounds_and_never_loses_its_start(tmp_path):
    _, p = _front_problem(tmp_path)
    sub = fixed_eps_problem(p, 0.1)
    x0 = np.array([[70.0, 33.0, 64.0, 70.0, -26.0]])
    a = de_search(sub, x0, population=10, generations=4, rng=np.random.default_rng(5))
    b = de_search(sub, x0, population=10, generations=4, rng=np.random.default_rng(5))
    assert np.array_equal(a[0], b[0]) and a[1] == b[1] and a[2] == 10 * 5
    assert np.all(a[0] >= sub.lower) and np.all(a[0] <= sub.upper)
    assert a[1] >= float(sub.rom(x0)[0])  # one-to-one survival keeps the warm start's ROM
    assert a[1] == pytest.approx(float(sub.rom(a[0][None, :])[0]))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 20), st.integers(0, 20)), min_size=1, max_size=40))
def test_nondominated_keeps_exactly_the_undominated_points(pts):
    F = -np.array(pts, float)  # minimised
    keep = set(nondominated(F).tolist())
    for i in range(len(F)):
        dominated = any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in range(len(F)))
        if dominated:
            assert i not in keep
    # every undominated value pair is represented once
    kept = {tuple(F[i]) for i in keep}
    assert len(kept) == len(keep)
    for i in range(len(F)):
        if not any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in range(len(F))):
            assert tuple(F[i]) in kept


def test_polished_front_is_nondominated_and_at_least_each_target_optimum(tmp_path):
    _f, p = _small(tmp_path)
    r = optimize(p, **KW)
    assert [s.method for s in r.stages] == ["nsga2", "front-polish"]
    pol = r.stages[1]
    assert pol.extra["targets"] == pytest.approx([0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3])
    F = np.array([[row["rom_percent"], row["eps"]] for row in r.pareto])
    for i in range(len(F)):  # no point of the front is dominated by another
        assert not any(np.all(F[j] >= F[i]) and np.any(F[j] > F[i]) for j in range(len(F)) if j != i)
    for e, rom in zip(pol.extra["targets"], pol.extra["rom"], strict=True):
        assert F[F[:, 1] >= e - 1e-12, 0].max() >= rom - 1e-12
    # the merged front is at least NSGA-II's own at every eps
    nsga = np.array([[row["rom_percent"], row["eps"]] for row in r.stages[0].extra["pareto_front"]])
    for e in pol.extra["targets"]:
        if np.any(nsga[:, 1] >= e):
            assert F[F[:, 1] >= e - 1e-12, 0].max() >= nsga[nsga[:, 1] >= e, 0].max() - 1e-12
    # pareto.csv: the selection set's ROM of each point
    sel = build_large_set(p, "selection", 6000)
    X = np.array([[row[n] for n in p.free] for row in r.pareto])
    np.testing.assert_allclose([row["selection_rom_percent"] for row in r.pareto], p.rom(X, sel.model))
    write_result_dir(r, tmp_path / "out")
    head = (tmp_path / "out" / "pareto.csv").read_text().splitlines()[0]
    assert head.startswith("eps,rom_percent,") and head.endswith(",selection_rom_percent")
    assert (tmp_path / "out" / "pareto.png").stat().st_size > 0


def test_front_polish_off_is_nsga2_alone(tmp_path):
    _f, p = _front_problem(tmp_path, extra="front_polish = false\n")
    r = optimize(p, **KW)
    assert [s.method for s in r.stages] == ["nsga2"] and r.pareto == r.stages[0].extra["pareto_front"]


def test_front_polish_resumes_after_a_target(tmp_path):
    f, p = _small(tmp_path)
    ref = optimize(p, **KW)
    s = settings_for(p, KW)

    class StopAfterTwoTargets(Checkpoint):
        def step(self, current):
            if current["kind"] == "front-polish" and len(current["done"]) == 2:
                request_stop(signal.SIGTERM)
            super().step(current)

    ck = StopAfterTwoTargets(tmp_path / "ck", Checkpoint.open(tmp_path / "ck", f, s, resume=False).identity)
    with stop_on_signals(announce=False), pytest.raises(Interrupted):
        optimize(p, **KW, checkpoint=ck)
    again = Checkpoint.open(tmp_path / "ck", f, s, resume=True)
    assert again.current["kind"] == "front-polish" and len(again.current["done"]) == 2 and len(again.stages) == 1
    got = optimize(p, **KW, checkpoint=again)
    assert got.pareto == ref.pareto and np.array_equal(got.x, ref.x) and got.history == ref.history


def test_merged_front_sorted_by_eps(tmp_path):
    _, p = _front_problem(tmp_path)
    X = np.column_stack([np.random.default_rng(0).uniform(p.lower[:5], p.upper[:5], (30, 5)), np.linspace(0, 0.3, 30)])
    Xf, ev = merged_front(p, X)
    eps = Xf[:, -1]
    assert np.all(np.diff(eps) > 0) and np.all(np.diff(ev.objective) < 0)


def test_monotone_sweep_makes_the_polished_rom_nonincreasing_in_eps(tmp_path):
    from exoopt.optimize.exo.front import monotone_sweep

    _, p = _front_problem(tmp_path)
    rng = np.random.default_rng(4)
    eps = np.array([0.0, 0.1, 0.2, 0.3])
    P = np.column_stack([rng.uniform(p.lower[:5], p.upper[:5], (4, 5)), eps])
    P[3, :5] = [70.0, 33.0, 64.0, 70.0, -26.0]  # a good design at the largest eps only
    Q = monotone_sweep(p, P)
    np.testing.assert_array_equal(Q[:, -1], eps)  # each target keeps its eps
    rom = p.rom(Q)
    assert np.all(np.diff(rom) <= 0)
    assert np.all(rom >= p.rom(P) - 1e-12)  # never worse than the target's own design

"""The evolutionary global stage in independent restarts (`run_restarts`)."""

import signal

import numpy as np
import pytest

from exoopt.optimize import Problem, optimize
from exoopt.optimize.core.checkpoint import Checkpoint
from exoopt.optimize.core.settings import settings_for
from exoopt.optimize.core.signals import Interrupted, request_stop, stop_on_signals
from exoopt.optimize.core.stage_result import ranks_ahead
from exoopt.optimize.search.evolution import restart_generations, restart_seed, run_evolution, run_restarts
from tests.test_parallel import small_problem


def test_restart_generations_split_the_budget():
    assert restart_generations(500, 3) == [167, 167, 166]
    assert restart_generations(5, 1) == [5] and restart_generations(4, 4) == [1, 1, 1, 1]
    assert sum(restart_generations(101, 7)) == 101
    with pytest.raises(ValueError, match="restarts 6"):
        restart_generations(5, 6)
    assert restart_seed(9, 0) == 9 and len({restart_seed(9, k) for k in range(5)}) == 5
    assert 0 <= restart_seed(2**32 - 1, 3) < 2**32


@pytest.mark.parametrize("algorithm", ["de", "ga"])
def test_restarts_are_independent_runs_combined(tmp_path, algorithm):
    p = Problem.from_toml(small_problem(tmp_path))
    kw = {"population": 12, "n_elite": 5, "algorithm": algorithm}
    one = run_restarts(p, restarts=1, generations=7, seed=3, **kw)
    alone = run_evolution(p, generations=7, seed=3, **kw)
    np.testing.assert_array_equal(one.x, alone.x)
    assert one.history == alone.history
    got = run_restarts(p, restarts=3, generations=7, seed=3, **kw)
    runs = [run_evolution(p, generations=g, seed=restart_seed(3, k), **kw) for k, g in enumerate([3, 2, 2])]
    best = runs[0]
    for r in runs[1:]:
        if ranks_ahead(r.evaluation, best.evaluation):
            best = r
    np.testing.assert_array_equal(got.x, best.x)
    assert got.objective == best.objective == max(r.objective for r in runs)
    # the budget is the single run's; the history is the runs' generations one after another
    assert got.n_evaluations == sum(r.n_evaluations for r in runs) == alone.n_evaluations
    assert [h["generation"] for h in got.history] == list(range(1, len(got.history) + 1))
    assert len(got.history) == sum(len(r.history) for r in runs)
    assert got.history[-1]["n_evaluations"] == got.n_evaluations
    # every run's elite is handed on, best first
    for r in runs:
        for x in r.elite:
            assert any(np.allclose(x, e, rtol=0, atol=1e-9) for e in got.elite)
    roms = p.rom(got.elite)
    assert roms[0] == pytest.approx(got.objective) and np.all(np.diff(roms) <= 1e-12)


def test_a_run_stopped_inside_a_later_restart_resumes_to_the_uninterrupted_result(tmp_path):
    f = small_problem(tmp_path)
    p = Problem.from_toml(f)
    kw = {"seed": 2, "population": 10, "generations": 6, "restarts": 3, "selection_samples": 0, "validation_samples": 0}
    ref = optimize(p, **kw)
    assert ref.stages[0].status == "3 runs of 2 generations"
    s = settings_for(p, kw)

    class StopInSecondRun(Checkpoint):
        def step(self, current):
            if current["kind"] == "ga" and current["state"]["restart"] == 1 and len(current["history"]) == 1:
                request_stop(signal.SIGTERM)
            super().step(current)

    ck = StopInSecondRun(tmp_path / "ck", Checkpoint.open(tmp_path / "ck", f, s, resume=False).identity)
    with stop_on_signals(announce=False), pytest.raises(Interrupted):
        optimize(p, **kw, checkpoint=ck)
    again = Checkpoint.open(tmp_path / "ck", f, s, resume=True)
    assert again.current["state"]["restart"] == 1 and len(again.current["history"]) == 1
    got = optimize(p, **kw, checkpoint=again)
    np.testing.assert_array_equal(got.x, ref.x)
    assert got.history == ref.history and got.n_evaluations == ref.n_evaluations
    np.testing.assert_array_equal(got.stages[0].elite, ref.stages[0].elite)


def test_never_more_runs_than_generations(tmp_path):
    p = Problem.from_toml(small_problem(tmp_path))
    assert settings_for(p, {})["restarts"] == 3
    r = optimize(p, seed=1, population=8, generations=2, selection_samples=0, validation_samples=0)
    assert r.settings["restarts"] == 3 and r.stages[0].status == "2 runs of 1 generations"
    assert r.n_evaluations == 8 * 2

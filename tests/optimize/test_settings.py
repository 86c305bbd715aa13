"""Settings: the defaults table per kind of problem, the layering of file and overrides, validation,
and the registry holding every stage a problem can name."""

from pathlib import Path

import pytest

from exoopt.optimize import Problem
from exoopt.optimize.core.schema import METHODS
from exoopt.optimize.core.settings import DEFAULTS, Settings, default_settings, settings_for
from exoopt.optimize.registry import STAGES, stage

PROBLEMS = Path(__file__).resolve().parents[2] / "problems"


@pytest.fixture(scope="module")
def problems():
    names = ("seed000_table3_mode2_eps0", "seed000_hard_margin_reaching", "seed000_pareto_mode2", "seed001_3_3")
    return {n: Problem.from_toml(PROBLEMS / f"{n}.toml") for n in names}


def test_each_kind_takes_its_row_of_the_defaults(problems):
    kinds = {n: p.settings_kind() for n, p in problems.items()}
    assert kinds == {
        "seed000_table3_mode2_eps0": "exo-maximize",
        "seed000_hard_margin_reaching": "exo-minimize",
        "seed000_pareto_mode2": "exo-pareto",
        "seed001_3_3": "cable",
    }
    assert default_settings(problems["seed001_3_3"]) is DEFAULTS["cable"]
    assert DEFAULTS["exo-maximize"].population * DEFAULTS["exo-maximize"].generations == 50_000


def test_file_then_overrides_then_validation(problems):
    p = problems["seed001_3_3"]  # the file says complex, 4 starts, seed 0
    s = settings_for(p)
    assert (s.method, s.starts, s.population, s.step) == ("complex", 4, 40, 25.0)
    t = settings_for(p, {"starts": 2, "seed": 5, "method": None})
    assert (t.method, t.starts, t.seed) == ("complex", 2, 5)
    with pytest.raises(ValueError, match="method 'nsga2': a Pareto objective takes nsga2"):
        settings_for(p, {"method": "nsga2"})
    with pytest.raises(ValueError, match="is not one of"):
        settings_for(p, {"method": "simplex"})
    with pytest.raises(ValueError, match="population 3 must be at least 4"):
        settings_for(p, {"population": 3})
    with pytest.raises(ValueError, match=r"starts 2\.5 is not an integer"):
        settings_for(p, {"starts": 2.5})
    with pytest.raises(ValueError, match="unknown optimizer setting 'pop'"):
        s.updated({"pop": 3})
    assert settings_for(p, {"population": 8.0}).population == 8


def test_settings_read_as_the_mapping_result_json_reports():
    s = Settings("de", 10, 3, True, 1, 5, 2, 10)
    first = {"method": "de", "population": 10, "generations": 3, "refine": True}
    first.update({"seed": 1, "elite": 5, "starts": 2, "step": 10})
    assert list(s)[:8] == list(first) and len(s) == len(list(s)) >= 8
    assert {k: s[k] for k in first} == first and dict(s) == {k: getattr(s, k) for k in s}
    assert s["seed"] == 1 and "seed" in s and "pop" not in s and s == dict(s)
    with pytest.raises(KeyError):
        s["pop"]


def test_every_stage_a_problem_can_name_is_registered(problems):
    for mech, methods in METHODS.items():
        assert set(methods) <= set(STAGES), mech
    for p in problems.values():
        for refine in (True, False):
            names = p.stage_names(settings_for(p, {"refine": refine}))
            assert all(n in STAGES for n in names) and names[0] == settings_for(p).method
            assert (any(STAGES[n].name.startswith("refine") for n in names)) == (refine and bool(p.refinement_stages()))
    assert all(STAGES[n].name == n for n in STAGES)
    with pytest.raises(ValueError, match="unknown stage 'simplex'"):
        stage("simplex")

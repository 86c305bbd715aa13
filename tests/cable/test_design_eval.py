import numpy as np
import pytest

from exoopt.cable.configurations import configuration
from exoopt.cable.design_eval import ArmLoad, CableDesignProblem, evaluate_designs, layout_builder
from exoopt.cable.layout import DESIGN_BOUNDS_MM, build_layout
from exoopt.cable.workspace import WorkspaceLimits, arm_load, evaluate_workspace


def random_designs(rng: np.random.Generator, k: int) -> np.ndarray:
    lo = np.array([DESIGN_BOUNDS_MM[d][0] for d in ("r1", "r2", "d1", "d2")])
    hi = np.array([DESIGN_BOUNDS_MM[d][1] for d in ("r1", "r2", "d1", "d2")])
    return lo + rng.random((k, 4)) * (hi - lo)


@pytest.mark.parametrize("family", ["3-3", "4-4", "6-6", "2-4", "3-2"])
def test_equals_evaluate_workspace_design_by_design(family):
    rng = np.random.default_rng(sum(map(ord, family)))
    X = random_designs(rng, 4)
    limits = WorkspaceLimits(theta_max_deg=120.0, sigma_deg=(-60.0, 80.0))
    s = evaluate_designs(family, X, n=8, limits=limits)
    build = layout_builder(family)
    for i, d in enumerate(X):
        r = evaluate_workspace(build(*d), 8, limits)
        assert s.wmi[i] == pytest.approx(r.wmi, abs=1e-12)
        assert s.gsci[i] == pytest.approx(r.gsci, abs=1e-12)
    np.testing.assert_array_equal(s.keys(), np.stack([-s.wmi, -s.gsci], 1))


def test_published_optimum_and_families():
    s = evaluate_designs("3-3", [[398, 103, 148, 96], [200, 100, 100, 200]], n=10)
    for d, wmi in zip(s.designs_mm, s.wmi, strict=True):
        assert wmi == pytest.approx(evaluate_workspace(build_layout("3-3", *d), 10).wmi, abs=1e-12)
    assert s.wmi[0] > s.wmi[1] and s.gsci[0] > s.gsci[1]  # the optimised design is better
    lay = layout_builder("8-8")(300, 120, 100, 150)
    assert lay.m == 8 and lay.name == "8-8"
    assert layout_builder(configuration("2-4"))(300, 120, 100, 150).m == 4
    with pytest.raises(ValueError, match="unknown configuration"):
        layout_builder("7-2")


def test_wfi_with_load_matches_evaluate_workspace():
    rng = np.random.default_rng(3)
    X = random_designs(rng, 2)
    load = ArmLoad(mass_kg=2.0, com_mm=150.0, t_min=5.0, t_max=200.0)
    p = CableDesignProblem("3-3", n=5, load=load)
    s = p.evaluate(X)
    assert s.wfi is not None
    for i, d in enumerate(X):
        r = evaluate_workspace(build_layout("3-3", *d), 5, load=arm_load(2.0, 150.0), t_min=5.0, t_max=200.0)
        assert s.wfi[i] == pytest.approx(r.wfi, abs=1e-12)
        assert s.wmi[i] == pytest.approx(r.wmi, abs=1e-12)


def test_fixed_and_free_dimensions():
    p = CableDesignProblem("3-3", n=6, free=("d2", "r1"), fixed={"r2": 103.0, "d1": 148.0})
    np.testing.assert_array_equal(p.lower, [50.0, 200.0])
    np.testing.assert_array_equal(p.upper, [300.0, 400.0])
    np.testing.assert_array_equal(p.full([[96.0, 398.0]]), [[398.0, 103.0, 148.0, 96.0]])
    a = p([[96.0, 398.0]])
    b = evaluate_designs("3-3", [[398.0, 103.0, 148.0, 96.0]], n=6).keys()
    np.testing.assert_array_equal(a, b)
    assert p.n_evaluations == 1
    with pytest.raises(ValueError, match="free or fixed"):
        CableDesignProblem("3-3", n=4, free=("r1",))
    with pytest.raises(ValueError, match="columns"):
        p.full([[1.0, 2.0, 3.0]])


def test_sfi_with_load_matches_evaluate_workspace():
    rng = np.random.default_rng(4)
    X = np.vstack([[398.0, 103.0, 148.0, 96.0], random_designs(rng, 1)])
    load = ArmLoad(2.0, 150.0, 5.0, 300.0, min_stiffness=120.0, k_prime=2e4)
    s = CableDesignProblem("3-3", n=5, load=load).evaluate(X)
    assert s.sfi is not None and s.wfi is not None and np.all(s.sfi <= s.wfi)
    for i, d in enumerate(X):
        r = evaluate_workspace(
            build_layout("3-3", *d),
            5,
            load=arm_load(2.0, 150.0),
            t_min=5.0,
            t_max=300.0,
            k_prime=2e4,
            min_stiffness=120.0,
        )
        assert s.sfi[i] == pytest.approx(r.sfi, abs=1e-12)
    assert CableDesignProblem("3-3", n=5, load=ArmLoad(2.0, 150.0)).evaluate(X).sfi is None


def test_every_configuration_name_is_a_family():
    """``layout_builder`` takes each name of the study (2-2 is the study's four-cable layout)."""
    from exoopt.cable.configurations import configuration, enumerate_configurations
    from exoopt.cable.design_eval import layout_builder

    for c in enumerate_configurations():
        lay = layout_builder(c.name)(300.0, 120.0, 40.0, 150.0)
        ref = configuration(c.name).build(300.0, 120.0, 40.0, 150.0)
        assert lay.m == c.m and lay.cables == ref.cables
        assert np.allclose(lay.base, ref.base) and np.allclose(lay.platform, ref.platform)


def test_unresolved_poses_are_counted_per_design(monkeypatch):
    from exoopt.cable import tensions as mod

    p = CableDesignProblem("12-12", n=4, load=ArmLoad(2.0, 300.0, t_max=200.0))  # 12 cables: clarabel
    X = np.array([[300.0, 120.0, 100.0, 200.0], [250.0, 110.0, 120.0, 180.0]])
    clean = p.evaluate(X)
    assert clean.n_unresolved is not None and np.all(clean.n_unresolved == 0)
    stuck = mod.TensionResult(False, np.full(12, np.nan), "unresolved: user_limit", resolved=False)
    monkeypatch.setattr(mod.MinimalTensions, "__call__", lambda self, *a: stuck)
    s = p.evaluate(X)
    n_poses = p.R.shape[0]
    assert s.n_unresolved is not None and s.n_unresolved.tolist() == [n_poses, n_poses]
    assert np.all(s.wfi == 0.0)

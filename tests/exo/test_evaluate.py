from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from exoopt.exo import CollisionModel, Design
from exoopt.exo.evaluate import RomModel
from exoopt.exo.kernels import REACHED
from exoopt.exo.samples import SampleSet
from exoopt.exo.tasks import TASK_A, TASK_B, DirectionRegion, RecordedRegion
from exoopt.sampling import random_rotations

BEST = Design.from_degrees([71.5, 32.3, 63.8, 71.1, -25.7])


def test_counts_are_exclusive_and_match_per_sample(default_samples):
    for mode, eps in ((1, 0.0), (2, 0.2)):
        r = RomModel(default_samples, mode=mode, eps=eps).evaluate(BEST, per_constraint=False)
        assert r.n_reached + r.n_unreachable + r.n_collision + r.n_singular == r.n_human == default_samples.n_human
        ps = RomModel(default_samples, mode=mode, eps=eps).per_sample(BEST)
        codes = np.bincount(ps.code[ps.code >= 0], minlength=4)
        assert codes.tolist() == [r.n_reached, r.n_unreachable, r.n_collision, r.n_singular]
        assert ps.reached.sum() == r.n_reached
        assert r.rom_percent == pytest.approx(100 * r.n_reached / r.n_human)


def test_batch_equals_single(default_samples):
    rng = np.random.default_rng(5)
    lo = np.array([-45, 0, 20, 20, -60])
    hi = np.array([90, 45, 160, 160, 0])
    designs = [Design.from_degrees(lo + (hi - lo) * rng.random(5)) for _ in range(12)]
    many = RomModel(default_samples, mode=2, eps=0.1).evaluate_many(designs)
    for d, r in zip(designs, many, strict=True):
        assert r.to_dict() == RomModel(default_samples, mode=2, eps=0.1).evaluate(d, per_constraint=False).to_dict()
    fast = RomModel(default_samples, mode=2).rom_of_designs(np.stack([d.as_array() for d in designs]), 0.1)
    np.testing.assert_allclose(fast, [r.rom_percent for r in many])


def test_modes_differ_only_through_collisions_at_eps_zero(default_samples):
    off = CollisionModel(enabled=False)
    rng = np.random.default_rng(6)
    for _ in range(5):
        d = Design.from_degrees(
            [rng.uniform(-45, 90), rng.uniform(0, 45), rng.uniform(20, 160), rng.uniform(20, 160), rng.uniform(-60, 0)]
        )
        assert (
            RomModel(default_samples, mode=1, eps=0.0, collision=off).evaluate(d, per_constraint=False).n_reached
            == RomModel(default_samples, mode=2, eps=0.0, collision=off).evaluate(d, per_constraint=False).n_reached
        )


def test_singularity_monotone_in_eps(default_samples):
    roms = [
        RomModel(default_samples, mode=2, eps=e).evaluate(BEST, per_constraint=False).rom_percent
        for e in (0.0, 0.1, 0.2, 0.3, 0.6)
    ]
    assert roms == sorted(roms, reverse=True)
    assert (
        RomModel(default_samples, mode=2, eps=1.0).evaluate(BEST, per_constraint=False).n_reached == 0
    )  # sigma_min of unit columns is <= 1


def test_failures_by_constraint_bound_exclusive_counts(default_samples):
    r = RomModel(default_samples, mode=2, eps=0.0).evaluate(BEST, per_constraint=True)
    f = r.failures_by_constraint
    assert f["reach"] == r.n_unreachable
    assert max(v for k, v in f.items() if "clearance" in k) <= r.n_collision + r.n_unreachable
    assert f == RomModel(default_samples, mode=2, eps=0.0).failures_by_constraint(BEST)


def test_task_subsets(default_samples):
    q = default_samples.quaternions
    a = SampleSet.from_quaternions(q, TASK_A)
    b = SampleSet.from_quaternions(q, TASK_B)
    assert 0 < a.n_human and 0 < b.n_human
    assert a.n_human + b.n_human <= default_samples.n_human
    assert np.count_nonzero(a.in_task & b.in_task) <= 1  # they share only the 70 deg boundary
    # elbow azimuth of task A samples lies in [0, 70] deg
    e = -a.R[a.active][:, :, 2]
    az = np.degrees(np.arctan2(e[:, 1], e[:, 0]))
    assert az.min() >= 0 and az.max() <= 70
    custom = SampleSet.from_quaternions(q, DirectionRegion("up", elevation_deg=(0, 90)))
    assert np.all(-custom.R[custom.active][:, 2, 2] >= 0)


def test_recorded_region():
    q = random_rotations(2000, seed=1)
    region = RecordedRegion("rec", q[:1], radius_deg=30.0)
    s = SampleSet.from_quaternions(q, region)
    assert s.in_task[0]
    ang = 2 * np.degrees(np.arccos(np.clip(np.abs(q @ q[0]), 0, 1)))
    np.testing.assert_array_equal(s.in_task, ang <= 30.0)


def test_non_unit_quaternions_are_normalised_and_counted():
    q = random_rotations(100, seed=2)
    q[:10] *= 3.0
    s = SampleSet.from_quaternions(q)
    assert s.n_normalised == 10
    np.testing.assert_allclose(np.linalg.norm(s.quaternions, axis=1), 1.0)


def test_bad_mode_and_eps(default_samples):
    with pytest.raises(ValueError, match="mode 3"):
        RomModel(default_samples, mode=3, eps=0.0).evaluate(BEST, per_constraint=False)
    with pytest.raises(ValueError, match=r"eps -0\.1"):
        RomModel(default_samples, mode=2, eps=-0.1).evaluate(BEST, per_constraint=False)


def _naive_reached(design, samples, mode, eps, cm):
    """Straightforward evaluation: IK, joint axes by forward kinematics, angles by arccos, SVD."""
    from exoopt.exo.kinematics import inverse_kinematics, jacobian, joint_axes
    from exoopt.spherical import arc_distance

    R = samples.R[samples.active]
    th, ok = inverse_kinematics(design, R, mode)
    z0, z1, z2 = joint_axes(design, th)
    e = -R[:, :, 2]
    free = np.ones(len(R), bool)
    for p in (z0, z1, z2, z0 + z1, z1 + z2):
        p = p / np.linalg.norm(p, axis=-1, keepdims=True)
        free &= np.degrees(np.arccos(np.clip(np.sum(p * e, -1), -1, 1))) >= cm.arm_radius_deg
        free &= np.degrees(arc_distance(p.T, cm.torso_a, cm.torso_b)) >= cm.torso_radius_deg
    sig = np.linalg.svd(jacobian(design, th), compute_uv=False)[:, -1]
    return int(np.count_nonzero(ok & free & (sig > eps)))


def test_kernel_counts_equal_a_naive_evaluation(default_samples):
    rng = np.random.default_rng(77)
    for _ in range(12):
        d = Design.from_degrees(
            [rng.uniform(-45, 90), rng.uniform(0, 45), rng.uniform(20, 160), rng.uniform(20, 160), rng.uniform(-60, 0)]
        )
        mode = int(rng.integers(1, 3))
        eps = float(rng.choice([0.0, 0.1, 0.3]))
        r = RomModel(default_samples, mode=mode, eps=eps).evaluate(d, per_constraint=False)
        assert r.n_reached == _naive_reached(d, default_samples, mode, eps, CollisionModel())


def test_kernel_codes_equal_definition_codes_per_sample(default_samples):

    for mode, eps in ((1, 0.1), (2, 0.3)):
        kernel = RomModel(default_samples, mode=mode, eps=eps).classify(BEST)
        ps = RomModel(default_samples, mode=mode, eps=eps).per_sample(BEST)
        np.testing.assert_array_equal(kernel, ps.code[default_samples.active])


# --- RomModel ------------------------------------------------------------------------------


def _z1_below_cap(g, ops):
    return ops.acos(ops.comp(g.z1, 2)) - np.radians(30.0)


ROOT = Path(__file__).resolve().parents[2]
#: Carmichael & Liu's best design with the z1 cap on the built-in set (reached, unreachable,
#: colliding, singular, other), as docs/constraints.md quotes them: the shipped set's 5,208
#: human-feasible samples, the same on every machine.
QUOTED = [2711, 129, 640, 0, 1728]


def _user_set():
    from exoopt.constraints import Constraint
    from exoopt.exo.margins import default_constraints

    return default_constraints().with_constraint(Constraint("z1_below_cap", "user", _z1_below_cap))


def _random_designs(rng, m):
    lo = np.array([-45, 0, 20, 20, -60])
    hi = np.array([90, 45, 160, 160, 0])
    return [Design.from_degrees(lo + (hi - lo) * rng.random(5)) for _ in range(m)]


def _codes(ps):
    return np.bincount(ps.code[ps.code >= 0], minlength=5)


def test_custom_constraint_counted_alike_by_every_path(default_samples):
    from exoopt.exo.evaluate import RomModel

    cs = _user_set()
    model = RomModel(default_samples, constraints=cs)
    # derived here, sample by sample, from the constraints' numpy definitions (not the counting
    # kernel): a sample's code is its first failing group in the order reach, collision,
    # singularity, user; every sample passing is reached
    margins = model.margins(BEST.as_array())
    failing = {g: np.zeros(default_samples.n_human, bool) for g in ("reach", "collision", "singularity", "user")}
    for c in cs:
        failing[c.group] |= ~(margins[c.name] > 0 if c.strict else margins[c.name] >= 0)
    code = np.zeros(default_samples.n_human, int)  # 0 reached
    for k, g in reversed(list(enumerate(("reach", "collision", "singularity", "user"), start=1))):
        code[failing[g]] = k  # the first failing group wins: assigned last
    expected = np.bincount(code, minlength=5).tolist()
    assert expected == QUOTED  # the counts docs/constraints.md quotes
    assert f"the counts are `{QUOTED}`" in (ROOT / "docs" / "constraints.md").read_text(encoding="utf-8")
    assert model.counts(BEST.as_array()).tolist() == [expected]
    r = model.evaluate(BEST)
    assert [r.n_reached, r.n_unreachable, r.n_collision, r.n_singular, r.n_other] == expected
    assert r.failures_by_constraint["z1_below_cap"] >= r.n_other
    assert model.evaluate_many([BEST, BEST])[1].to_dict() == model.evaluate(BEST, per_constraint=False).to_dict()
    assert model.rom_of_designs(BEST.as_array())[0] == pytest.approx(100 * QUOTED[0] / default_samples.n_human)
    assert _codes(model.per_sample(BEST)).tolist() == expected
    assert np.bincount(model.classify(BEST), minlength=5).tolist() == expected
    # the module-level functions take the same set
    assert RomModel(default_samples, constraints=cs).evaluate(BEST, per_constraint=False).n_reached == QUOTED[0]
    assert RomModel(default_samples, constraints=cs).evaluate_many([BEST])[0].n_other == 1728
    assert (
        RomModel(default_samples, mode=2, constraints=cs).rom_of_designs(BEST.as_array()[None], 0.0)[0] == r.rom_percent
    )
    assert _codes(RomModel(default_samples, constraints=cs).per_sample(BEST)).tolist() == expected
    assert (
        np.bincount(RomModel(default_samples, mode=2, eps=0.0, constraints=cs).classify(BEST), minlength=5).tolist()
        == expected
    )
    # without the user constraint the samples it removed are reached
    assert RomModel(default_samples).counts(BEST.as_array())[0, 0] == QUOTED[0] + QUOTED[4]


def test_custom_sets_kernel_and_definitions_agree(default_samples):
    from exoopt.exo.evaluate import RomModel
    from exoopt.exo.margins import default_constraints

    rng = np.random.default_rng(11)
    full = default_constraints()
    sets = {
        "user": _user_set(),
        "no reach": full.without_group("reach"),
        "no singularity": full.without_group("singularity"),
        "partial collision": ConstraintSetOf([c for c in full if c.name != "arm_clearance_z0"]),
    }
    for name, cs in sets.items():
        model = RomModel(default_samples, mode=2, eps=0.2, constraints=cs)
        for d in _random_designs(rng, 3):
            got = model.counts(d.as_array())[0]
            ref = _codes(model.per_sample(d))
            assert np.array_equal(got, ref), (name, got, ref)
            assert got.sum() == default_samples.n_human


def ConstraintSetOf(items):
    from exoopt.constraints import ConstraintSet

    return ConstraintSet(items)


def test_set_without_collision_equals_collision_disabled(default_samples):
    from exoopt.exo.evaluate import RomModel
    from exoopt.exo.margins import default_constraints

    rng = np.random.default_rng(12)
    D = np.stack([d.as_array() for d in _random_designs(rng, 20)])
    off = RomModel(default_samples, eps=0.1, collision=CollisionModel(enabled=False))
    without = RomModel(default_samples, eps=0.1, constraints=default_constraints().without_group("collision"))
    np.testing.assert_array_equal(off.counts(D), without.counts(D))
    # the switch also removes the built-in collision checks from an explicit set
    explicit = off.replace(constraints=default_constraints(True))
    np.testing.assert_array_equal(explicit.counts(D), off.counts(D))
    assert "arm_clearance_z0" not in explicit.margins(D[0])


def test_per_design_eps(default_samples):
    from exoopt.exo.evaluate import RomModel

    rng = np.random.default_rng(13)
    D = np.stack([d.as_array() for d in _random_designs(rng, 8)])
    eps = rng.uniform(0, 0.5, len(D))
    for cs in (None, _user_set()):
        model = RomModel(default_samples, constraints=cs)
        each = np.stack([model.replace(eps=float(e)).counts(d)[0] for d, e in zip(D, eps, strict=True)])
        np.testing.assert_array_equal(model.counts(D, eps), each)
        np.testing.assert_allclose(model.rom_of_designs(D, eps), 100 * each[:, 0] / model.n_human)
    np.testing.assert_allclose(
        RomModel(default_samples, mode=2).rom_of_designs(D, eps), RomModel(default_samples).rom_of_designs(D, eps)
    )
    with pytest.raises(ValueError, match="shape"):
        RomModel(default_samples).counts(D, eps[:3])
    with pytest.raises(ValueError, match=r"eps 1\.5"):
        RomModel(default_samples).counts(D, np.full(len(D), 1.5))


def test_rom_model_validation(default_samples):
    from exoopt.exo.evaluate import RomModel

    for kwargs, needle in (
        ({"mode": 0}, "mode 0"),
        ({"eps": 1.01}, r"eps 1\.01"),
        ({"eps": float("nan")}, "eps nan"),
        ({"clearance_deg": -1.0}, "clearance_deg -1.0"),
        ({"clearance_deg": float("inf")}, "clearance_deg inf"),
        ({"clearance_deg": 40.0}, "clearance_deg 40.0 plus collision arm_radius_deg"),
        ({"constraints": [1, 2]}, "constraints"),
    ):
        with pytest.raises(ValueError, match=needle):
            RomModel(default_samples, **kwargs)
    model = RomModel(default_samples, eps=1.0)
    assert model.counts(BEST.as_array())[0, 0] == 0  # sigma_min of unit columns is <= 1
    with pytest.raises(ValueError, match="mode 3"):
        model.replace(mode=3)


def test_empty_sample_set_raises_everywhere():
    from exoopt.exo.evaluate import RomModel

    s = SampleSet.from_quaternions(np.array([[0.0, 1.0, 0.0, 0.0]]))  # elbow up and back: not feasible
    assert s.n_human == 0
    with pytest.raises(ValueError, match="no human-feasible samples in task full"):
        RomModel(s)
    for call in (
        lambda: RomModel(s).evaluate(BEST, per_constraint=False),
        lambda: RomModel(s).evaluate_many([BEST]),
        lambda: RomModel(s, mode=2).rom_of_designs(BEST.as_array()[None], 0.0),
        lambda: RomModel(s).per_sample(BEST),
    ):
        with pytest.raises(ValueError, match="no human-feasible samples"):
            call()


def test_failures_by_constraint_only_past_reach(default_samples):
    from exoopt.exo.evaluate import RomModel

    rng = np.random.default_rng(14)
    off = CollisionModel(enabled=False)
    for d in [BEST, *_random_designs(rng, 6)]:
        model = RomModel(default_samples, eps=0.2, collision=off)
        r = model.evaluate(d)
        f = r.failures_by_constraint
        assert f["reach"] == r.n_unreachable
        assert f["singularity"] == r.n_singular  # no collision group: singular = past reach and singular
    r = RomModel(default_samples, mode=2, eps=0.0).evaluate(BEST, per_constraint=True)
    assert r.failures_by_constraint["singularity"] == r.n_singular == 0


def test_margins_and_margins_function(default_samples):
    from exoopt.exo.evaluate import RomModel

    rng = np.random.default_rng(15)
    model = RomModel(default_samples, mode=1, eps=0.15, clearance_deg=5.0, constraints=_user_set())
    d = _random_designs(rng, 1)[0].as_array()
    m = model.margins(d)
    assert list(m) == model.constraint_set.names
    assert all(v.shape == (model.n_human,) for v in m.values())
    f = model.margins_function()
    cols = default_samples.cols
    for i in rng.choice(model.n_human, 20, replace=False):
        sym = f(d, cols[:3, i], cols[3:, i]).full().ravel()
        np.testing.assert_allclose(sym, [m[n][i] for n in m], atol=1e-12)
    # the margins' signs give the model's counts
    ok = np.ones(model.n_human, bool)
    for c in model.constraint_set:
        ok &= c.satisfied(m[c.name])
    assert int(ok.sum()) == int(model.counts(d)[0, 0])
    # eps enters the singularity margin once
    np.testing.assert_allclose(model.margins(d, eps=0.0)["singularity"] - m["singularity"], 0.15)


def test_unreachable_samples_have_zero_sigma_min(default_samples):
    ps = RomModel(default_samples, mode=2, eps=0.0).per_sample(BEST)
    assert np.all(ps.sigma_min[ps.code == 1] == 0.0)


def test_evaluate_refuses_what_it_cannot_mean(default_samples):
    from exoopt.exo.evaluate import RomModel

    best = Design.from_degrees([71.5, 32.3, 63.8, 71.1, -25.7])
    with pytest.raises(TypeError, match=r"is a list, not a Design: build one with Design.from_degrees"):
        RomModel(default_samples).evaluate([71.5, 32.3, 63.8, 71.1, -25.7], per_constraint=False)
    with pytest.raises(TypeError, match="is a ndarray, not a Design"):
        RomModel(default_samples).per_sample(np.radians([71.5, 32.3, 63.8, 71.1, -25.7]))
    with pytest.raises(TypeError, match="sequence of 2 designs: use evaluate_many"):
        RomModel(default_samples).evaluate([best, best], per_constraint=False)
    with pytest.raises(TypeError, match="must be a Design, got str"):
        RomModel(default_samples, mode=2, eps=0.0).classify("71.5,32.3,63.8,71.1,-25.7")
    model = RomModel(default_samples)
    with pytest.raises(TypeError, match="evaluate_many takes a sequence of designs"):
        model.evaluate_many(best)
    with pytest.raises(TypeError, match=r"designs\[1\]"):
        model.evaluate_many([best, (1, 2, 3, 4, 5)])
    assert (
        RomModel(default_samples).evaluate_many((best,))[0].n_reached
        == RomModel(default_samples).evaluate(best, per_constraint=False).n_reached
    )
    with pytest.raises(ValueError, match=r"samples None is not a SampleSet \(build one with SampleSet\.default\(\)\)"):
        RomModel(None)  # type: ignore[arg-type]


def test_sigma_min_is_zero_for_unreachable_samples(default_samples):
    ps = RomModel(default_samples).per_sample(Design.from_degrees([71.5, 32.3, 63.8, 71.1, -25.7]))
    unreachable = ~ps.reachable
    assert unreachable.any() and np.all(ps.sigma_min[unreachable] == 0.0)
    assert np.all(ps.sigma_min[ps.reachable & ps.human_feasible] > 0.0)


@pytest.fixture(scope="module")
def random_samples():
    return SampleSet.from_quaternions(random_rotations(4000, 21))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    design=st.tuples(st.floats(-45, 90), st.floats(0, 45), st.floats(20, 160), st.floats(20, 160), st.floats(-60, 0)),
    eps=st.tuples(st.floats(0.0, 0.5), st.floats(0.0, 0.5)).map(sorted),
    clearance=st.tuples(st.floats(0.0, 10.0), st.floats(0.0, 10.0)).map(sorted),
    mode=st.sampled_from([1, 2]),
)
def test_reached_set_shrinks_as_eps_and_clearance_grow(random_samples, design, eps, clearance, mode):
    """Sample by sample: what is reached at the larger eps (or clearance) is reached at the smaller one."""
    d = Design.from_degrees(list(design))
    reached = {}
    for e in eps:
        for c in clearance:
            code = RomModel(random_samples, mode=mode, eps=e, clearance_deg=c).classify(d)
            reached[e, c] = code == REACHED
    (e0, e1), (c0, c1) = eps, clearance
    for small, large in (((e0, c0), (e1, c0)), ((e0, c0), (e0, c1)), ((e0, c1), (e1, c1))):
        assert not np.any(reached[large] & ~reached[small]), (small, large)


# --- the model's surface: every path, every field ----------------------------------------------


def test_rom_percent_takes_every_documented_form(default_samples):
    model = RomModel(default_samples)
    # the README and docs/examples.md quote 85.23 % for the reference design (4,439 of 5,208)
    one = model.rom_percent(BEST)
    assert isinstance(one, float) and one == pytest.approx(100 * 4439 / 5208) and round(one, 2) == 85.23
    row = model.rom_percent(np.array(BEST.degrees()))
    assert isinstance(row, float) and row == pytest.approx(one)
    other = Design.from_degrees([70.0, 30.0, 60.0, 60.0, 0.0])
    two = model.rom_percent([BEST, other])
    assert isinstance(two, np.ndarray) and two.shape == (2,)
    assert two[0] == pytest.approx(one) and two[1] == pytest.approx(model.rom_percent(other))
    rows = model.rom_percent(np.array([BEST.degrees(), other.degrees()]))
    assert isinstance(rows, np.ndarray) and rows.shape == (2,)
    np.testing.assert_allclose(rows, two)
    # degrees, not radians: the same design given in radians is another design entirely
    assert model.rom_percent(np.array(BEST.degrees())) != pytest.approx(model.rom_percent(BEST.as_array()))
    for bad in ([], np.zeros(4), np.zeros((2, 4)), np.zeros((1, 1, 5))):
        with pytest.raises(ValueError, match=r"^designs_deg has shape .*; give \(5,\) or \(m, 5\) angles in degrees$"):
            model.rom_percent(bad)


def test_codes_of_many_designs_are_the_definition_codes(default_samples):
    from exoopt.exo.margins import default_constraints

    rng = np.random.default_rng(31)
    designs = [*_random_designs(rng, 2), BEST]
    D = np.stack([d.as_array() for d in designs])
    eps = np.array([0.0, 0.2, 0.4])
    # the kernel's set; a user group, which fails on some samples of the reference design; no
    # reach group, so that singularity is evaluated by its definition at each design's eps
    for cs, seen in ((None, 3), (_user_set(), 4), (default_constraints().without_group("reach"), 3)):
        model = RomModel(default_samples, constraints=cs)
        # each row from the numpy definitions of per_sample at that design's eps
        want = np.stack(
            [
                model.replace(eps=float(e)).per_sample(d).code[default_samples.active]
                for d, e in zip(designs, eps, strict=True)
            ]
        )
        got = model.codes(D, eps)
        assert got.dtype == np.int8 and got.shape == (3, default_samples.n_human)
        np.testing.assert_array_equal(got, want)
        assert np.count_nonzero(got[2] == seen) > 0
        one = model.replace(eps=0.2).codes(D[1])
        assert one.shape == (1, default_samples.n_human)
        np.testing.assert_array_equal(one[0], want[1])
        np.testing.assert_array_equal(model.codes(D, 0.2)[1], want[1])
        for j in range(3):
            assert np.bincount(got[j], minlength=5).tolist() == model.counts(D[j], eps[j])[0].tolist()


def test_counts_are_integers_in_five_columns(default_samples):
    for cs in (None, _user_set()):
        c = RomModel(default_samples, constraints=cs).counts(BEST.as_array())
        assert c.dtype == np.int64 and c.shape == (1, 5)
    assert RomModel(default_samples).counts(BEST.as_array()).tolist() == [[QUOTED[0] + QUOTED[4], 129, 640, 0, 0]]


def test_design_array_refuses_other_shapes_by_name(default_samples):
    model = RomModel(default_samples)
    with pytest.raises(ValueError, match=r"^designs have shape \(4,\), expected \(m, 5\) radians$"):
        model.counts(np.zeros(4))
    with pytest.raises(ValueError, match=r"^designs have shape \(2, 4\), expected \(m, 5\) radians$"):
        model.counts(np.zeros((2, 4)))


def test_per_design_eps_checks_every_entry(default_samples):
    model = RomModel(default_samples)
    D = np.stack([BEST.as_array(), BEST.as_array()])
    # the valid edges are accepted per design, and give the counts of the same model at that eps
    edges = model.counts(D, [0.0, 1.0])
    assert edges.tolist() == [
        model.counts(BEST.as_array())[0].tolist(),
        model.replace(eps=1.0).counts(BEST.as_array())[0].tolist(),
    ]
    assert edges[1, 0] == 0  # sigma_min of unit columns is <= 1
    # one bad entry beside a valid one (also a valid edge) is named, whatever comes first
    for eps in ([0.0, 1.5], [1.0, 1.5], [0.1, 1.5], [1.5, 0.1]):
        with pytest.raises(ValueError, match=r"^eps 1\.5 must be a finite number in \[0, 1\]"):
            model.counts(D, eps)


def test_model_fields_are_normalised(default_samples):
    model = RomModel(default_samples, mode=2.0, eps=0, clearance_deg=1)
    assert type(model.mode) is int and model.mode == 2
    assert type(model.eps) is float and model.eps == 0.0
    assert type(model.clearance_deg) is float and model.clearance_deg == 1.0
    with pytest.raises(ValueError, match=r"^collision 'none' is not a CollisionModel$"):
        RomModel(default_samples, collision="none")  # type: ignore[arg-type]


def test_design_refusal_names_the_design():
    from exoopt.exo.evaluate import as_design

    with pytest.raises(TypeError, match=r"^design must be a Design, got str$"):
        as_design("71.5,32.3,63.8,71.1,-25.7")
    with pytest.raises(TypeError, match=r"^design \[1, 2, 3, 4, 5\] is a list, not a Design"):
        as_design([1, 2, 3, 4, 5])


def test_evaluate_many_refuses_one_design_in_full(default_samples):
    with pytest.raises(TypeError, match=r"^evaluate_many takes a sequence of designs; use evaluate for one Design$"):
        RomModel(default_samples).evaluate_many(BEST)


def test_result_reports_the_model_and_the_samples():
    q = random_rotations(3000, seed=41)
    q[:7] *= 2.5  # seven quaternions that are not unit length
    s = SampleSet.from_quaternions(q, TASK_A)
    cm = CollisionModel(arm_radius_deg=40.0)
    model = RomModel(s, mode=1, eps=0.1, clearance_deg=2.5, collision=cm)
    r = model.evaluate(BEST)
    assert r.design_deg == {"a0x": 71.5, "a0y": 32.3, "a1": 63.8, "a2": 71.1, "a3": -25.7}
    assert (r.mode, r.eps, r.clearance_deg, r.task) == (1, 0.1, 2.5, "A")
    assert r.n_samples == 3000 and r.n_normalised == 7
    assert r.collision == {
        "enabled": True,
        "arm_radius_deg": 40.0,
        "torso_a": list(cm.torso_a),
        "torso_b": list(cm.torso_b),
        "torso_radius_deg": cm.torso_radius_deg,
    }
    # the human model's removals, counted here from its two checks
    within, free = s.human.within_limits, s.human.torso_free
    assert r.n_human_outside_limits == int(np.sum(~within)) > 0
    assert r.n_human_torso_collision == int(np.sum(within & ~free)) > 0
    assert r.n_human == int(np.sum(within & free & s.in_task))
    d = r.to_dict()
    assert "design_deg" not in d and d["design"] == r.design_deg
    assert d["failures_by_constraint"] == r.failures_by_constraint
    bare = model.evaluate(BEST, per_constraint=False).to_dict()
    assert "failures_by_constraint" not in bare and bare["design"] == r.design_deg


def _two_user_groups():
    from exoopt.constraints import Constraint
    from exoopt.exo.margins import default_constraints

    def always(g, ops):
        return g.c * 0.0 + 2.0

    cap = Constraint("z1_below_cap", "cap", _z1_below_cap)
    return default_constraints().with_constraint(cap).with_constraint(Constraint("always", "loose", always))


def test_per_sample_fields_follow_the_margins(default_samples):
    """Each group flag of per_sample against the margins of the active samples, and the codes
    against the kernel's, with a clearance, a second user group and collision switched off."""
    act = default_samples.active
    cases = [
        RomModel(default_samples, mode=1, eps=0.2, clearance_deg=5.0, constraints=_two_user_groups()),
        RomModel(default_samples, eps=0.1, collision=CollisionModel(enabled=False)),
        RomModel(default_samples, mode=2, eps=0.3, clearance_deg=3.0),
    ]
    for model in cases:
        ps = model.per_sample(BEST)
        m = model.margins(BEST.as_array())
        group_ok = {}
        for c in model.constraint_set:
            ok = m[c.name] > 0 if c.strict else m[c.name] >= 0
            group_ok[c.group] = group_ok.get(c.group, True) & ok
        n = model.n_human
        for field, group in (("reachable", "reach"), ("collision_free", "collision"), ("nonsingular", "singularity")):
            np.testing.assert_array_equal(getattr(ps, field)[act], np.broadcast_to(group_ok.get(group, True), (n,)))
        user = np.ones(n, bool)
        for g, ok in group_ok.items():
            if g not in ("reach", "collision", "singularity"):
                user &= ok
        assert ps.other_ok is not None
        np.testing.assert_array_equal(ps.other_ok[act], user)
        np.testing.assert_array_equal(ps.in_task, default_samples.in_task)
        assert ps.code.dtype == np.int8
        assert np.all(ps.code[~act] == -1) and np.all(ps.code[act] >= 0)
        np.testing.assert_array_equal(ps.code[act], model.classify(BEST))
    # the second user group passes everywhere, so the cap's failures are the "other" samples
    assert np.bincount(cases[0].classify(BEST), minlength=5)[4] > 0


def test_classify_evaluates_singularity_by_definition_without_reach(default_samples):
    from exoopt.exo.margins import default_constraints

    model = RomModel(default_samples, eps=0.3, constraints=default_constraints().without_group("reach"))
    ps = model.per_sample(BEST)
    code = model.classify(BEST)
    np.testing.assert_array_equal(code, ps.code[default_samples.active])
    assert np.count_nonzero(code == 3) > 0  # eps 0.3 leaves singular samples of the reference design


def test_failures_by_constraint_past_every_reach_constraint(default_samples):
    from exoopt.constraints import Constraint

    # a second reach-group constraint, after the built-in one: the others count only past both
    cs = _user_set().without_group("user").with_constraint(Constraint("z1_below_cap", "reach", _z1_below_cap))
    model = RomModel(default_samples, constraints=cs)
    m = model.margins(BEST.as_array())
    past = (m["reach"] > 0) & (m["z1_below_cap"] >= 0)
    f = model.failures_by_constraint(BEST)
    assert f["z1_below_cap"] == int(np.sum(m["z1_below_cap"] < 0))
    for c in cs:
        if c.group != "reach":
            fail = ~(m[c.name] > 0) if c.strict else m[c.name] < 0
            assert f[c.name] == int(np.sum(fail & past)), c.name
    # past the cap alone (the last reach constraint) some constraint fails on more samples
    cap_only = {c.name: int(np.sum((m[c.name] < 0) & (m["z1_below_cap"] >= 0))) for c in cs if c.group != "reach"}
    assert any(f[k] != v for k, v in cap_only.items())


def test_margins_are_float_for_integer_margins(default_samples):
    from exoopt.constraints import Constraint

    cs = _user_set().with_constraint(Constraint("count", "user", lambda g, ops: np.ones(np.shape(g.c), int)))
    m = RomModel(default_samples, constraints=cs).margins(BEST.as_array())
    assert m["count"].dtype == np.float64 and np.all(m["count"] == 1.0)

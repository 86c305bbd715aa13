import numpy as np
import pytest

from exoopt.evaluate import SampleSet, evaluate, evaluate_many, failures_by_constraint, per_sample, rom_of_designs
from exoopt.exo import CollisionModel, Design
from exoopt.sampling import random_rotations
from exoopt.tasks import TASK_A, TASK_B, DirectionRegion, RecordedRegion

BEST = Design.from_degrees([71.5, 32.3, 63.8, 71.1, -25.7])


def test_counts_are_exclusive_and_match_per_sample(default_samples):
    for mode, eps in ((1, 0.0), (2, 0.2)):
        r = evaluate(BEST, default_samples, mode, eps)
        assert r.n_reached + r.n_unreachable + r.n_collision + r.n_singular == r.n_human == default_samples.n_human
        ps = per_sample(BEST, default_samples, mode, eps)
        codes = np.bincount(ps.code[ps.code >= 0], minlength=4)
        assert codes.tolist() == [r.n_reached, r.n_unreachable, r.n_collision, r.n_singular]
        assert ps.reached.sum() == r.n_reached
        assert r.rom_percent == pytest.approx(100 * r.n_reached / r.n_human)


def test_batch_equals_single(default_samples):
    rng = np.random.default_rng(5)
    lo = np.array([-45, 0, 20, 20, -60])
    hi = np.array([90, 45, 160, 160, 0])
    designs = [Design.from_degrees(lo + (hi - lo) * rng.random(5)) for _ in range(12)]
    many = evaluate_many(designs, default_samples, 2, 0.1)
    for d, r in zip(designs, many, strict=True):
        assert r.to_dict() == evaluate(d, default_samples, 2, 0.1).to_dict()
    fast = rom_of_designs(np.stack([d.as_array() for d in designs]), default_samples, 2, 0.1)
    np.testing.assert_allclose(fast, [r.rom_percent for r in many])


def test_modes_differ_only_through_collisions_at_eps_zero(default_samples):
    off = CollisionModel(enabled=False)
    rng = np.random.default_rng(6)
    for _ in range(5):
        d = Design.from_degrees(
            [rng.uniform(-45, 90), rng.uniform(0, 45), rng.uniform(20, 160), rng.uniform(20, 160), rng.uniform(-60, 0)]
        )
        assert (
            evaluate(d, default_samples, 1, 0.0, off).n_reached == evaluate(d, default_samples, 2, 0.0, off).n_reached
        )


def test_singularity_monotone_in_eps(default_samples):
    roms = [evaluate(BEST, default_samples, 2, e).rom_percent for e in (0.0, 0.1, 0.2, 0.3, 0.6)]
    assert roms == sorted(roms, reverse=True)
    assert evaluate(BEST, default_samples, 2, 1.0).n_reached == 0  # sigma_min of unit columns is <= 1


def test_failures_by_constraint_bound_exclusive_counts(default_samples):
    r = evaluate(BEST, default_samples, 2, 0.0, per_constraint=True)
    f = r.failures_by_constraint
    assert f["reach"] == r.n_unreachable
    assert max(v for k, v in f.items() if "clearance" in k) <= r.n_collision + r.n_unreachable
    assert f == failures_by_constraint(BEST, default_samples, 2, 0.0)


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
        evaluate(BEST, default_samples, 3, 0.0)
    with pytest.raises(ValueError, match=r"eps -0\.1"):
        evaluate(BEST, default_samples, 2, -0.1)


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
        r = evaluate(d, default_samples, mode, eps)
        assert abs(r.n_reached - _naive_reached(d, default_samples, mode, eps, CollisionModel())) <= 1


def test_kernel_codes_equal_definition_codes_per_sample(default_samples):
    from exoopt.evaluate import classify

    for mode, eps in ((1, 0.1), (2, 0.3)):
        kernel = classify(BEST, default_samples, mode, eps)
        ps = per_sample(BEST, default_samples, mode, eps)
        np.testing.assert_array_equal(kernel, ps.code[default_samples.active])

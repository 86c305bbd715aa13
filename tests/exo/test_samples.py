"""The sample set: human feasibility, task membership, the packed columns and the counts."""

import numpy as np

from exoopt.exo.samples import SampleSet
from exoopt.exo.tasks import TASK_A, DirectionRegion
from exoopt.human.rom import HumerusTorsoModel, ShoulderLimits
from exoopt.rotations import matrix_from_quaternion
from exoopt.sampling import random_rotations


def test_columns_hold_the_active_samples_first_and_third_columns():
    q = random_rotations(400, seed=5)
    s = SampleSet.from_quaternions(q, TASK_A)
    assert s.task_name == "A"
    np.testing.assert_array_equal(s.active, s.human.feasible & s.in_task)
    R = matrix_from_quaternion(q)
    sel = np.flatnonzero(s.active)
    assert s.cols.shape == (6, len(sel)) and s.cols.flags.c_contiguous
    np.testing.assert_allclose(s.cols[:3].T, R[sel][:, :, 0])
    np.testing.assert_allclose(s.cols[3:].T, R[sel][:, :, 2])
    assert s.n_samples == 400 and s.n_human == len(sel) and type(s.n_human) is int and type(s.n_samples) is int
    assert 0 < s.n_human < 400


def test_non_unit_quaternions_are_counted_and_normalised():
    q = random_rotations(50, seed=6)
    q[[3, 7, 11]] *= [[2.0], [0.5], [-3.0]]
    s = SampleSet.from_quaternions(q)
    assert s.n_normalised == 3 and type(s.n_normalised) is int
    np.testing.assert_allclose(np.linalg.norm(s.quaternions, axis=1), 1.0)
    np.testing.assert_allclose(s.R, matrix_from_quaternion(random_rotations(50, seed=6)), atol=1e-12)


def test_the_human_model_is_the_one_given():
    q = random_rotations(3000, seed=7)
    base = SampleSet.from_quaternions(q)
    assert base.human.n_torso_collision > 0
    # without the humerus-torso check only eq. (1) removes samples
    no_torso = SampleSet.from_quaternions(q, torso=HumerusTorsoModel(enabled=False))
    assert no_torso.human.n_torso_collision == 0
    np.testing.assert_array_equal(no_torso.human.feasible, base.human.within_limits)
    # tighter limits (an impaired subject's 90 deg abduction) remove more
    tight = SampleSet.from_quaternions(q, limits=ShoulderLimits(phi_AM_deg=90.0))
    assert tight.human.n_outside_limits > base.human.n_outside_limits
    assert not np.any(tight.human.within_limits & ~base.human.within_limits)


def test_default_set_and_its_parameters():
    s = SampleSet.default()
    assert (s.n_samples, s.n_human, s.task_name) == (30_000, 5208, "full")  # the figures docs/constraints.md quotes
    a = SampleSet.default(TASK_A)
    assert a.task_name == "A" and np.array_equal(a.quaternions, s.quaternions) and a.n_human < s.n_human
    r = SampleSet.default(method="random", n=300, seed=9)
    np.testing.assert_allclose(r.quaternions, random_rotations(300, seed=9))
    up = DirectionRegion("up", elevation_deg=(0.0, 90.0))
    small = SampleSet.default(
        up, "random", 300, 9, limits=ShoulderLimits(phi_AM_deg=90.0), torso=HumerusTorsoModel(enabled=False)
    )
    assert small.task_name == "up" and small.human.n_torso_collision == 0
    assert small.human.n_outside_limits > r.human.n_outside_limits
    # the humerus-torso model given is the one used
    many = SampleSet.default(method="random", n=3000, seed=7)
    free = SampleSet.default(method="random", n=3000, seed=7, torso=HumerusTorsoModel(enabled=False))
    assert many.human.n_torso_collision > 0 and free.human.n_torso_collision == 0


def test_default_asks_for_the_built_in_set(monkeypatch):
    # Carmichael & Liu's 30,000 evenly spread rotations: the repulsion set, seed 0
    import exoopt.exo.samples as samples
    from exoopt.sampling.so3 import RotationSet

    asked = []

    def fake(method, n, seed):
        asked.append((method, n, seed))
        return RotationSet(random_rotations(20, seed=1), method, seed)

    monkeypatch.setattr(samples, "rotation_set", fake)
    SampleSet.default()
    SampleSet.default(method="random", n=20, seed=4)
    assert asked == [("repulsion", 30_000, 0), ("random", 20, 4)]

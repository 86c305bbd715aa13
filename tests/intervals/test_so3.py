"""The rotation-vector chart of SO(3): Rodrigues' formula, the Haar measure and its box volumes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from exoopt.intervals import IntervalFunction
from exoopt.intervals.so3 import (
    haar_density,
    haar_volume,
    norm_range,
    rotation_columns,
    rotation_matrices,
    rotation_vectors,
    sinc_terms,
)


def test_rotation_matrices_match_scipy_and_round_trip():
    rng = np.random.default_rng(0)
    v = rng.uniform(-1.8, 1.8, (500, 3))
    v = v[np.linalg.norm(v, axis=1) < np.pi]
    R = rotation_matrices(v)
    assert np.allclose(R, Rotation.from_rotvec(v).as_matrix(), atol=1e-13)
    assert np.allclose(rotation_vectors(R), v, atol=1e-9)
    assert np.allclose(rotation_matrices(np.zeros((1, 3))), np.eye(3))


def test_haar_density_integrates_to_one_over_the_ball():
    # int_0^pi rho(t) 4 pi t^2 dt = 1, by the trapezoid rule on a fine grid (independent of the box rule)
    t = np.linspace(0.0, np.pi, 200_001)
    assert np.trapezoid(haar_density(t) * 4 * np.pi * t**2, t) == pytest.approx(1.0, abs=1e-9)
    assert haar_density(0.0) == pytest.approx(1 / (8 * np.pi**2))
    assert haar_density(1e-9) == pytest.approx(1 / (8 * np.pi**2))


def test_a_paving_of_the_cube_sums_to_one():
    # 16^3 boxes over [-pi, pi]^3: inside, on and beyond the sphere |v| = pi
    e = np.linspace(-np.pi, np.pi, 17)
    g = np.stack(np.meshgrid(e[:-1], e[:-1], e[:-1], indexing="ij"), -1).reshape(-1, 3)
    vol = haar_volume(g, g + e[1] - e[0])
    assert vol.sum() == pytest.approx(1.0, abs=2e-5)
    assert np.all(vol >= 0)


def test_box_volumes_match_uniform_random_rotations():
    # the share of uniformly random rotations with v in a box is the box's Haar volume
    rng = np.random.default_rng(1)
    v = rotation_vectors(Rotation.random(400_000, random_state=2).as_matrix())
    for _ in range(6):
        lo = rng.uniform(-np.pi, 1.5, 3)
        hi = lo + rng.uniform(0.4, 1.6, 3)
        share = np.mean(np.all((v >= lo) & (v <= hi), axis=1))
        vol = haar_volume(lo[None], hi[None])[0]
        se = np.sqrt(vol * (1 - vol) / len(v))
        assert abs(share - vol) < 5 * se + 1e-6


def test_inside_boxes_are_integrated_exactly_enough():
    # a box inside the ball against a fine 3-D midpoint rule
    lo, hi = np.array([0.3, -0.2, 0.5]), np.array([0.5, 0.1, 0.7])
    n = 80
    x = [np.linspace(a, b, n + 1)[:-1] + (b - a) / (2 * n) for a, b in zip(lo, hi, strict=True)]
    P = np.stack(np.meshgrid(*x, indexing="ij"), -1).reshape(-1, 3)
    ref = haar_density(np.linalg.norm(P, axis=1)).sum() * np.prod(hi - lo) / n**3
    assert haar_volume(lo[None], hi[None])[0] == pytest.approx(ref, rel=1e-6)


def test_boxes_beyond_the_ball_have_no_volume():
    assert haar_volume(np.array([[3.0, 3.0, 3.0]]), np.array([[3.1, 3.1, 3.1]]))[0] == 0.0


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_boxes_are_errors(bad):
    with pytest.raises(ValueError, match="non-finite"):
        haar_volume(np.array([[0.0, 0.0, bad]]), np.array([[1.0, 1.0, 1.0]]))


def test_norm_range_brackets_the_norms_in_the_box():
    rng = np.random.default_rng(3)
    lo = rng.uniform(-3, 2, (200, 3))
    hi = lo + rng.uniform(0, 1, (200, 3))
    tmin, tmax = norm_range(lo, hi)
    pts = rng.uniform(lo[:, None, :], hi[:, None, :], (200, 300, 3))
    t = np.linalg.norm(pts, axis=2)
    assert np.all(tmin[:, None] <= t) and np.all(t <= tmax[:, None])
    # a box holding the origin reaches 0
    assert norm_range(np.array([[-1.0, -1, -1]]), np.array([[1.0, 1, 1]]))[0][0] == 0.0


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 3.0), st.floats(0.0, 0.5))
def test_sinc_terms_enclose_A_and_B(t0, dt):
    t1 = t0 + dt
    alo, ahi, blo, bhi = sinc_terms(np.array([t0]), np.array([t1]))
    flint = pytest.importorskip("flint", reason="the test extra's python-flint gives the true values")
    old = flint.ctx.prec
    flint.ctx.prec = 200  # the true values, to 60 digits, in Arb's ball arithmetic
    try:
        for t in np.linspace(t0, min(t1, np.pi), 21):
            if t > 0:
                m = flint.arb(float(t))
                A, B = m.sin() / m, 2 * (m / 2).sin() ** 2 / m**2
                assert flint.arb(float(alo[0])) <= A <= flint.arb(float(ahi[0]))
                assert flint.arb(float(blo[0])) <= B <= flint.arb(float(bhi[0]))
    finally:
        flint.ctx.prec = old


def test_rotation_columns_enclose_the_rotations_of_a_box():
    import casadi as ca

    v, ab = ca.SX.sym("v", 3), ca.SX.sym("ab", 2)
    f = ca.Function("R", [v, ab], [ca.vertcat(*rotation_columns(v, ab))])
    rng = np.random.default_rng(4)
    c = rng.uniform(-1.7, 1.7, (300, 3))
    h = 0.02
    lo, hi = c - h, c + h
    alo, ahi, blo, bhi = sinc_terms(*norm_range(lo, hi))
    L = np.hstack([lo, alo[:, None], blo[:, None]])
    H = np.hstack([hi, ahi[:, None], bhi[:, None]])
    elo, ehi = IntervalFunction(f)(L, H)
    pts = rng.uniform(lo[:, None, :], hi[:, None, :], (300, 50, 3))
    R = rotation_matrices(pts.reshape(-1, 3)).reshape(300, 50, 3, 3)
    cols = np.concatenate([R[..., :, 0], R[..., :, 1], R[..., :, 2]], axis=-1)  # (300, 50, 9)
    assert np.all(elo[:, None, :] <= cols) and np.all(cols <= ehi[:, None, :])

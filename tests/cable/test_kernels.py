"""The numba kernels' shared pieces against their numpy definitions."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from exoopt.cable.kernels.common import _tilt_torsion_matrix
from exoopt.cable.pose import tilt_torsion_matrix


def test_kernel_rotation_is_the_tilt_and_torsion_matrix():
    rng = np.random.default_rng(7)
    for phi, theta, sigma in rng.uniform(-np.pi, np.pi, size=(200, 3)):
        fast = np.array(_tilt_torsion_matrix(phi, theta, sigma)).reshape(3, 3)
        np.testing.assert_allclose(fast, tilt_torsion_matrix(phi, theta, sigma), atol=1e-14)


_seg = arrays(np.float64, (4, 3), elements=st.floats(-500.0, 500.0, allow_nan=False, width=64))


@settings(max_examples=200, deadline=None)
@given(st.one_of(_seg, _seg.map(lambda p: np.vstack([p[:2], p[:2] + 1e-7 * p[2:]]))))
@example(np.array([[1e-7, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]]))  # nearly parallel, touching
@example(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 10.0], [3.0, 0.0, 2.0], [3.0, 0.0, 20.0]]))  # parallel, overlapping
def test_kernel_segment_distance_is_the_numpy_definition(pts):
    """Scalar numba distance = `segment_distance` (general, nearly parallel and point-like segments)."""
    from exoopt.cable.interference import segment_distance
    from exoopt.cable.kernels.interference import _segment_distance

    fast = _segment_distance(*pts.ravel())
    assert fast == pytest.approx(float(segment_distance(*pts)), abs=1e-9, rel=1e-12)


def _closure_by_lp(A: np.ndarray) -> bool:
    """Force closure from its definition, independently of the induced-vector test: the columns
    span R^3 (rank 3, by SVD) and some strictly positive tensions balance, ``A T = 0, T >= 1`` (an LP)."""
    from scipy.optimize import linprog

    s = np.linalg.svd(A, compute_uv=False)
    if s.size < 3 or s[2] <= 1e-9 * s[0]:
        return False
    m = A.shape[1]
    res = linprog(np.zeros(m), A_eq=A, b_eq=np.zeros(3), bounds=[(1.0, None)] * m, method="highs")
    return res.status == 0


@st.composite
def _structure_matrices(draw):
    """``(3, m)`` column sets of rank 1, 2 or 3 (planar and colinear layouts included)."""
    m = draw(st.integers(2, 8))
    rank = draw(st.integers(1, 3))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    basis = rng.normal(size=(3, rank))
    return basis @ rng.normal(size=(rank, m))


@settings(max_examples=300, deadline=None)
@given(_structure_matrices())
@example(np.array([[1.0, -1.0, 2.0, -3.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]]))  # colinear, both senses
@example(np.array([[1.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, -1.0], [0.0, 0.0, 0.0, 0.0]]))  # planar, closed in-plane
@example(np.array([[1.0, 0.0, 0.0, -1.0], [0.0, 1.0, 0.0, -1.0], [0.0, 0.0, 1.0, -1.0]]))  # the 4-cable simplex
def test_kernel_force_closure_is_the_lp_definition(A):
    """The batch kernel's induced-vector test agrees with the LP definition on every rank."""
    from exoopt.cable.kernels.closure import _closure
    from exoopt.cable.statics import induced_vector_closure

    expected = _closure_by_lp(A)
    assert bool(_closure(np.ascontiguousarray(A), 1e-12)) == expected
    assert bool(induced_vector_closure(A)) == expected


@pytest.mark.parametrize("t_max", [np.inf, 1e12])
@pytest.mark.parametrize("norm", [1, 2])
def test_exact_minimal_tensions_without_an_upper_bound_are_scipys_lp(t_max, norm):
    # no upper tension limit (the workspace's default) or a huge one: a pose is wrench-feasible
    # exactly when scipy's LP finds tensions >= t_min, and the tensions hold the moment
    from scipy.optimize import linprog

    from exoopt.cable.layout import layout_3_3
    from exoopt.cable.statics import arm_moment, structure_matrix
    from exoopt.cable.tensions import minimal_tensions

    lay = layout_3_3(398, 103, 148, 96)
    rng = np.random.default_rng(0)
    R = tilt_torsion_matrix(rng.uniform(-3, 3, 120), rng.uniform(0, 2.4, 120), rng.uniform(-1.5, 1.5, 120))
    A, _ = structure_matrix(R, lay)
    w = arm_moment(R, 2.0, 150.0)
    lps = [linprog(np.ones(6), A_eq=A[i], b_eq=-w[i], bounds=[(1.0, None)] * 6, method="highs") for i in range(120)]
    held = np.array([lp.status == 0 for lp in lps])
    assert 0 < held.sum() < len(held)
    mt = minimal_tensions(A, w, 1.0, t_max, norm, method="fast")
    np.testing.assert_array_equal(mt.feasible, held)
    T = mt.tensions[held]
    np.testing.assert_allclose(np.einsum("nij,nj->ni", A[held], T), -w[held], atol=1e-9)
    assert T.min() >= 1.0
    if norm == 1:
        np.testing.assert_allclose(T.sum(1), [lp.fun for lp in np.array(lps, object)[held]], rtol=1e-9)

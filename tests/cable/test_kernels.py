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

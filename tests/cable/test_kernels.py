"""The numba kernels' shared pieces against their numpy definitions."""

import numpy as np

from exoopt.cable.kernels import _tilt_torsion_matrix
from exoopt.cable.pose import tilt_torsion_matrix


def test_kernel_rotation_is_the_tilt_and_torsion_matrix():
    rng = np.random.default_rng(7)
    for phi, theta, sigma in rng.uniform(-np.pi, np.pi, size=(200, 3)):
        fast = np.array(_tilt_torsion_matrix(phi, theta, sigma)).reshape(3, 3)
        np.testing.assert_allclose(fast, tilt_torsion_matrix(phi, theta, sigma), atol=1e-14)

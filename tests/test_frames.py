import numpy as np

from exoopt.frames import R_G_FROM_B, seed000_to_seed001, seed001_to_seed000


def test_named_directions():
    # Mustafa et al.: x anterior, y superior, z lateral; Carmichael & Liu: x lateral, y anterior, z superior
    np.testing.assert_array_equal(seed001_to_seed000([1, 0, 0]), [0, 1, 0])  # anterior
    np.testing.assert_array_equal(seed001_to_seed000([0, 1, 0]), [0, 0, 1])  # superior
    np.testing.assert_array_equal(seed001_to_seed000([0, 0, 1]), [1, 0, 0])  # lateral
    assert np.linalg.det(R_G_FROM_B) == 1.0


def test_round_trip():
    v = np.random.default_rng(0).standard_normal((20, 3))
    np.testing.assert_allclose(seed000_to_seed001(seed001_to_seed000(v)), v)

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from exoopt.rotations import (
    canonical_quaternions,
    matrix_from_quaternion,
    normalize_quaternions,
    quaternion_from_matrix,
    rot_x,
    rot_y,
    rot_z,
    rotation_angle_between,
)
from exoopt.sampling import random_rotations


def test_elementary_rotations_by_hand():
    np.testing.assert_allclose(rot_x(np.pi / 2) @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(rot_y(np.pi / 2) @ [0, 0, 1], [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(rot_z(np.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)


def test_quaternion_matrix_round_trip():
    rng = np.random.default_rng(1)
    q = canonical_quaternions(rng.standard_normal((500, 4)))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    R = matrix_from_quaternion(q)
    np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    np.testing.assert_allclose(quaternion_from_matrix(R), q, atol=1e-9)


def test_quaternion_of_x_rotation_is_scalar_first():
    a = 0.7
    q = np.array([np.cos(a / 2), np.sin(a / 2), 0, 0])
    np.testing.assert_allclose(matrix_from_quaternion(q), rot_x(a), atol=1e-15)


def test_normalise_reports_changes():
    q, changed = normalize_quaternions([[2.0, 0, 0, 0], [1.0, 0, 0, 0]])
    np.testing.assert_allclose(q, [[1, 0, 0, 0], [1, 0, 0, 0]])
    assert changed.tolist() == [True, False]
    q, changed = normalize_quaternions([[1e300, 1e300, 0, 0], [1e-300, 0, 0, 0]])
    np.testing.assert_allclose(q, [[2**-0.5, 2**-0.5, 0, 0], [1, 0, 0, 0]])
    assert changed.all()


def test_rotation_angle_treats_antipodes_as_one():
    q = random_rotations(10, seed=3)
    np.testing.assert_allclose(rotation_angle_between(q, -q), 0.0, atol=1e-7)
    q2 = np.array([np.cos(0.25), np.sin(0.25), 0, 0])
    np.testing.assert_allclose(rotation_angle_between([1, 0, 0, 0], q2), 0.5)


def test_quaternion_product_composes_rotations() -> None:
    from exoopt.rotations import matrix_from_quaternion, quaternion_product
    from exoopt.sampling import random_rotations

    a, b = random_rotations(50, 3), random_rotations(50, 4)
    ab = quaternion_product(a, b)
    np.testing.assert_allclose(np.linalg.norm(ab, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(
        matrix_from_quaternion(ab), matrix_from_quaternion(a) @ matrix_from_quaternion(b), atol=1e-12
    )
    # the identity (1, 0, 0, 0) on either side
    e = np.array([1.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(quaternion_product(e, b), b, atol=0)
    np.testing.assert_allclose(quaternion_product(b, e), b, atol=0)


_unit4 = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=4, max_size=4).filter(
    lambda v: np.linalg.norm(v) > 1e-3
)


@given(_unit4, _unit4, _unit4)
@settings(max_examples=60, deadline=None)
def test_quaternion_product_is_associative_and_keeps_unit_length(a, b, c):
    from exoopt.rotations import matrix_from_quaternion, quaternion_product

    a, b, c = (np.asarray(v) / np.linalg.norm(v) for v in (a, b, c))
    left = quaternion_product(quaternion_product(a, b), c)
    right = quaternion_product(a, quaternion_product(b, c))
    np.testing.assert_allclose(left, right, atol=1e-12)
    assert abs(np.linalg.norm(left) - 1.0) < 1e-12
    np.testing.assert_allclose(
        matrix_from_quaternion(left),
        matrix_from_quaternion(a) @ matrix_from_quaternion(b) @ matrix_from_quaternion(c),
        atol=1e-12,
    )

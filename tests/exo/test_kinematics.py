import numpy as np
import pytest

from exoopt.exo import CLOSING, Design, base_rotation, forward_kinematics, inverse_kinematics, jacobian
from exoopt.exo.design import BOUNDS_DEG, PARAMETER_NAMES
from exoopt.exo.kinematics import joint_axes
from exoopt.rotations import matrix_from_quaternion, rot_x, rot_y
from exoopt.sampling import random_rotations


def random_design(rng) -> Design:
    return Design.from_degrees([rng.uniform(*BOUNDS_DEG[n]) for n in PARAMETER_NAMES])


def test_eq2_matches_paper_matrix():
    d = Design.from_degrees([30, 20, 90, 90, 0])
    ax, ay = d.a0x, d.a0y
    paper = np.array(
        [
            [np.cos(ay), 0, np.sin(ay)],
            [np.sin(ax) * np.sin(ay), np.cos(ax), -np.sin(ax) * np.cos(ay)],
            [-np.cos(ax) * np.sin(ay), np.sin(ax), np.cos(ax) * np.cos(ay)],
        ]
    )
    np.testing.assert_allclose(base_rotation(d), paper, atol=1e-15)
    np.testing.assert_allclose(base_rotation(d), rot_x(ax) @ rot_y(ay))


def test_closing_rotation_maps_joint3_axis():
    for a3 in np.radians([-60, -25.7, 0]):
        np.testing.assert_allclose(CLOSING @ [0, np.sin(a3), np.cos(a3)], [np.cos(a3), 0, np.sin(a3)], atol=1e-15)
    assert np.linalg.det(CLOSING) == pytest.approx(1.0)


def test_ik_by_hand():
    # z0 = +z, z2 = R_H e_x = +x: 90 deg apart; a1 = a2 = 90 deg gives theta2 = +-90 deg.
    # Mode 1 by hand: theta1 = 0, theta2 = 90, theta3 = -90 deg; z1 = -y.
    d = Design.from_degrees([0, 0, 90, 90, 0])
    th, ok = inverse_kinematics(d, np.eye(3)[None], 1)
    assert ok[0]
    np.testing.assert_allclose(np.degrees(th[0]), [0, 90, -90], atol=1e-12)
    z0, z1, z2 = joint_axes(d, th[0])
    np.testing.assert_allclose([z0, z1, z2], [[0, 0, 1], [0, -1, 0], [1, 0, 0]], atol=1e-15)
    th2, _ = inverse_kinematics(d, np.eye(3)[None], 2)
    np.testing.assert_allclose(np.degrees(th2[0, 1]), -90, atol=1e-12)


@pytest.mark.parametrize("mode", [1, 2])
def test_fk_of_ik_returns_rotation(mode):
    rng = np.random.default_rng(100 + mode)
    R = matrix_from_quaternion(random_rotations(3000, seed=mode))
    n_ok = 0
    for _ in range(10):
        d = random_design(rng)
        th, ok = inverse_kinematics(d, R, mode)
        n_ok += ok.sum()
        np.testing.assert_allclose(forward_kinematics(d, th[ok]), R[ok], atol=1e-10)
        s = np.sign(th[ok, 1])
        assert np.all(s == (1 if mode == 1 else -1))
    assert n_ok > 3000


def test_det_jacobian():
    rng = np.random.default_rng(7)
    for _ in range(20):
        d = random_design(rng)
        th = rng.uniform(-np.pi, np.pi, (200, 3))
        det = np.linalg.det(jacobian(d, th))
        np.testing.assert_allclose(det, np.sin(d.a1) * np.sin(d.a2) * np.sin(th[:, 1]), atol=1e-12)


def test_reachability_beyond_180_deg_links():
    # a1 + a2 = 300 deg: the axes z0, z2 can be at most 60 deg apart, not 300 (eq. 5 as printed)
    d = Design.from_degrees([0, 0, 150, 150, 0])
    R = matrix_from_quaternion(random_rotations(5000, seed=8))
    th, ok = inverse_kinematics(d, R, 1)
    z0 = base_rotation(d)[:, 2]
    ang = np.degrees(np.arccos(np.clip((R @ [1, 0, 0]) @ z0, -1, 1)))
    np.testing.assert_array_equal(ok, ang < 60)
    np.testing.assert_allclose(forward_kinematics(d, th[ok]), R[ok], atol=1e-10)


def test_reachability_eq5():
    d = Design.from_degrees([10, 20, 40, 60, -30])
    R = matrix_from_quaternion(random_rotations(5000, seed=3))
    _, ok = inverse_kinematics(d, R, 1)
    z0 = base_rotation(d)[:, 2]
    z2 = R @ [np.cos(d.a3), 0, np.sin(d.a3)]
    ang = np.arccos(np.clip(z2 @ z0, -1, 1))
    np.testing.assert_array_equal(ok, (ang > np.radians(20)) & (ang < np.radians(100)))
    assert 0 < ok.mean() < 1


def test_design_validation():
    with pytest.raises(ValueError, match=r"a0x=95 deg is outside Table 2's bounds \[-45, 90\]"):
        Design.from_degrees([95, 0, 90, 90, 0])
    with pytest.raises(ValueError, match="five angles"):
        Design.from_degrees([1, 2, 3])
    with pytest.raises(ValueError, match="a1=nan is not finite"):
        Design.from_degrees([0, 0, float("nan"), 90, 0])
    with pytest.raises(ValueError, match="mode 3"):
        inverse_kinematics(Design.from_degrees([0, 0, 90, 90, 0]), np.eye(3), 3)
    d = Design.from_degrees([71.5, 32.3, 63.8, 71.1, -25.7])
    np.testing.assert_allclose(d.degrees(), [71.5, 32.3, 63.8, 71.1, -25.7])


def _vee(W):
    """The vector of a skew-symmetric matrix (angular velocity from R' R^T)."""
    return np.stack([W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]], -1)


def test_jacobian_columns_are_the_angular_velocity_per_joint():
    # eq. (7) by its meaning: J @ theta_dot is the angular velocity of R_H, here from central
    # differences of the forward kinematics (dR/dt R^T = [omega]x)
    rng = np.random.default_rng(12)
    h = 1e-6
    for _ in range(5):
        d = random_design(rng)
        th = rng.uniform(-np.pi, np.pi, (50, 3))
        rate = rng.standard_normal((50, 3))
        R = forward_kinematics(d, th)
        dR = (forward_kinematics(d, th + h * rate) - forward_kinematics(d, th - h * rate)) / (2 * h)
        omega = _vee(dR @ np.swapaxes(R, -1, -2))
        np.testing.assert_allclose(np.einsum("nij,nj->ni", jacobian(d, th), rate), omega, atol=1e-7)


def test_jacobian_of_one_configuration_by_hand():
    # a0 = 0: z0 = +z; a1 = 90 deg, theta1 = 90 deg: z1 = Rz(90) (0, -1, 0) = +x; a2 = 90 deg,
    # theta2 = 0: z2 = Rz(90) Rx(90) (0, -1, 0) = -z. J's columns are z0, z1, z2.
    d = Design.from_degrees([0, 0, 90, 90, 0])
    J = jacobian(d, np.radians([90.0, 0.0, 30.0]))
    np.testing.assert_allclose(J, [[0, 1, 0], [0, 0, 0], [1, 0, -1]], atol=1e-15)


def test_ik_of_one_orientation_and_of_a_grid_of_them():
    rng = np.random.default_rng(13)
    d = random_design(rng)
    R = matrix_from_quaternion(random_rotations(24, seed=14)).reshape(4, 6, 3, 3)
    th, ok = inverse_kinematics(d, R, 2)
    assert th.shape == (4, 6, 3) and ok.shape == (4, 6)
    flat, flat_ok = inverse_kinematics(d, R.reshape(24, 3, 3), 2)
    np.testing.assert_allclose(th.reshape(24, 3), flat)
    np.testing.assert_array_equal(ok.reshape(24), flat_ok)
    one, one_ok = inverse_kinematics(d, R[1, 2], 2)
    assert one.shape == (3,) and one_ok.shape == ()
    np.testing.assert_allclose(one, th[1, 2])


def test_reach_bounds_are_strict():
    # eq. (5) with strict inequalities: z0 . z2 = 1 is reached by no design with a1 = a2 (theta2 = 0
    # folds z2 onto z0 only as a limit), and z0 . z2 = -1 by none with a1 + a2 = 180 deg
    d = Design.from_degrees([0, 0, 90, 90, 0])  # z0 = +z, z2 = R_H e_x
    onto = np.array([[0.0, 0, -1], [0, 1, 0], [1, 0, 0]])  # R_H e_x = +z
    away = np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]])  # R_H e_x = -z
    _, ok = inverse_kinematics(d, np.stack([onto, away, np.eye(3)]), 1)
    np.testing.assert_array_equal(ok, [False, False, True])

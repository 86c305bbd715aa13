import numpy as np
import pytest

from exoopt.cable.kernels.closure import fc_sci_batch
from exoopt.cable.layout import CableLayout, layout_3_3, layout_n_n
from exoopt.cable.pose import tilt_torsion_angles, tilt_torsion_matrix
from exoopt.cable.statics import (
    arm_moment,
    geometric_stiffness,
    induced_vector_closure,
    stiffness_condition_index,
    stiffness_matrix,
    structure_matrix,
    structure_matrix_function,
)
from exoopt.cable.tensions import ForceClosureLP
from exoopt.rotations import rot_x, rot_y, rot_z


def random_poses(rng, n):
    return rng.uniform(-np.pi, np.pi, n), rng.uniform(0, np.radians(170), n), rng.uniform(-np.pi / 2, np.pi / 2, n)


def random_layout(rng) -> CableLayout:
    m = int(rng.integers(4, 9))
    base = rng.normal(0, 250, (m, 3)) + [0, 0, -100]
    plat = rng.normal(0, 120, (m, 3)) + [0, 0, 150]
    return CableLayout(base, plat, [(i, i) for i in range(m)])


def test_tilt_torsion_by_hand_and_round_trip():
    # theta = 0: the arm points along base z (lateral); R = Rz(sigma)
    np.testing.assert_allclose(tilt_torsion_matrix(0.3, 0.0, 0.5), rot_z(0.5), atol=1e-15)
    np.testing.assert_allclose(tilt_torsion_matrix(0.3, 0.7, 0.2), rot_z(0.3) @ rot_y(0.7) @ rot_z(-0.3) @ rot_z(0.2))
    rng = np.random.default_rng(0)
    phi, th, sg = rng.uniform(-np.pi, np.pi, 500), rng.uniform(0.01, np.pi - 0.01, 500), rng.uniform(-np.pi, np.pi, 500)
    back = tilt_torsion_angles(tilt_torsion_matrix(phi, th, sg))
    np.testing.assert_allclose(tilt_torsion_matrix(*back), tilt_torsion_matrix(phi, th, sg), atol=1e-12)
    np.testing.assert_allclose(back[1], th, atol=1e-12)


def test_structure_matrix_by_hand():
    # one cable from platform point (0, 100, 0) mm to base point (100, 100, 0) mm at R = I:
    # l = +x, a = p x l = (0, 0.1, 0) m x (1, 0, 0) = (0, 0, -0.1) N m per N
    lay = CableLayout(np.array([[100.0, 100, 0]] * 4), np.array([[0.0, 100, 0]] * 4), [(0, 0)] * 4)
    A, L = structure_matrix(np.eye(3), lay)
    np.testing.assert_allclose(A[:, 0], [0, 0, -0.1], atol=1e-15)
    np.testing.assert_allclose(L, 100.0)


def test_rotation_moves_platform_points():
    lay = layout_3_3(200, 100, 100, 200)
    R = rot_x(0.4)
    A, L = structure_matrix(R, lay)
    p = (R @ lay.cable_platform_points().T).T
    d = lay.cable_base_points() - p
    np.testing.assert_allclose(L, np.linalg.norm(d, axis=1))
    np.testing.assert_allclose(A.T, np.cross(p * 1e-3, d / L[:, None]))


def test_symbolic_structure_matrix_agrees():
    rng = np.random.default_rng(5)
    lay = random_layout(rng)
    f = structure_matrix_function(lay)
    phi, th, sg = random_poses(rng, 50)
    A, L = structure_matrix(tilt_torsion_matrix(phi, th, sg), lay)
    for i in range(50):
        As, Ls = f(phi[i], th[i], sg[i])
        np.testing.assert_allclose(As.full(), A[i], atol=1e-12)
        np.testing.assert_allclose(Ls.full().ravel(), L[i], rtol=1e-12)


def test_induced_vectors_agree_with_lp_on_10000_poses():
    rng = np.random.default_rng(1)
    lp = {m: ForceClosureLP(m) for m in range(4, 9)}
    n_fc = 0
    total = 0
    for _ in range(100):
        lay = (
            random_layout(rng)
            if rng.random() < 0.7
            else layout_3_3(*rng.uniform([200, 100, 0, 50], [400, 150, 200, 300]))
        )
        R = tilt_torsion_matrix(*random_poses(rng, 100))
        A, _ = structure_matrix(R, lay)
        iv = induced_vector_closure(A)
        ref = np.array([lp[lay.m](A[i]) for i in range(len(A))])
        np.testing.assert_array_equal(iv, ref)
        n_fc += iv.sum()
        total += len(A)
    assert total == 10_000 and 0.1 * total < n_fc < 0.9 * total


def test_degenerate_cases():
    # all columns in a plane: rank 2, never force-closed even if they positively span the plane
    A = np.array([[1.0, -1, 0, 0], [0, 0, 1, -1], [0, 0, 0, 0]])
    assert not induced_vector_closure(A)
    assert not ForceClosureLP(4)(A)
    # the six signed axes: force-closed
    A = np.hstack([np.eye(3), -np.eye(3)])
    assert induced_vector_closure(A) and ForceClosureLP(6)(A)
    # one column removed: a half-space is missing
    assert not induced_vector_closure(A[:, :5]) and not ForceClosureLP(5)(A[:, :5])


def test_kernel_matches_numpy():
    rng = np.random.default_rng(2)
    for _ in range(20):
        lay = random_layout(rng)
        phi, th, sg = random_poses(rng, 500)
        A, L = structure_matrix(tilt_torsion_matrix(phi, th, sg), lay)
        fc, sci = fc_sci_batch(phi, th, sg, lay.cable_platform_points(), lay.cable_base_points())
        np.testing.assert_array_equal(fc, induced_vector_closure(A))
        np.testing.assert_allclose(sci, stiffness_condition_index(stiffness_matrix(A, L)), atol=1e-9)


def test_stiffness_by_hand():
    # three orthogonal unit-moment cables of length 1000 mm: S = k' I / 1 m
    A = np.eye(3)
    S = stiffness_matrix(A, np.array([1000.0, 1000.0, 1000.0]), k_prime=5.0)
    np.testing.assert_allclose(S, 5.0 * np.eye(3))
    assert stiffness_condition_index(S) == pytest.approx(1.0)
    assert stiffness_condition_index(np.diag([4.0, 2.0, 1.0])) == pytest.approx(0.25)


def _expm_skew(w):
    th = np.linalg.norm(w)
    k = w / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def test_full_stiffness_against_finite_differences():
    # cables as springs T = T0 + k (L - L_ref), k = k'/L: K = -dM/dw with M = A(w) T(w)
    lay = layout_n_n(6, 300, 120, 100, 150)
    R0 = tilt_torsion_matrix(0.4, 0.9, 0.2)
    T0 = np.array([20.0, 35, 50, 15, 40, 25])
    kp = 2000.0
    A0, L0 = structure_matrix(R0, lay)
    k = kp / (L0 * 1e-3)

    def moment(w):
        A, L = structure_matrix(_expm_skew(w) @ R0 if np.any(w) else R0, lay)
        T = T0 + k * (L - L0) * 1e-3
        return A @ T

    h = 1e-6
    K_fd = -np.stack([(moment(h * e) - moment(-h * e)) / (2 * h) for e in np.eye(3)], 1)
    K = stiffness_matrix(A0, L0, kp) + geometric_stiffness(R0, lay, T0)
    np.testing.assert_allclose(K, K_fd, rtol=1e-5, atol=1e-6)


def test_arm_moment_by_hand():
    # theta = 90 deg, phi = 0: arm points anterior (+x); weight 2 kg * 9.81 at 0.15 m: moment about z = -2.943 N m
    R = tilt_torsion_matrix(0.0, np.pi / 2, 0.0)
    np.testing.assert_allclose(R[:, 2], [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(arm_moment(R, 2.0, 150.0), [0, 0, -2 * 9.81 * 0.15], atol=1e-12)


# ------------------------------------------------------------------ the design as a symbolic input


def test_affine_family_reproduces_the_builder_and_refuses_a_non_affine_one():
    from exoopt.cable.layout import AffineFamily, layout_3_3, layout_n_n

    rng = np.random.default_rng(1)
    for build in (layout_3_3, lambda r1, r2, d1, d2: layout_n_n(5, r1, r2, d1, d2, 20.0)):
        fam = AffineFamily.from_builder(build, (300.0, 120.0, 100.0, 150.0))
        for x in rng.uniform([200, 100, 0, 50], [400, 150, 200, 300], (5, 4)):
            P, B = fam.points(x)
            lay = build(*x)
            np.testing.assert_allclose(P, lay.cable_platform_points(), atol=1e-9)
            np.testing.assert_allclose(B, lay.cable_base_points(), atol=1e-9)

    def curved(r1, r2, d1, d2):
        return layout_3_3(r1, r2, d1 + 1e-3 * r1**2, d2)

    with pytest.raises(ValueError, match="not affine"):
        AffineFamily.from_builder(curved, (300.0, 120.0, 100.0, 150.0))


def test_structure_matrix_and_stiffness_with_the_design_as_input_equal_the_numpy_forms():
    from exoopt.cable.layout import AffineFamily, layout_3_3
    from exoopt.cable.pose import tilt_torsion_matrix
    from exoopt.cable.statics import stiffness_terms_function, structure_matrix_function
    from exoopt.cable.stiffness import stiffness_terms

    fam = AffineFamily.from_builder(layout_3_3, (300.0, 120.0, 100.0, 150.0))
    S = structure_matrix_function(fam)
    K = stiffness_terms_function(fam, 5000.0)
    rng = np.random.default_rng(2)
    for _ in range(10):
        x = rng.uniform([200, 100, 0, 50], [400, 150, 200, 300])
        ang = (rng.uniform(-np.pi, np.pi), rng.uniform(0, 2.4), rng.uniform(-1.5, 1.5))
        R = tilt_torsion_matrix(*ang)
        lay = layout_3_3(*x)
        A, L = structure_matrix(R, lay)
        As, Ls = S(x, *ang)
        np.testing.assert_allclose(np.asarray(As), A, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(np.asarray(Ls).ravel(), L, rtol=1e-12)
        K0, G = stiffness_terms(R, lay, 5000.0)
        K0s, Gs = K(x, *ang)
        np.testing.assert_allclose(np.asarray(K0s), K0, rtol=1e-10, atol=1e-10)
        Gs = np.asarray(Gs).reshape(3, lay.m, 3).transpose(1, 0, 2)
        np.testing.assert_allclose(Gs, G, rtol=1e-10, atol=1e-12)

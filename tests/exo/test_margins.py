"""The symbolic definitions, their numpy evaluation and the counting kernel agree."""

import numpy as np
import pytest

from exoopt.constraints import Constraint
from exoopt.exo import CollisionModel, Design, inverse_kinematics, jacobian
from exoopt.exo.design import BOUNDS_DEG, PARAMETER_NAMES
from exoopt.exo.kernels import classify_design, count_design, design_vector
from exoopt.exo.kinematics import joint_axes
from exoopt.exo.margins import default_constraints, exo_geometry, margins_function, sigma_min_from_gram
from exoopt.rotations import matrix_from_quaternion
from exoopt.sampling import random_rotations


def random_design(rng) -> Design:
    return Design.from_degrees([rng.uniform(*BOUNDS_DEG[n]) for n in PARAMETER_NAMES])


def random_collision(rng) -> CollisionModel:
    a, b = rng.standard_normal((2, 3))
    return CollisionModel(rng.uniform(20, 70), tuple(a), tuple(b), rng.uniform(5, 50))


def cols(R):
    return R[:, :, 0].T, R[:, :, 2].T


def test_sigma_min_closed_form_against_svd():
    rng = np.random.default_rng(1)
    J = rng.standard_normal((5000, 3, 3))
    J /= np.linalg.norm(J, axis=1, keepdims=True)
    G = np.swapaxes(J, 1, 2) @ J
    s = sigma_min_from_gram(G[:, 0, 1], G[:, 1, 2], G[:, 0, 2])
    np.testing.assert_allclose(s, np.linalg.svd(J, compute_uv=False)[:, -1], atol=1e-10)
    # orthonormal columns and rank-deficient by hand
    assert sigma_min_from_gram(0.0, 0.0, 0.0) == pytest.approx(1.0)
    assert sigma_min_from_gram(1.0, 1.0, 1.0) == pytest.approx(0.0, abs=1e-7)


@pytest.mark.parametrize("mode", [1, 2])
def test_geometry_matches_kinematics(mode):
    rng = np.random.default_rng(10 + mode)
    R = matrix_from_quaternion(random_rotations(2000, seed=mode))
    for _ in range(10):
        d = random_design(rng)
        th, ok = inverse_kinematics(d, R, mode)
        _z0, z1, _z2 = joint_axes(d, th)
        g = exo_geometry(d.as_array(), *cols(R), mode, 0.0, CollisionModel())
        np.testing.assert_allclose(g.z1.T[ok], z1[ok], atol=1e-9)
        np.testing.assert_allclose(g.z2.T, R @ [np.cos(d.a3), 0, np.sin(d.a3)], atol=1e-14)
        sig = np.linalg.svd(jacobian(d, th[ok]), compute_uv=False)[:, -1]
        np.testing.assert_allclose(sigma_min_from_gram(np.cos(d.a1), np.cos(d.a2), g.c[ok]), sig, atol=1e-7)


@pytest.mark.parametrize("mode", [1, 2])
def test_symbolic_and_numeric_margins_agree(mode):
    rng = np.random.default_rng(20 + mode)
    R = matrix_from_quaternion(random_rotations(200, seed=40 + mode))
    for _ in range(5):
        d = random_design(rng)
        cm = random_collision(rng)
        eps = rng.uniform(0, 0.4)
        cs = default_constraints()
        f = margins_function(mode, eps, cm, cs)
        sym = np.array([f(d.as_array(), R[i, :, 0], R[i, :, 2]).full().ravel() for i in range(len(R))])
        m = cs.margins(exo_geometry(d.as_array(), *cols(R), mode, eps, cm))
        num = np.stack([m[n] for n in cs.names], 1)
        np.testing.assert_allclose(sym, num, rtol=0, atol=1e-12)


@pytest.mark.parametrize("form", [1, 2])
@pytest.mark.parametrize("mode", [1, 2])
def test_interval_forms_of_the_geometry_are_the_same_function_where_reached(mode, form):
    # the middle axis from the azimuth of z2 and the triangle's angle against the definition,
    # symbolic and numeric, over random designs, rotations and collision models, wherever reached
    rng = np.random.default_rng(60 + mode + 10 * form)
    R = matrix_from_quaternion(random_rotations(400, seed=70 + mode))
    cs = default_constraints()
    compared = 0
    for _ in range(6):
        d = random_design(rng)
        cm = random_collision(rng)
        eps = rng.uniform(0, 0.4)
        g0 = exo_geometry(d.as_array(), *cols(R), mode, eps, cm)
        g1 = exo_geometry(d.as_array(), *cols(R), mode, eps, cm, interval_form=form)
        ok = cs.margins(g0)["reach"] > 1e-4
        compared += int(ok.sum())
        for name in ("z1", "m01", "m12"):
            np.testing.assert_allclose(getattr(g1, name)[:, ok], getattr(g0, name)[:, ok], rtol=0, atol=1e-8)
        f0 = margins_function(mode, eps, cm, cs)
        f1 = margins_function(mode, eps, cm, cs, interval_form=form)
        for i in np.flatnonzero(ok)[::9]:
            a = f0(d.as_array(), R[i, :, 0], R[i, :, 2]).full().ravel()
            b = f1(d.as_array(), R[i, :, 0], R[i, :, 2]).full().ravel()
            np.testing.assert_allclose(b, a, rtol=0, atol=1e-8)
        # the reach margin, the only one that means anything beyond reach, is shared
        np.testing.assert_allclose(cs.margins(g1)["reach"], cs.margins(g0)["reach"], rtol=0, atol=1e-12)
    assert compared > 500


@pytest.mark.parametrize("mode", [1, 2])
def test_kernel_classifies_like_the_definitions(mode):
    rng = np.random.default_rng(30 + mode)
    R = matrix_from_quaternion(random_rotations(4000, seed=50 + mode))
    c1, c3 = cols(R)
    packed = np.ascontiguousarray(np.vstack([c1, c3]))
    seen = np.zeros(4, int)
    for trial in range(40):
        d = random_design(rng)
        cm = random_collision(rng) if trial % 4 else CollisionModel(enabled=False)
        eps = float(rng.choice([0.0, rng.uniform(0, 0.5)]))
        # a clearance keeping both radii below 90 deg, or none
        clr = 0.0 if trial % 3 == 0 else rng.uniform(0, min(20.0, 89.0 - max(cm.arm_radius_deg, cm.torso_radius_deg)))
        clr = np.radians(clr)
        cs = default_constraints(cm.enabled)
        m = cs.margins(exo_geometry(d.as_array(), c1, c3, mode, eps, cm, clearance=clr))
        ok = cs.group_satisfied(m)
        ref = np.where(
            ~ok["reach"],
            1,
            np.where(~ok.get("collision", np.ones(len(R), bool)), 2, np.where(~ok["singularity"], 3, 0)),
        )
        # compare away from the boundaries (margins within 1e-9 of zero); past an
        # unreachable sample's reach margin the other margins are meaningless
        others = np.all(np.abs(np.stack([v for k, v in m.items() if k != "reach"])) > 1e-9, axis=0)
        clear = (np.abs(m["reach"]) > 1e-9) & ((m["reach"] < 0) | others)
        got = classify_design(design_vector(d.as_array(), mode, eps, cm, clr), packed)
        np.testing.assert_array_equal(got[clear], ref[clear])
        assert clear.mean() > 0.99
        seen += np.bincount(got, minlength=4)
        np.testing.assert_array_equal(
            count_design(design_vector(d.as_array(), mode, eps, cm, clr), packed), np.bincount(got, minlength=4)
        )
    assert np.all(seen > 0)  # every outcome occurred


def test_margin_signs_by_hand():
    # z0 = +z, R_H = I: z2 = +x, elbow = -z. a1 = a2 = 90 deg, theta2 = 90 deg (mode 1): z1 = -y.
    d = Design.from_degrees([0, 0, 90, 90, 0])
    cm = CollisionModel(30.0, (0, 0, -1), (-1, 0, 0), 10.0)
    g = exo_geometry(d.as_array(), np.array([[1.0], [0], [0]]), np.array([[0.0], [0], [1]]), 1, 0.5, cm)
    m = default_constraints().margins(g)
    assert float(m["reach"][0]) == pytest.approx(np.pi / 2)  # 90 deg from both bounds 0 and 180
    # z1 = -y is 90 deg from the elbow (-z), 90 deg from the arc (-z .. -x)
    assert float(m["arm_clearance_z1"][0]) == pytest.approx(np.radians(60))
    assert float(m["torso_clearance_z1"][0]) == pytest.approx(np.radians(80))
    # z0 = +z is 180 deg from the elbow; distance to the arc end -x (nearer end) is 90 deg
    assert float(m["arm_clearance_z0"][0]) == pytest.approx(np.radians(150))
    assert float(m["torso_clearance_z0"][0]) == pytest.approx(np.radians(80))
    # J orthonormal: sigma_min = 1
    assert float(m["singularity"][0]) == pytest.approx(0.5)


def test_user_constraint_extends_the_set():
    # a user keeps joint 2's axis out of the superior cap of 30 deg
    def superior_clearance(g, ops):
        return ops.acos(ops.comp(g.z1, 2)) - np.radians(30)

    cs = default_constraints().with_constraint(Constraint("z1_below_cap", "user", superior_clearance))
    assert cs.groups == ["reach", "collision", "singularity", "user"]
    f = margins_function(2, 0.0, CollisionModel(), cs)
    assert f.size1_out(0) == len(cs)
    with pytest.raises(ValueError, match="duplicate"):
        cs.with_constraint(Constraint("reach", "reach", superior_clearance))


def test_symbolic_gradients_match_finite_differences():
    # the CasADi form is the one IPOPT will differentiate: its Jacobian with respect to the
    # design must match central differences of the numeric evaluation of the same definitions
    import casadi as ca

    rng = np.random.default_rng(60)
    R = matrix_from_quaternion(random_rotations(40, seed=61))
    cm = CollisionModel()
    cs = default_constraints()
    f = margins_function(2, 0.1, cm, cs)
    d = ca.SX.sym("d", 5)
    c1, c3 = ca.SX.sym("c1", 3), ca.SX.sym("c3", 3)
    jac = ca.Function("J", [d, c1, c3], [ca.jacobian(f(d, c1, c3), d)])
    checked = agree = rows = 0
    for _ in range(10):
        x = random_design(rng).as_array()
        for i in range(len(R)):
            m0 = cs.margins(exo_geometry(x, R[i, :, 0:1], R[i, :, 2:3], 2, 0.1, cm))
            if float(m0["reach"][0]) < 0.05:
                continue  # outside the reachable set the geometry is clamped, not smooth
            J = jac(x, R[i, :, 0], R[i, :, 2]).full()
            h = 1e-6
            fd = np.zeros_like(J)
            for k in range(5):
                e = np.zeros(5)
                e[k] = h
                mp = cs.margins(exo_geometry(x + e, R[i, :, 0:1], R[i, :, 2:3], 2, 0.1, cm))
                mm = cs.margins(exo_geometry(x - e, R[i, :, 0:1], R[i, :, 2:3], 2, 0.1, cm))
                fd[:, k] = [(float(mp[n][0]) - float(mm[n][0])) / (2 * h) for n in cs.names]
            agree += int(np.count_nonzero(np.all(np.abs(J - fd) < 1e-5 * (1 + np.abs(fd)), axis=1)))
            rows += J.shape[0]
            checked += 1
    assert checked > 100
    # a row may sit at a kink (the torso distance switching between the arc and an end point)
    assert agree / rows > 0.99, (agree, rows)


def test_clearance_zero_changes_nothing_and_more_never_reaches_more():
    from exoopt.exo.evaluate import RomModel
    from exoopt.exo.samples import SampleSet

    rng = np.random.default_rng(70)
    samples = SampleSet.from_quaternions(random_rotations(6000, seed=71))
    D = np.stack([random_design(rng).as_array() for _ in range(30)])
    base = RomModel(samples, eps=0.1)
    np.testing.assert_array_equal(base.replace(clearance_deg=0.0).counts(D), base.counts(D))
    cm = CollisionModel()
    np.testing.assert_array_equal(
        design_vector(D[0], 2, 0.1, cm, 0.0), design_vector(D[0], 2, 0.1, cm)
    )  # the default is no clearance
    reached = np.stack([base.replace(clearance_deg=c).counts(D)[:, 0] for c in (0.0, 1.0, 3.0, 8.0, 20.0, 39.0)])
    assert np.all(np.diff(reached, axis=0) <= 0)
    assert reached[-1].sum() < reached[0].sum()
    # a clearance shifts every collision margin by exactly its angle
    m0 = base.margins(D[0])
    m5 = base.replace(clearance_deg=5.0).margins(D[0])
    for name in m0:
        shift = np.radians(5.0) if "clearance" in name else 0.0
        np.testing.assert_allclose(m0[name] - m5[name], shift, atol=1e-12)


def _hand_geometry(clearance=0.0, ops=None):
    # z0 = +z, R_H = I: z2 = +x, elbow = -z; a1 = a2 = 90 deg, mode 1: z1 = -y (as above);
    # mid-points m01 = (0, -1, 1)/sqrt 2, m12 = (1, -1, 0)/sqrt 2; the torso arc is the quarter
    # circle from -y to -x in the horizontal plane
    d = Design.from_degrees([0, 0, 90, 90, 0])
    cm = CollisionModel(30.0, (0, -1, 0), (-1, 0, 0), 10.0)
    return exo_geometry(
        d.as_array(), np.array([[1.0], [0], [0]]), np.array([[0.0], [0], [1]]), 1, 0.0, cm, clearance=clearance
    )


#: By hand: each point's angle to the elbow (-z) and its distance to the torso arc (degrees). +z is
#: the arc's pole; -y is its end; m01 projects onto the end -y (45 deg above it); m12 (azimuth -45)
#: and +x lie beyond the end -y.
HAND_ARM = {"z0": 180.0, "z1": 90.0, "z2": 90.0, "m01": 135.0, "m12": 90.0}
HAND_TORSO = {"z0": 90.0, "z1": 0.0, "z2": 90.0, "m01": 45.0, "m12": 45.0}


@pytest.mark.parametrize("clearance", [0.0, 0.05])
def test_each_collision_margin_by_hand(clearance):
    from exoopt.exo.margins import CHECK_POINTS, _arm_margin, _torso_margin
    from exoopt.ops import NUMPY

    g = _hand_geometry(clearance)
    m = default_constraints().margins(g)
    for p in CHECK_POINTS:
        arm = np.radians(HAND_ARM[p] - 30.0) - clearance
        torso = np.radians(HAND_TORSO[p] - 10.0) - clearance
        for got, want in ((m[f"arm_clearance_{p}"], arm), (_arm_margin(p)(g, NUMPY), arm)):
            assert float(got[0]) == pytest.approx(want, abs=1e-12), p
        for got, want in ((m[f"torso_clearance_{p}"], torso), (_torso_margin(p)(g, NUMPY), torso)):
            assert float(got[0]) == pytest.approx(want, abs=1e-12), p
        assert _arm_margin(p).__doc__ == (
            f"Angle (rad) from {p} to the elbow direction, less the arm radius and clearance."
        )
        assert _torso_margin(p).__doc__ == (
            f"Angular distance (rad) from {p} to the torso arc, less the torso radius and clearance."
        )


def test_collision_margin_factories_symbolically():
    import casadi as ca

    from exoopt.exo.margins import CHECK_POINTS, _arm_margin, _torso_margin
    from exoopt.ops import CASADI

    d = Design.from_degrees([0, 0, 90, 90, 0]).as_array()
    cm = CollisionModel(30.0, (0, -1, 0), (-1, 0, 0), 10.0)
    c1, c3 = ca.SX.sym("c1", 3), ca.SX.sym("c3", 3)
    g = exo_geometry(d, c1, c3, 1, 0.0, cm, CASADI, 0.05)
    for p in CHECK_POINTS:
        for factory, table, radius in ((_arm_margin, HAND_ARM, 30.0), (_torso_margin, HAND_TORSO, 10.0)):
            f = ca.Function("f", [c1, c3], [factory(p)(g, CASADI)])
            got = float(f([1, 0, 0], [0, 0, 1]))
            assert got == pytest.approx(np.radians(table[p] - radius) - 0.05, abs=1e-12), (factory, p)


def test_margins_function_defaults_and_names():
    rng = np.random.default_rng(80)
    R = matrix_from_quaternion(random_rotations(30, seed=81))
    d = random_design(rng).as_array()
    for cm in (CollisionModel(), CollisionModel(enabled=False)):
        f = margins_function(2, 0.1, cm)  # the set defaults to default_constraints(cm.enabled)
        cs = default_constraints(cm.enabled)
        assert f.size1_out(0) == len(cs) == (12 if cm.enabled else 2)
        assert f.name() == "exo_margins"
        assert f.name_in() == ["design", "col1", "col3"] and f.name_out() == ["margins"]
        m = cs.margins(exo_geometry(d, *cols(R), 2, 0.1, cm))
        for i in range(len(R)):
            out = f(design=d, col1=R[i, :, 0], col3=R[i, :, 2])["margins"].full().ravel()
            np.testing.assert_allclose(out, [m[n][i] for n in cs.names], atol=1e-12)


def test_margins_function_evaluates_the_definitions_symbolically():
    from exoopt.ops import CASADI

    seen = []

    def z1_height(g, ops):
        seen.append(ops)
        return ops.where(ops.comp(g.z1, 2) > 0.5, 1.0, -1.0)

    cs = default_constraints().with_constraint(Constraint("z1_height", "user", z1_height))
    f = margins_function(1, 0.0, CollisionModel(), cs)
    assert seen == [CASADI]
    assert f.size1_out(0) == 13


def test_geometry_refuses_an_unknown_mode():
    g = np.array([[1.0], [0], [0]]), np.array([[0.0], [0], [1]])
    with pytest.raises(ValueError, match=r"^mode 0 must be 1 or 2$"):
        exo_geometry(Design.from_degrees([0, 0, 90, 90, 0]).as_array(), *g, 0, 0.0, CollisionModel())

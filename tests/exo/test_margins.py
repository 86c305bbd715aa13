"""The symbolic definitions, their numpy evaluation and the counting kernel agree."""

import casadi as ca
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


@pytest.mark.parametrize("c_input", [False, True])
def test_margins_function_evaluates_the_definitions_symbolically(c_input):
    from exoopt.ops import CASADI

    seen = []

    def z1_height(g, ops):
        seen.append(ops)
        return ops.where(ops.comp(g.z1, 2) > 0.5, 1.0, -1.0)

    cs = default_constraints().with_constraint(Constraint("z1_height", "user", z1_height))
    f = margins_function(1, 0.0, CollisionModel(), cs, c_input=c_input)
    assert seen == [CASADI]
    assert f.size1_out(0) == 13


def test_geometry_refuses_an_unknown_mode():
    g = np.array([[1.0], [0], [0]]), np.array([[0.0], [0], [1]])
    with pytest.raises(ValueError, match=r"^mode 0 must be 1 or 2$"):
        exo_geometry(Design.from_degrees([0, 0, 90, 90, 0]).as_array(), *g, 0, 0.0, CollisionModel())


def _rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def _rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def _reach_eq5(a1, a2, c):
    # eq. (5) with its second bound (docs/constraints.md), from the angle between z0 and z2
    ang = np.arccos(np.clip(c, -1.0, 1.0))
    return min(ang - abs(a1 - a2), min(a1 + a2, 2 * np.pi - a1 - a2) - ang)


@pytest.mark.parametrize("form", [0, 1, 2])
def test_margins_function_with_c_input_names_and_uses_its_c(form):
    rng = np.random.default_rng(90 + form)
    R = matrix_from_quaternion(random_rotations(60, seed=91 + form))
    cs = default_constraints()
    f4 = margins_function(1, 0.1, CollisionModel(), cs, interval_form=form, c_input=True)
    assert f4.name() == "exo_margins"
    assert f4.name_in() == ["design", "col1", "col3", "c"] and f4.name_out() == ["margins"]
    assert f4.n_in() == 4 and f4.size1_in(3) == 1
    f3 = margins_function(1, 0.1, CollisionModel(), cs, interval_form=form)
    i_reach = cs.names.index("reach")
    compared = 0
    for _ in range(4):
        d = random_design(rng)
        v = d.as_array()
        # z0 = Rx(a0x) Ry(a0y) e3, z2 = R_H (cos a3, 0, sin a3): the base and end axes by hand
        z0 = _rot_x(d.a0x) @ _rot_y(d.a0y) @ [0.0, 0.0, 1.0]
        for Ri in R:
            z2 = Ri @ [np.cos(d.a3), 0.0, np.sin(d.a3)]
            c = float(np.clip(z0 @ z2, -1.0, 1.0))
            if _reach_eq5(d.a1, d.a2, c) <= 1e-4:
                continue
            compared += 1
            a = f3(v, Ri[:, 0], Ri[:, 2]).full().ravel()
            b = f4(design=v, col1=Ri[:, 0], col3=Ri[:, 2], c=c)["margins"].full().ravel()
            np.testing.assert_allclose(b, a, rtol=0, atol=1e-9)
            # another c is another geometry: the reach margin follows eq. (5) at that c
            c_other = c - 0.05 if c > 0 else c + 0.05
            other = f4(v, Ri[:, 0], Ri[:, 2], c_other).full().ravel()
            assert other[i_reach] == pytest.approx(_reach_eq5(d.a1, d.a2, c_other), abs=1e-12)
            assert abs(other[i_reach] - a[i_reach]) > 1e-3
    assert compared > 20


def _cut_box(x, delta=0.01):
    # design a0x = a0y = 0 (so z0 = e3, e1 = (1, 0, 0), e2 = (0, 1, 0)) and a3 = 0 (so z2 = col1):
    # z2 = (x, 0, 0.6) has azimuth psi = pi about z0 for x < 0, psi = 0 for x > 0; the box is
    # +-delta about it in every column entry, and c = z0 . z2 = col1_z spans 0.6 +- delta
    a1 = np.radians(60.0)
    d = np.array([0.0, 0.0, a1, a1, 0.0])
    col1 = np.array([x, 0.0, 0.6])
    col3 = np.array([-0.6, 0.0, x])  # unit, orthogonal to col1
    p = np.concatenate([d, col1, col3, [0.6]])
    w = np.r_[np.zeros(5), np.full(7, delta)]
    return p - w, p + w, a1


@pytest.mark.parametrize("mode", [1, 2])
def test_interval_forms_have_their_atan2_cuts_half_a_turn_apart(mode):
    # form 1 takes psi = atan2(z2 . e2, z2 . e1), cut at psi = pi; form 2 turns (e1, e2) half a
    # turn, which moves the cut to psi = 0. Across a form's cut the enclosure of psi is the whole
    # circle, so z1's components along e1 and e2, sin a1 cos t and sin a1 sin t, enclose
    # [-sin a1, sin a1]; across the other form's cut psi, and so z1, stay within the box's size
    from exoopt.intervals import IntervalFunction
    from exoopt.ops import CASADI

    d, c1, c3 = ca.SX.sym("design", 5), ca.SX.sym("col1", 3), ca.SX.sym("col3", 3)
    for form, cut_x in ((1, -0.8), (2, 0.8)):
        g = exo_geometry(d, c1, c3, mode, 0.0, CollisionModel(), CASADI, interval_form=form)
        z1 = IntervalFunction(ca.Function("z1", [d, c1, c3], [g.z1]))
        for x in (cut_x, -cut_x):
            lo, hi, a1 = _cut_box(x)
            zl, zh = z1(lo[:11], hi[:11])
            if x == cut_x:
                assert np.all(zl[:2] <= -np.sin(a1) + 1e-12) and np.all(zh[:2] >= np.sin(a1) - 1e-12), (form, x)
            else:
                assert np.all(zh - zl < 0.2), (form, x, zh - zl)
            # the point at the box's centre is the same vector in both forms (and the definition's)
            p = (lo[:11] + hi[:11]) / 2
            g0 = exo_geometry(p[:5], p[5:8, None], p[8:11, None], mode, 0.0, CollisionModel())
            assert np.all(zl <= g0.z1[:, 0] + 1e-12) and np.all(g0.z1[:, 0] <= zh + 1e-12)


@pytest.mark.parametrize("c_input", [False, True])
def test_margins_function_builds_the_interval_form_asked_for(c_input):
    # the arm clearance of z1 on the boxes of the test above: wide (beyond 1 rad) across the
    # form's own atan2 cut, narrow across the other's; the definition (form 0) has no cut, and
    # its enclosure is narrow on both boxes
    from exoopt.intervals import IntervalFunction

    cs = default_constraints()
    k = cs.names.index("arm_clearance_z1")
    n_in = 12 if c_input else 11
    widths = {}
    for form in (0, 1, 2):
        f = IntervalFunction(margins_function(1, 0.0, CollisionModel(), cs, interval_form=form, c_input=c_input))
        for x in (-0.8, 0.8):
            lo, hi, _a1 = _cut_box(x)
            ml, mh = f(lo[:n_in], hi[:n_in])
            widths[form, x] = mh[k] - ml[k]
    assert widths[1, -0.8] > 1.0 and widths[1, 0.8] < 0.2, widths
    assert widths[2, 0.8] > 1.0 and widths[2, -0.8] < 0.2, widths
    assert widths[0, -0.8] < 0.2 and widths[0, 0.8] < 0.2, widths


@pytest.mark.parametrize("form", [1, 2])
def test_interval_forms_with_an_untilted_base(form):
    # a0x = 0 exactly: e2 = (0, 1, 0) and z1 is the definition's (finite, no 0 / 0)
    rng = np.random.default_rng(95 + form)
    R = matrix_from_quaternion(random_rotations(300, seed=96 + form))
    cs = default_constraints()
    for _ in range(3):
        d = random_design(rng).as_array()
        d[0] = 0.0
        for mode in (1, 2):
            g0 = exo_geometry(d, *cols(R), mode, 0.0, CollisionModel())
            g1 = exo_geometry(d, *cols(R), mode, 0.0, CollisionModel(), interval_form=form)
            ok = cs.margins(g0)["reach"] > 1e-4
            assert ok.sum() > 20
            for name in ("z1", "m01", "m12"):
                np.testing.assert_allclose(getattr(g1, name)[:, ok], getattr(g0, name)[:, ok], rtol=0, atol=1e-8)

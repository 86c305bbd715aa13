"""Cable interference margins: exact segment distance, numpy/CasADi/numba agreement, smooth form."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from exoopt.cable.configurations import configuration
from exoopt.cable.interference import (
    Interference,
    cable_margins,
    closest_parameters,
    disjoint_pairs,
    interference_constraints,
    margins_batch,
    pose_margins,
    segment_distance,
    separation_constraints,
    separation_start,
)
from exoopt.cable.layout import CableLayout
from exoopt.cable.pose import tilt_torsion_matrix
from exoopt.ops import CASADI
from exoopt.ops import NUMPY as NUMPY_OPS


def brute_distance(p0, p1, q0, q1, k=1501):
    """Smallest distance over k x k points on the two segments, and the grid's error bound."""
    s = np.linspace(0.0, 1.0, k)
    a = p0[None] + s[:, None] * (p1 - p0)[None]
    b = q0[None] + s[:, None] * (q1 - q0)[None]
    d = np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(-1)).min()
    h = (np.linalg.norm(p1 - p0) + np.linalg.norm(q1 - q0)) / (2 * (k - 1))
    return d, h


def dist(p0, p1, q0, q1):
    return float(segment_distance(*(np.asarray(v, float) for v in (p0, p1, q0, q1))))


def special_cases():
    rng = np.random.default_rng(3)
    x, y, z = np.eye(3)
    o = np.zeros(3)
    cases = {
        "crossing at height 2": (-x, x, -y + 2 * z, y + 2 * z),
        "crossing, touching": (-x, x, -y, y),
        "T touching at an end": (-x, x, o, y),
        "parallel overlapping": (o, 4 * x, x + 3 * y, 6 * x + 3 * y),
        "parallel disjoint": (o, x, 3 * x + 4 * y, 5 * x + 4 * y),
        "collinear disjoint": (o, x, 3 * x, 5 * x),
        "collinear overlapping": (o, 3 * x, x, 5 * x),
        "antiparallel": (o, 4 * x, 6 * x + y, 2 * x + y),
        "shared end point": (o, x, o, y),
        "both degenerate": (x, x, 2 * y, 2 * y),
        "first degenerate": (2 * z, 2 * z, -x, x),
        "second degenerate": (-x, x, 3 * y, 3 * y),
        "point beyond the end": (-x, x, 3 * x + y, 3 * x + y),
        "nearly parallel": (o, 10 * x, y, 10 * x + y + 1e-9 * z),
    }
    for k in range(12):
        cases[f"random {k}"] = tuple(rng.normal(size=(4, 3)) * rng.uniform(0.1, 300))
    return cases


@pytest.mark.parametrize("name", list(special_cases()))
def test_segment_distance_against_brute_force(name):
    p0, p1, q0, q1 = (np.asarray(v, float) for v in special_cases()[name])
    exact = dist(p0, p1, q0, q1)
    brute, h = brute_distance(p0, p1, q0, q1)
    assert exact <= brute + 1e-9 * (1 + brute)
    assert brute - exact <= h + 1e-9
    # the returned parameters are in [0, 1] and their points are at that distance
    s, t = (float(v) for v in closest_parameters(p0, p1, q0, q1))
    assert 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0
    assert np.linalg.norm(p0 + s * (p1 - p0) - q0 - t * (q1 - q0)) == pytest.approx(exact, abs=1e-12)


def test_segment_distance_hand_values():
    x, y, z = np.eye(3)
    assert dist(-x, x, -y + 2 * z, y + 2 * z) == pytest.approx(2.0, abs=1e-15)  # crossing, 2 apart
    assert dist(-x, x, -y, y) == 0.0
    assert dist(np.zeros(3), x, 3 * x + 4 * y, 5 * x + 4 * y) == pytest.approx(np.hypot(2, 4))
    assert dist(np.zeros(3), 4 * x, x + 3 * y, 6 * x + 3 * y) == pytest.approx(3.0)
    assert dist(x, x, 2 * y, 2 * y) == pytest.approx(np.sqrt(5))


def test_segment_distance_invariants():
    """Symmetry, reversal, rigid motions and the end-point bound on many random segments."""
    rng = np.random.default_rng(11)
    P = rng.normal(size=(4, 3, 2000)) * rng.uniform(0.01, 100, size=2000)
    d = segment_distance(*P)
    assert np.allclose(d, segment_distance(P[2], P[3], P[0], P[1]), rtol=1e-12, atol=1e-12)
    assert np.allclose(d, segment_distance(P[1], P[0], P[3], P[2]), rtol=1e-9, atol=1e-12)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    shift = rng.normal(size=(3, 1)) * 50
    moved = [Q @ v + shift for v in P]
    assert np.allclose(d, segment_distance(*moved), rtol=1e-9, atol=1e-9)
    ends = [np.linalg.norm(P[i] - P[j], axis=0) for i in (0, 1) for j in (2, 3)]
    assert np.all(d <= np.min(ends, axis=0) + 1e-12)
    assert np.all(d >= 0)


def test_casadi_distance_matches_numpy():
    rng = np.random.default_rng(5)
    sym = [ca.SX.sym(k, 3) for k in "abcd"]
    f = ca.Function("d", sym, [segment_distance(*sym, CASADI)])
    pts = rng.normal(size=(40, 4, 3)) * 100
    pts[::7, 1] = pts[::7, 0]  # degenerate first segment
    pts[3::7, 3] = pts[3::7, 2] + 2 * (pts[3::7, 1] - pts[3::7, 0])  # parallel
    for p in pts:
        assert float(f(*p)) == pytest.approx(dist(*p), rel=1e-12, abs=1e-12)


def hand_layout():
    """At R = I: cable 1 crosses the humerus axis at z = 150; cable 2 passes it 60 mm away;
    cables 3 and 4 touch (cable 4 ends on cable 3)."""
    base = [[-100, 0, 150], [-100, 60, 150], [50, -100, -50], [-50, 3, -50], [150, 150, 150]]
    plat = [[100, 0, 150], [100, 60, 150], [50, 100, -50], [50, 3, -50], [160, 150, 150]]
    return CableLayout(np.array(base, float), np.array(plat, float), ((0, 0), (1, 1), (2, 2), (3, 3)))


def test_hand_case_cable_through_the_arm_and_crossing_cables():
    lay = hand_layout()
    arm, cab = pose_margins(np.eye(3), lay, Interference(300, 40, 5))
    # cable 1 through the arm: distance 0; cable 2: 60 mm from the axis
    assert arm[0, 0] == pytest.approx(-40.0)
    assert arm[0, 1] == pytest.approx(20.0)
    pairs = disjoint_pairs(lay.cables)
    assert pairs == ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))
    # cables 3 (x = 50, along y at z = -50) and 4 (y = 3, along x at z = -50) meet: distance 0
    assert cab[0, pairs.index((2, 3))] == pytest.approx(-5.0)
    # cable 1 (z = 150) and cable 3 (z = -50): 200 mm apart
    assert cab[0, pairs.index((0, 2))] == pytest.approx(195.0)
    # the arm axis ends at humerus_length: a shorter arm no longer reaches cable 1 at z = 150
    arm2, _ = pose_margins(np.eye(3), lay, Interference(100, 40, 5))
    assert arm2[0, 0] == pytest.approx(50.0 - 40.0)


def test_disjoint_pairs_exclude_shared_points():
    assert disjoint_pairs(((0, 0), (0, 1), (1, 0), (1, 1))) == ((0, 3), (1, 2))
    # 3-3: cables (0,0) (0,2) (1,0) (1,1) (2,1) (2,2), listed by hand
    c33 = configuration("3-3").cables()
    assert c33 == ((0, 0), (0, 2), (1, 0), (1, 1), (2, 1), (2, 2))
    assert disjoint_pairs(c33) == ((0, 3), (0, 4), (0, 5), (1, 2), (1, 3), (1, 4), (2, 4), (2, 5), (3, 5))
    assert len(disjoint_pairs(configuration("6-6").cables())) == 15


@pytest.mark.parametrize("name", ["3-2", "3-3", "6-6", "2-2", "4-2"])
def test_numpy_casadi_and_kernel_agree_on_random_poses(name):
    rng = np.random.default_rng(7)
    lay = configuration(name).build(*rng.uniform([200, 100, 0, 50], [400, 150, 200, 300]))
    n = 300
    phi, theta, sigma = rng.uniform(-np.pi, np.pi, n), rng.uniform(0, 2.5, n), rng.uniform(-1.6, 1.6, n)
    R = tilt_torsion_matrix(phi, theta, sigma)
    geo = Interference(280.0, 35.0, 7.0)
    arm, cab = pose_margins(R, lay, geo)
    ka, kc = margins_batch(phi, theta, sigma, lay, geo)
    assert np.allclose(ka, arm.min(1), atol=1e-9)
    assert np.allclose(kc, cab.min(1) if cab.shape[1] else np.inf, atol=1e-9)
    Rs = ca.SX.sym("R", 3, 3)
    bs = [ca.SX.sym(f"b{i}", 3) for i in range(len(lay.base))]
    ps = [ca.SX.sym(f"p{i}", 3) for i in range(len(lay.platform))]
    sa, sc = cable_margins(Rs, bs, ps, lay.cables, geo, CASADI)
    f = ca.Function("m", [Rs, *bs, *ps], [ca.vertcat(*sa, *sc)])
    for k in range(0, n, 37):
        got = np.array(f(R[k], *lay.base, *lay.platform)).ravel()
        assert np.allclose(got, np.concatenate([arm[k], cab[k]]), atol=1e-9)
        na, nc = cable_margins(R[k], list(lay.base), list(lay.platform), lay.cables, geo, NUMPY_OPS)
        assert np.allclose(np.concatenate([na, nc]), got, atol=1e-9)


def test_kernel_without_disjoint_pairs_gives_infinite_cable_margin():
    base = np.array([[300.0, 0, -50], [-150, 260, -50], [-150, -260, -50]])
    plat = np.array([[100.0, 0, 200], [-50, 87, 200], [-50, -87, 200], [0, -100, 150]])
    lay = CableLayout(base, plat, ((0, 0), (0, 1), (0, 2), (0, 3)))
    assert disjoint_pairs(lay.cables) == ()
    a, c = margins_batch(np.zeros(3), np.array([0.1, 0.5, 1.0]), np.zeros(3), lay)
    assert np.all(np.isinf(c)) and np.all(np.isfinite(a))


def test_separation_form_recovers_the_exact_distance():
    """max gap s.t. separation_constraints(n, c, gap) >= 0 equals the exact segment distance."""
    rng = np.random.default_rng(2)
    x = ca.MX.sym("x", 5)  # n, c, gap
    pts = [ca.MX.sym(k, 3) for k in "abcd"]
    g = ca.vertcat(*separation_constraints(*pts, x[0:3], x[3], x[4]))
    solver = ca.nlpsol(
        "s",
        "ipopt",
        {"x": x, "p": ca.vertcat(*pts), "f": -x[4], "g": g},
        {"ipopt.print_level": 0, "print_time": False, "ipopt.tol": 1e-10},
    )
    cases = [rng.normal(size=(4, 3)) * 100 for _ in range(8)]
    x_, y_, z_ = np.eye(3)
    cases.append(np.array([-x_, x_, -y_ + 2 * z_, y_ + 2 * z_]) * 50)  # crossing, 100 apart
    cases.append(np.array([0 * x_, 4 * x_, x_ + 3 * y_, 6 * x_ + 3 * y_]) * 10)  # parallel, 30 apart
    for p in cases:
        exact = dist(*p)
        n0, c0 = separation_start(*p)
        # the start from the closest points is feasible for gap = exact distance
        assert np.min(separation_constraints(*p, n0, c0, exact)) >= -1e-9 * (1 + exact)
        r = solver(
            x0=[*n0, c0, 0.0], p=p.ravel(), lbx=[-1, -1, -1, -1e4, 0], ubx=[1, 1, 1, 1e4, 1e4], lbg=0, ubg=np.inf
        )
        assert float(r["x"][4]) == pytest.approx(exact, rel=1e-6, abs=1e-6)
        # and no plane separates them by more
        assert np.min(separation_constraints(*p, n0, c0, 1.01 * exact + 1e-3)) < 0


@pytest.mark.parametrize("design", [(400, 100, 0.3, 93.3), (398, 103, 148, 96)])
def test_interference_constraints_feasible_exactly_when_margins_are(design):
    """At the closest-point start values, g >= 0 holds for the margins that are >= 0 and fails
    (for every (n, c), since the start is then the best plane) for those that are not."""
    name = "3-2" if design[2] < 1 else "3-3"
    lay = configuration(name).build(*design)
    geo = Interference()
    Rs = ca.MX.sym("R", 3, 3)
    con = interference_constraints(Rs, list(lay.base), list(lay.platform), lay.cables, geo)
    assert con.n_margins == lay.m + len(disjoint_pairs(lay.cables))
    assert con.g.shape[0] == 5 * con.n_margins and con.x.shape[0] == 4 * con.n_margins
    f = ca.Function("g", [Rs, con.x], [con.g])
    rng = np.random.default_rng(1)
    for _ in range(20):
        R = tilt_torsion_matrix(rng.uniform(-np.pi, np.pi), rng.uniform(0, 2.4), rng.uniform(-1.5, 1.5))
        arm, cab = pose_margins(R, lay, geo)
        margins = np.concatenate([arm[0], cab[0]])
        g = np.array(f(R, con.start(R, lay, geo))).reshape(-1, 5)
        worst = g.min(axis=1)
        for mg, w in zip(margins, worst, strict=True):
            if mg > 1e-6:
                assert w >= -1e-9
            elif mg < -1e-6:
                assert w < 0


def test_interference_geometry_is_checked():
    with pytest.raises(ValueError, match="humerus_length"):
        Interference(humerus_length=0)
    with pytest.raises(ValueError, match="cable_clearance"):
        Interference(cable_clearance=-1)
    with pytest.raises(ValueError, match="not finite"):
        Interference(humerus_radius=float("nan"))


@pytest.mark.parametrize(
    ("name", "design", "wmi", "wmi_free"),
    [
        # the study's best 3-2 design; the interference-free share and WMI 0.253 of an independent
        # computation (same capsule, 5 mm clearance); without interference every pose is force-closed
        ("3-2", (400.0, 100.0, 0.3, 93.3), 1.0, 0.253),
        # the published 3-3 design (Mustafa et al.): 0.516 independently
        ("3-3", (398.0, 103.0, 148.0, 96.0), 0.8132, 0.516),
        # the WMI-optimised 3-3 design of docs/optimisation-results.json: 0.550 independently
        ("3-3", (381.40330990016804, 139.82875863386977, 59.66263556508059, 236.39983310887618), 0.8300, 0.550),
    ],
)
def test_published_designs_with_and_without_interference(name, design, wmi, wmi_free):
    from exoopt.cable.design_eval import evaluate_designs
    from exoopt.cable.workspace import evaluate_workspace

    lay = configuration(name).build(*design)
    plain = evaluate_workspace(lay, 25)
    res = evaluate_workspace(lay, 25, interference=Interference())
    assert plain.wmi == pytest.approx(wmi, abs=1e-4)
    assert plain.interference_free_share is None
    assert res.wmi == pytest.approx(wmi_free, abs=1.5e-3)
    assert res.wmi <= res.interference_free_share + 1e-12
    if name == "3-2":
        assert res.interference_free_share == pytest.approx(0.253, abs=1.5e-3)  # "25 %"
    # the force-closed, interference-free poses are exactly what is counted
    ach = res.force_closure & res.in_workspace & res.interference_free
    w = res.partition.weight
    assert res.wmi == pytest.approx(w[ach].sum() / w[res.in_workspace].sum(), rel=1e-12)
    # the design evaluator (only the workspace's poses) gives the same numbers
    s = evaluate_designs(name, [design], 25, interference=Interference())
    assert s.wmi[0] == pytest.approx(res.wmi, rel=1e-12) and s.gsci[0] == pytest.approx(res.gsci, rel=1e-12)
    assert s.interference_free[0] == pytest.approx(res.interference_free_share, rel=1e-12)


def test_wrench_feasible_share_counts_only_interference_free_poses():
    from exoopt.cable.workspace import arm_load, evaluate_workspace

    lay = configuration("3-3").build(398, 103, 148, 96)
    kw = dict(load=arm_load(2.0, 150.0), t_min=1.0, t_max=300.0)
    plain = evaluate_workspace(lay, 8, **kw)
    res = evaluate_workspace(lay, 8, interference=Interference(), **kw)
    assert np.array_equal(res.wrench_feasible, plain.wrench_feasible & res.interference_free)
    assert res.wfi < plain.wfi


# ---------------------------------------------------------------- property-based (Hypothesis)

_coords = arrays(np.float64, (4, 3), elements=st.floats(-500.0, 500.0, allow_nan=False, width=64))


@settings(max_examples=150, deadline=None)
@given(_coords, st.floats(0.0, 1.0), st.floats(0.0, 1.0))
# nearly parallel segments that touch at an end point (distance 0, not their 1e-7 offset)
@example(np.array([[1e-7, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), 1.0, 0.0)
def test_distance_is_a_lower_bound_attained_by_its_closest_points(pts, u, v):
    """No pair of points on the two segments is closer than the distance, and the closest
    parameters attain it; the distance is symmetric."""
    p0, p1, q0, q1 = pts
    d = dist(p0, p1, q0, q1)
    other = np.linalg.norm(p0 + u * (p1 - p0) - q0 - v * (q1 - q0))
    assert d <= other + 1e-9 * (1.0 + other)
    s, t = (float(x) for x in closest_parameters(p0, p1, q0, q1))
    assert np.linalg.norm(p0 + s * (p1 - p0) - q0 - t * (q1 - q0)) == pytest.approx(d, abs=1e-9)
    assert dist(q0, q1, p0, p1) == pytest.approx(d, abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from(["2-2", "3-2", "2-3", "3-3", "6-6", "4-2"]),
    arrays(np.float64, (4,), elements=st.floats(0.0, 1.0, allow_nan=False)),
    arrays(np.float64, (5, 3), elements=st.floats(-3.2, 3.2, allow_nan=False)),
)
def test_kernel_equals_the_numpy_definition(name, u, angles):
    lo, hi = np.array([200.0, 100.0, 0.0, 50.0]), np.array([400.0, 150.0, 200.0, 300.0])
    lay = configuration(name).build(*(lo + u * (hi - lo)))
    phi, theta, sigma = angles[:, 0], np.abs(angles[:, 1]), angles[:, 2] / 2
    arm, cab = pose_margins(tilt_torsion_matrix(phi, theta, sigma), lay)
    ka, kc = margins_batch(phi, theta, sigma, lay)
    np.testing.assert_allclose(ka, arm.min(1), atol=1e-8)
    np.testing.assert_allclose(kc, cab.min(1), atol=1e-8)


def test_geometry_to_json_names_each_length_in_mm():
    from exoopt.cable.interference import Interference

    g = Interference(humerus_length=300.0, humerus_radius=45.0, cable_clearance=2.5)
    assert g.to_json() == {"humerus_length_mm": 300.0, "humerus_radius_mm": 45.0, "cable_clearance_mm": 2.5}


# ---------------------------------------------------------------- edges of the geometry and the forms


def test_geometry_accepts_zero_and_small_radius_and_clearance_and_names_the_rule():
    # a radius or clearance of 0 (a line arm, touching cables allowed) and below 1 mm are valid
    for v in (0.0, 0.5):
        g = Interference(humerus_length=300.0, humerus_radius=v, cable_clearance=v)
        assert (g.humerus_radius, g.cable_clearance) == (v, v)
    assert Interference(humerus_length=0.5).humerus_length == 0.5
    with pytest.raises(ValueError, match=r"humerus_length = 0 mm must be positive$"):
        Interference(humerus_length=0)
    with pytest.raises(ValueError, match=r"humerus_radius = -1 mm must be >= 0$"):
        Interference(humerus_radius=-1)
    with pytest.raises(ValueError, match=r"cable_clearance = -0.5 mm must be >= 0$"):
        Interference(cable_clearance=-0.5)
    # at most 10,000 mm, that included
    assert Interference(humerus_length=1e4).humerus_length == 1e4
    with pytest.raises(ValueError, match=r"^humerus_length = 10000.5 mm is above 10,000 mm"):
        Interference(humerus_length=10000.5)


def test_numpy_margins_of_one_cable_from_lists_and_columns():
    # one cable from (-100, 60, 150) to (100, 60, 150) at R = I: 60 mm from the humerus axis
    # (the z axis up to 300 mm); the points given as plain lists or as (3, 1) columns
    geo = Interference(300.0, 40.0, 5.0)
    for b, p in (
        ([-100, 60, 150], [100, 60, 150]),
        (np.array([[-100.0], [60], [150]]), np.array([[100.0], [60], [150]])),
    ):
        arm, cab = cable_margins(np.eye(3).tolist(), [b], [p], [(0, 0)], geo, NUMPY_OPS)
        assert cab == [] and len(arm) == 1
        assert np.ndim(arm[0]) == 0 and float(arm[0]) == pytest.approx(20.0, abs=1e-12)


def test_pose_margins_of_a_layout_without_disjoint_pairs():
    # every cable shares the base point: no cable-cable margin, an (n, 0) array
    base = np.array([[300.0, 0, -50]])
    plat = np.array([[100.0, 0, 200], [-50, 87, 200], [-50, -87, 200], [0, -100, 150]])
    lay = CableLayout(base, plat, ((0, 0), (0, 1), (0, 2), (0, 3)))
    arm, cab = pose_margins(np.stack([np.eye(3)] * 2), lay)
    assert arm.shape == (2, 4) and cab.shape == (2, 0)


def test_separation_constraints_on_numpy_points_by_hand():
    # the plane x = 1 between [(2, 0, 0), (2, 1, 0)] and [(0, 0, 0), (0, 0, 1)], gap 0.5
    x, y, z = np.eye(3)
    g = separation_constraints(2 * x, 2 * x + y, 0 * x, z, x, 1.0, 0.5)
    assert all(isinstance(v, float | np.floating) for v in g)
    np.testing.assert_allclose(g, [0.5, 0.5, 1.0, 1.0, 0.0], atol=1e-15)


def test_separation_start_by_hand():
    x, y, z = np.eye(3)
    # half a millimetre apart along x: the unit normal from the second segment to the first
    n, c = separation_start(0.5 * x - y, 0.5 * x + y, -z, z)
    np.testing.assert_allclose(n, x, atol=1e-15)
    assert c == pytest.approx(0.0, abs=1e-15)
    # the points as rows (1, 3) are read as the same points
    n2, c2 = separation_start(*(v.reshape(1, 3) for v in (0.5 * x - y, 0.5 * x + y, -z, z)))
    np.testing.assert_allclose(n2, n) and c2 == c
    # touching segments (crossing at (0, 0, 2)): a unit normal, no NaN, and c = n . b*
    n, c = separation_start(-x + 2 * z, x + 2 * z, -y + 2 * z, y + 2 * z)
    assert np.all(np.isfinite(n)) and np.linalg.norm(n) == pytest.approx(1.0, abs=1e-15)
    assert c == pytest.approx(float(n @ (2 * z)), abs=1e-15)


def _numeric_margin_values(con, R, lay, geo):
    """g at the start values, through a CasADi function of the constraint variables only."""
    f = ca.Function("g", [con.x], [con.g])
    return np.array(f(con.start(R, lay, geo))).ravel()


def test_interference_constraints_bounds_names_and_numeric_pose():
    lay = configuration("3-3").build(398, 103, 148, 96)
    geo = Interference()
    R = tilt_torsion_matrix(0.4, 1.1, -0.3)
    con = interference_constraints(R, list(lay.base), list(lay.platform), lay.cables, geo)
    k = con.n_margins
    # n in [-1, 1]^3 and c in [-c_bound, c_bound], the default bound 10,000 mm
    np.testing.assert_array_equal(con.lbx, np.tile([-1.0, -1.0, -1.0, -1e4], k))
    np.testing.assert_array_equal(con.ubx, np.tile([1.0, 1.0, 1.0, 1e4], k))
    assert [v.name() for v in ca.symvar(con.x)] == [f"sep_{i}" for i in range(k)]
    # a numeric pose (numpy R) gives the same constraints as the symbolic one evaluated there
    Rs = ca.MX.sym("R", 3, 3)
    sym = interference_constraints(Rs, list(lay.base), list(lay.platform), lay.cables, geo, prefix="q")
    x0 = con.start(R, lay, geo)
    expect = np.array(ca.Function("g", [Rs, sym.x], [sym.g])(R, x0)).ravel()
    np.testing.assert_allclose(_numeric_margin_values(con, R, lay, geo), expect, atol=1e-9)


def test_interference_constraints_on_symbolic_points():
    # base and platform points as expressions of design variables (here one scale factor)
    lay = configuration("3-2").build(400, 100, 0.3, 93.3)
    s = ca.MX.sym("s")
    R = tilt_torsion_matrix(-0.7, 0.9, 0.2)
    con = interference_constraints(
        R, [s * ca.DM(b) for b in lay.base], [s * ca.DM(p) for p in lay.platform], lay.cables
    )
    num = interference_constraints(R, list(lay.base), list(lay.platform), lay.cables)
    x0 = num.start(R, lay)
    got = np.array(ca.Function("g", [s, con.x], [con.g])(1.0, x0)).ravel()
    np.testing.assert_allclose(got, _numeric_margin_values(num, R, lay, Interference()), atol=1e-9)


def test_start_values_are_clipped_to_the_plane_offset_bound():
    lay = configuration("3-3").build(398, 103, 148, 96)
    geo = Interference()
    R = tilt_torsion_matrix(1.0, 2.0, -1.0)  # plane offsets from -89 to 75 mm
    bound = 50.0
    con = interference_constraints(R, list(lay.base), list(lay.platform), lay.cables, geo, c_bound=bound)
    got = con.start(R, lay, geo).reshape(-1, 4)
    # the offsets from the exact closest points, margin by margin, then clipped by hand
    B, P = lay.cable_base_points(), lay.cable_platform_points() @ R.T
    tip = geo.humerus_length * R[:, 2]
    raw = [separation_start(B[i], P[i], np.zeros(3), tip) for i in range(lay.m)]
    raw += [separation_start(B[i], P[i], B[j], P[j]) for i, j in disjoint_pairs(lay.cables)]
    c = np.array([ci for _, ci in raw])
    assert (c > bound).any() and (c < -bound).any()
    np.testing.assert_allclose(got[:, 3], np.minimum(np.maximum(c, -bound), bound), atol=1e-12)
    np.testing.assert_allclose(got[:, :3], np.array([n for n, _ in raw]), atol=1e-12)


def test_kernel_margins_of_single_precision_angles_are_computed_in_double():
    # float32 angles are read as the doubles they round to: the numpy definition at those doubles
    lay = configuration("3-3").build(398, 103, 148, 96)
    rng = np.random.default_rng(8)
    ang = [rng.uniform(-3, 3, 20).astype(np.float32), rng.uniform(0, 2.4, 20).astype(np.float32)]
    ang.append(rng.uniform(-1.5, 1.5, 20).astype(np.float32))
    arm, cab = pose_margins(tilt_torsion_matrix(*(a.astype(float) for a in ang)), lay)
    ka, kc = margins_batch(*ang, lay)
    np.testing.assert_allclose(ka, arm.min(1), rtol=0, atol=1e-9)
    np.testing.assert_allclose(kc, cab.min(1), rtol=0, atol=1e-9)


def test_degenerate_segments_get_parameter_zero():
    # a segment of zero length gets parameter 0 (its only point), whichever segment it is
    x, y = np.eye(3)[:2]
    for p0, p1, q0, q1, expect in (
        (2 * y, 2 * y, -x, x, (0.0, 0.5)),  # the first a point above Q's middle
        (-x, x, 3 * y, 3 * y, (0.5, 0.0)),  # the second a point
        (x, x, 2 * y, 2 * y, (0.0, 0.0)),  # both points
    ):
        assert tuple(float(v) for v in closest_parameters(p0, p1, q0, q1)) == expect
    # a point half a unit from Q's start, nearer than Q is long: read as a point, not divided by 0
    s, t = closest_parameters(0.5 * y, 0.5 * y, 0 * x, 4 * x)
    assert (float(s), float(t)) == (0.0, 0.0)
    assert dist(0.5 * y, 0.5 * y, 0 * x, 4 * x) == 0.5
    # nearly zero length (1e-10 mm at 1,000 mm from the other segment) counts as a point: parameter 0,
    # though its end nearer to the other segment is p1
    p0 = np.array([1000.0, 0.0, 0.0])
    q0, q1 = np.array([4000.0, -1.0, 0.0]), np.array([4000.0, 1.0, 0.0])
    s, t = closest_parameters(p0, p0 + [1e-10, 0, 0], q0, q1)
    assert float(s) == 0.0 and float(t) == pytest.approx(0.5)
    s, t = closest_parameters(q0, q1, p0, p0 + [1e-10, 0, 0])
    assert float(t) == 0.0 and float(s) == pytest.approx(0.5)


def test_the_parallel_cut_is_relative_to_both_lengths():
    # a 10 mm segment crossing a 100 mm one at 2e-7 rad: sin^2 = 4e-14 is below the cut 1e-12
    # (relative to both squared lengths), so they count as parallel and the closest pair has an end
    # point (1e-6 mm apart, the angle times the 5 mm to the crossing)
    p0, p1 = np.array([45.0, 0, 0]), np.array([55.0, 0, 0])
    s, t = (float(v) for v in closest_parameters(p0, p1, np.array([0, -1e-5, 0.0]), np.array([100, 1e-5, 0.0])))
    assert s == 0.0 and t == pytest.approx(0.45, abs=1e-12)
    # at 2e-5 rad (sin^2 = 4e-10) they are not: the crossing in both interiors is found
    s, t = (float(v) for v in closest_parameters(p0, p1, np.array([0, -1e-3, 0.0]), np.array([100, 1e-3, 0.0])))
    assert s == pytest.approx(0.5, abs=1e-5) and t == pytest.approx(0.5, abs=1e-6)
    # a segment of 1e-13 mm ending on the other's start point is a point: parameter 0
    s, t = closest_parameters(np.array([0, -1e-13, 0.0]), np.zeros(3), np.zeros(3), np.array([1.0, 0, 0]))
    assert (float(s), float(t)) == (0.0, 0.0)

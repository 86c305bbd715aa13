import numpy as np
import pytest

from exoopt.cable.layout import layout_3_3
from exoopt.cable.workspace import (
    WorkspaceLimits,
    arm_load,
    evaluate_workspace,
    global_stiffness_conditioning_index,
    partition,
    workspace_matching_index,
)
from exoopt.published import published


def test_partition_by_hand():
    p = partition(1)
    assert p.phi.size == 4
    np.testing.assert_allclose(p.theta, np.pi / 2)
    np.testing.assert_allclose(p.sigma, 0.0)
    np.testing.assert_allclose(np.sort(p.phi), np.sort([np.pi / 4, 3 * np.pi / 4, -3 * np.pi / 4, -np.pi / 4]))
    for n in (2, 5, 25):
        assert partition(n).phi.size == 4 * n**3


def test_partition_volume_converges_to_so3_half():
    # sum of sin(theta)/theta * pi^4/4n^3 over theta in (0, pi), height pi: the Haar volume
    # of the rotations with torsion in [-pi/2, pi/2] is 2 * 2 pi * pi = 4 pi^2
    vols = [np.sum(partition(n).weight) * partition(n).element_volume for n in (10, 40)]
    assert abs(vols[1] - 4 * np.pi**2) < abs(vols[0] - 4 * np.pi**2)
    assert vols[1] == pytest.approx(4 * np.pi**2, rel=1e-3)


def test_indices_by_hand():
    w = np.array([1.0, 2.0, 3.0, 4.0])
    ach = np.array([True, False, True, True])
    ws = np.array([True, True, True, False])
    assert workspace_matching_index(ach, ws, w) == pytest.approx(4 / 6)
    assert global_stiffness_conditioning_index(np.array([0.5, 0.9, 0.1, 0.2]), ach, w) == pytest.approx(
        (0.5 + 0.3 + 0.8) / 8
    )


def test_profile_limits():
    lim = WorkspaceLimits(theta_max_profile=((-180, 0, 180), (100, 140, 100)))
    np.testing.assert_allclose(np.degrees(lim.theta_max(np.radians([0, 90, 180, -90]))), [140, 120, 100, 120])


@pytest.mark.parametrize("which", ["initial_3_3", "optimised_3_3"])
def test_box_workspace_regression(which):
    # an independent check of this geometry with the box workspace gives
    # WMI 0.50 -> 0.81 and GSCI 0.12 -> 0.28 (paper: 0.361 -> 0.707, 0.111 -> 0.294; see docs/reproduction.md)
    d = published()["seed001"][which]
    r = evaluate_workspace(layout_3_3(d["r1"], d["r2"], d["d1"], d["d2"]), 25)
    expect = {"initial_3_3": (0.50, 0.12), "optimised_3_3": (0.81, 0.28)}[which]
    assert r.wmi == pytest.approx(expect[0], abs=0.01)
    assert r.gsci == pytest.approx(expect[1], abs=0.01)
    # the optimised design beats the initial one on both indices, as in the paper
    if which == "optimised_3_3":
        d0 = published()["seed001"]["initial_3_3"]
        r0 = evaluate_workspace(layout_3_3(d0["r1"], d0["r2"], d0["d1"], d0["d2"]), 25)
        assert r.wmi > r0.wmi and r.gsci > r0.gsci


def test_wrench_feasible_within_force_closure_share():
    from scipy.optimize import linprog

    from exoopt.cable.pose import tilt_torsion_matrix
    from exoopt.cable.statics import arm_moment, structure_matrix

    lay = layout_3_3(398, 103, 148, 96)
    r = evaluate_workspace(lay, 10, load=arm_load(2.0, 150.0), t_min=1.0, t_max=200.0)
    # each pose inside the workspace against scipy's LP: tensions of 1-200 N holding the 2 kg arm
    part, inside = r.partition, r.in_workspace
    R = tilt_torsion_matrix(part.phi[inside], part.theta[inside], part.sigma[inside])
    A, _ = structure_matrix(R, lay)
    load = arm_moment(R, 2.0, 150.0)
    held = np.array(
        [linprog(np.zeros(6), A_eq=A[i], b_eq=-load[i], bounds=[(1.0, 200.0)] * 6).status == 0 for i in range(len(R))]
    )
    assert r.wrench_feasible is not None and np.array_equal(r.wrench_feasible[inside], held)
    assert not r.wrench_feasible[~inside].any()
    w = part.weight[inside]
    assert r.wfi == pytest.approx(np.sum(w[held]) / np.sum(w), rel=1e-12) and 0.05 < r.wfi < 0.95
    # a zero load with t_min > 0 needs a strictly positive null vector: force closure
    r0 = evaluate_workspace(layout_3_3(398, 103, 148, 96), 10, load=arm_load(0.0, 150.0), t_min=1.0, t_max=1e6)
    assert r0.wfi == pytest.approx(r0.wmi, abs=1e-9)


def test_tension_stiffness_option():
    lay = layout_3_3(398, 103, 148, 96)
    base = evaluate_workspace(lay, 8)
    # with very stiff cables the tension-induced term is negligible: eq. (3)'s GSCI
    stiff = evaluate_workspace(lay, 8, t_min=5.0, t_max=300.0, tension_stiffness=True, k_prime=1e12)
    assert stiff.gsci == pytest.approx(base.gsci, rel=1e-6)
    soft = evaluate_workspace(
        lay, 8, load=arm_load(2.0, 150.0), t_min=5.0, t_max=300.0, tension_stiffness=True, k_prime=1e3
    )
    assert soft.gsci != pytest.approx(base.gsci, rel=1e-3)
    assert 0.0 <= soft.gsci <= 1.0
    # the poses keeping eq. (3)'s SCI are the force-closed workspace poses where no tensions in
    # [5, 300] N hold the arm: those the wrench-feasibility test of the same run rejects
    no_tensions = soft.force_closure & soft.in_workspace & ~soft.wrench_feasible
    assert soft.n_sci_eq3_fallback == int(np.count_nonzero(no_tensions)) > 0
    with pytest.raises(ValueError, match="k_prime > 0"):
        evaluate_workspace(lay, 4, tension_stiffness=True, k_prime=-1.0, t_max=10.0)


def test_human_profile_by_hand():
    # Carmichael & Liu's healthy limits seen in Mustafa et al.'s base frame (x anterior, y superior, z lateral):
    # the hanging arm (elbow along -y: phi = -90, theta = 90 deg) is inside; overhead, abduction
    # stops at 170 deg, i.e. 10 deg short of vertical: theta_max(phi = 90 deg) is about 80 deg
    from exoopt.cable.workspace import human_theta_max_profile

    phi, tmax = (np.array(v) for v in human_theta_max_profile(n=100_000))
    assert np.all((tmax > 0) & (tmax <= 180))
    assert np.interp(-90, phi, tmax) >= 90
    assert 75 <= np.interp(90, phi, tmax) < 90


def test_stiffness_feasible_share():
    from exoopt.cable.pose import tilt_torsion_matrix
    from exoopt.cable.statics import structure_matrix
    from exoopt.cable.stiffness import max_stiffness_tensions, stiffness_terms

    lay = layout_3_3(398, 103, 148, 96)
    kw = {"load": arm_load(2.0, 150.0), "t_min": 5.0, "t_max": 300.0, "k_prime": 1e4}
    r = evaluate_workspace(lay, 8, min_stiffness=150.0, **kw)
    assert r.sfi is not None and r.wfi is not None and 0 < r.sfi < r.wfi
    # by definition: the optimal lambda_min per pose (solved to the optimum) against the minimum
    part = r.partition
    idx = np.flatnonzero(r.in_workspace)
    R = tilt_torsion_matrix(part.phi[idx], part.theta[idx], part.sigma[idx])
    A, _ = structure_matrix(R, lay)
    K0, G = stiffness_terms(R, lay, 1e4)
    opt = max_stiffness_tensions(A, kw["load"](R), K0, G, 5.0, 300.0)
    expect = np.zeros(part.phi.size, bool)
    expect[idx] = opt.feasible & (opt.lambda_min >= 150.0)
    np.testing.assert_array_equal(r.stiffness_feasible, expect)
    assert r.sfi == pytest.approx(workspace_matching_index(expect, r.in_workspace, part.weight), abs=1e-12)
    # no stiffness asked for: every wrench-feasible pose counts
    low = evaluate_workspace(lay, 8, min_stiffness=-1e12, **kw)
    assert low.sfi == pytest.approx(low.wfi, abs=1e-12)
    with pytest.raises(ValueError, match="needs a load"):
        evaluate_workspace(lay, 4, min_stiffness=1.0, t_max=10.0)


def _stuck_clarabel(monkeypatch, stuck_every: int = 1):
    """Make every ``stuck_every``-th clarabel pose unresolved (a solver that stops on ``user_limit``)."""
    from exoopt.cable import tensions as mod

    real = mod.MinimalTensions.__call__
    calls = [0]

    def call(self, A, w, t_min, t_max):
        calls[0] += 1
        if calls[0] % stuck_every == 0:
            return mod.TensionResult(False, np.full(self.m, np.nan), "unresolved: user_limit", resolved=False)
        return real(self, A, w, t_min, t_max)

    monkeypatch.setattr(mod.MinimalTensions, "__call__", call)
    return calls


def test_unresolved_poses_are_counted_not_silently_infeasible(monkeypatch):
    from exoopt.cable.layout import layout_n_n

    lay = layout_n_n(12, 300.0, 120.0, 100.0, 200.0)  # 12 cables: the auto method is clarabel
    load = arm_load(2.0, 300.0)
    clean = evaluate_workspace(lay, 4, load=load, t_max=200.0, tension_stiffness=True)
    assert clean.n_unresolved == 0
    calls = _stuck_clarabel(monkeypatch, stuck_every=3)
    res = evaluate_workspace(lay, 4, load=load, t_max=200.0, tension_stiffness=True)
    assert calls[0] > 0
    # every third clarabel solve is stuck: over the WFI and the tension-SCI passes
    assert res.n_unresolved == calls[0] // 3 > 0


def _expm_skew(w):
    th = np.linalg.norm(w)
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]) / th
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def _tension_sci_by_definition(lay, R, load, t_min, t_max, kp):
    """Per pose: the least-sum tensions by scipy's LP, the stiffness of spring cables holding
    them by central differences of the moment, and the SCI of its symmetric part (NaN without
    tensions)."""
    from scipy.optimize import linprog

    from exoopt.cable.statics import structure_matrix

    out = []
    for Ri in R:
        A, L0 = structure_matrix(Ri, lay)
        w = np.zeros(3) if load is None else load(Ri[None])[0]
        lp = linprog(np.ones(lay.m), A_eq=A, b_eq=-w, bounds=[(t_min, t_max)] * lay.m, method="highs")
        if lp.status != 0:
            out.append(np.nan)
            continue

        def moment(v, Ri=Ri, L0=L0, T0=lp.x):
            A, L = structure_matrix(_expm_skew(v) @ Ri, lay)
            return A @ (T0 + kp / (L0 * 1e-3) * (L - L0) * 1e-3)

        h = 1e-6
        K = -np.stack([(moment(h * e) - moment(-h * e)) / (2 * h) for e in np.eye(3)], 1)
        ev = np.linalg.eigvalsh(0.5 * (K + K.T))
        out.append(max(ev[0], 0.0) / ev[-1])
    return np.array(out)


def test_tension_sci_against_the_lp_and_finite_differences():
    from exoopt.cable.pose import tilt_torsion_matrix
    from exoopt.cable.workspace import tension_sci

    lay = layout_3_3(398, 103, 148, 96)
    rng = np.random.default_rng(4)
    R = tilt_torsion_matrix(rng.uniform(-np.pi, np.pi, 24), rng.uniform(0.2, 1.8, 24), rng.uniform(-1.2, 1.2, 24))
    load = arm_load(2.0, 150.0)
    # soft cables (k' = 500 N): the tension term moves the SCI; t_max = 40 N leaves some poses without tensions
    expect = _tension_sci_by_definition(lay, R, load, 5.0, 40.0, 500.0)
    sci, ok = tension_sci(R, lay, load, 5.0, 40.0, 500.0)
    assert sci.dtype == float and 0 < ok.sum() < len(R)
    np.testing.assert_array_equal(ok, np.isfinite(expect))
    np.testing.assert_allclose(sci, expect, rtol=1e-5, atol=1e-7)
    sci3, ok3, n_unres = tension_sci(R, lay, load, 5.0, 40.0, 500.0, with_unresolved=True)
    np.testing.assert_array_equal(sci3, sci)
    assert sci3.dtype == float and np.array_equal(ok3, ok) and n_unres == 0
    # no load: the least tensions of at least 5 N that balance each other (force-closed poses only)
    expect0 = _tension_sci_by_definition(lay, R, None, 5.0, 1e3, 500.0)
    sci0, ok0 = tension_sci(R, lay, None, 5.0, 1e3, 500.0)
    np.testing.assert_array_equal(ok0, np.isfinite(expect0))
    np.testing.assert_allclose(sci0, expect0, rtol=1e-5, atol=1e-7)
    # twelve cables (solved by clarabel, one pose at a time), no load
    from exoopt.cable.layout import layout_n_n

    lay12 = layout_n_n(12, 300.0, 120.0, 100.0, 200.0)
    expect12 = _tension_sci_by_definition(lay12, R[:4], None, 5.0, 1e3, 500.0)
    sci12, ok12 = tension_sci(R[:4], lay12, None, 5.0, 1e3, 500.0)
    assert ok12.any()
    np.testing.assert_array_equal(ok12, np.isfinite(expect12))
    np.testing.assert_allclose(sci12, expect12, rtol=1e-5, atol=1e-7)


def test_tension_sci_bounds_on_k_prime_and_t_max():
    from exoopt.cable.pose import tilt_torsion_matrix
    from exoopt.cable.workspace import tension_sci

    lay = layout_3_3(398, 103, 148, 96)
    R = tilt_torsion_matrix(np.array([0.3]), np.array([0.8]), np.array([0.1]))
    for kp, t_max in ((0.0, 10.0), (-1.0, 10.0), (np.inf, 10.0), (1.0, 0.0), (1.0, -2.0)):
        with pytest.raises(ValueError, match="k_prime > 0"):
            tension_sci(R, lay, None, 0.0, t_max, kp)
    # any positive k' and t_max, however small: zero tensions hold no load, eq. (3)'s SCI
    sci, ok = tension_sci(R, lay, None, 0.0, 0.5, 0.5)
    assert ok[0] and sci[0] == pytest.approx(_tension_sci_by_definition(lay, R, None, 0.0, 0.5, 0.5)[0], rel=1e-6)


def test_human_profile_bins_by_hand(monkeypatch):
    # the elbow directions replaced by hand-placed ones (base frame): per 10 deg bin of phi, the
    # largest theta; the bins are [lo, hi), a direction on an edge counts in the bin above it
    import exoopt.frames
    from exoopt.cable.workspace import human_theta_max_profile

    c, s = np.cos(np.radians(175.0)), np.sin(np.radians(175.0))
    h = np.sqrt(0.5)
    e = np.array(
        [
            [0.0, 1.0, 0.0],  # phi 90 exactly, theta 90: bin [90, 100)
            [0.0, -1.0, 0.0],  # phi -90 exactly, theta 90: bin [-90, -80)
            [-h, -h, 0.0],  # phi -135, theta 90: bin [-140, -130)
            [c, s, 0.0],  # phi 175, theta 90: the last bin [170, 180)
            [0.5, 0.0, np.sqrt(0.75)],  # phi 0, theta 30: bin [0, 10)
            [0.0, 0.0, 1.0 + 4e-16],  # rounding just beyond the poles: theta 0 and 180, not NaN
            [0.0, 0.0, -1.0 - 4e-16],
        ]
    )
    monkeypatch.setattr(exoopt.frames, "seed000_to_seed001", lambda v: e)
    phi, tmax = human_theta_max_profile(n=2_000)
    assert phi == (-135.0, -85.0, 5.0, 95.0, 175.0)
    np.testing.assert_allclose(tmax, [90.0, 90.0, 180.0, 90.0, 90.0], atol=1e-12)
    # 20 deg bins
    phi, tmax = human_theta_max_profile(bin_deg=20.0, n=2_000)
    assert phi == (-130.0, -90.0, 10.0, 90.0, 170.0)


def test_human_profile_defaults_and_seeds():
    from exoopt.cable.workspace import human_theta_max_profile

    # 10 deg bins over 200,000 rotations of seed 0, reproducibly; another seed, another sample
    base = human_theta_max_profile()
    assert base == human_theta_max_profile(10.0, 200_000, 0)
    assert np.allclose(np.diff(base[0]), 10.0)
    one, two = human_theta_max_profile(n=20_000, seed=1), human_theta_max_profile(n=20_000, seed=2)
    assert one == human_theta_max_profile(n=20_000, seed=1) and one != two


def test_workspace_limits_contain_their_edges():
    from exoopt.cable.workspace import Partition

    # poses exactly on the edges of the box (theta = theta_max, sigma = either torsion limit) are inside
    lim = WorkspaceLimits(theta_max_deg=90.0, sigma_deg=(-45.0, 45.0))
    t, s = np.radians(90.0), np.radians(45.0)
    part = Partition(1, np.zeros(5), np.array([t, t, t, np.nextafter(t, 4.0), t]), np.array([0.0, -s, s, 0.0, -0.8]))
    np.testing.assert_array_equal(lim.contains(part), [True, True, True, False, False])
    # and on the edge of an irregular boundary (100 deg at phi = 90 deg, between the knots 140 and 60)
    prof = WorkspaceLimits(theta_max_profile=((0.0, 180.0), (140.0, 60.0)))
    part = Partition(1, np.radians([90.0, 90.0, 0.0]), np.radians([100.0, 100.5, 139.0]), np.zeros(3))
    np.testing.assert_array_equal(prof.contains(part), [True, False, True])


def _eq3_sci(lay, part, idx):
    from exoopt.cable.pose import tilt_torsion_matrix
    from exoopt.cable.statics import structure_matrix

    A, L = structure_matrix(tilt_torsion_matrix(part.phi[idx], part.theta[idx], part.sigma[idx]), lay)
    s = np.linalg.svd(np.einsum("nim,nm,njm->nij", A, 1.0 / L, A), compute_uv=False)
    return s[:, -1] / s[:, 0]


def test_defaults_resolution_bounds_and_eq3_sci():
    from scipy.optimize import linprog

    from exoopt.cable.pose import tilt_torsion_matrix
    from exoopt.cable.statics import structure_matrix
    from exoopt.cable.workspace import tension_sci

    lay = layout_3_3(398, 103, 148, 96)
    # resolution 25 by default
    assert evaluate_workspace(lay).partition.n == 25
    # with a load and nothing else: tensions in [0, inf) (scipy's LP) and eq. (3)'s SCI
    load = arm_load(2.0, 150.0)
    r = evaluate_workspace(lay, 5, load=load)
    part, inside = r.partition, r.in_workspace
    R = tilt_torsion_matrix(part.phi[inside], part.theta[inside], part.sigma[inside])
    A, _ = structure_matrix(R, lay)
    w = load(R)
    held = np.array(
        [linprog(np.zeros(6), A_eq=A[i], b_eq=-w[i], bounds=[(0.0, None)] * 6).status == 0 for i in range(len(R))]
    )
    np.testing.assert_array_equal(r.wrench_feasible[inside], held)
    # tensions from 0 N by default: no load is held by slack cables at every pose of the workspace
    assert evaluate_workspace(lay, 5, load=arm_load(0.0, 150.0)).wfi == 1.0
    fc = np.flatnonzero(r.force_closure)
    np.testing.assert_allclose(r.sci[fc], _eq3_sci(lay, part, fc), rtol=1e-9, atol=1e-12)
    assert r.n_sci_eq3_fallback == 0
    # the tension term with the default cable stiffness k' = 1e4 N
    t = evaluate_workspace(lay, 5, load=load, t_min=5.0, t_max=300.0, tension_stiffness=True)
    idx = np.flatnonzero(t.force_closure & t.in_workspace)
    R = tilt_torsion_matrix(part.phi[idx], part.theta[idx], part.sigma[idx])
    sci, ok = tension_sci(R, lay, load, 5.0, 300.0, 1e4)
    assert ok.any()
    np.testing.assert_allclose(t.sci[idx[ok]], sci[ok], rtol=1e-12)


def test_interference_geometry_and_zero_margins():
    from exoopt.cable.interference import Interference, pose_margins
    from exoopt.cable.layout import CableLayout
    from exoopt.cable.pose import tilt_torsion_matrix

    # a geometry other than the default one is the one checked: margins as the numpy definition gives them
    lay = layout_3_3(398, 103, 148, 96)
    geo = Interference(250.0, 30.0, 2.0)
    r = evaluate_workspace(lay, 4, interference=geo)
    part = r.partition
    arm, cab = pose_margins(tilt_torsion_matrix(part.phi, part.theta, part.sigma), lay, geo)
    np.testing.assert_allclose(r.arm_margin, arm.min(1), atol=1e-9)
    np.testing.assert_allclose(r.cable_margin, cab.min(1), atol=1e-9)
    assert r.interference is geo
    # a margin of exactly 0 is interference-free (every margin >= 0): two cables leave the
    # shoulder centre (two base points there), so at every pose they touch each other and the
    # humerus axis; with a line arm and no clearance both smallest margins are 0
    base = np.array([[0.0, 0, 0], [0, 0, 0], [200, 0, -50], [-200, 0, -50]])
    plat = np.array([[100.0, 0, 150], [0, 100, 150], [-100, 0, 150], [0, -100, 150]])
    touch = CableLayout(base, plat, ((0, 0), (1, 1), (2, 2), (3, 3)))
    z = evaluate_workspace(touch, 4, interference=Interference(300.0, 0.0, 0.0))
    assert np.all(z.arm_margin == 0.0) and np.all(z.cable_margin == 0.0)
    assert z.interference_free.all() and z.interference_free_share == 1.0


def test_indices_of_an_empty_workspace_and_of_small_weights():
    import warnings

    w = np.array([0.1, 0.2, 0.3])
    none = np.zeros(3, bool)
    ach = np.array([True, False, True])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no 0/0 is computed
        # no pose in the workspace: WMI undefined; no pose achieved: GSCI 0
        assert np.isnan(workspace_matching_index(ach, none, w))
        assert global_stiffness_conditioning_index(np.array([0.5, 0.9, 0.1]), none, w) == 0.0
    # weights summing to less than 1 are a share like any others
    assert workspace_matching_index(ach, np.ones(3, bool), w) == pytest.approx(0.4 / 0.6)
    assert global_stiffness_conditioning_index(np.array([0.5, 0.9, 0.1]), ach, w) == pytest.approx(0.08 / 0.4)


def test_stiffness_options_are_reported_and_a_missing_load_named():
    lay = layout_3_3(398, 103, 148, 96)
    r = evaluate_workspace(lay, 3, load=arm_load(2.0, 150.0), t_min=5.0, t_max=300.0, min_stiffness=150.0)
    assert r.min_stiffness == 150.0 and r.sfi is not None
    with pytest.raises(ValueError, match=r"^the stiffness-feasible workspace \(min_stiffness\) needs a load$"):
        evaluate_workspace(lay, 3, min_stiffness=1.0)


def test_partition_order_default_and_refusal():
    # eq. (5)'s order: k = 1..4(2j-1) within each ring j, the rings inside out, then the heights
    p = partition(1)
    np.testing.assert_allclose(p.phi, [np.pi / 4, 3 * np.pi / 4, -3 * np.pi / 4, -np.pi / 4])
    p2 = partition(2)
    np.testing.assert_allclose(p2.phi[4:8], np.array([1, 3, 5, 7]) * np.pi / 12)
    np.testing.assert_allclose(p2.theta[:5], [np.pi / 4] * 4 + [3 * np.pi / 4])
    np.testing.assert_allclose(p2.sigma[[0, 15, 16]], [-np.pi / 4, -np.pi / 4, np.pi / 4])
    assert partition().n == 25 and partition().phi.size == 4 * 25**3
    with pytest.raises(ValueError, match=r"^partition resolution n=0 must be at least 1$"):
        partition(0)


def test_box_and_periodic_profile_limits():
    # the box gives one theta_max per phi
    box = WorkspaceLimits(theta_max_deg=120.0)
    tm = box.theta_max(np.zeros(3))
    assert tm.shape == (3,) and np.all(tm == np.radians(120.0))
    # knots at -90, 0 and 90 deg only: phi = 180 deg lies between 90 deg and 270 = -90 deg (periodic)
    lim = WorkspaceLimits(theta_max_profile=((-90, 0, 90), (100, 140, 120)))
    np.testing.assert_allclose(np.degrees(lim.theta_max(np.radians([180.0, -135.0, 135.0]))), [110, 105, 115])

"""Certified force closure of cells of poses: every class holds at dense poses, by the batch kernel."""

from __future__ import annotations

import numpy as np
import pytest

from exoopt.cable.certify import ClosureCertifier, certify_workspace, closure_at, eq6_volume
from exoopt.cable.layout import layout_3_3, layout_n_n
from exoopt.cable.workspace import evaluate_workspace
from exoopt.intervals.paving import BAD, GOOD
from exoopt.published import seed001_design


def test_inside_and_outside_cells_hold_at_dense_poses():
    rng = np.random.default_rng(0)
    lay = layout_3_3(*seed001_design("initial_3_3"))
    res = certify_workspace(lay, width=0.0, time_limit=1e9, max_cells=40_000, form="natural")
    pv = res.paving
    for k, want in ((GOOD, True), (BAD, False)):
        idx = np.flatnonzero(pv.status == k)
        assert len(idx) > 5
        pick = rng.choice(idx, min(60, len(idx)), replace=False)
        q = rng.uniform(pv.lo[pick, None, :], pv.hi[pick, None, :], (len(pick), 80, 3)).reshape(-1, 3)
        assert np.all(closure_at(lay, q) == want)
    assert 0.0 < res.wmi_lower < res.wmi_upper < 1.0
    assert sum(res.class_volumes().values()) == pytest.approx(1.0)


@pytest.mark.parametrize("form", ["natural", "mean-value"])
def test_random_layouts_and_cells_are_sound(form):
    rng = np.random.default_rng(1)
    decided = 0
    for n in (4, 5, 6):
        lay = layout_n_n(n, rng.uniform(80, 200), rng.uniform(40, 120), rng.uniform(-150, -50), rng.uniform(20, 120))
        cert = ClosureCertifier(lay, form=form)
        c = np.column_stack([rng.uniform(-3, 3, 400), rng.uniform(0.05, 2.4, 400), rng.uniform(-1.5, 1.5, 400)])
        h = np.radians(rng.uniform(0.2, 3.0, (400, 1)))
        _, good = cert.classify(c - h, c + h)
        for i in np.flatnonzero(good != -1):
            q = rng.uniform(c[i] - h[i], c[i] + h[i], (60, 3))
            assert np.all(closure_at(lay, q) == (good[i] == 1))
        decided += int(np.count_nonzero(good != -1))
    assert decided > 200


def test_point_cells_agree_with_the_kernel():
    rng = np.random.default_rng(2)
    lay = layout_3_3(*seed001_design("initial_3_3"))
    q = np.column_stack([rng.uniform(-np.pi, np.pi, 3000), rng.uniform(0, 2.4, 3000), rng.uniform(-1.5, 1.5, 3000)])
    _, good = ClosureCertifier(lay, form="natural").classify(q, q)
    assert np.all((good == 1) == closure_at(lay, q))
    assert np.all(good != -1)


def test_the_bounds_bracket_the_partition_estimate():
    # the feature points of eq. (5) estimate the WMI; the certified bounds hold it within the
    # partition's own discretisation (n = 25: 62,500 points)
    lay = layout_3_3(*seed001_design("initial_3_3"))
    res = certify_workspace(lay, width=0.0, time_limit=1e9, max_cells=30_000, form="natural")
    wmi = evaluate_workspace(lay, n=25).wmi
    assert res.wmi_lower - 0.01 <= wmi <= res.wmi_upper + 0.01


def test_eq6_volume_is_the_weighted_cylinder_volume():
    # the whole box: int sin(theta) over [0, 140 deg] times 2 pi times pi
    lo, hi = np.array([[-np.pi, 0.0, -np.pi / 2]]), np.array([[np.pi, np.radians(140), np.pi / 2]])
    assert eq6_volume(lo, hi)[0] == pytest.approx((1 - np.cos(np.radians(140))) * 2 * np.pi * np.pi)
    # against a midpoint rule of the Cartesian cylinder volume theta dtheta dphi dsigma times sin(theta)/theta
    t = np.linspace(0.3, 0.5, 10_001)
    mid = (t[1:] + t[:-1]) / 2
    ref = np.sum(np.sin(mid) / mid * mid * np.diff(t)) * 0.2 * 0.1
    assert eq6_volume(np.array([[0.0, 0.3, 0.0]]), np.array([[0.2, 0.5, 0.1]]))[0] == pytest.approx(ref, rel=1e-7)


def test_bad_arguments_are_errors():
    lay = layout_3_3(*seed001_design("initial_3_3"))
    with pytest.raises(ValueError, match="theta_max"):
        certify_workspace(lay, theta_max_deg=200)
    with pytest.raises(ValueError, match="sigma"):
        certify_workspace(lay, sigma_deg=(10, -10))
    with pytest.raises(ValueError, match="not finite"):
        certify_workspace(lay, width=float("nan"))

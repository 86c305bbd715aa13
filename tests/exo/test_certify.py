"""Certified ROM: every class of cell holds at dense points, by the numpy definitions of the margins."""

from __future__ import annotations

import math

import numpy as np
import pytest

from exoopt.exo.certify import CHARTS, STATUS_NAMES, RomCertifier, certify_rom
from exoopt.exo.design import REFERENCE_DESIGN_DEG, Design
from exoopt.exo.evaluate import RomModel
from exoopt.exo.samples import SampleSet
from exoopt.exo.tasks import FULL, TASK_A, RecordedRegion
from exoopt.human.rom import HumerusTorsoModel
from exoopt.intervals.paving import BAD, GOOD, NO, OPEN, OUTSIDE, UNKNOWN, YES
from exoopt.rotations import quaternion_from_matrix
from exoopt.sampling import random_rotations

PAPER = np.radians(REFERENCE_DESIGN_DEG)


def _model(eps=0.0, clearance=0.0, mode=2):
    return RomModel(SampleSet.default(n=2000), mode=mode, eps=eps, clearance_deg=clearance)


def _truth(model, cert, design_rad, R):
    """(in the domain, reached) of rotations R by the numpy per-sample path (independent of the intervals)."""
    s = SampleSet.from_quaternions(quaternion_from_matrix(R), cert.task, cert.limits, cert.torso)
    dom = s.human.feasible & s.in_task
    if not dom.any():
        return dom, np.zeros_like(dom)
    ps = model.replace(samples=s).per_sample(Design(*map(float, design_rad)))
    return ps.human_feasible & ps.in_task, ps.reached


def _check_classes(model, cert, design_rad, res, rng, per_class=40, points=60, designs=None):
    pv = res.paving
    seen = set()
    for k in (GOOD, BAD, OUTSIDE):
        idx = np.flatnonzero(pv.status == k)
        if len(idx) == 0:
            continue
        seen.add(k)
        pick = rng.choice(idx, min(per_class, len(idx)), replace=False)
        x = rng.uniform(pv.lo[pick, None, :], pv.hi[pick, None, :], (len(pick), points, 3)).reshape(-1, 3)
        x = x[cert.chart.contains(x)]
        R = cert.chart.matrices(x)
        for d in designs if designs is not None else [design_rad]:
            dom, reached = _truth(model, cert, d, R)
            if k == GOOD:
                assert dom.all() and reached.all(), STATUS_NAMES[k]
            elif k == BAD:
                assert dom.all() and not reached.any(), STATUS_NAMES[k]
            else:
                assert not dom.any(), STATUS_NAMES[k]
    return seen


@pytest.mark.parametrize("chart", sorted(CHARTS))
def test_every_class_holds_at_dense_points_of_its_cells(chart):
    rng = np.random.default_rng(0)
    model = _model(eps=0.2, clearance=2.0)
    cert = RomCertifier(model, chart=CHARTS[chart])
    res = certify_rom(cert, PAPER, width_points=0.0, time_limit=1e9, max_cells=80_000)
    assert res.paving.stopped == "cells"
    assert _check_classes(model, cert, PAPER, res, rng) == {GOOD, BAD, OUTSIDE}
    v = res.class_volumes()
    assert sum(v.values()) == pytest.approx(1.0, abs=1e-4)


def test_random_designs_modes_and_tasks_are_sound():
    rng = np.random.default_rng(1)
    for i in range(3):
        deg = np.array([rng.uniform(40, 100), rng.uniform(0, 60), rng.uniform(40, 90), rng.uniform(40, 90), 0.0])
        deg[4] = rng.uniform(-60, 60)
        model = _model(eps=rng.uniform(0, 0.3), mode=1 + i % 2)
        task = [FULL, TASK_A][i % 2]
        cert = RomCertifier(model, task=task, torso=HumerusTorsoModel(enabled=i != 1))
        res = certify_rom(cert, np.radians(deg), width_points=0.0, time_limit=1e9, max_cells=15_000)
        _check_classes(model, cert, np.radians(deg), res, rng, per_class=25, points=40)


def test_the_bounds_bracket_an_independent_sample_estimate():
    model = _model(eps=0.1)
    cert = RomCertifier(model)
    res = certify_rom(cert, PAPER, width_points=0.0, time_limit=1e9, max_cells=60_000)
    q = random_rotations(200_000, seed=11)
    ev = model.replace(samples=SampleSet.from_quaternions(q)).evaluate(Design(*map(float, PAPER)))
    se = 100 * math.sqrt(0.25 / ev.n_human)
    assert res.rom_lower - 4 * se <= ev.rom_percent <= res.rom_upper + 4 * se
    assert 0.0 < res.rom_lower < res.rom_upper < 100.0


def test_a_recorded_task_region_is_certified():
    rng = np.random.default_rng(2)
    model = _model()
    # the arm at rest, raised forward and abducted (humerus angles, deg), 20 deg around each
    from exoopt.human.rom import humerus_matrix

    angles = np.radians([[0.0, 0.0, 0.0], [0.0, 60.0, -20.0], [70.0, 10.0, 0.0]])
    rec = quaternion_from_matrix(humerus_matrix(angles[:, 0], angles[:, 1], angles[:, 2]))
    task = RecordedRegion("rec", rec, radius_deg=20.0)
    cert = RomCertifier(model, task=task)
    res = certify_rom(cert, PAPER, width_points=0.0, time_limit=1e9, max_cells=40_000)
    assert GOOD in _check_classes(model, cert, PAPER, res, rng)


def test_a_tolerance_holds_for_every_design_of_the_box():
    rng = np.random.default_rng(3)
    model = _model()
    cert = RomCertifier(model)
    t = 0.5
    res = certify_rom(cert, PAPER, width_points=0.0, time_limit=1e9, max_cells=20_000, tolerance_deg=t)
    designs = [PAPER + np.radians(rng.uniform(-t, t, 5)) for _ in range(4)] + [PAPER + np.radians(t)]
    _check_classes(model, cert, PAPER, res, rng, per_class=25, points=30, designs=designs)
    exact = certify_rom(cert, PAPER, width_points=0.0, time_limit=1e9, max_cells=20_000)
    assert res.class_volumes()["reached"] < exact.class_volumes()["reached"]


def test_a_cell_on_a_boundary_is_never_certain():
    # humerus angles: a cell whose face lies on phi_A = phi_Am (-10 deg), or that straddles it
    model = _model()
    cert = RomCertifier(model, chart=CHARTS["humerus-angles"], torso=HumerusTorsoModel(enabled=False))
    classify = cert.classifier(PAPER, PAPER)
    am = math.radians(-10.0)
    lo = np.array([[am, 0.10, -0.20], [am - 1e-3, 0.10, -0.20], [am + 1e-3, 0.10, -0.20]])
    hi = np.array([[am + 1e-3, 0.11, -0.19], [am + 1e-3, 0.11, -0.19], [am + 2e-3, 0.11, -0.19]])
    dom, _ = classify(lo, hi)
    assert dom[0] == UNKNOWN and dom[1] == UNKNOWN
    assert dom[2] == YES  # just inside: certain
    lo2, hi2 = np.array([[am - 2e-3, 0.10, -0.20]]), np.array([[am - 1e-3, 0.11, -0.19]])
    assert classify(lo2, hi2)[0][0] == NO  # just outside, at this flexion sol. 2 is out of range too


def test_counterexamples_fail_by_the_numpy_definitions():
    rng = np.random.default_rng(4)
    model = _model(eps=0.2)
    cert = RomCertifier(model)
    res = certify_rom(cert, PAPER, width_points=0.0, time_limit=1e9, max_cells=20_000)
    names = list(model.constraint_set.names)
    found = 0
    for i in np.flatnonzero(np.isin(res.paving.status, (BAD, OPEN)))[:40]:
        ce = cert.counterexample(PAPER, res.paving.lo[i], res.paving.hi[i], rng)
        if ce is None:
            continue
        found += 1
        R = np.array(ce["R"])[None]
        dom, reached = _truth(model, cert, PAPER, R)
        assert dom[0] and not reached[0]
        assert ce["constraint"] in names
        m = model.replace(samples=SampleSet.from_quaternions(quaternion_from_matrix(R))).margins(PAPER)
        assert m[ce["constraint"]][0] == pytest.approx(ce["margin"], abs=1e-9)
    assert found >= 10


def test_bad_arguments_are_errors():
    cert = RomCertifier(_model())
    with pytest.raises(ValueError, match="non-finite"):
        certify_rom(cert, [np.nan, 0, 1, 1, 0])
    with pytest.raises(ValueError, match="tolerance"):
        certify_rom(cert, PAPER, tolerance_deg=-1)
    with pytest.raises(ValueError, match="form"):
        RomCertifier(_model(), form="taylor")

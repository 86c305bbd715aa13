"""The branch-and-prune paving on boxes whose classes are known exactly (hand-computed shares)."""

from __future__ import annotations

import numpy as np
import pytest

from exoopt.intervals.paving import BAD, GOOD, NO, OPEN, OUTSIDE, UNKNOWN, YES, Bounds, pave, share_bounds, status_of


def _tri(yes, no):
    out = np.full(yes.shape, UNKNOWN, np.int8)
    out[yes] = YES
    out[no] = NO
    return out


def halfspaces(lo, hi):
    """Domain x0 < 0.75, good x1 < 0.4 on the unit cube: the good share is exactly 0.4."""
    return _tri(hi[:, 0] <= 0.75, lo[:, 0] >= 0.75), _tri(hi[:, 1] <= 0.4, lo[:, 1] >= 0.4)


def lebesgue(lo, hi):
    return np.prod(hi - lo, axis=1)


def test_share_bounds_by_hand():
    dom = np.array([YES, YES, UNKNOWN, NO, UNKNOWN, YES], np.int8)
    good = np.array([YES, NO, YES, YES, UNKNOWN, UNKNOWN], np.int8)
    vol = np.array([1.0, 2.0, 4.0, 8.0, 16.0, 32.0])
    b = share_bounds(dom, good, vol)
    # a_lo: certain good in the domain; a_hi: not out, not bad; b_lo: certain bad; b_hi: not out, not good
    assert (b.a_lo, b.a_hi, b.b_lo, b.b_hi) == (1.0, 1 + 4 + 16 + 32, 2.0, 2 + 16 + 32)
    assert b.lower == pytest.approx(1 / (1 + 50))
    assert b.upper == pytest.approx(53 / (53 + 2))
    assert list(status_of(dom, good)) == [GOOD, BAD, OPEN, OUTSIDE, OPEN, OPEN]
    assert Bounds(0.0, 0.0, 0.0, 0.0).lower == 0.0 and Bounds(0.0, 0.0, 0.0, 0.0).upper == 1.0


def test_the_paving_brackets_the_exact_share_and_narrows_to_the_width():
    lo, hi = np.zeros((1, 3)), np.ones((1, 3))
    seen = []
    pv = pave(halfspaces, lebesgue, lo, hi, width=0.01, time_limit=1e9, batch=1000,
              progress=lambda r, n, b: seen.append((b.lower, b.upper)))  # fmt: skip
    assert pv.stopped == "width"
    b = pv.bounds
    assert b.lower <= 0.4 <= b.upper and b.width <= 0.01
    assert all(lo_ <= 0.4 <= hi_ for lo_, hi_ in seen)
    assert pv.volume.sum() == pytest.approx(1.0)  # the leaves tile the cube
    v = pv.class_volumes()
    assert v[GOOD] <= 0.75 * 0.4 <= v[GOOD] + v[OPEN]
    assert v[OUTSIDE] <= 0.25 <= v[OUTSIDE] + v[OPEN]


def test_boxes_on_a_dyadic_boundary_are_all_decided():
    # 0.75 and 0.375 are dyadic: the bisection lands on them and every cell is decided exactly
    def dyadic(lo, hi):
        return _tri(hi[:, 0] <= 0.75, lo[:, 0] >= 0.75), _tri(hi[:, 1] <= 0.375, lo[:, 1] >= 0.375)

    pv = pave(dyadic, lebesgue, np.zeros((1, 3)), np.ones((1, 3)), width=0.0, time_limit=1e9)
    assert pv.stopped == "decided"
    assert pv.bounds.lower == pv.bounds.upper == pytest.approx(0.375)


def test_children_keep_what_their_parent_proved():
    calls = []

    def forgetful(lo, hi):
        calls.append(len(lo))
        d, g = halfspaces(lo, hi)
        if len(calls) > 1:  # after the root, the domain is never proved again: only inheritance keeps it
            d[:] = UNKNOWN
        return d, g

    lo, hi = np.array([[0.0, 0.0, 0.0]]), np.array([[0.5, 1.0, 1.0]])  # in the domain; good where x1 < 0.4
    pv = pave(forgetful, lebesgue, lo, hi, width=0.02, time_limit=1e9, max_cells=20_000)
    assert pv.stopped == "width"
    assert pv.bounds.lower <= 0.4 <= pv.bounds.upper
    assert np.all(pv.domain == YES)


@pytest.mark.parametrize(
    ("kw", "reason"), [({"max_cells": 50}, "cells"), ({"min_size": 0.3}, "size"), ({"time_limit": 0.0}, "time")]
)
def test_stop_reasons(kw, reason):
    args = {"width": 0.0, "time_limit": 1e9, "batch": 10, **kw}
    pv = pave(halfspaces, lebesgue, np.zeros((1, 3)), np.ones((1, 3)), **args)
    assert pv.stopped == reason
    assert pv.volume.sum() == pytest.approx(1.0)


def test_bad_roots_and_widths_are_errors():
    with pytest.raises(ValueError, match="finite"):
        pave(halfspaces, lebesgue, np.array([[0.0, 0.0, np.nan]]), np.ones((1, 3)))
    with pytest.raises(ValueError, match="lo <= hi"):
        pave(halfspaces, lebesgue, np.ones((1, 3)), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="width"):
        pave(halfspaces, lebesgue, np.zeros((1, 3)), np.ones((1, 3)), width=1.5)

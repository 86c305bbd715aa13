"""Branch-and-prune paving of a box: certified bounds on the share of a set that is good.

A *classifier* maps boxes to two three-valued answers (``YES``, ``NO``, ``UNKNOWN``) that hold
for every point of each box:

- ``domain``: is every point in the set measured over (``YES``), none (``NO``)?
- ``good``: does every point of the box that lies in the domain pass (``YES``), none (``NO``)?

The paving bisects every box whose answer leaves its class open, largest measure first, until
the bounds on the good share are narrow enough, a time or cell budget is spent, or the boxes
reach a smallest size. With ``a`` the measure of good domain points and ``b`` of the others,
the share ``a / (a + b)`` lies in

    [a_lo / (a_lo + b_hi),  a_hi / (a_hi + b_lo)]

where ``a_lo`` is the measure of boxes certainly in the domain and good, ``a_hi`` of boxes
neither out of the domain nor certainly bad, and ``b_lo``, ``b_hi`` likewise for the bad ones
(the share increases with ``a`` and decreases with ``b``). Children inherit their parent's
certain answers, which hold on every subset.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Tri = NDArray[np.int8]

YES, NO, UNKNOWN = 1, 0, -1

#: A cell's class, from its two answers, in the order of `STATUS_NAMES`.
GOOD, BAD, OUTSIDE, OPEN = 0, 1, 2, 3

#: Classifier: ``(lo, hi)`` of shape ``(n, d)`` -> ``(domain, good)``, each ``(n,)`` of YES/NO/UNKNOWN.
Classifier = Callable[[Array, Array], tuple[Tri, Tri]]


def status_of(domain: Tri, good: Tri) -> NDArray[np.int8]:
    """Class of each cell: `GOOD` (in the domain, good), `BAD` (in the domain, not good), `OUTSIDE`
    (out of the domain), `OPEN` (undecided)."""
    s = np.full(domain.shape, OPEN, np.int8)
    s[(domain == YES) & (good == YES)] = GOOD
    s[(domain == YES) & (good == NO)] = BAD
    s[domain == NO] = OUTSIDE
    return s


@dataclass
class Bounds:
    """Certified bounds on the good share of the domain, from the measures of the four sums."""

    a_lo: float
    a_hi: float
    b_lo: float
    b_hi: float

    @property
    def lower(self) -> float:
        den = self.a_lo + self.b_hi
        return self.a_lo / den if den > 0 else 0.0

    @property
    def upper(self) -> float:
        den = self.a_hi + self.b_lo
        return self.a_hi / den if den > 0 else 1.0

    @property
    def width(self) -> float:
        return self.upper - self.lower


def share_bounds(domain: Tri, good: Tri, volume: Array) -> Bounds:
    """`Bounds` of cells with answers ``domain``, ``good`` and measures ``volume``."""
    dom_maybe = domain != NO

    def vol(mask: NDArray[np.bool_]) -> float:
        return float(np.sum(volume[mask]))

    return Bounds(
        a_lo=vol((domain == YES) & (good == YES)),
        a_hi=vol(dom_maybe & (good != NO)),
        b_lo=vol((domain == YES) & (good == NO)),
        b_hi=vol(dom_maybe & (good != YES)),
    )


@dataclass
class Paving:
    """The cells of a finished paving and what is certified of each.

    Attributes
    ----------
    lo, hi : ndarray, shape (n, d)
        The cells (leaves of the bisection tree; together they cover the root box, less the
        boxes of zero measure that were dropped).
    domain, good : ndarray of int8, shape (n,)
        The classifier's answers (``YES`` 1, ``NO`` 0, ``UNKNOWN`` -1).
    volume : ndarray, shape (n,)
        Each cell's measure.
    rounds : int
        Bisection rounds run.
    seconds : float
    stopped : str
        Why it stopped: ``"width"`` (the bounds are as narrow as asked), ``"time"``,
        ``"cells"`` (the cell budget), ``"size"`` (every open cell is at the smallest size) or
        ``"decided"`` (no open cell is left).
    """

    lo: Array
    hi: Array
    domain: Tri
    good: Tri
    volume: Array
    rounds: int
    seconds: float
    stopped: str
    status: NDArray[np.int8] = field(init=False)

    def __post_init__(self) -> None:
        self.status = status_of(self.domain, self.good)

    @property
    def bounds(self) -> Bounds:
        return share_bounds(self.domain, self.good, self.volume)

    @property
    def n_cells(self) -> int:
        return len(self.volume)

    def class_volumes(self) -> Array:
        """Measure of each class, in the order `GOOD`, `BAD`, `OUTSIDE`, `OPEN`, shape ``(4,)``."""
        return np.array([float(np.sum(self.volume[self.status == k])) for k in range(4)])


def _evaluate(classify: Classifier, lo: Array, hi: Array, chunk: int) -> tuple[Tri, Tri]:
    dom = np.empty(len(lo), np.int8)
    good = np.empty(len(lo), np.int8)
    for s in range(0, len(lo), chunk):
        d, g = classify(lo[s : s + chunk], hi[s : s + chunk])
        dom[s : s + chunk], good[s : s + chunk] = d, g
    return dom, good


def _inherit(own: Tri, parent: Tri) -> Tri:
    return np.where(parent == UNKNOWN, own, parent).astype(np.int8)


def pave(
    classify: Classifier,
    volume: Callable[[Array, Array], Array],
    lo: Array,
    hi: Array,
    *,
    width: float = 0.01,
    time_limit: float = 60.0,
    max_cells: int = 20_000_000,
    min_size: float = 1e-9,
    batch: int = 50_000,
    chunk: int = 50_000,
    progress: Callable[[int, int, Bounds], None] | None = None,
) -> Paving:
    """Pave the boxes ``[lo, hi]`` (shape ``(n, d)``) by bisection until the bounds are certain.

    Parameters
    ----------
    classify : callable
        ``(lo, hi) -> (domain, good)``; every answer other than ``UNKNOWN`` must hold for every
        point of its box (that is what makes the bounds certain).
    volume : callable
        ``(lo, hi) -> measure`` of each box, shape ``(n,)``; boxes of measure 0 are dropped.
    lo, hi : ndarray, shape (n, d)
        The root boxes.
    width : float
        Stop once ``upper - lower`` of the good share is at most this (a share, 0-1).
    time_limit : float
        Seconds; checked after every round.
    max_cells : int
        Stop before a round would take the cells beyond this.
    min_size : float
        Open cells whose widest side is below this are not bisected.
    batch : int
        Open cells bisected per round, the largest measure first.
    chunk : int
        Boxes per call of ``classify``.
    progress : callable, optional
        ``progress(round, n_cells, bounds)`` after every round.
    """
    t0 = time.perf_counter()
    lo = np.array(lo, float, ndmin=2)
    hi = np.array(hi, float, ndmin=2)
    if lo.shape != hi.shape:
        raise ValueError(f"root boxes lo {lo.shape} and hi {hi.shape} differ in shape")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))) or np.any(hi < lo):
        raise ValueError("root boxes must have finite bounds with lo <= hi")
    if not (0.0 <= width <= 1.0):
        raise ValueError(f"width {width} must be a share in [0, 1]")
    unknown = np.full(len(lo), UNKNOWN, np.int8)
    # the cells to classify, with the answers they inherit
    new_lo, new_hi, inh_dom, inh_good = lo, hi, unknown, unknown
    done: list[tuple[Array, Array, Tri, Tri, Array]] = []  # decided (or too small) cells
    open_lo = np.empty((0, lo.shape[1]))
    open_hi = open_lo.copy()
    open_dom = np.empty(0, np.int8)
    open_good = open_dom.copy()
    open_vol = np.empty(0)
    rounds = 0
    n_done = 0
    sums = np.zeros(4)  # a_lo, a_hi, b_lo, b_hi of the finished cells
    stopped = "decided"
    any_small_open = False
    while True:
        vol = volume(new_lo, new_hi)
        keep = vol > 0.0
        new_lo, new_hi, vol = new_lo[keep], new_hi[keep], vol[keep]
        dom, good = _evaluate(classify, new_lo, new_hi, chunk)
        dom, good = _inherit(dom, inh_dom[keep]), _inherit(good, inh_good[keep])
        st = status_of(dom, good)
        small = np.max(new_hi - new_lo, axis=1) < min_size
        fin = (st != OPEN) | small
        any_small_open = any_small_open or bool(np.any(small & (st == OPEN)))
        done.append((new_lo[fin], new_hi[fin], dom[fin], good[fin], vol[fin]))
        o = ~fin
        open_lo = np.concatenate([open_lo, new_lo[o]])
        open_hi = np.concatenate([open_hi, new_hi[o]])
        open_dom = np.concatenate([open_dom, dom[o]])
        open_good = np.concatenate([open_good, good[o]])
        open_vol = np.concatenate([open_vol, vol[o]])
        n_done += int(np.count_nonzero(fin))
        part = share_bounds(dom[fin], good[fin], vol[fin])
        sums = sums + np.array([part.a_lo, part.a_hi, part.b_lo, part.b_hi])
        op = share_bounds(open_dom, open_good, open_vol)
        b = Bounds(*(sums + np.array([op.a_lo, op.a_hi, op.b_lo, op.b_hi])))
        if progress is not None:
            progress(rounds, n_done + len(open_vol), b)
        if len(open_vol) == 0:
            stopped = "size" if any_small_open else "decided"
            break
        if b.width <= width:
            stopped = "width"
            break
        if time.perf_counter() - t0 >= time_limit:
            stopped = "time"
            break
        k = min(batch, len(open_vol))
        if n_done + len(open_vol) + k > max_cells:
            stopped = "cells"
            break
        pick = np.argsort(-open_vol, kind="stable")[:k]
        rest = np.ones(len(open_vol), bool)
        rest[pick] = False
        plo, phi = open_lo[pick], open_hi[pick]
        axis = np.argmax(phi - plo, axis=1)
        mid = (plo[np.arange(k), axis] + phi[np.arange(k), axis]) / 2.0
        left_hi, right_lo = phi.copy(), plo.copy()
        left_hi[np.arange(k), axis] = mid
        right_lo[np.arange(k), axis] = mid
        new_lo = np.concatenate([plo, right_lo])
        new_hi = np.concatenate([left_hi, phi])
        inh_dom = np.concatenate([open_dom[pick]] * 2)
        inh_good = np.concatenate([open_good[pick]] * 2)
        open_lo, open_hi = open_lo[rest], open_hi[rest]
        open_dom, open_good, open_vol = open_dom[rest], open_good[rest], open_vol[rest]
        rounds += 1
    parts = [*done, (open_lo, open_hi, open_dom, open_good, open_vol)]
    return Paving(
        lo=np.concatenate([p[0] for p in parts]),
        hi=np.concatenate([p[1] for p in parts]),
        domain=np.concatenate([p[2] for p in parts]),
        good=np.concatenate([p[3] for p in parts]),
        volume=np.concatenate([p[4] for p in parts]),
        rounds=rounds,
        seconds=time.perf_counter() - t0,
        stopped=stopped,
    )

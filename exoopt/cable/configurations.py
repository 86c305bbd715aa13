"""Mustafa et al.'s configuration study: the symmetric cable layouts with 4 to 6 cables.

Mustafa et al. restrict the design to a *symmetric design*: "regular polygonal
shapes for the cable attachment points on the base and moving platform, with the
same number of cables in each attachment point group", and to 4-6 cables (n + 1
to 2n for n = 3 rotational freedoms, Caratheodory and Steinitz). Their Fig. 11
(not reproduced in the text we have) shows the 4-, 5- and 6-cable configurations;
they pick 3-3.

The rule, as enumerated here (`enumerate_configurations()`):

- ``nb`` base points on a regular polygon of radius r1 (plane z = -d1) and ``np``
  platform points on a regular polygon of radius r2 (plane z' = d2), ``nb, np >= 2``
  (a single point makes every cable pass through it: all moments are normal to
  it, rank A <= 2, never force-closed);
- every base point carries ``cb`` cables and every platform point ``cp``, so the
  number of cables is ``m = nb cb = np cp``, with ``4 <= m <= 6``;
- each cable joins a distinct (base point, platform point) pair, so ``cb <= np`` and
  ``cp <= nb``.
- ``rule="per-ring"`` (default) allows ``cb != cp``; ``rule="per-point"`` (the
  stricter reading: every attachment point of both rings carries the same number of
  cables) demands ``cb == cp``, hence ``nb == np``.

The name is ``"nb-np"`` (unique within 4-6 cables). Cables and angles:

- ``nb == np`` with one cable per point is the existing N-N family
  ([`layout_n_n()`][exoopt.cable.layout.layout_n_n]): base k at ``360 k / N``, platform k at
  ``360 k / N + 180 / N``, joined one to one.
- Otherwise the ring with fewer points (the base on a tie) is the *coarse* ring; its
  points are at ``360 k / n_coarse`` on the base, or offset as below on the platform;
  each coarse point is joined to the ``c`` angularly nearest points of the fine ring
  (``c`` = cables per coarse point), and the fine ring is placed so that these are
  centred on it: offset half a fine spacing when ``c`` is even, none when odd. For
  3-3 this is Mustafa et al.'s layout (base 0, 120, 240 deg, platform 60, 180, 300 deg,
  each base point joined to its two neighbouring platform points).

With the default rule the 13 configurations are 2-2, 2-4, 4-2, 4-4 (4 cables),
5-5 (5 cables) and 2-3, 3-2, 2-6, 6-2, 3-3, 3-6, 6-3, 6-6 (6 cables).

Mobility (`mobility()`): Mustafa et al.'s modified Grübler-Kutzbach criterion, eq. (1),
for the "cable equivalent" rigid-link model (m SPS legs and the shoulder's S joint).

The study's optimisation of each configuration is
`exoopt.optimize.cable.configurations.optimise_configuration()` (the optimisation layer; this
module only describes the layouts).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from exoopt.cable.layout import CableLayout, check_dimensions, layout_3_3, layout_n_n

Array = NDArray[np.float64]
RULES = ("per-ring", "per-point")


@dataclass(frozen=True)
class Configuration:
    """A symmetric cable arrangement, parametric in the dimensions r1, r2, d1, d2 (mm).

    Attributes
    ----------
    n_base, n_platform : int
        Attachment points on the base and platform rings.
    cables_per_base, cables_per_platform : int
        Cables at every base point and at every platform point.
    """

    n_base: int
    n_platform: int
    cables_per_base: int
    cables_per_platform: int

    def __post_init__(self) -> None:
        if self.n_base * self.cables_per_base != self.n_platform * self.cables_per_platform:
            raise ValueError(
                f"{self.n_base} base points x {self.cables_per_base} cables != "
                f"{self.n_platform} platform points x {self.cables_per_platform} cables"
            )
        if self.cables_per_base > self.n_platform or self.cables_per_platform > self.n_base:
            raise ValueError("a point cannot carry more cables than there are points on the other ring")
        if min(self.n_base, self.n_platform) < 2 or min(self.cables_per_base, self.cables_per_platform) < 1:
            raise ValueError("each ring needs at least two points and each point at least one cable")

    @property
    def name(self) -> str:
        return f"{self.n_base}-{self.n_platform}"

    @property
    def m(self) -> int:
        """Number of cables."""
        return self.n_base * self.cables_per_base

    @property
    def is_n_n(self) -> bool:
        return self.n_base == self.n_platform and self.cables_per_base == 1

    def angles_deg(self) -> tuple[Array, Array]:
        """Base and platform point angles (degrees, from +x towards +y)."""
        nb, npl = self.n_base, self.n_platform
        if self.is_n_n:
            ang = 360.0 * np.arange(nb) / nb
            return ang, ang + 180.0 / nb
        if nb <= npl:  # coarse base, fine platform
            off = 180.0 / npl if self.cables_per_base % 2 == 0 else 0.0
            return 360.0 * np.arange(nb) / nb, off + 360.0 * np.arange(npl) / npl
        off = 180.0 / nb if self.cables_per_platform % 2 == 0 else 0.0
        return 360.0 * np.arange(nb) / nb, off + 360.0 * np.arange(npl) / npl

    def cables(self) -> tuple[tuple[int, int], ...]:
        """``(base index, platform index)`` pairs, sorted."""
        nb, npl = self.n_base, self.n_platform
        if self.is_n_n:
            return tuple((k, k) for k in range(nb))
        ab, ap = self.angles_deg()
        pairs: set[tuple[int, int]] = set()
        if nb <= npl:
            for i in range(nb):
                for j in _nearest(ab[i], ap, self.cables_per_base):
                    pairs.add((i, j))
        else:
            for j in range(npl):
                for i in _nearest(ap[j], ab, self.cables_per_platform):
                    pairs.add((i, j))
        out = tuple(sorted(pairs))
        cb = np.bincount([i for i, _ in out], minlength=nb)
        cp = np.bincount([j for _, j in out], minlength=npl)
        if len(out) != self.m or np.any(cb != self.cables_per_base) or np.any(cp != self.cables_per_platform):
            raise RuntimeError(f"configuration {self.name}: nearest-point joining is not symmetric")
        return out

    def build(self, r1: float, r2: float, d1: float, d2: float) -> CableLayout:
        """The layout for dimensions r1, r2 (ring radii) and d1, d2 (ring offsets), mm."""
        if self.is_n_n:
            return layout_n_n(self.n_base, r1, r2, d1, d2)
        if (self.n_base, self.n_platform, self.cables_per_base) == (3, 3, 2):
            return layout_3_3(r1, r2, d1, d2)
        check_dimensions(r1, r2, d1, d2)
        ab, ap = self.angles_deg()
        return CableLayout(_ring(r1, -d1, ab), _ring(r2, d2, ap), self.cables(), self.name)


def _ring(radius: float, z: float, angles_deg: Array) -> Array:
    a = np.radians(angles_deg)
    return np.stack([radius * np.cos(a), radius * np.sin(a), np.full_like(a, z)], 1)


def _nearest(angle: float, others: Array, c: int) -> list[int]:
    """Indices of the ``c`` angularly nearest of ``others`` (deg); exact ties are refused."""
    d = np.abs((others - angle + 180.0) % 360.0 - 180.0)
    order = np.argsort(d, kind="stable")
    if c < d.size and math.isclose(d[order[c - 1]], d[order[c]], abs_tol=1e-9):
        raise RuntimeError(f"tie between attachment points at {d[order[c - 1]]:g} deg")
    return [int(k) for k in order[:c]]


def enumerate_configurations(min_cables: int = 4, max_cables: int = 6, rule: str = "per-ring") -> list[Configuration]:
    """All symmetric configurations with ``min_cables`` to ``max_cables`` cables (module docstring).

    Sorted by cable count, then base points, then platform points.
    """
    if rule not in RULES:
        raise ValueError(f"rule {rule!r} must be one of {', '.join(RULES)}")
    out = []
    for m in range(min_cables, max_cables + 1):
        for nb in range(2, m + 1):
            if m % nb:
                continue
            for npl in range(2, m + 1):
                if m % npl:
                    continue
                cb, cp = m // nb, m // npl
                if cb > npl or cp > nb or (rule == "per-point" and cb != cp):
                    continue
                out.append(Configuration(nb, npl, cb, cp))
    return out


def configuration(name: str) -> Configuration:
    """The 4-6 cable configuration called ``name`` (e.g. ``"3-3"``, ``"2-4"``)."""
    for c in enumerate_configurations():
        if c.name == name:
            return c
    names = ", ".join(c.name for c in enumerate_configurations())
    raise ValueError(f"unknown configuration {name!r}; choose one of {names}")


@dataclass(frozen=True)
class Mobility:
    """Terms of the modified Grübler-Kutzbach criterion, eq. (1) of Mustafa et al."""

    lam: int
    n_links: int
    n_joints: int
    sum_joint_dof: int
    passive_dof: int

    @property
    def F(self) -> int:
        """``F = lambda (n - j - 1) + sum f_i - I_d``."""
        return self.lam * (self.n_links - self.n_joints - 1) + self.sum_joint_dof - self.passive_dof


def mobility(m_or_layout: int | CableLayout | Configuration) -> Mobility:
    """Mustafa et al.'s eq. (1) for the cable-equivalent rigid-link model with ``m`` cables.

    Each cable is an S-P-S leg (two links, ball joints at both ends and a prismatic
    joint between), the humerus is joined to the base by the shoulder's S joint:
    ``lambda = 6``, ``n = 2 m + 2`` links (base, humerus, two per leg),
    ``j = 3 m + 1`` joints, ``sum f_i = m (3 + 3 + 1) + 3`` and ``I_d = m`` (each leg
    spins freely about the line through its two ball joints). Hence
    ``F = 6 {(2m + 2) - (3m + 1) - 1} + {7 m + 3} - m = 3`` for every ``m``: the
    count does not depend on which points the cables share.
    """
    if isinstance(m_or_layout, CableLayout | Configuration):
        m = m_or_layout.m
    else:
        m = int(m_or_layout)
    if m < 1:
        raise ValueError(f"m={m} cables")
    return Mobility(lam=6, n_links=2 * m + 2, n_joints=3 * m + 1, sum_joint_dof=m * (3 + 3 + 1) + 3, passive_dof=m)

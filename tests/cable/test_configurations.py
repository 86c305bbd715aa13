import numpy as np
import pytest

from exoopt.cable.configurations import (
    Configuration,
    configuration,
    enumerate_configurations,
    mobility,
)
from exoopt.cable.layout import layout_3_3, layout_n_n

EXPECTED = {
    "2-2": (4, 2, 2),
    "2-4": (4, 2, 1),
    "4-2": (4, 1, 2),
    "4-4": (4, 1, 1),
    "5-5": (5, 1, 1),
    "2-3": (6, 3, 2),
    "2-6": (6, 3, 1),
    "3-2": (6, 2, 3),
    "3-3": (6, 2, 2),
    "3-6": (6, 2, 1),
    "6-2": (6, 1, 3),
    "6-3": (6, 1, 2),
    "6-6": (6, 1, 1),
}


def test_enumeration_count_and_cable_counts():
    configs = enumerate_configurations()
    assert len(configs) == 13
    assert {c.name: (c.m, c.cables_per_base, c.cables_per_platform) for c in configs} == EXPECTED
    assert [c.name for c in enumerate_configurations(rule="per-point")] == ["2-2", "4-4", "5-5", "3-3", "6-6"]
    rng = np.random.default_rng(1)
    for c in configs:
        r1, r2, d1, d2 = rng.uniform([200, 100, 0, 50], [400, 150, 200, 300])
        lay = c.build(r1, r2, d1, d2)
        assert lay.m == c.m and 4 <= lay.m <= 6
        assert len(set(lay.cables)) == lay.m  # no duplicated cable
        per_base = np.bincount([i for i, _ in lay.cables], minlength=c.n_base)
        per_plat = np.bincount([j for _, j in lay.cables], minlength=c.n_platform)
        assert np.all(per_base == c.cables_per_base) and np.all(per_plat == c.cables_per_platform)
        # regular polygons on the rings, in their planes
        np.testing.assert_allclose(np.hypot(lay.base[:, 0], lay.base[:, 1]), r1)
        np.testing.assert_allclose(np.hypot(lay.platform[:, 0], lay.platform[:, 1]), r2)
        np.testing.assert_allclose(lay.base[:, 2], -d1)
        np.testing.assert_allclose(lay.platform[:, 2], d2)
        for pts in (lay.base, lay.platform):
            ang = np.sort(np.degrees(np.arctan2(pts[:, 1], pts[:, 0])) % 360)
            np.testing.assert_allclose(np.diff(np.r_[ang, ang[0] + 360]), 360 / len(pts), atol=1e-9)


def test_layouts_match_existing_builders():
    def point(r, z, deg):
        return (round(r * np.cos(np.radians(deg)), 9), round(r * np.sin(np.radians(deg)), 9), round(z, 9))

    def cable_set(lay):
        pts = zip(lay.cable_base_points().tolist(), lay.cable_platform_points().tolist(), strict=True)
        return {(tuple(round(v, 9) for v in b), tuple(round(v, 9) for v in p)) for b, p in pts}

    # Mustafa et al.'s 3-3, by hand: base points at 0, 120, 240 deg on r1 (z = -d1), each joined
    # to the two platform points 60 deg either side of it on r2 (z = d2)
    hand_33 = {(point(398, -148, b), point(103, 96, b + s)) for b in (0, 120, 240) for s in (-60, 60)}
    assert cable_set(configuration("3-3").build(398, 103, 148, 96)) == hand_33
    assert cable_set(layout_3_3(398, 103, 148, 96)) == hand_33
    # 5-5: base k at 72 k deg joined to platform k at 72 k + 36 deg
    hand_55 = {(point(300, -50, 72 * k), point(120, 100, 72 * k + 36)) for k in range(5)}
    assert cable_set(configuration("5-5").build(300, 120, 50, 100)) == hand_55
    assert cable_set(layout_n_n(5, 300, 120, 50, 100)) == hand_55
    cfg = configuration("3-3")
    ab, ap = cfg.angles_deg()
    np.testing.assert_allclose(ab, [0, 120, 240])
    np.testing.assert_allclose(ap, [60, 180, 300])
    # 2-4: each base point joined to the two platform points 45 deg either side of it
    ab, ap = configuration("2-4").angles_deg()
    for i, j in configuration("2-4").cables():
        assert abs((ap[j] - ab[i] + 180) % 360 - 180) == pytest.approx(45.0)


def test_bad_configurations():
    with pytest.raises(ValueError):
        Configuration(2, 3, 2, 2)  # 4 != 6
    with pytest.raises(ValueError):
        Configuration(2, 2, 3, 3)  # three cables per point, two points on the other ring
    with pytest.raises(ValueError, match="unknown configuration"):
        configuration("1-4")


def test_mobility_by_hand():
    # 3-3, m = 6: n = 2*6 + 2 = 14 links, j = 3*6 + 1 = 19 joints,
    # sum f = 6*(3 + 3 + 1) + 3 = 45, I_d = 6:  F = 6*(14 - 19 - 1) + 45 - 6 = -36 + 39 = 3 (paper: 3 DOF)
    mob = mobility(configuration("3-3"))
    assert (mob.lam, mob.n_links, mob.n_joints, mob.sum_joint_dof, mob.passive_dof) == (6, 14, 19, 45, 6)
    assert mob.F == 3
    # 4 cables: 6*(10 - 13 - 1) + 31 - 4 = 3
    assert mobility(4).n_links == 10 and mobility(4).F == 3
    assert all(mobility(c).F == 3 for c in enumerate_configurations())

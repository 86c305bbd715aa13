"""Carmichael & Liu's published numbers as regression tests (tolerances stated and explained in docs/reproduction.md).

The fitted four-parameter collision model cannot match both kinds of published evidence exactly:
(i) the ten (design, ROM) pairs and (ii) the published optima. The bounds below are those of the
fit (mean |residual| 0.67, largest 1.41 points, grid best +0.78 points) with a margin of about half
a point for the sample set, which differs from the paper's (its 30,000 rotations are not published).
"""

import numpy as np
import pytest

from exoopt.exo import CollisionModel
from exoopt.published import published, seed000_cases
from exoopt.reproduction import case_roms, grid_best, grid_designs, published_grid_best

PAPER = np.array([c["rom"] for c in seed000_cases()])


@pytest.fixture(scope="module")
def model_roms():
    return case_roms(CollisionModel())


@pytest.fixture(scope="module")
def free_roms():
    return case_roms(CollisionModel(enabled=False))


def test_published_cases_under_default_model(model_roms):
    res = model_roms - PAPER
    assert np.mean(np.abs(res)) < 1.0
    assert np.max(np.abs(res)) < 2.5
    # Table 3's ordering by eps within each mode is preserved
    for mode_rows in (slice(0, 4), slice(4, 8)):
        assert np.all(np.diff(model_roms[mode_rows]) < 0)
    # mode 2 beats mode 1 at every eps, as the paper concludes
    assert np.all(model_roms[4:8] > model_roms[0:4])


def test_collisions_close_the_gap(free_roms, model_roms):
    # an independent evaluation: without collisions Table 3's designs reach about 6-11 points more (mode 2, eps 0:
    # 97.5 %); here 7.0-14.1 points (docs/reproduction.md)
    assert free_roms[4] == pytest.approx(97.5, abs=0.5)
    gap = free_roms[:8] - PAPER[:8]
    assert np.all((gap > 5.0) & (gap < 15.0))
    assert np.all(model_roms <= free_roms)


def test_exhaustive_grid_best():
    # §4.1: the 10 deg grid's best for mode 2, eps 0 was 83.7 %, below the GA's 86.42 %
    assert len(grid_designs(10.0)) == 14 * 5 * 15 * 15 * 7
    best, _ = grid_best(CollisionModel(), 2, 0.0)
    assert best == pytest.approx(published_grid_best(), abs=1.5)
    ga = next(r["rom"] for r in published()["seed000"]["table3"] if r["mode"] == 2 and r["eps"] == 0.0)
    assert best < ga
    free_best, _ = grid_best(CollisionModel(enabled=False), 2, 0.0)
    assert free_best > 95.0  # without collisions the grid would contradict the published optimum

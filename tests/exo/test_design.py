"""``exoopt.exo.design``: the radian constructor refuses degrees; ``from_degrees`` names radians."""

import math

import numpy as np
import pytest

from exoopt.exo.design import BOUNDS_DEG, Design, design_grid

BEST_DEG = (71.5, 32.3, 63.8, 71.1, -25.7)


def test_degrees_into_radian_constructor_refused():
    with pytest.raises(ValueError, match=r"a0x=71.5 exceeds 2 pi.*Design.from_degrees\(\[71.5, 32.3"):
        Design(*BEST_DEG)
    with pytest.raises(ValueError, match=r"a3=-25\.7"):
        Design(1.2, 0.5, 1.1, 1.2, -25.7)


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_radian_constructor_refuses_non_finite(bad):
    with pytest.raises(ValueError, match="not finite"):
        Design(1.2, 0.5, bad, 1.2, -0.4)


def test_radian_constructor_refuses_non_numbers():
    with pytest.raises(TypeError, match=r"a1=.1\.1. must be a real number"):
        Design(1.2, 0.5, "1.1", 1.2, -0.4)  # type: ignore[arg-type]


def test_radian_constructor_accepts_radians_and_numpy():
    d = Design(*np.radians(BEST_DEG))
    assert d.degrees() == pytest.approx(list(BEST_DEG))
    assert all(type(v) is float for v in d.as_array().tolist())
    assert Design.from_degrees(BEST_DEG) == d


def test_from_degrees_names_radians():
    rad = [round(math.radians(v), 3) for v in BEST_DEG]
    with pytest.raises(ValueError, match="look like radians: give degrees"):
        Design.from_degrees(rad)
    with pytest.raises(ValueError, match="outside Table 2's bounds") as exc:
        Design.from_degrees((71.5, 32.3, 10.0, 71.1, -25.7))
    assert "radians" not in str(exc.value)


def test_grid_designs_construct():
    rng = np.random.default_rng(0)
    G = design_grid(30.0)
    for row in G[rng.choice(len(G), 20, replace=False)]:
        d = Design.from_degrees(row)
        assert all(BOUNDS_DEG[k][0] <= v <= BOUNDS_DEG[k][1] for k, v in d.as_dict_deg().items())

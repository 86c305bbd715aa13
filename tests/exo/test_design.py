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


def test_radian_constructor_types_and_messages():
    d = Design(1, np.int64(0), np.float32(1.5), 2.0, -1)
    assert all(type(v) is float for v in (d.a0x, d.a0y, d.a1, d.a2, d.a3))
    assert d.a2 == 2.0 and d.a3 == -1.0
    with pytest.raises(TypeError, match=r"^Design a0y=True must be a real number \(radians\)$"):
        Design(1.0, True, 1.0, 1.0, 0.0)
    with pytest.raises(TypeError, match=r"^Design a3=None must be a real number \(radians\)$"):
        Design(1.0, 0.5, 1.0, 1.0, None)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^Design a2=inf is not finite$"):
        Design(1.0, 0.5, 1.0, float("inf"), 0.0)
    # 2 pi itself is a radian value; just beyond it is not
    Design(2 * math.pi, -2 * math.pi, 1.0, 1.0, 0.0)
    with pytest.raises(
        ValueError,
        match=r"^Design takes radians, but a1=6\.3 exceeds 2 pi: these look like degrees; "
        r"use Design.from_degrees\(\[0, 0, 6\.3, -7, 0\]\)$",
    ):
        Design(0.0, 0.0, 6.3, -7.0, 0.0)


def test_from_degrees_reads_numbers_and_numeric_strings():
    d = Design.from_degrees(["71.5", 32.3, np.float64(63.8), 71, "-25.7"])
    assert d.degrees() == pytest.approx(list(BEST_DEG[:3]) + [71.0, -25.7])
    for bad, shown in (("7_1.5", "'7_1.5'"), ("\u0661\u0662", "'\u0661\u0662'"), (None, "None"), ("x", "'x'")):
        with pytest.raises(ValueError, match=rf"^design a0x={shown} is not a number$"):
            Design.from_degrees([bad, 0, 90, 90, 0])
    with pytest.raises(ValueError, match=r"^design a2=nan is not finite$"):
        Design.from_degrees([0, 0, 90, "nan", 0])
    with pytest.raises(
        ValueError, match=r"^design needs five angles a0x,a0y,a1,a2,a3 \(degrees\), got 6: \[1, 2, 3, 4, 5, 6\]$"
    ):
        Design.from_degrees([1, 2, 3, 4, 5, 6])


def test_from_degrees_bounds_are_inclusive():
    lo = [BOUNDS_DEG[n][0] for n in ("a0x", "a0y", "a1", "a2", "a3")]
    hi = [BOUNDS_DEG[n][1] for n in ("a0x", "a0y", "a1", "a2", "a3")]
    assert Design.from_degrees(lo).degrees() == pytest.approx(lo)
    assert Design.from_degrees(hi).degrees() == pytest.approx(hi)
    with pytest.raises(ValueError, match=r"^design a0y=-0\.001 deg is outside Table 2's bounds \[0, 45\]$"):
        Design.from_degrees([0, -0.001, 90, 90, 0])
    with pytest.raises(ValueError, match=r"^design a3=0\.5 deg is outside Table 2's bounds \[-60, 0\]$"):
        Design.from_degrees([0, 0, 90, 90, 0.5])
    # the radians hint needs all five within +-pi
    with pytest.raises(ValueError, match=r"bounds \[20, 160\]; all five values lie within \+-pi") as exc:
        Design.from_degrees([1.2, 0.5, 1.1, 1.2, -0.4])
    assert "a1=1.1 deg" in str(exc.value)
    with pytest.raises(ValueError, match=r"bounds \[20, 160\]$"):
        Design.from_degrees([3.2, 0.5, 1.1, 1.2, -0.4])
    with pytest.raises(
        ValueError, match=r"; all five values lie within \+-pi, so they look like radians: give degrees$"
    ):
        Design.from_degrees([math.pi, 0.5, 1.1, 1.2, -0.4])  # pi itself is within +-pi
    far = Design.from_degrees([100, -10, 170, 10, 30], check_bounds=False)
    assert far.degrees() == pytest.approx([100, -10, 170, 10, 30])


def test_design_as_arrays_and_degrees():
    d = Design.from_degrees(BEST_DEG)
    np.testing.assert_allclose(d.as_array(), np.radians(BEST_DEG), rtol=0, atol=0)
    assert d.as_dict_deg() == {"a0x": 71.5, "a0y": 32.3, "a1": 63.8, "a2": 71.1, "a3": -25.7}  # rounded to 1e-10
    assert Design(0.1, 0.2, 0.3, 0.4, 0.5).as_dict_deg()["a0x"] == round(math.degrees(0.1), 10)


def test_design_grid_by_hand():
    from exoopt.exo.design import design_grid_size

    # at 10 deg: 14 a0x values (-45 .. 85), 5 a0y (0 .. 40), 15 a1 and a2 (20 .. 160), 7 a3 (-60 .. 0)
    assert design_grid_size() == design_grid_size(10.0) == 14 * 5 * 15 * 15 * 7 == 110_250
    assert len(design_grid()) == 110_250
    # at 1 deg: 136 a0x values, 46 a0y, 141 a1 and a2, 61 a3
    assert design_grid_size(1.0) == 136 * 46 * 141 * 141 * 61
    G = design_grid(30.0)
    # a0x -45 .. 75 (5), a0y 0, 30 (2), a1 and a2 20 .. 140 (5 each), a3 -60, -30, 0 (3)
    assert G.shape == (750, 5) == (design_grid_size(30.0), 5)
    np.testing.assert_array_equal(G[0], [-45, 0, 20, 20, -60])
    np.testing.assert_array_equal(G[1], [-45, 0, 20, 20, -30])  # the last parameter varies fastest
    np.testing.assert_array_equal(G[-1], [75, 30, 140, 140, 0])
    for bad in (0.0, -5.0, float("nan"), float("inf")):
        for f in (design_grid, design_grid_size):
            with pytest.raises(ValueError, match=rf"^grid step {bad} must be a positive number of degrees$"):
                f(bad)

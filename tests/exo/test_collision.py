"""The sphere-region collision model's parameters: directions, validation, radii, record."""

import math

import numpy as np
import pytest

from exoopt.exo import CollisionModel
from exoopt.exo.collision import FITTED, direction_from_angles


def test_direction_from_angles_by_hand():
    np.testing.assert_allclose(direction_from_angles(0, 0), (1, 0, 0), atol=1e-16)
    np.testing.assert_allclose(direction_from_angles(90, 0), (0, 1, 0), atol=1e-16)
    np.testing.assert_allclose(direction_from_angles(0, 90), (0, 0, 1), atol=1e-16)
    np.testing.assert_allclose(direction_from_angles(180, -30), (-math.sqrt(3) / 2, 0, -0.5), atol=1e-15)
    np.testing.assert_allclose(
        direction_from_angles(-45, 60), (0.5 / math.sqrt(2), -0.5 / math.sqrt(2), math.sqrt(3) / 2)
    )


def test_fitted_defaults_as_documented():
    m = CollisionModel()
    assert (m.arm_radius_deg, m.torso_radius_deg, m.enabled) == (50.0887, 44.3068, True)
    # the arc runs from azimuth 192.1968 deg, elevation 4.2494 deg to 206.0549 deg, -86.8293 deg
    for v, (az, el) in ((m.torso_a, (192.1968, 4.2494)), (m.torso_b, (206.0549, -86.8293))):
        assert math.degrees(math.atan2(v[1], v[0])) % 360 == pytest.approx(az)
        assert math.degrees(math.asin(v[2])) == pytest.approx(el)
    assert m.torso_a == FITTED["torso_a"]


def test_torso_ends_are_stored_as_unit_float_tuples():
    m = CollisionModel(torso_a=(0, 0, -3), torso_b=[2, 0, 0])
    assert m.torso_a == (0.0, 0.0, -1.0) and m.torso_b == (1.0, 0.0, 0.0)
    assert all(type(x) is float for x in m.torso_a + m.torso_b)
    # nearly but not quite coincident ends are accepted
    CollisionModel(torso_a=(1, 0, 0), torso_b=(1, 1e-5, 0))
    # the refusal starts beyond |a . b| = 1 - 1e-12: these ends are exactly that far apart
    edge = CollisionModel(torso_a=(1, 0, 0), torso_b=(0.999999999999, 1.4141979198682754e-06, 0.0))
    assert float(np.dot(edge.torso_a, edge.torso_b)) == 1.0 - 1e-12
    with pytest.raises(ValueError, match="coincide or are antipodal"):
        CollisionModel(torso_a=(1, 0, 0), torso_b=(-1, 1e-7, 0))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"torso_a": (1, 0)}, r"^collision torso_a=\(1, 0\) is not a finite 3-vector$"),
        ({"torso_b": (1, 0, float("nan"))}, r"^collision torso_b=\(1, 0, nan\) is not a finite 3-vector$"),
        ({"torso_a": (1, 0, float("inf"))}, r"^collision torso_a=\(1, 0, inf\) is not a finite 3-vector$"),
        ({"torso_a": (0, 0, 0)}, r"^collision torso_a=\(0, 0, 0\) is the zero vector$"),
        ({"torso_b": (0.0, 0.0, 0.0)}, r"^collision torso_b=\(0.0, 0.0, 0.0\) is the zero vector$"),
        (
            {"torso_a": (1, 0, 0), "torso_b": (2, 0, 0)},
            r"^collision torso_a=\(1, 0, 0\) and torso_b=\(2, 0, 0\) coincide or are antipodal$",
        ),
        ({"torso_a": (0, 1, 0), "torso_b": (0, -1, 0)}, "coincide or are antipodal"),
        ({"arm_radius_deg": 90.0}, r"^collision arm_radius_deg=90.0 must be in \[0, 90\) degrees$"),
        ({"arm_radius_deg": -0.5}, r"^collision arm_radius_deg=-0.5 must be in \[0, 90\) degrees$"),
        ({"torso_radius_deg": 90.0}, r"^collision torso_radius_deg=90.0 must be in \[0, 90\) degrees$"),
        ({"torso_radius_deg": float("nan")}, r"^collision torso_radius_deg=nan must be in \[0, 90\) degrees$"),
        ({"torso_radius_deg": -1e-9}, "torso_radius_deg"),
    ],
)
def test_bad_parameters_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        CollisionModel(**kwargs)


def test_radius_edges_accepted():
    m = CollisionModel(arm_radius_deg=0.0, torso_radius_deg=89.999)
    assert m.arm_radius == 0.0 and m.torso_radius == pytest.approx(math.pi / 2 * 89.999 / 90)


def test_radii_in_radians_with_clearance():
    m = CollisionModel(30.0, (0, 0, -1), (-1, 0, 0), 10.0)
    assert m.arm_radius == pytest.approx(math.pi / 6) and m.torso_radius == pytest.approx(math.pi / 18)
    assert m.radii() == pytest.approx((math.pi / 6, math.pi / 18))
    assert m.radii(0.1) == pytest.approx((math.pi / 6 + 0.1, math.pi / 18 + 0.1))


def test_clearance_checks():
    m = CollisionModel(arm_radius_deg=50.0, torso_radius_deg=60.0)
    m.check_clearance(0.0)
    m.check_clearance(29.999)
    for bad, message in (
        (-0.1, r"^clearance_deg -0.1 must be a finite number >= 0$"),
        (float("nan"), r"^clearance_deg nan must be a finite number >= 0$"),
        (float("inf"), r"^clearance_deg inf must be a finite number >= 0$"),
        (30.0, r"^clearance_deg 30.0 plus collision torso_radius_deg=60.0 must stay below 90 degrees$"),
    ):
        with pytest.raises(ValueError, match=message):
            m.check_clearance(bad)
    with pytest.raises(ValueError, match=r"^clearance_deg 40.0 plus collision arm_radius_deg=50.0 must stay below"):
        m.check_clearance(40.0)
    with pytest.raises(ValueError, match=r"arm_radius_deg=70\.0"):
        CollisionModel(arm_radius_deg=70.0, torso_radius_deg=10.0).check_clearance(20.0)


def test_to_dict():
    m = CollisionModel(30.0, (0, 0, -2), (-1, 0, 0), 10.0, enabled=False)
    assert m.to_dict() == {
        "enabled": False,
        "arm_radius_deg": 30.0,
        "torso_a": [0.0, 0.0, -1.0],
        "torso_b": [-1.0, 0.0, 0.0],
        "torso_radius_deg": 10.0,
    }
    assert CollisionModel(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in m.to_dict().items()}) == m

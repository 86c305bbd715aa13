"""Task regions: the azimuth/elevation box of the elbow direction and recorded orientations."""

import math

import numpy as np
import pytest

from exoopt.exo.tasks import FULL, TASK_A, TASK_B, TASKS, DirectionRegion, RecordedRegion
from exoopt.rotations import matrix_from_quaternion, quaternion_from_matrix, rot_x, rot_y, rot_z
from exoopt.sampling import random_rotations


def _elbow_at(az_deg, el_deg):
    """A humerus orientation whose elbow direction -R[:, 2] has the given azimuth and elevation."""
    az, el = math.radians(az_deg), math.radians(el_deg)
    e = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    z = -e
    x = np.cross([0.3, -0.2, 0.9], z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=1)


def test_box_membership_by_hand():
    R = np.stack([_elbow_at(az, el) for az, el in ((0, 0), (35, -20), (70, 10), (71, 0), (-1, 0), (120, 80))])
    np.testing.assert_array_equal(TASK_A.contains(R), [True, True, True, False, False, False])
    np.testing.assert_array_equal(TASK_B.contains(R), [False, False, True, True, False, True])
    assert FULL.contains(R).all()
    up = DirectionRegion("up", elevation_deg=(0.0, 90.0))
    np.testing.assert_array_equal(up.contains(R), [True, False, True, True, True, True])
    # both ends of both ranges are inside
    edge = DirectionRegion("edge", azimuth_deg=(35.0, 70.0), elevation_deg=(-20.0, 10.0))
    np.testing.assert_array_equal(edge.contains(R), [False, True, True, False, False, False])
    assert edge.contains(R[1]) and not edge.contains(R[0])  # one orientation, shape (3, 3)


def test_box_exact_edges_are_inside():
    # arm hanging, then raised laterally: elbow straight down (elevation -90) and lateral (0, 0)
    down = np.eye(3)  # elbow -z
    lateral = np.array([[0.0, 0, -1], [0, 1, 0], [1, 0, 0]])  # -R[:, 2] = +x exactly
    assert DirectionRegion("floor", elevation_deg=(-90.0, -90.0)).contains(down)
    assert DirectionRegion("lat", azimuth_deg=(0.0, 0.0), elevation_deg=(0.0, 0.0)).contains(lateral)
    assert not DirectionRegion("lat", azimuth_deg=(1e-9, 1.0)).contains(lateral)


def test_named_tasks():
    assert TASKS == {"full": FULL, "A": TASK_A, "B": TASK_B}
    assert (TASK_A.azimuth_deg, TASK_B.azimuth_deg) == ((0.0, 70.0), (70.0, 180.0))
    assert FULL.azimuth_deg == (-180.0, 180.0) and FULL.elevation_deg == (-90.0, 90.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"azimuth_deg": (10.0, 5.0)}, r"^task azimuth range \(10.0, 5.0\) must satisfy -180 <= lo <= hi <= 180$"),
        ({"azimuth_deg": (-181.0, 5.0)}, r"^task azimuth range \(-181.0, 5.0\)"),
        ({"azimuth_deg": (0.0, 180.5)}, r"^task azimuth range \(0.0, 180.5\)"),
        ({"azimuth_deg": (float("nan"), 5.0)}, r"^task azimuth range \(nan, 5.0\)"),
        ({"azimuth_deg": (0.0, float("inf"))}, r"^task azimuth range \(0.0, inf\)"),
        ({"elevation_deg": (10.0, 5.0)}, r"^task elevation range \(10.0, 5.0\) must satisfy -90 <= lo <= hi <= 90$"),
        ({"elevation_deg": (-90.5, 5.0)}, r"^task elevation range \(-90.5, 5.0\)"),
        ({"elevation_deg": (0.0, 91.0)}, r"^task elevation range \(0.0, 91.0\)"),
        ({"elevation_deg": (float("nan"), 5.0)}, r"^task elevation range \(nan, 5.0\)"),
        ({"elevation_deg": (0.0, float("nan"))}, r"^task elevation range \(0.0, nan\)"),
        ({"azimuth_deg": (float("-inf"), 0.0)}, "azimuth"),
        ({"elevation_deg": (float("-inf"), 0.0)}, "elevation"),
    ],
)
def test_box_refuses_bad_ranges(kwargs, message):
    with pytest.raises(ValueError, match=message):
        DirectionRegion("bad", **kwargs)


def test_box_edges_of_the_valid_ranges_accepted():
    DirectionRegion("all", azimuth_deg=(-180.0, 180.0), elevation_deg=(-90.0, 90.0))
    DirectionRegion("point", azimuth_deg=(180.0, 180.0), elevation_deg=(90.0, 90.0))
    DirectionRegion("low", azimuth_deg=(-180.0, -180.0), elevation_deg=(-90.0, -90.0))


def test_recorded_region_by_rotation_angle():
    rec = np.array([[1.0, 0.0, 0.0, 0.0]])  # identity
    region = RecordedRegion("rec", rec, radius_deg=20.0)
    # rotations about three axes by known angles, and the same rotation by -q
    R = np.stack([rot_x(np.radians(19.9)), rot_z(np.radians(-20.1)), rot_y(np.radians(5.0)), np.eye(3)])
    np.testing.assert_array_equal(region.contains(R), [True, False, True, True])
    assert region.contains(rot_x(np.radians(19.9)))  # one orientation
    # a quaternion and its negative are one rotation
    q = quaternion_from_matrix(rot_x(np.radians(10.0)))
    assert RecordedRegion("neg", -q[None], radius_deg=10.5).contains(np.eye(3)[None])[0]
    assert not RecordedRegion("neg", -q[None], radius_deg=9.5).contains(np.eye(3)[None])[0]
    # default radius 10 degrees
    assert RecordedRegion("d", rec).radius_deg == 10.0
    np.testing.assert_array_equal(
        RecordedRegion("d", rec).contains(np.stack([rot_x(np.radians(9.9)), rot_x(np.radians(10.1))])), [True, False]
    )


def test_recorded_region_nearest_of_many():
    q = random_rotations(500, seed=3)
    rec = q[:5]
    R = matrix_from_quaternion(q)
    got = RecordedRegion("many", rec, radius_deg=40.0).contains(R)
    # the rotation angle between unit quaternions p, q is 2 acos(|p . q|), here to the nearest recorded one
    ang = 2 * np.degrees(np.arccos(np.clip(np.abs(q @ rec.T), 0, 1))).min(axis=1)
    np.testing.assert_array_equal(got, ang <= 40.0)
    assert 0 < got.mean() < 1


def test_box_elevation_of_rounded_matrices_at_the_poles():
    # a rotation matrix rounded so that the elbow component passes -1 or +1 by one ulp still has
    # its elbow straight down (or up): elevation -90 (or 90), not NaN
    past = np.nextafter(1.0, 2.0)
    down = np.diag([1.0, 1.0, past])  # elbow -R[:, 2]: z component -past
    up = np.diag([1.0, -1.0, -past])  # z component +past
    assert DirectionRegion("floor", elevation_deg=(-90.0, -80.0)).contains(down)
    assert DirectionRegion("top", elevation_deg=(80.0, 90.0)).contains(up)


def test_recorded_region_radius_is_inclusive():
    rec = np.array([[1.0, 0.0, 0.0, 0.0]])
    assert RecordedRegion("zero", rec, radius_deg=0.0).contains(np.eye(3)[None])[0]
    assert not RecordedRegion("zero", rec, radius_deg=0.0).contains(rot_x(np.radians(1.0))[None])[0]

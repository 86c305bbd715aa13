import casadi as ca
import numpy as np
import pytest

from exoopt.ops import CASADI
from exoopt.spherical import arc_distance


def _brute(p, a, b, n=20001):
    w = np.arccos(np.clip(a @ b, -1, 1))
    t = np.linspace(0, 1, n)
    perp = b - (a @ b) * a
    perp /= np.linalg.norm(perp)
    arc = np.cos(t * w)[:, None] * a + np.sin(t * w)[:, None] * perp
    return np.min(np.arccos(np.clip(arc @ p, -1, 1)), axis=0)


def test_arc_distance_by_hand():
    a, b = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    p = np.array([[0, 0, 1.0], [1, 1, 0], [-1, 0, 0], [0.0, -1, 0]]).T
    p = p / np.linalg.norm(p, axis=0)
    np.testing.assert_allclose(arc_distance(p, a, b), [np.pi / 2, 0, np.pi / 2, np.pi / 2], atol=1e-12)


def test_arc_distance_against_brute_force():
    rng = np.random.default_rng(3)
    for _ in range(10):
        a, b = rng.standard_normal((2, 3))
        a /= np.linalg.norm(a)
        b /= np.linalg.norm(b)
        p = rng.standard_normal((3, 200))
        p /= np.linalg.norm(p, axis=0)
        np.testing.assert_allclose(arc_distance(p, a, b), _brute(p, a, b), atol=2e-4)


def test_arc_distance_symbolic():
    rng = np.random.default_rng(4)
    a, b = np.array([0.0, 0, -1]), np.array([-1.0, 0.2, 0])
    b /= np.linalg.norm(b)
    x = ca.SX.sym("p", 3)
    f = ca.Function("d", [x], [arc_distance(x, a, b, CASADI)])
    p = rng.standard_normal((3, 100))
    p /= np.linalg.norm(p, axis=0)
    np.testing.assert_allclose([float(f(p[:, i])) for i in range(100)], arc_distance(p, a, b), atol=1e-12)


def test_degenerate_arc():
    with pytest.raises(ValueError, match="antipodal"):
        arc_distance(np.array([[1.0], [0.0], [0.0]]), [1, 0, 0], [-1, 0, 0])

"""The constraint object and the ordered set: satisfaction at the boundary, names, groups, margins."""

import numpy as np
import pytest

from exoopt.constraints import Constraint, ConstraintSet
from exoopt.ops import CASADI, NUMPY


def _take(key):
    """A margin that reads one entry of a dict standing in for the geometry."""

    def margin(g, ops):
        return np.asarray(g[key], float)

    return margin


def test_constraint_defaults():
    c = Constraint("c", "user", _take("x"))
    assert (c.unit, c.strict, c.scale, c.description) == ("rad", False, 1.0, "")


def test_evaluate_passes_numpy_unless_told():
    seen = []

    def margin(g, ops):
        seen.append(ops)
        return g

    c = Constraint("c", "user", margin)
    assert c.evaluate(3.0) == 3.0
    assert c.evaluate(4.0, CASADI) == 4.0
    assert seen == [NUMPY, CASADI]


def test_satisfied_at_the_boundary():
    g = np.array([-1.0, -1e-300, 0.0, 1e-300, 2.0])
    np.testing.assert_array_equal(Constraint("c", "u", _take("x")).satisfied(g), [False, False, True, True, True])
    np.testing.assert_array_equal(
        Constraint("c", "u", _take("x"), strict=True).satisfied(g), [False, False, False, True, True]
    )


def _set():
    return ConstraintSet(
        [
            Constraint("a1", "A", _take("a1")),
            Constraint("b1", "B", _take("b1"), strict=True),
            Constraint("a2", "A", _take("a2")),
            Constraint("c1", "C", _take("c1")),
        ]
    )


def test_set_is_an_ordered_sequence():
    cs = _set()
    assert len(cs) == 4 and cs[0].name == "a1" and cs[-1].name == "c1"
    assert [c.name for c in cs] == cs.names == ["a1", "b1", "a2", "c1"]
    assert cs.groups == ["A", "B", "C"]  # first appearance, a group named once
    with pytest.raises(ValueError, match=r"^duplicate constraint names in \['a', 'b', 'a'\]$"):
        ConstraintSet([Constraint(n, "g", _take(n)) for n in ("a", "b", "a")])


def test_with_and_without():
    cs = _set()
    more = cs.with_constraint(Constraint("d1", "D", _take("d1")))
    assert more.names == ["a1", "b1", "a2", "c1", "d1"] and cs.names == ["a1", "b1", "a2", "c1"]
    assert cs.without_group("A").names == ["b1", "c1"]
    assert cs.without_group("Z").names == cs.names
    with pytest.raises(ValueError, match="duplicate"):
        cs.with_constraint(Constraint("a1", "D", _take("a1")))


def test_margins_and_group_satisfied():
    cs = _set()
    geo = {"a1": [1.0, 0.0, -1.0, 1.0], "a2": [1.0, 1.0, 1.0, -0.5], "b1": [0.0, 1.0, 1.0, 1.0], "c1": [0.0] * 4}
    m = cs.margins(geo)
    assert list(m) == ["a1", "b1", "a2", "c1"]
    np.testing.assert_array_equal(m["a2"], geo["a2"])
    ok = cs.group_satisfied(m)
    assert list(ok) == ["A", "B", "C"]
    # group A holds where both its constraints do; B is strict, so its zero fails
    np.testing.assert_array_equal(ok["A"], [True, True, False, False])
    np.testing.assert_array_equal(ok["B"], [False, True, True, True])
    np.testing.assert_array_equal(ok["C"], [True] * 4)
    # margins given as lists are read as arrays
    assert cs.group_satisfied({k: list(v) for k, v in m.items()})["A"].tolist() == [True, True, False, False]


def test_margins_pass_the_ops_given():
    seen = []

    def margin(g, ops):
        seen.append(ops)
        return g

    cs = ConstraintSet([Constraint("a", "A", margin), Constraint("b", "B", margin)])
    assert cs.margins(1.0) == {"a": 1.0, "b": 1.0}
    cs.margins(2.0, CASADI)
    assert seen == [NUMPY, NUMPY, CASADI, CASADI]

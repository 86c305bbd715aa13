"""Constraints of the bad-input corpus: each is wrong in one way (never imported by exoopt itself)."""


def nan_margin(g, ops):
    """A margin that is NaN at every sample."""
    return ops.comp(g.z1, 2) * float("nan")


def wrong_shape(g, ops):
    """A margin of the wrong shape (three numbers whatever the samples)."""
    return [0.0, 1.0, 2.0]


def raises(g, ops):
    """A margin that raises."""
    raise RuntimeError("this constraint fails")

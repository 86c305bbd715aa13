"""A constraint module that exits when imported (the bad-input corpus)."""

import sys

sys.exit(3)


def f(g, ops):
    return ops.comp(g.z1, 2)

"""A user's own per-sample constraint, for problem files: ``constraints = ["my_constraints:joint2_below_cap"]``.

A constraint is one margin function ``g(geometry, ops) >= 0``, written once with ``ops`` so that
exoopt evaluates it on numpy arrays (counting, the GA) and on CasADi symbols (IPOPT) alike.
"""

import numpy as np


def joint2_below_cap(g, ops):
    """Angle (rad) between joint 2's axis z1 and the superior direction, less 30 deg."""
    return ops.acos(ops.comp(g.z1, 2)) - np.radians(30.0)


if __name__ == "__main__":
    print(joint2_below_cap.__doc__)

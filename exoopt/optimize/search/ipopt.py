"""What every IPOPT refinement shares: the return statuses that count as a converged solve."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


#: IPOPT return statuses that count as a converged solve.
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def certifies(statuses: list[str], feasible: bool) -> bool:
    """Whether an exchange method's solves certify its design: a feasible final design and at
    least one solve that IPOPT reports as ``Solve_Succeeded`` (the acceptable level is not enough)."""
    return bool(feasible) and "Solve_Succeeded" in statuses

"""Design parameters of the 3R exoskeleton (seed 000 Table 2)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

#: Parameter names in Table 2's order.
PARAMETER_NAMES = ("a0x", "a0y", "a1", "a2", "a3")
#: Table 2 bounds (degrees), ``name -> (lower, upper)``.
BOUNDS_DEG: dict[str, tuple[float, float]] = {
    "a0x": (-45.0, 90.0),
    "a0y": (0.0, 45.0),
    "a1": (20.0, 160.0),
    "a2": (20.0, 160.0),
    "a3": (-60.0, 0.0),
}


@dataclass(frozen=True)
class Design:
    """One exoskeleton design ``DP = {a0x, a0y, a1, a2, a3}``, stored in radians.

    Build it from degrees with :meth:`from_degrees`, which checks Table 2's bounds.
    """

    a0x: float
    a0y: float
    a1: float
    a2: float
    a3: float

    @classmethod
    def from_degrees(cls, values: Sequence[float | str], check_bounds: bool = True) -> Design:
        """Design from five angles in degrees, Table 2's order (numbers or numeric strings).

        Raises
        ------
        ValueError
            Not five numbers, a NaN or infinite value, or (with ``check_bounds``) a
            value outside Table 2's bounds; the message names the value.
        """
        vals = list(values)
        if len(vals) != 5:
            raise ValueError(f"design needs five angles a0x,a0y,a1,a2,a3 (degrees), got {len(vals)}: {vals}")
        out = []
        for name, v in zip(PARAMETER_NAMES, vals, strict=True):
            try:
                x = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"design {name}={v!r} is not a number") from None
            if not math.isfinite(x):
                raise ValueError(f"design {name}={v} is not finite")
            lo, hi = BOUNDS_DEG[name]
            if check_bounds and not lo <= x <= hi:
                raise ValueError(f"design {name}={x:g} deg is outside Table 2's bounds [{lo:g}, {hi:g}]")
            out.append(math.radians(x))
        return cls(*out)

    def as_array(self) -> NDArray[np.float64]:
        """``[a0x, a0y, a1, a2, a3]`` in radians, shape (5,)."""
        return np.array([self.a0x, self.a0y, self.a1, self.a2, self.a3])

    def degrees(self) -> list[float]:
        """The five angles in degrees, Table 2's order."""
        return [math.degrees(v) for v in self.as_array()]

    def as_dict_deg(self) -> dict[str, float]:
        return dict(zip(PARAMETER_NAMES, (round(v, 10) for v in self.degrees()), strict=True))


def design_grid(step_deg: float = 10.0) -> NDArray[np.float64]:
    """The exhaustive grid of seed 000 §4.1: each parameter from its lower bound in ``step_deg``
    steps up to its upper bound; shape ``(m, 5)`` in degrees (110,250 designs at 10 deg)."""
    if not (math.isfinite(step_deg) and step_deg > 0):
        raise ValueError(f"grid step {step_deg} must be a positive number of degrees")
    axes = [np.arange(BOUNDS_DEG[n][0], BOUNDS_DEG[n][1] + 1e-9, step_deg) for n in PARAMETER_NAMES]
    return np.array(list(itertools.product(*axes)), float)

"""The constraint object: a named, unit-carrying per-sample margin.

A [`Constraint`][exoopt.constraints.Constraint] wraps one definition ``margin(geometry, ops) -> g`` that is
satisfied when ``g >= 0`` (or ``g > 0`` when ``strict``). The same definition is
evaluated numerically (``ops=NUMPY``, vectorised over samples) and symbolically
(``ops=CASADI``) for derivatives and IPOPT; exoopt's fast counting kernel is
tested against it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from exoopt.ops import NUMPY, Ops


@dataclass(frozen=True)
class Constraint:
    """One per-sample margin.

    Attributes
    ----------
    name : str
        Unique name, used in every count, failure reason and solver residual.
    group : str
        Failure class it belongs to (``"reach"``, ``"collision"``, ``"singularity"``
        or a user group); evaluation counts failures per group, in group order.
    margin : callable
        ``margin(geometry, ops) -> g``; ``geometry`` is an [`ExoGeometry`][exoopt.exo.ExoGeometry].
    unit : str
        Unit of the margin (``"rad"`` or ``"1"``).
    strict : bool
        Satisfied when ``g > 0`` if True, ``g >= 0`` otherwise.
    scale : float
        Typical magnitude, for scaling NLP residuals.
    """

    name: str
    group: str
    margin: Callable[[Any, Ops], Any]
    unit: str = "rad"
    strict: bool = False
    scale: float = 1.0
    description: str = ""

    def evaluate(self, geometry: Any, ops: Ops = NUMPY) -> Any:
        return self.margin(geometry, ops)

    def satisfied(self, g: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Boolean satisfaction of numeric margins ``g``."""
        return g > 0.0 if self.strict else g >= 0.0


class ConstraintSet(Sequence[Constraint]):
    """An ordered collection of constraints with unique names."""

    def __init__(self, constraints: Sequence[Constraint]):
        names = [c.name for c in constraints]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate constraint names in {names}")
        self._items = tuple(constraints)

    def __getitem__(self, i: int) -> Constraint:  # type: ignore[override]
        return self._items[i]

    def __len__(self) -> int:
        return len(self._items)

    def __iter__(self) -> Iterator[Constraint]:
        return iter(self._items)

    @property
    def names(self) -> list[str]:
        return [c.name for c in self._items]

    @property
    def groups(self) -> list[str]:
        """Groups in first-appearance order (the order of exclusive failure counts)."""
        out: list[str] = []
        for c in self._items:
            if c.group not in out:
                out.append(c.group)
        return out

    def with_constraint(self, constraint: Constraint) -> ConstraintSet:
        """A new set with ``constraint`` appended."""
        return ConstraintSet([*self._items, constraint])

    def without_group(self, group: str) -> ConstraintSet:
        return ConstraintSet([c for c in self._items if c.group != group])

    def margins(self, geometry: Any, ops: Ops = NUMPY) -> dict[str, Any]:
        """Every margin by name."""
        return {c.name: c.evaluate(geometry, ops) for c in self._items}

    def group_satisfied(self, margins: dict[str, NDArray[np.float64]]) -> dict[str, NDArray[np.bool_]]:
        """Per group, whether all its margins are satisfied (numeric margins)."""
        out: dict[str, NDArray[np.bool_]] = {}
        for c in self._items:
            ok = c.satisfied(np.asarray(margins[c.name]))
            out[c.group] = ok if c.group not in out else out[c.group] & ok
        return out

"""Array back-ends that let one formula run on numbers and on CasADi symbols.

Every constraint in exoopt is written once against the small interface below.
`NumpyOps` evaluates it on float arrays, vectorised over samples (vectors
have shape ``(3, ...)``); `CasadiOps` evaluates it on CasADi ``SX``/``MX``
expressions (vectors are ``3x1`` columns), which is the symbolic source of truth
used for derivatives and IPOPT.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np


class NumpyOps:
    """Numerical back-end over ``numpy`` arrays; vectors are arrays of shape ``(3, ...)``."""

    name = "numpy"
    sin = staticmethod(np.sin)
    cos = staticmethod(np.cos)
    sqrt = staticmethod(np.sqrt)
    fabs = staticmethod(np.abs)
    atan2 = staticmethod(np.arctan2)
    minimum = staticmethod(np.minimum)
    maximum = staticmethod(np.maximum)

    @staticmethod
    def acos(x: Any) -> Any:
        return np.arccos(np.clip(x, -1.0, 1.0))

    @staticmethod
    def asin(x: Any) -> Any:
        return np.arcsin(np.clip(x, -1.0, 1.0))

    @staticmethod
    def where(cond: Any, a: Any, b: Any) -> Any:
        return np.where(cond, a, b)

    @staticmethod
    def vec(x: Any, y: Any, z: Any) -> Any:
        x, y, z = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), np.asarray(z, float))
        return np.stack([x, y, z])

    @staticmethod
    def dot(u: Any, v: Any) -> Any:
        return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]

    @staticmethod
    def cross(u: Any, v: Any) -> Any:
        return np.stack(
            [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ]
        )

    @staticmethod
    def comp(u: Any, i: int) -> Any:
        return u[i]


class CasadiOps:
    """Symbolic back-end over CasADi expressions; vectors are ``3x1`` columns."""

    name = "casadi"
    sin = staticmethod(ca.sin)
    cos = staticmethod(ca.cos)
    sqrt = staticmethod(ca.sqrt)
    fabs = staticmethod(ca.fabs)
    atan2 = staticmethod(ca.atan2)
    minimum = staticmethod(ca.fmin)
    maximum = staticmethod(ca.fmax)

    @staticmethod
    def acos(x: Any) -> Any:
        return ca.acos(ca.fmin(ca.fmax(x, -1.0), 1.0))

    @staticmethod
    def asin(x: Any) -> Any:
        return ca.asin(ca.fmin(ca.fmax(x, -1.0), 1.0))

    @staticmethod
    def where(cond: Any, a: Any, b: Any) -> Any:
        return ca.if_else(cond, a, b)

    @staticmethod
    def vec(x: Any, y: Any, z: Any) -> Any:
        return ca.vertcat(x, y, z)

    @staticmethod
    def dot(u: Any, v: Any) -> Any:
        return ca.dot(u, v)

    @staticmethod
    def cross(u: Any, v: Any) -> Any:
        return ca.cross(u, v)

    @staticmethod
    def comp(u: Any, i: int) -> Any:
        return u[i]


Ops = NumpyOps | CasadiOps
NUMPY = NumpyOps()
CASADI = CasadiOps()

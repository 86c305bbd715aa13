"""IPOPT plumbing of the exoskeleton's refinements.

Used by `exoopt.optimize.exo.refine` and `exoopt.optimize.exo.refine_hard`. The records of
solves and starts, the solver options, the checks of the inputs and the normalised slack
functions over the per-sample margins.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


CountFn = Callable[[Array], NDArray[np.int64]]


#: Default floor (normalised by ``scales``) on every margin: makes the strict margins
#: (``reach``, ``singularity``: satisfied when > 0) strict inside the NLP and costs the
#: others a negligible 1e-6.
DEFAULT_FLOOR = 1e-6


#: Link angles (rad) at which margins are evaluated, and then discarded, where the gate fails.
SAFE_A12 = math.pi / 2


@dataclass
class SolveRecord:
    """One IPOPT solve.

    Attributes
    ----------
    start : int
        Index of the start (row of ``x0s``).
    stage : int
        Temperature index (`refine_rom()`) or exchange round, from 0
        (`refine_hard()`).
    status : str
        IPOPT's ``stats()['return_status']`` (or ``"exception: ..."`` if CasADi raised).
    success : bool
        ``status`` in `SUCCESS_STATUSES`.
    iterations : int
    seconds : float
        Wall time of the solve (s).
    objective : float
        NLP objective at IPOPT's returned point (surrogate or ``f``).
    n_active : int
        Samples in the NLP.
    temperature : float or None
        `refine_rom()` only (normalised-margin units).
    n_reached : int or None
        Exact count of the returned design (`refine_rom()`).
    n_violated : int or None
        Required samples the returned design violates (`refine_hard()`).
    accepted : bool
        Whether the returned design became the start's incumbent.
    """

    start: int
    stage: int
    status: str
    success: bool
    iterations: int
    seconds: float
    objective: float
    n_active: int
    temperature: float | None = None
    n_reached: int | None = None
    n_violated: int | None = None
    accepted: bool = False


@dataclass
class StartRecord:
    """Outcome of one start.

    Attributes
    ----------
    x0 : ndarray, shape (5,)
        The start (rad), clipped into the bounds.
    x : ndarray, shape (5,)
        The start's incumbent at the end (rad).
    objective0, objective : float
        Objective at ``x0`` and at ``x`` (`refine_rom()`: the exact count).
    n_reached0, n_reached : int or None
        Exact count at ``x0`` and ``x`` (`refine_rom()`).
    n_violated0, n_violated : int or None
        Violated required samples at ``x0`` and ``x`` (`refine_hard()`).
    feasible : bool
    rounds : int
        Exchange rounds (`refine_hard()`) or temperature stages run.
    active_sizes : list of int
        Samples in each solve's NLP.
    statuses : list of str
        IPOPT status of each solve.
    """

    x0: Array
    x: Array
    objective0: float
    objective: float
    feasible: bool
    n_reached0: int | None = None
    n_reached: int | None = None
    n_violated0: int | None = None
    n_violated: int | None = None
    rounds: int = 0
    active_sizes: list[int] = field(default_factory=list)
    statuses: list[str] = field(default_factory=list)


@dataclass
class RefineResult:
    """Best refined design over all starts.

    Attributes
    ----------
    x : ndarray, shape (5,)
        Best design (rad): largest exact count (`refine_rom()`), or the feasible
        design with the smallest objective (`refine_hard()`; if no start is
        feasible, the one with the fewest violated samples).
    objective : float
        `refine_rom()`: the exact count ``n_reached``; `refine_hard()`: ``f(x)``.
    n_reached : int
        Exact number of reached samples (`refine_rom()`: by ``count``;
        `refine_hard()`: required samples satisfying every margin and floor).
    feasible : bool
        `refine_rom()`: always True (designs stay in the bounds);
        `refine_hard()`: no required sample violated, checked numerically on all.
    n_violated : int or None
        `refine_hard()`: required samples ``x`` violates.
    start : int
        Index of the start that gave ``x``.
    starts : list of StartRecord
    solves : list of SolveRecord
    n_solves : int
    seconds : float
        Wall time of the whole call (s).
    """

    x: Array
    objective: float
    n_reached: int
    feasible: bool
    n_violated: int | None
    start: int
    starts: list[StartRecord]
    solves: list[SolveRecord]
    n_solves: int
    seconds: float

    @property
    def statuses(self) -> list[str]:
        """IPOPT status of every solve, in order."""
        return [s.status for s in self.solves]


def ipopt_options(max_iter: int, tol: float, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    ipopt: dict[str, Any] = {
        "print_level": 0,
        "sb": "yes",
        "max_iter": int(max_iter),
        "tol": float(tol),
        "hessian_approximation": "limited-memory",
    }
    if extra:
        ipopt.update(extra)
    return {"ipopt": ipopt, "print_time": False, "error_on_fail": False}


def prepare(
    margins: ca.Function, scales: ArrayLike, cols: ArrayLike, lower: ArrayLike, upper: ArrayLike, x0s: ArrayLike
) -> tuple[int, Array, Array, Array, Array, Array]:
    if margins.n_in() != 3 or margins.size1_in(0) != 5 or margins.size1_in(1) != 3 or margins.size1_in(2) != 3:
        raise ValueError(f"margins must map (design[5], col1[3], col3[3]) -> margins[m], got {margins}")
    m = int(margins.size1_out(0))
    s = np.asarray(scales, float).reshape(-1)
    if s.shape != (m,) or not np.all(np.isfinite(s) & (s > 0)):
        raise ValueError(f"scales must be {m} positive finite numbers, got {s}")
    C = np.ascontiguousarray(np.asarray(cols, float))
    if C.ndim != 2 or C.shape[0] != 6:
        raise ValueError(f"cols must be a (6, n) array, got shape {C.shape}")
    lo = np.asarray(lower, float).reshape(-1)
    hi = np.asarray(upper, float).reshape(-1)
    if lo.shape != (5,) or hi.shape != (5,) or np.any(lo > hi) or not np.all(np.isfinite(lo) & np.isfinite(hi)):
        raise ValueError(f"bounds must be finite (5,) arrays with lower <= upper, got {lo}, {hi}")
    X0 = np.atleast_2d(np.asarray(x0s, float))
    if X0.shape[1] != 5 or X0.shape[0] == 0 or not np.all(np.isfinite(X0)):
        raise ValueError(f"x0s must be a finite (k, 5) array, got shape {X0.shape}")
    return m, s, C, lo, hi, np.clip(X0, lo, hi)


def margin_floors(floors: ArrayLike | None, m: int) -> Array:
    f = np.full(m, DEFAULT_FLOOR) if floors is None else np.asarray(floors, float).reshape(-1)
    if f.shape != (m,) or not np.all(np.isfinite(f)):
        raise ValueError(f"floors must be {m} finite numbers, got {f}")
    return f


def slack_function(margins: ca.Function, scales: Array, floors: Array, gate: int | None) -> ca.Function:
    """Per-sample ``(design[5], col1[3], col3[3]) -> u[m]``, ``u_i = (g_i - floor_i) / s_i``.

    With a ``gate``, a sample whose gate margin is ``<= 0`` gets ``u_i = u_gate`` for every
    ``i``. Masking alone is not enough: the masked margins' partial derivatives are
    infinite there (``sqrt`` at a clamped zero), and zero adjoints times infinity give NaN
    gradients. So the masked branch is evaluated at `SAFE_A12` (``a1 = a2 = 90 deg``,
    where every orientation with ``|z0 . z2| < 1`` is reachable and the geometry is
    smooth), which gives finite values and derivatives that the mask then discards.
    """
    m = scales.shape[0]
    d, c1, c3 = ca.SX.sym("design", 5), ca.SX.sym("col1", 3), ca.SX.sym("col3", 3)
    g = margins(d, c1, c3)
    if gate is None:
        u = (g - ca.DM(floors)) / ca.DM(scales)
    else:
        ok = g[gate] > 0
        d_safe = ca.vertcat(d[0], d[1], ca.if_else(ok, d[2], SAFE_A12), ca.if_else(ok, d[3], SAFE_A12), d[4])
        u_ok = (margins(d_safe, c1, c3) - ca.DM(floors)) / ca.DM(scales)
        u_gate = (g[gate] - floors[gate]) / scales[gate]
        u = ca.if_else(ok, u_ok, ca.repmat(u_gate, m, 1))
    return ca.Function("slacks", [d, c1, c3], [u])


def solve_once(solver: ca.Function, args: dict[str, Any]) -> tuple[Array, float, str, int, float]:
    """Run one solve; never raises. Returns ``x, f, status, iterations, seconds``."""
    t = time.perf_counter()
    try:
        sol = solver(**args)
        st = solver.stats()
        status = str(st.get("return_status", "unknown"))
        iters = int(st.get("iter_count", 0))
        x = np.asarray(sol["x"], float).reshape(-1)
        f = float(sol["f"])
    except Exception as exc:  # CasADi raises on e.g. invalid inputs: reported, not propagated
        status, iters, x, f = f"exception: {exc}".splitlines()[0][:200], 0, np.full(5, np.nan), math.nan
    return x, f, status, iters, time.perf_counter() - t


def numeric_slacks(margins: ca.Function, C: Array, scales: Array, floors: Array) -> Callable[[Array], Array]:
    """``x -> (m, n)`` normalised slacks ``(g - floor) / s`` at all samples of ``C`` (numeric)."""
    n = C.shape[1]
    fmap = margins.map(n)
    c1, c3 = ca.DM(C[:3]), ca.DM(C[3:])

    def slacks(x: Array) -> Array:
        G = np.asarray(fmap(ca.DM(x), c1, c3), float).reshape(-1, n)
        return (G - floors[:, None]) / scales[:, None]

    return slacks


def column_min(U: Any) -> Any:
    """Column-wise minimum of an ``(m, n)`` expression, shape ``(1, n)``."""
    out = U[0, :]
    for i in range(1, U.shape[0]):
        out = ca.fmin(out, U[i, :])
    return out

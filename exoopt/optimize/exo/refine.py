"""Gradient refinement of exoskeleton designs with IPOPT on the symbolic per-sample margins.

Both refinements work on the constraints' source of truth, the CasADi function
``margins(design[5], col1[3], col3[3]) -> margins[m]`` (each margin satisfied when
``>= 0``; see [`exoopt.constraints.margins_function()`][exoopt.constraints.margins_function]), mapped over the samples,
never on a black-box count:

- `refine_rom()` raises the range of motion (a count of reached samples,
  piecewise constant in the design) through a smooth surrogate, a sum over samples of
  a sigmoid of the sample's smooth smallest normalised margin, at a temperature that
  shrinks over a few solves. A refined design is kept only when its exact count (the
  caller's fast kernel) is at least the incumbent's.
- `refine_hard()` minimises an objective subject to every margin of every
  required sample, ``g_ij(x) >= floor_i``, a semi-infinite-like program solved by an
  exchange (active-set) method (Hettich & Kortanek, SIAM Review 35, 1993): solve on
  the active samples, add every required sample the new design violates, repeat until
  none is violated. Every constraint is always in the model.

Design vectors are ``a0x, a0y, a1, a2, a3`` in radians; a variable whose lower and
upper bounds are equal is fixed. Margins are divided by ``scales`` before IPOPT, and
IPOPT uses a limited-memory (L-BFGS) Hessian: exact Hessians over thousands of
samples are far too slow and not needed with five variables.

Undefined margins: where the gate margin (``reach``, the first output of the built-in
and extended constraint sets) fails, the middle axis ``z1`` does not exist and the
derivatives of the margins that depend on it are NaN. Inside the NLP each margin of
such a sample is replaced by the gate's own margin (see `_slack_function()`); with
a positive gate floor this leaves the feasible set unchanged, since the sample is
infeasible either way.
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
#: IPOPT return statuses that count as a converged solve.
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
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


# --------------------------------------------------------------------------- helpers


def _ipopt_options(max_iter: int, tol: float, extra: dict[str, Any] | None = None) -> dict[str, Any]:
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


def _prepare(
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


def _floors(floors: ArrayLike | None, m: int) -> Array:
    f = np.full(m, DEFAULT_FLOOR) if floors is None else np.asarray(floors, float).reshape(-1)
    if f.shape != (m,) or not np.all(np.isfinite(f)):
        raise ValueError(f"floors must be {m} finite numbers, got {f}")
    return f


def _slack_function(margins: ca.Function, scales: Array, floors: Array, gate: int | None) -> ca.Function:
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


def _solve(solver: ca.Function, args: dict[str, Any]) -> tuple[Array, float, str, int, float]:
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


def _numeric_slacks(margins: ca.Function, C: Array, scales: Array, floors: Array) -> Callable[[Array], Array]:
    """``x -> (m, n)`` normalised slacks ``(g - floor) / s`` at all samples of ``C`` (numeric)."""
    n = C.shape[1]
    fmap = margins.map(n)
    c1, c3 = ca.DM(C[:3]), ca.DM(C[3:])

    def slacks(x: Array) -> Array:
        G = np.asarray(fmap(ca.DM(x), c1, c3), float).reshape(-1, n)
        return (G - floors[:, None]) / scales[:, None]

    return slacks


# --------------------------------------------------------------------------- (a) ROM


def refine_rom(
    margins: ca.Function,
    scales: ArrayLike,
    cols: ArrayLike,
    lower: ArrayLike,
    upper: ArrayLike,
    x0s: ArrayLike,
    count: CountFn,
    *,
    temperatures: tuple[float, ...] = (0.1, 0.03, 0.01),
    max_iter: int = 30,
    max_samples: int = 3000,
    floors: ArrayLike | None = None,
    gate: int | None = 0,
    tol: float = 1e-6,
    seed: int = 0,
) -> RefineResult:
    """Raise the exact count of reached samples from each start by a smooth surrogate.

    For each temperature ``T`` (shrinking) IPOPT maximises the mean over samples ``j``
    of ``sigmoid(h_j / T)``, ``h_j = -T log sum_i exp(-u_ij / T)``, the smooth minimum
    of the sample's normalised slacks ``u_ij = (g_ij - floor_i) / s_i``. Each stage
    starts from the start's incumbent; a stage's design replaces the incumbent only if
    its exact ``count`` is at least the incumbent's, so no start ends below its own
    count and the result is never below the best start's.

    Parameters
    ----------
    margins : casadi.Function
        ``(design[5], col1[3], col3[3]) -> margins[m]``; satisfied when ``>= 0``.
    scales : array_like, shape (m,)
        Typical magnitude of each margin (its unit); margins are divided by it.
    cols : array_like, shape (6, n)
        Rows ``x1, y1, w1, x3, y3, w3``: columns 1 and 3 of ``R_H`` of the samples
        (the samples ``count`` counts over).
    lower, upper : array_like, shape (5,)
        Design bounds (rad); equal bounds fix a variable.
    x0s : array_like, shape (k, 5)
        Starts (rad), e.g. a genetic algorithm's elite; clipped into the bounds.
    count : callable
        ``count(X (k, 5)) -> (k,) int``: exact reached samples over all of ``cols``.
    temperatures : tuple of float
        Surrogate temperatures, normalised-margin units, in solve order.
    max_iter : int
        IPOPT iterations per solve.
    max_samples : int
        The surrogate uses at most this many samples (a seeded random subset); the
        acceptance always uses the exact count on all.
    floors : array_like, shape (m,), optional
        Margin floors (margin units); default `DEFAULT_FLOOR` times ``scales``.
    gate : int or None
        Index of the margin where the others are undefined when it fails (``reach``: 0).
    tol : float
        IPOPT tolerance.
    seed : int
        Seed of the subset.

    Returns
    -------
    RefineResult
        ``objective`` and ``n_reached`` are the exact count of ``x``; ``solves`` holds
        one record per start and temperature.

    Notes
    -----
    The NLP is built once, with the subset's columns and ``T`` as parameters, and
    re-solved for every start and temperature. Large ``T`` smooths the landscape and
    lets the design move across many sample boundaries; small ``T`` makes the surrogate
    close to the count (a sigmoid of width ``T`` normalised-margin units, e.g. 0.01 rad).
    """
    t_all = time.perf_counter()
    m, s, C, lo, hi, X0 = _prepare(margins, scales, cols, lower, upper, x0s)
    f = _floors(floors, m) if floors is not None else DEFAULT_FLOOR * s
    n = C.shape[1]
    if n == 0:
        raise ValueError("cols holds no samples")
    temps = tuple(float(t) for t in temperatures)
    if not temps or not all(t > 0 and math.isfinite(t) for t in temps):
        raise ValueError(f"temperatures must be positive, got {temperatures}")
    rng = np.random.default_rng(seed)
    sub = np.sort(rng.choice(n, size=max_samples, replace=False)) if n > max_samples else np.arange(n)
    ns = sub.size

    # The NLP is built once: the samples and the temperature are parameters.
    x = ca.MX.sym("x", 5)
    P = ca.MX.sym("cols", 6, ns)
    T = ca.MX.sym("T")
    U = _slack_function(margins, s, f, gate).map(ns)(x, P[:3, :], P[3:, :])
    # Smooth minimum by log-sum-exp rather than a product of per-margin sigmoids. The
    # exact count depends on each sample's smallest margin only; the soft minimum follows
    # it with a bounded, one-sided error (min - T log m <= h <= min: it errs on the safe
    # side) and gives the binding margin almost all the weight. A product of sigmoids
    # depends on every near-binding margin at once (two margins at zero give 1/4, one
    # gives 1/2) although the sample counts the same either way. Shifted by the exact minimum for
    # stability; the shifted form has the same value and gradient.
    umin = _colmin(U)
    h = umin - T * ca.log(ca.sum1(ca.exp(-(U - ca.repmat(umin, U.shape[0], 1)) / T)))
    surrogate = ca.sum2(0.5 * (1.0 + ca.tanh(h / (2.0 * T)))) / ns
    nlp = {"x": x, "p": ca.vertcat(ca.vec(P), T), "f": -surrogate}
    solver = ca.nlpsol("refine_rom", "ipopt", nlp, _ipopt_options(max_iter, tol))
    pcols = np.asarray(C[:, sub], float).reshape(-1, order="F")

    counts0 = np.asarray(count(X0), np.int64).reshape(-1)
    starts: list[StartRecord] = []
    solves: list[SolveRecord] = []
    for k, x0 in enumerate(X0):
        best_x, best_c = x0.copy(), int(counts0[k])
        sizes: list[int] = []
        stats: list[str] = []
        for stage, temp in enumerate(temps):
            xs, fval, status, iters, secs = _solve(
                solver, {"x0": best_x, "lbx": lo, "ubx": hi, "p": np.concatenate([pcols, [temp]])}
            )
            rec = SolveRecord(k, stage, status, status in SUCCESS_STATUSES, iters, secs, fval, ns, temperature=temp)
            if np.all(np.isfinite(xs)):
                xs = np.clip(xs, lo, hi)
                c = int(np.asarray(count(xs[None, :]), np.int64).reshape(-1)[0])
                rec.n_reached = c
                if c >= best_c:
                    best_x, best_c, rec.accepted = xs, c, True
            solves.append(rec)
            sizes.append(ns)
            stats.append(status)
        starts.append(
            StartRecord(
                x0=x0,
                x=best_x,
                objective0=float(counts0[k]),
                objective=float(best_c),
                feasible=True,
                n_reached0=int(counts0[k]),
                n_reached=best_c,
                rounds=len(temps),
                active_sizes=sizes,
                statuses=stats,
            )
        )
    ib = int(np.argmax([st.n_reached or 0 for st in starts]))
    b = starts[ib]
    return RefineResult(
        x=b.x,
        objective=float(b.objective),
        n_reached=int(b.n_reached or 0),
        feasible=True,
        n_violated=None,
        start=ib,
        starts=starts,
        solves=solves,
        n_solves=len(solves),
        seconds=time.perf_counter() - t_all,
    )


def _colmin(U: Any) -> Any:
    """Column-wise minimum of an ``(m, n)`` expression, shape ``(1, n)``."""
    out = U[0, :]
    for i in range(1, U.shape[0]):
        out = ca.fmin(out, U[i, :])
    return out


# --------------------------------------------------------------------------- (b) hard constraints


def refine_hard(
    margins: ca.Function,
    scales: ArrayLike,
    cols: ArrayLike,
    required: ArrayLike,
    lower: ArrayLike,
    upper: ArrayLike,
    x0s: ArrayLike,
    objective: Callable[[ca.SX], ca.SX],
    *,
    floors: ArrayLike | None = None,
    tol: float = 1e-7,
    max_rounds: int = 20,
    initial_active: int = 300,
    max_iter: int = 300,
    gate: int | None = 0,
) -> RefineResult:
    """Minimise ``objective`` with every margin satisfied on every required sample.

    Solves ``min f(x)  s.t.  g_ij(x) >= floor_i`` for every required sample ``j`` and
    every constraint ``i`` (a reached percentage of 100 on the required set) by an
    exchange method: the NLP holds every constraint of the active samples only,
    starting from the ``initial_active`` required samples with the smallest normalised
    slack at the start; after each solve every required sample the design violates
    (numerically, all constraints) joins the active set and the NLP is solved again,
    warm-started, until none is violated or ``max_rounds`` solves have run. Active
    samples are never dropped.

    Per start the incumbent is the start itself if it is feasible; a solve's design
    replaces it only when it is verified feasible on all required samples and has a
    smaller objective (or the incumbent is infeasible and the design violates fewer
    samples), whatever IPOPT's status. A failed solve is recorded with its status.

    Parameters
    ----------
    margins : casadi.Function
        ``(design[5], col1[3], col3[3]) -> margins[m]``; satisfied when ``>= 0``.
    scales : array_like, shape (m,)
        Typical magnitude of each margin; slacks are divided by it.
    cols : array_like, shape (6, n)
        Rows ``x1, y1, w1, x3, y3, w3`` of columns 1 and 3 of ``R_H``.
    required : array_like of bool, shape (n,)
        Samples that must all be reached.
    lower, upper : array_like, shape (5,)
        Design bounds (rad); equal bounds fix a variable.
    x0s : array_like, shape (k, 5)
        Starts (rad), feasible or not; clipped into the bounds.
    objective : callable
        ``objective(x: casadi.SX (5,)) -> casadi.SX`` scalar, minimised.
    floors : array_like, shape (m,), optional
        Smallest accepted margin of each constraint (margin units); default
        `DEFAULT_FLOOR` times ``scales``, which makes the strict ``reach`` and
        ``singularity`` margins strictly positive.
    tol : float
        A sample is violated when some ``(g_ij - floor_i) / s_i < -tol``; also IPOPT's
        tolerance.
    max_rounds : int
        Solves per start.
    initial_active : int
        Size of the first active set.
    max_iter : int
        IPOPT iterations per solve.
    gate : int or None
        Index of the margin where the others are undefined when it fails (``reach``: 0).

    Returns
    -------
    RefineResult
        ``n_reached``/``n_violated`` count required samples satisfying / violating
        some margin at ``x``; ``feasible`` means ``n_violated == 0``. Never raises on
        a failed or infeasible solve.
    """
    t_all = time.perf_counter()
    m, s, C, lo, hi, X0 = _prepare(margins, scales, cols, lower, upper, x0s)
    f = _floors(floors, m) if floors is not None else DEFAULT_FLOOR * s
    req = np.asarray(required, bool).reshape(-1)
    if req.shape != (C.shape[1],):
        raise ValueError(f"required must be ({C.shape[1]},) booleans, got shape {req.shape}")
    idx = np.flatnonzero(req)
    Creq = np.ascontiguousarray(C[:, idx])
    nr = idx.size
    xs_sym = ca.SX.sym("x", 5)
    fobj = ca.Function("objective", [xs_sym], [objective(xs_sym)])
    if fobj.size1_out(0) * fobj.size2_out(0) != 1:
        raise ValueError("objective must return a scalar")

    def fval(x: Array) -> float:
        return float(fobj(ca.DM(x)))

    if nr:
        slacks_all = _numeric_slacks(margins, Creq, s, f)
    else:

        def slacks_all(x: Array) -> Array:
            return np.zeros((m, 0))

    def violated(x: Array) -> NDArray[np.bool_]:
        """``(nr,)``: required samples with a slack below ``-tol`` (NaN counts as violated)."""
        U = slacks_all(x)
        return ~np.all(U >= -tol, axis=0)

    solvers: dict[int, ca.Function] = {}
    slack_fn = _slack_function(margins, s, f, gate)

    def solver_for(k: int) -> ca.Function:
        if k not in solvers:
            x = ca.MX.sym("x", 5)
            P = ca.MX.sym("cols", 6, k)
            U = slack_fn.map(k)(x, P[:3, :], P[3:, :])
            nlp = {"x": x, "p": ca.vec(P), "f": fobj(x), "g": ca.vec(U)}
            # constraint violation held to ``tol`` (IPOPT's default allows 1e-4) and bounds not
            # relaxed, so that a converged design passes the numerical check on its own samples
            opts = _ipopt_options(max_iter, tol, {"constr_viol_tol": tol, "bound_relax_factor": 0.0})
            solvers[k] = ca.nlpsol(f"refine_hard_{k}", "ipopt", nlp, opts)
        return solvers[k]

    starts: list[StartRecord] = []
    solves: list[SolveRecord] = []
    for k0, x0 in enumerate(X0):
        v0 = violated(x0)
        nv0 = int(v0.sum())
        f0 = fval(x0)
        inc_x, inc_f, inc_nv = x0.copy(), f0, nv0
        # first active set: the smallest slacks at x0 (all violated ones first)
        umin0 = np.nan_to_num(slacks_all(x0).min(axis=0, initial=np.inf), nan=-np.inf)
        active = np.zeros(nr, bool)
        active[np.argsort(umin0, kind="stable")[: max(1, min(int(initial_active), nr))]] = True
        xk = x0.copy()
        sizes: list[int] = []
        stats: list[str] = []
        rounds = 0
        while nr and rounds < max_rounds:
            a = np.flatnonzero(active)
            sol = solver_for(a.size)
            pa = np.asarray(Creq[:, a], float).reshape(-1, order="F")
            x, fv, status, iters, secs = _solve(
                sol, {"x0": xk, "lbx": lo, "ubx": hi, "lbg": 0.0, "ubg": np.inf, "p": pa}
            )
            rounds += 1
            rec = SolveRecord(k0, rounds - 1, status, status in SUCCESS_STATUSES, iters, secs, fv, int(a.size))
            solves.append(rec)
            sizes.append(int(a.size))
            stats.append(status)
            if not np.all(np.isfinite(x)):
                break
            x = np.clip(x, lo, hi)
            v = violated(x)
            nv = int(v.sum())
            rec.n_violated = nv
            fx = fval(x)
            better = (nv == 0 and (inc_nv > 0 or fx < inc_f)) or (inc_nv > 0 and nv < inc_nv)
            if better:
                inc_x, inc_f, inc_nv, rec.accepted = x, fx, nv, True
            new = v & ~active
            if status == "Infeasible_Problem_Detected" or not new.any():
                # infeasible on a subset => infeasible on all; or nothing left to add
                break
            active |= new
            xk = x
        starts.append(
            StartRecord(
                x0=x0,
                x=inc_x,
                objective0=f0,
                objective=inc_f,
                feasible=inc_nv == 0,
                n_violated0=nv0,
                n_violated=inc_nv,
                n_reached=nr - inc_nv,
                n_reached0=nr - nv0,
                rounds=rounds,
                active_sizes=sizes,
                statuses=stats,
            )
        )
    feas = [i for i, st in enumerate(starts) if st.feasible]
    if feas:
        ib = min(feas, key=lambda i: starts[i].objective)
    else:
        ib = min(range(len(starts)), key=lambda i: (starts[i].n_violated or 0, starts[i].objective))
    b = starts[ib]
    return RefineResult(
        x=b.x,
        objective=float(b.objective),
        n_reached=int(b.n_reached or 0),
        feasible=b.feasible,
        n_violated=int(b.n_violated or 0),
        start=ib,
        starts=starts,
        solves=solves,
        n_solves=len(solves),
        seconds=time.perf_counter() - t_all,
    )

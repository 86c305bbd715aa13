"""The hard-margin refinement.

Minimise an objective subject to every margin of every required sample, by an exchange
(active-set) method over the samples (see `exoopt.optimize.exo.refine` for the margins and the
NLP's conventions).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from exoopt.optimize.exo.ipopt import (
    DEFAULT_FLOOR,
    RefineResult,
    SolveRecord,
    StartRecord,
    ipopt_options,
    margin_floors,
    numeric_slacks,
    prepare,
    slack_function,
    solve_once,
)
from exoopt.optimize.search.ipopt import SUCCESS_STATUSES

Array = NDArray[np.float64]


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
    m, s, C, lo, hi, X0 = prepare(margins, scales, cols, lower, upper, x0s)
    f = margin_floors(floors, m) if floors is not None else DEFAULT_FLOOR * s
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
        slacks_all = numeric_slacks(margins, Creq, s, f)
    else:

        def slacks_all(x: Array) -> Array:
            return np.zeros((m, 0))

    def violated(x: Array) -> NDArray[np.bool_]:
        """``(nr,)``: required samples with a slack below ``-tol`` (NaN counts as violated)."""
        U = slacks_all(x)
        return ~np.all(U >= -tol, axis=0)

    solvers: dict[int, ca.Function] = {}
    slack_fn = slack_function(margins, s, f, gate)

    def solver_for(k: int) -> ca.Function:
        if k not in solvers:
            x = ca.MX.sym("x", 5)
            P = ca.MX.sym("cols", 6, k)
            U = slack_fn.map(k)(x, P[:3, :], P[3:, :])
            nlp = {"x": x, "p": ca.vec(P), "f": fobj(x), "g": ca.vec(U)}
            # constraint violation held to ``tol`` (IPOPT's default allows 1e-4) and bounds not
            # relaxed, so that a converged design passes the numerical check on its own samples
            opts = ipopt_options(max_iter, tol, {"constr_viol_tol": tol, "bound_relax_factor": 0.0})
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
            x, fv, status, iters, secs = solve_once(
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

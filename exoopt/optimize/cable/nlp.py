"""Cable design with hard margins: the design and every pose's tensions as one NLP, solved by IPOPT.

For a `CableTaskProblem` the variables are
the free design variables ``x`` (mm, scaled to [0, 1] inside), per active pose ``j`` the
cable tensions ``T_j`` (N, scaled by a typical tension) and, for ``peak_tension``, one epigraph
variable ``tau``. Per pose:

- ``A(x, R_j) T_j + w_j = 0`` (three equations, scaled by the largest load moment), with
  ``A`` the symbolic structure matrix of
  `structure_matrix_function` over the
  layout's affine design map (one definition of the columns, differentiated exactly by CasADi);
- ``t_min <= T_j <= t_max`` (variable bounds) and, for ``peak_tension``, ``T_j <= tau``;
- with ``min_stiffness = K``: ``sym K(x, R_j, T_j) - K I = L_j L_j^T`` with ``L_j`` a lower
  triangular factor as extra variables (diagonal ``>= 0``), the smooth form of the 3 x 3
  semidefinite condition (`exoopt.cable.statics.stiffness_terms_function()`).

The objective is the design expression (e.g. ``r1 + r2``) or ``tau``. The NLP holds the
*active* poses only; `exchange()` solves it, checks every required pose by the exact LP
(and SDP), adds every pose the new design violates and solves again, warm-started, until no
required pose is violated (Hettich & Kortanek, SIAM Review 35, 1993). A solve's design
replaces the start's incumbent only when it is verified feasible on every required pose and
better, so a failed solve never makes the answer worse.

Every record this module returns is plain numbers, lists and strings (JSON-serialisable), so
a checkpoint can hold it as it is.
"""

from __future__ import annotations

import math
import time
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.cable.task import CableTaskProblem
from exoopt.optimize.core.checkpoint import done_of, state_check
from exoopt.optimize.core.pipeline import Context, State
from exoopt.optimize.core.problem import Problem
from exoopt.optimize.core.settings import Settings
from exoopt.optimize.core.stage_result import StageResult, better

Array = NDArray[np.float64]

#: IPOPT return statuses that count as a converged solve.
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
#: Upper tension bound inside the NLP, relative to ``t_max`` (so that the exact check, which
#: allows ``t_max`` itself, passes an NLP point with round-off in its equations).
INNER_MARGIN = 1e-6
#: Poses in the first active set.
INITIAL_ACTIVE = 10
#: Exchange rounds per start.
MAX_ROUNDS = 40
#: Violated poses added per exchange round at most (the worst first): a design far from
#: feasible violates hundreds of poses of a long task, most of them held once the worst are.
MAX_ADD = 12
#: IPOPT iterations per solve.
MAX_ITER = 400


class TaskNLP:
    """The NLP of a cable task on a set of active poses (module docstring).

    Built once per problem; `solver()` gives (and caches) the IPOPT solver for ``k``
    active poses.

    Parameters
    ----------
    problem : CableTaskProblem
    """

    def __init__(self, problem: CableTaskProblem) -> None:
        from exoopt.cable.statics import stiffness_terms_function, structure_matrix_function

        self.problem = p = problem
        self.m = m = int(p.family.m)
        self.nf = p.n_free
        self.peak = p.minimizes_peak
        self.stiff = p.min_stiffness is not None
        self.lo, self.hi = np.asarray(p.lower, float), np.asarray(p.upper, float)
        self.span = np.where(self.hi > self.lo, self.hi - self.lo, 1.0)
        self.free_index = [("r1", "r2", "d1", "d2").index(n) for n in p.free]
        self.d0 = np.array([p.reference[n] for n in ("r1", "r2", "d1", "d2")], float)
        self.wscale = float(max(np.abs(p.w).max(initial=0.0), 1e-3))
        self.tscale = float(max(p.t_max if math.isfinite(p.t_max) else 1.0, 1e-6))
        self.t_hi = p.t_max * (1.0 - INNER_MARGIN)
        self.kmin = float(p.min_stiffness) if p.min_stiffness is not None else 0.0
        self.kscale = self.kmin if self.stiff else 1.0
        # objective scale: the expression's magnitude over the bounds
        if p.expression is not None:
            mid = 0.5 * (self.lo + self.hi)
            fm = float(np.asarray(p.expression.numpy(p.full(mid[None, :])), float).reshape(-1)[0])
            self.fscale = max(abs(fm), 1e-6)
        else:
            self.fscale = 1.0

        # --- one pose: (design[4], T[m] scaled, tau scaled, Lc[6], ang[3], w[3]) -> g
        S = structure_matrix_function(p.family)
        d = ca.SX.sym("design", 4)
        t = ca.SX.sym("t", m)
        tau = ca.SX.sym("tau")
        lc = ca.SX.sym("lc", 6)
        ang = ca.SX.sym("ang", 3)
        w = ca.SX.sym("w", 3)
        T = t * self.tscale
        A = S(d, ang[0], ang[1], ang[2])[0]
        g = [(A @ T + w) / self.wscale]
        self.n_eq = 3
        if self.peak:
            g.append(t - tau)
        if self.stiff:
            K0, Gs = stiffness_terms_function(p.family, p.k_prime)(d, ang[0], ang[1], ang[2])
            K = K0
            for i in range(m):
                K = K + T[i] * Gs[:, 3 * i : 3 * i + 3]
            Ks = 0.5 * (K + K.T) - self.kmin * (1.0 + INNER_MARGIN) * ca.SX.eye(3)
            sl = lc * math.sqrt(self.kscale)
            Lm = ca.vertcat(ca.horzcat(sl[0], 0, 0), ca.horzcat(sl[1], sl[2], 0), ca.horzcat(sl[3], sl[4], sl[5]))
            D = (Ks - Lm @ Lm.T) / self.kscale
            g.append(ca.vertcat(D[0, 0], D[1, 0], D[1, 1], D[2, 0], D[2, 1], D[2, 2]))
        self.pose_fn = ca.Function("pose_constraints", [d, t, tau, lc, ang, w], [ca.vertcat(*g)])
        self.interf: Any = None
        self.n_sep = 0
        if p.interference is not None:
            self._interference()
        self.ng_pose = int(self.pose_fn.size1_out(0))
        self._solvers: dict[int, ca.Function] = {}

    def _interference(self) -> None:
        """The per-pose smooth interference constraints of
        [`interference_constraints`][exoopt.cable.interference.interference_constraints], with
        the design and the pose as inputs: ``(design[4], ang[3], sep[n_sep]) -> g >= 0``."""
        from exoopt.cable.interference import interference_constraints
        from exoopt.cable.statics import tilt_torsion_sx

        p = self.problem
        cables = p.build_layout(*self.d0).cables
        d = ca.MX.sym("design", 4)
        ang = ca.MX.sym("ang", 3)
        plat, base = p.family.points(d)
        nb = 1 + max(i for i, _ in cables)
        npf = 1 + max(j for _, j in cables)
        bpts = [base[next(c for c, (i, _) in enumerate(cables) if i == b)] for b in range(nb)]
        ppts = [plat[next(c for c, (_, j) in enumerate(cables) if j == q)] for q in range(npf)]
        R = tilt_torsion_sx(ang[0], ang[1], ang[2])
        ic = interference_constraints(R, bpts, ppts, cables, p.interference)
        self.interf = ic
        self.n_sep = int(ic.x.shape[0])
        self.interf_fn = ca.Function("interference", [d, ang, ic.x], [ic.g])
        self.ng_interf = int(ic.g.shape[0])

    # -- variables ----------------------------------------------------------------------------
    def design(self, u: Any) -> Any:
        """Full design (mm) from scaled free variables ``u`` (numbers or CasADi)."""
        x = self.lo + self.span * u if isinstance(u, np.ndarray) else ca.DM(self.lo) + ca.DM(self.span) * u
        if isinstance(u, np.ndarray):
            d = self.d0.copy()
            d[self.free_index] = x
            return d
        parts = [ca.DM(self.d0[k]) for k in range(4)]
        for j, k in enumerate(self.free_index):
            parts[k] = x[j]
        return ca.vertcat(*parts)

    def n_vars(self, k: int) -> int:
        return self.nf + self.m * k + (1 if self.peak else 0) + (6 * k if self.stiff else 0) + self.n_sep * k

    def split(self, z: Array, k: int) -> tuple[Array, Array, float, Array]:
        """``(u (nf,), t (m, k), tau, lc (6, k))`` from the NLP's variable vector."""
        i = self.nf
        u = z[:i]
        t = z[i : i + self.m * k].reshape(k, self.m).T
        i += self.m * k
        tau = float(z[i]) if self.peak else float("nan")
        i += 1 if self.peak else 0
        lc = z[i : i + 6 * k].reshape(k, 6).T if self.stiff else np.zeros((6, k))
        return u, t, tau, lc

    def solver(self, k: int) -> ca.Function:
        """IPOPT on ``k`` active poses (cached); parameters ``(ang (3k), w (3k))``."""
        if k in self._solvers:
            return self._solvers[k]
        z = ca.MX.sym("z", self.n_vars(k))
        par = ca.MX.sym("p", 6 * k)
        u = z[: self.nf]
        i = self.nf
        t = ca.reshape(z[i : i + self.m * k], self.m, k)
        i += self.m * k
        tau = z[i] if self.peak else ca.MX(0)
        i += 1 if self.peak else 0
        lc = ca.reshape(z[i : i + 6 * k], 6, k) if self.stiff else ca.MX.zeros(6, k)
        ang = ca.reshape(par[: 3 * k], 3, k)
        w = ca.reshape(par[3 * k :], 3, k)
        d = self.design(u)
        i += 6 * k if self.stiff else 0
        gm = ca.vec(self.pose_fn.map(k)(d, t, tau, lc, ang, w))
        if self.interf is not None:
            sep = ca.reshape(z[i : i + self.n_sep * k], self.n_sep, k)
            gm = ca.vertcat(gm, ca.vec(self.interf_fn.map(k)(d, ang, sep)))
        if self.peak:
            f = tau
        else:
            p = self.problem
            assert p.expression is not None
            vals = {n: d[j] for j, n in enumerate(("r1", "r2", "d1", "d2"))}
            f = p.expression.casadi(vals) / self.fscale
        opts: dict[str, Any] = {
            "ipopt": {
                "print_level": 0,
                "sb": "yes",
                "max_iter": MAX_ITER,
                "tol": 1e-8,
                "constr_viol_tol": 1e-9,
                "bound_relax_factor": 0.0,
                "mu_strategy": "adaptive",
            },
            "print_time": False,
            "error_on_fail": False,
        }
        problem: dict[str, Any] = {"x": z, "p": par, "f": f, "g": gm}
        self._solvers[k] = ca.nlpsol(f"cable_task_{k}", "ipopt", problem, opts)
        return self._solvers[k]

    def bounds(self, k: int) -> tuple[Array, Array, Array, Array]:
        """``lbx, ubx, lbg, ubg`` for ``k`` active poses."""
        p = self.problem
        fixed = self.hi <= self.lo
        lbx = [np.zeros(self.nf)]
        ubx = [np.where(fixed, 0.0, 1.0)]
        lbx.append(np.full(self.m * k, p.t_min / self.tscale))
        ubx.append(np.full(self.m * k, self.t_hi / self.tscale))
        if self.peak:
            lbx.append(np.array([p.t_min / self.tscale]))
            ubx.append(np.array([self.t_hi / self.tscale]))
        if self.stiff:
            lo6 = np.tile(np.array([0.0, -np.inf, 0.0, -np.inf, -np.inf, 0.0]), k)
            lbx.append(lo6)
            ubx.append(np.full(6 * k, np.inf))
        if self.interf is not None:
            lbx.append(np.tile(self.interf.lbx, k))
            ubx.append(np.tile(self.interf.ubx, k))
        lg = np.zeros(self.ng_pose)
        ug = np.zeros(self.ng_pose)
        if self.peak:
            lg[3 : 3 + self.m] = -np.inf
        lgs, ugs = [np.tile(lg, k)], [np.tile(ug, k)]
        if self.interf is not None:
            lgs.append(np.zeros(self.ng_interf * k))
            ugs.append(np.full(self.ng_interf * k, np.inf))
        return np.concatenate(lbx), np.concatenate(ubx), np.concatenate(lgs), np.concatenate(ugs)

    def initial(self, u: Array, poses: NDArray[np.int64], warm: dict[int, Array]) -> Array:
        """Variables at design ``u`` for ``poses``: min-max tensions of the exact LP (or ``warm``
        tensions of a previous solve), the peak over them, Cholesky factors of the stiffness."""
        from exoopt.cable.statics import structure_matrix
        from exoopt.cable.stiffness import full_stiffness, stiffness_terms, symmetric_part
        from exoopt.cable.tensions import peak_tensions

        p = self.problem
        lay = p.build_layout(*self.design(u))
        R, w = p.R[poses], p.w[poses]
        A, _ = structure_matrix(R, lay)
        _, T = peak_tensions(A, w, p.t_min)
        mid = 0.5 * (p.t_min + min(self.t_hi, 2.0 * max(p.t_min, 1.0)))
        T = np.where(np.isfinite(T), np.clip(T, p.t_min, self.t_hi), mid)
        for r, j in enumerate(poses):
            if int(j) in warm:
                T[r] = warm[int(j)]
        parts = [u, (T / self.tscale).reshape(-1)]
        if self.peak:
            parts.append(np.array([float(T.max()) / self.tscale]))
        if self.stiff:
            K0, Gm = stiffness_terms(R, lay, p.k_prime)
            Ks = symmetric_part(full_stiffness(K0, Gm, T)) - self.kmin * np.eye(3)
            Lc = np.zeros((len(poses), 6))
            for r in range(len(poses)):
                ev, V = np.linalg.eigh(Ks[r])
                M = (V * np.maximum(ev, 1e-6 * self.kscale)) @ V.T
                Lr = np.linalg.cholesky(M)
                Lc[r] = [Lr[0, 0], Lr[1, 0], Lr[1, 1], Lr[2, 0], Lr[2, 1], Lr[2, 2]]
            parts.append((Lc / math.sqrt(self.kscale)).reshape(-1))
        if self.interf is not None:
            parts.extend(self.interf.start(p.R[j], lay, p.interference) for j in poses)
        return np.concatenate(parts)

    def solve_fixed(self, x: Array, poses: NDArray[np.int64]) -> tuple[str, Array]:
        """Solve the NLP on ``poses`` with the design held at ``x`` (free variables, mm).

        The NLP's own verdict on a design: IPOPT's status (``Solve_Succeeded`` when tensions
        exist that satisfy every constraint of every pose, ``Infeasible_Problem_Detected`` when
        it finds none) and the tensions ``(m, len(poses))`` N it returns.
        """
        k = len(poses)
        u = self.to_unit(x)
        lbx, ubx, lbg, ubg = self.bounds(k)
        lbx[: self.nf] = u
        ubx[: self.nf] = u
        # a cold start (every tension at mid-range), not the exact LP's answer
        mid = np.full(self.m, 0.5 * (self.problem.t_min + self.t_hi))
        z0 = np.clip(self.initial(u, poses, {int(j): mid for j in poses}), lbx, ubx)
        sol = self.solver(k)
        out = sol(x0=z0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=self.params(poses))
        _, t, _, _ = self.split(np.asarray(out["x"], float).reshape(-1), k)
        return str(sol.stats().get("return_status", "unknown")), t * self.tscale

    def params(self, poses: NDArray[np.int64]) -> Array:
        p = self.problem
        return np.concatenate([p.poses[poses].reshape(-1), p.w[poses].reshape(-1)])

    def to_free(self, u: Array) -> Array:
        """Free variables (mm) from scaled ``u``, clipped into the bounds."""
        return np.clip(self.lo + self.span * np.clip(u, 0.0, 1.0), self.lo, self.hi)

    def to_unit(self, x: Array) -> Array:
        return np.clip((np.asarray(x, float) - self.lo) / self.span, 0.0, 1.0)


def check_poses(problem: CableTaskProblem, x: Array, poses: NDArray[np.int64]) -> tuple[NDArray[np.bool_], Array]:
    """Exact check of design ``x`` (free variables, mm) at ``poses``: ``(held, peak N)``.

    ``held``: the peak tension is within ``t_max`` and, with ``min_stiffness``, the stiffness
    floor is reached (the exact LP, and the SDP's fast method with a certificate).
    """
    peak = problem.peaks(x[None, :], poses)[0]
    held = problem.holds_peak(peak)
    if problem.interference is not None:
        ok = np.flatnonzero(held)
        held[ok] = problem.interference_free(x, poses[ok])
    if problem.min_stiffness is not None:
        ok = np.flatnonzero(held)
        held[ok] = problem.stiff_enough(x, poses[ok])
    return np.asarray(held), peak


def required_poses(problem: CableTaskProblem, x0: Array) -> NDArray[np.int64]:
    """Poses the NLP must hold from start ``x0``: all of them at ``wrench_feasible_percent = 100``;
    otherwise those ``x0`` holds if they are enough, else the ``n_required`` with the smallest peaks."""
    n = problem.n_poses
    if problem.n_required >= n:
        return np.arange(n)
    s = problem.task_scores(x0[None, :])
    held = np.flatnonzero(s.held[0])
    if held.size >= problem.n_required:
        return held
    return np.sort(np.argsort(s.peak[0], kind="stable")[: problem.n_required]).astype(np.int64)


def exchange(
    nlp: TaskNLP,
    x0: Array,
    *,
    start: int = 0,
    initial_active: int = INITIAL_ACTIVE,
    max_rounds: int = MAX_ROUNDS,
    all_poses: bool = False,
    max_add: int | None = MAX_ADD,
) -> dict[str, Any]:
    """The exchange method from one start ``x0`` (free variables, mm).

    Parameters
    ----------
    nlp : TaskNLP
    x0 : ndarray, shape (n_free,)
    start : int
        Index recorded with the solves.
    initial_active : int
        Poses in the first NLP: the required ones with the largest peak tensions at ``x0``.
    max_rounds : int
        Solves at most.
    all_poses : bool
        Solve on every required pose at once (no exchange; the reference the exchange is tested against).
    max_add : int or None
        Poses added per round at most (the violated ones with the largest peak tensions);
        None adds every violated pose.

    Returns
    -------
    dict
        ``x`` (list, mm), ``objective``, ``feasible`` (every required pose verified), ``n_violated``,
        ``converged`` (the last solve succeeded and left no required pose violated, at the
        returned design), ``required`` (count), ``active_sizes``, ``solves`` (one dict per solve:
        ``start, round, status, success, iterations, seconds, objective, n_active, n_violated,
        accepted``). Plain JSON values.
    """
    p = nlp.problem
    x0 = np.clip(np.asarray(x0, float), p.lower, p.upper)
    req = required_poses(p, x0)
    nr = req.size

    def objective(x: Array) -> float:
        if p.minimizes_peak:
            pk = p.peaks(x[None, :], req)[0]
            return float(pk.max()) if pk.size else 0.0
        return float(p.objective_values(x[None, :], np.zeros(1))[0])

    held0, pk0 = check_poses(p, x0, req)
    inc_x, inc_nv, inc_f = x0.copy(), int((~held0).sum()), objective(x0)
    inc_converged = False
    active = np.zeros(nr, bool)
    if all_poses:
        active[:] = True
    else:
        order = np.lexsort((-np.nan_to_num(pk0, posinf=1e300), held0))
        active[order[: max(1, min(int(initial_active), nr))]] = True
    u = nlp.to_unit(x0)
    warm: dict[int, Array] = {}
    solves: list[dict[str, Any]] = []
    sizes: list[int] = []
    for rnd in range(max_rounds):
        a = req[np.flatnonzero(active)]
        k = int(a.size)
        lbx, ubx, lbg, ubg = nlp.bounds(k)
        z0 = np.clip(nlp.initial(u, a, warm), lbx, ubx)
        t = time.perf_counter()
        sol = nlp.solver(k)
        try:
            out = sol(x0=z0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=nlp.params(a))
            st = sol.stats()
            status, iters = str(st.get("return_status", "unknown")), int(st.get("iter_count", 0))
            z = np.asarray(out["x"], float).reshape(-1)
            fz = float(out["f"])
        except Exception as exc:  # CasADi raises on invalid numbers: recorded, not propagated
            status, iters, z, fz = f"exception: {exc}".splitlines()[0][:200], 0, np.full(z0.size, np.nan), math.nan
        rec: dict[str, Any] = {
            "start": int(start),
            "round": rnd,
            "status": status,
            "success": status in SUCCESS_STATUSES,
            "iterations": iters,
            "seconds": round(time.perf_counter() - t, 4),
            "objective": fz if math.isfinite(fz) else None,
            "n_active": k,
            "n_violated": None,
            "accepted": False,
        }
        solves.append(rec)
        sizes.append(k)
        if not np.all(np.isfinite(z)):
            break
        uz, tz, tauz, _ = nlp.split(z, k)
        x = nlp.to_free(uz)
        held, pk = check_poses(p, x, req)
        nv = int((~held).sum())
        rec["n_violated"] = nv
        # poses to add: every one the design fails, and (peak_tension) every one above the NLP's tau
        viol = ~held
        if p.minimizes_peak:
            viol = viol | (pk > tauz * nlp.tscale * (1.0 + 1e-6) + 1e-9)
        fx = objective(x)
        if nv == 0 and (inc_nv > 0 or fx <= inc_f + 1e-9 * max(1.0, abs(inc_f))):
            inc_x, inc_nv, inc_f, rec["accepted"] = x, 0, fx, True
        elif nv > 0 and inc_nv > 0 and nv < inc_nv:
            inc_x, inc_nv, inc_f, rec["accepted"] = x, nv, fx, True
        new = viol & ~active
        for r, j in enumerate(a):
            warm[int(j)] = tz[:, r] * nlp.tscale
        u = uz
        if status == "Infeasible_Problem_Detected" or not new.any():
            inc_converged = bool(rec["success"] and not new.any() and nv == 0 and rec["accepted"])
            break
        add = np.flatnonzero(new)
        if max_add is not None and add.size > max_add:
            # the worst first: poses that cannot be held at all, then by peak tension
            add = add[np.argsort(-np.nan_to_num(pk[add], posinf=1e300), kind="stable")[:max_add]]
        active[add] = True
    return {
        "start": int(start),
        "x0": [float(v) for v in x0],
        "x": [float(v) for v in inc_x],
        "objective": float(inc_f),
        "feasible": inc_nv == 0,
        "n_violated": int(inc_nv),
        "converged": inc_converged,
        "required": int(nr),
        "active_sizes": sizes,
        "solves": solves,
    }


def exchange_start(problem: CableTaskProblem, item: tuple[Array, int]) -> dict[str, Any]:
    """One work item of the IPOPT stage: the exchange method from one start (a picklable function)."""
    x0, k = item
    return exchange(_nlp_for(problem), np.asarray(x0, float), start=int(k))


_NLP_CACHE: dict[int, TaskNLP] = {}


def _nlp_for(problem: CableTaskProblem) -> TaskNLP:
    key = id(problem)
    if key not in _NLP_CACHE or _NLP_CACHE[key].problem is not problem:
        _NLP_CACHE.clear()
        _NLP_CACHE[key] = TaskNLP(problem)
    return _NLP_CACHE[key]


def refine_task_stage(
    problem: CableTaskProblem,
    starts: Array,
    *,
    executor: Any = None,
    checkpoint: Any = None,
    stage_index: int = 0,
) -> StageResult:
    """IPOPT with the exchange over poses from each start (free variables, mm; ``(k, n_free)``).

    Each start is one work item of
    [`run_resumable`][exoopt.optimize.core.resumable.run_resumable], checkpointed as it finishes
    (kind ``"cable-nlp"``; the records as [`exchange`][exoopt.optimize.cable.nlp.exchange]
    returns them, plain JSON values). The stage's design is the best verified one over the
    starts, or, when none is feasible, the one that violates the fewest required poses.
    """
    from exoopt.optimize.core.resumable import run_resumable

    t0 = time.perf_counter()
    X0 = np.atleast_2d(np.asarray(starts, float))
    recs = run_resumable(
        exchange_start,
        problem,
        [(X0[k], k) for k in range(len(X0))],
        kind="cable-nlp",
        index=stage_index,
        executor=executor,
        checkpoint=checkpoint,
    )
    best_x: Array | None = None
    best_ev = None
    best_rec: dict[str, Any] | None = None
    for rec in recs:
        x = np.asarray(rec["x"], float)
        ev = problem.evaluate(x[None, :])
        if best_ev is None or better(ev, best_ev):
            best_x, best_ev, best_rec = x, ev, rec
    assert best_x is not None and best_ev is not None and best_rec is not None
    statuses = [s["status"] for r in recs for s in r["solves"]]
    ok = sum(s in SUCCESS_STATUSES for s in statuses)
    summary = f"{len(statuses)} IPOPT solves, {ok} succeeded"
    if statuses:
        summary += f" (most: {max(set(statuses), key=statuses.count)})"
    solver = {
        "statuses": statuses,
        "feasible": bool(best_rec["feasible"]),
        "converged": bool(best_rec["converged"]),
        "starts": recs,
    }
    return StageResult(
        "ipopt-exchange",
        best_x,
        best_ev,
        len(statuses),
        time.perf_counter() - t0,
        summary,
        [],
        best_x[None, :],
        {"solver": solver},
    )


def verification_stage(problem: CableTaskProblem, x: Array) -> StageResult:
    """The final design verified pose by pose by the exact LP (clarabel's SDP for ``min_stiffness``).

    ``extra["verification"]`` holds, as plain lists, per pose: ``held``, ``peak`` (N, None where
    no tensions hold it), ``tensions`` (N), ``lambda_min`` (N m/rad, with ``min_stiffness``), and
    the summary of `CableTaskProblem.verify()`.
    """
    t0 = time.perf_counter()
    x = np.asarray(x, float)
    v = problem.verify(x)
    ev = problem.evaluate(x[None, :])

    def num(a: Any) -> Any:
        return [None if not np.isfinite(z) else float(z) for z in np.asarray(a, float).reshape(-1)]

    rec = {
        "n_poses": v["n_poses"],
        "n_held": v["n_held"],
        "failing": v["failing"],
        "peak_tension": v["peak_tension"],
        "smallest_tension_slack": v["smallest_tension_slack"],
        "slack_pose": v["slack_pose"],
        "held": [bool(h) for h in v["held"]],
        "peak": num(v["peak"]),
        "tensions": [num(t) for t in v["T"]],
        "lambda_min": None if v["lambda_min"] is None else num(v["lambda_min"]),
    }
    ok = v["n_held"] >= problem.n_required
    status = f"{v['n_held']} of {v['n_poses']} poses hold the load" + ("" if ok else f"; {problem.n_required} required")
    return StageResult(
        "verify", x, ev, int(v["n_poses"]), time.perf_counter() - t0, status, [], x[None, :], {"verification": rec}
    )


#: Global-stage designs that start the IPOPT stage (beside ``starts`` Sobol points).
ELITE_STARTS = 3


def task_starts(problem: CableTaskProblem, glob: StageResult, starts: int, seed: int) -> Array:
    """Starts of the IPOPT stage: the global stage's best designs, then ``starts`` Sobol points."""
    from exoopt.optimize.search.sampling import sobol_points

    elite = np.atleast_2d(glob.elite)[:ELITE_STARTS] if glob.elite.size else glob.x[None, :]
    return np.vstack([elite, sobol_points(problem, int(starts), int(seed) + 7)])


class TaskRefineStage:
    """The IPOPT stage of a cable task (``refine-cable-task``): the exchange method from the global
    stage's best designs and ``starts`` Sobol points
    ([`refine_task_stage`][exoopt.optimize.cable.nlp.refine_task_stage])."""

    name = "refine-cable-task"
    record = True

    def run(self, problem: Problem, state: State, settings: Settings, context: Context) -> StageResult:
        task = _task(problem)
        starts = task_starts(task, state.global_stage, settings.starts, settings.seed)
        return refine_task_stage(
            task, starts, executor=context.executor, checkpoint=context.checkpoint, stage_index=context.index
        )


class TaskVerifyStage:
    """The verification of a cable task's final design pose by pose (``verify-cable-task``;
    [`verification_stage`][exoopt.optimize.cable.nlp.verification_stage]). Recorded, so that the
    result lists it and the problem's final check reads it; its design is the incumbent's."""

    name = "verify-cable-task"
    record = True

    def run(self, problem: Problem, state: State, settings: Settings, context: Context) -> StageResult:
        x, _ = state.incumbent()
        return verification_stage(_task(problem), np.asarray(x, float))


def _task(problem: Problem) -> CableTaskProblem:
    if not isinstance(problem, CableTaskProblem):
        raise TypeError(f"the cable-task stages take a cable task of poses, not a {type(problem).__name__}")
    return problem


#: Fields of a start's record (`exchange`).
_NLP_KEYS = ("x", "objective", "feasible", "n_violated", "converged", "solves")
state_check(
    "cable-nlp",
    ("done",),
    done_of(
        "a start's exchange record",
        lambda v: (
            isinstance(v, dict)
            and all(k in v for k in _NLP_KEYS)
            and isinstance(v["x"], list)
            and all(isinstance(z, float) for z in v["x"])
        ),
    ),
)

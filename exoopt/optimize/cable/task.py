"""Cable design for a task of poses: hold a load at every pose with bounded tensions.

A cable problem file that names ``poses = "exercise.csv"`` (columns ``phi,theta,sigma``,
tilt-and-torsion in degrees, resolved from the problem file's folder) and a load
(``arm_mass`` with ``arm_com``, or a fixed ``moment``) with ``tmin``/``tmax`` is a
`CableTaskProblem`. Per pose ``j`` the question is an LP in the ``m`` cable tensions;
the design couples the poses through the structure matrix ``A(x, R_j)``.

The exact per-pose figure is the **peak tension** ``p_j(x) = min { tau : A T + w_j = 0,
t_min <= T <= tau }`` (`exoopt.cable.tensions.peak_tensions()`): the pose holds the load
within ``[t_min, t_max]`` exactly when ``p_j <= t_max``. With ``[require] min_stiffness = K``
a held pose must also reach ``lambda_min(sym K(T)) >= K`` for some such tensions (the SDP of
`exoopt.cable.stiffness`).

With ``population = ...`` the load is each wearer's arm, held through the two extreme loads
(`exoopt.optimize.cable.population`): ``n_poses`` counts the load cases, ``n_task_poses`` the poses.

Figures (``Evaluation.metrics``): ``held_percent`` (poses that hold the load, and the
stiffness floor where asked), ``peak_tension`` (largest peak over the held poses, N),
``tension_slack`` (``t_max`` minus it, N) and ``peak_tension_all_poses`` (the largest peak
over every pose whatever ``t_max``; +inf, ``null`` in JSON, when some pose cannot be held by
any tensions). Objectives: an expression of ``r1, r2, d1, d2``
or ``peak_tension``; the requirement ``wrench_feasible_percent`` (default 100).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from exoopt.cable.layout import DESIGN_BOUNDS_MM
from exoopt.optimize.cable.poses import TaskScores, failing_pose_rows, read_poses, tension_rows, verify_task
from exoopt.optimize.cable.schema import CABLE_VARIABLES, PEAK_TENSION, SCHEMA
from exoopt.optimize.core.expression import Expression, parse_expression
from exoopt.optimize.core.keywords import keyword_constructor
from exoopt.optimize.core.problem import Evaluation, Problem, free_bounds
from exoopt.optimize.core.schema import ProblemError, ProblemSpec
from exoopt.optimize.core.settings import Settings

Array = NDArray[np.float64]
DIMENSIONS = tuple(CABLE_VARIABLES)
#: Relative tolerance of the exact per-pose checks (a peak within ``t_max (1 + TOL)`` holds).
TOL = 1e-9
#: Peak tension reported for a design that holds no pose at all (N).
NO_POSE = 1e12
#: The reference design of a problem file that gives none (mm).
DEFAULT_DESIGN = {"r1": 200.0, "r2": 100.0, "d1": 100.0, "d2": 200.0}
#: Stage names of a task's pipeline (keys of `STAGES`).
REFINE_STAGE, VERIFY_STAGE = "refine-cable-task", "verify-cable-task"


@keyword_constructor
@dataclass
class CableTaskProblem(Problem):
    """A rehabilitator design over ``r1, r2, d1, d2`` (mm) for a task of poses (module docstring).

    Attributes
    ----------
    build_layout : callable
        ``(r1, r2, d1, d2) -> CableLayout``.
    family : AffineFamily
        The same layouts as an affine map of the design (for the symbolic NLP).
    poses : ndarray, shape (n, 3)
        ``phi, theta, sigma`` (rad).
    R : ndarray, shape (n, 3, 3)
    w : ndarray, shape (n, 3)
        The load's moment at each pose (N m, base frame).
    t_min, t_max : float
        Tension bounds (N).
    percent : float
        Poses that must hold the load (%).
    min_stiffness : float or None
        ``lambda_min(sym K(T))`` floor (N m/rad).
    k_prime : float
        Cables' axial stiffness (N), for ``K(T)``.
    expression : Expression or None
        The minimised expression (None for ``peak_tension``).
    """

    build_layout: Any = None
    family: Any = None
    layout_name: str = "3-3"
    poses: Array = field(default_factory=lambda: np.zeros((0, 3)))
    R: Array = field(default_factory=lambda: np.zeros((0, 3, 3)))
    w: Array = field(default_factory=lambda: np.zeros((0, 3)))
    t_min: float = 0.0
    t_max: float = 1000.0
    percent: float = 100.0
    min_stiffness: float | None = None
    k_prime: float = 1e4
    expression: Expression | None = None
    load: dict[str, Any] = field(default_factory=dict)
    interference: Any = None
    population: Any = None

    mechanism = "cable"
    default_bounds: ClassVar[dict[str, tuple[float, float]] | None] = dict(DESIGN_BOUNDS_MM)
    kind = "cable-task"
    design_picture = "tensions.png"

    @property
    def threaded(self) -> bool:
        return True

    @property
    def n_poses(self) -> int:
        """Load cases: the task's poses, once per load (twice for a population's two extremes)."""
        return int(self.poses.shape[0])

    @property
    def n_loads(self) -> int:
        """Loads a pose is checked under: 1, or a population's extreme wearers (1 or 2)."""
        return 1 if self.population is None else len(self.population.extremes)

    @property
    def n_task_poses(self) -> int:
        """The task's poses (`n_poses` over `n_loads`)."""
        return self.n_poses // self.n_loads

    @property
    def minimizes_peak(self) -> bool:
        return self.terms == PEAK_TENSION

    @property
    def n_required(self) -> int:
        """Poses that must hold the load: ``ceil(percent n / 100)``."""
        return int(np.ceil(self.percent * self.n_poses / 100.0 - 1e-9))

    # -- construction ---------------------------------------------------------------------------
    @classmethod
    def build(cls, spec: ProblemSpec) -> CableTaskProblem:
        from exoopt.cable.design_eval import layout_builder
        from exoopt.cable.layout import AffineFamily, layout_n_n
        from exoopt.cable.pose import tilt_torsion_matrix
        from exoopt.cable.statics import arm_moment

        o = spec.options
        where = f"problem file {str(spec.path)!r}" if spec.path else "problem"
        name = o.get("layout", "3-3")
        if name.lower().endswith(".json"):
            raise ProblemError(
                f"{where}: layout = {name!r}: optimisation varies a parametric layout "
                "(3-3, N-N or a configuration name), not a file of points"
            )
        ref = {d: float(o.get(d, DEFAULT_DESIGN[d])) for d in DIMENSIONS}
        x0 = [ref[d] for d in DIMENSIONS]
        try:
            if "twist" in o:
                parts = name.split("-")
                if not (len(parts) == 2 and parts[0] == parts[1] and parts[0].isdigit() and name != "3-3"):
                    raise ProblemError(f"{where}: twist applies to N-N layouts, not {name!r}")
                nk, tw = int(parts[0]), float(o["twist"])
                build: Any = lambda r1, r2, d1, d2: layout_n_n(nk, r1, r2, d1, d2, tw)  # noqa: E731
            else:
                build = layout_builder(name)
            family = AffineFamily.from_builder(build, x0, name)
        except ValueError as exc:
            raise ProblemError(f"{where}: layout = {name!r}: {exc}") from None
        poses = read_poses(spec.resolve(o["poses"]), where)
        R = tilt_torsion_matrix(poses[:, 0], poses[:, 1], poses[:, 2])
        population = None
        if "population" in o:
            from exoopt.optimize.cable.population import population_load, stack_load_cases

            population = population_load(spec, where)
            poses, R, w = stack_load_cases(poses, R, population.moments(R))
            load: dict[str, Any] = {"population": population.to_dict()}
        elif "moment" in o:
            w = np.broadcast_to(np.asarray(o["moment"], float), (len(R), 3)).copy()
            load = {"moment_nm": list(o["moment"])}
        else:
            mass, com = float(o["arm_mass"]), float(o.get("arm_com", 150.0))
            w = np.asarray(arm_moment(R, mass, com), float)
            load = {"arm_mass_kg": mass, "arm_com_mm": com}
        t_min, t_max = float(o.get("tmin", 0.0)), float(o.get("tmax", 1000.0))
        if t_min > t_max:
            raise ProblemError(f"{where}: tmin = {t_min:g} N exceeds tmax = {t_max:g} N")
        if not spec.objective:
            spec.objective = {"sense": "minimize", "terms": PEAK_TENSION}
        expr = None
        if spec.objective["terms"] != PEAK_TENSION:
            expr = parse_expression(spec.objective["terms"], list(DIMENSIONS))
        free = tuple(d for d in DIMENSIONS if d in spec.bounds)
        if not free:
            raise ProblemError(f"{where}: [bounds] names no variable, so there is nothing to optimise")
        load.update({"t_min": t_min, "t_max": t_max})
        ms = spec.require.get("min_stiffness")
        kp = float(o.get("k_prime", 1e4))
        if ms is not None:
            load.update({"min_stiffness": ms, "k_prime": kp})
        elif "k_prime" in o:
            raise ProblemError(f"{where}: k_prime applies with [require] min_stiffness only (remove it)")
        interference = None
        geo = {k: float(o[k]) for k in ("humerus_length", "humerus_radius", "cable_clearance") if k in o}
        if geo and not o.get("interference", False):
            raise ProblemError(
                f"{where}: {', '.join(geo)} apply only with interference = true (add it, or remove them)"
            )
        if o.get("interference", False):
            from exoopt.cable.interference import Interference

            try:
                interference = Interference(**geo)
            except ValueError as exc:
                raise ProblemError(f"{where}: {exc}") from None
        return cls(
            spec,
            DIMENSIONS,
            free,
            *free_bounds(spec.bounds, free),
            ref,
            build_layout=build,
            family=family,
            layout_name=name,
            poses=poses,
            R=R,
            w=w,
            t_min=t_min,
            t_max=t_max,
            percent=float(spec.require.get("wrench_feasible_percent", 100.0)),
            min_stiffness=ms,
            k_prime=kp,
            expression=expr,
            load=load,
            interference=interference,
            population=population,
        )

    # -- exact per-pose figures -------------------------------------------------------------
    def designs_mm(self, X: Array) -> Array:
        """``(k, 4)`` designs ``r1, r2, d1, d2`` (mm) from free variables ``(k, n_free)``."""
        v = self.all_variables(X)
        return np.stack([v[d] for d in DIMENSIONS], axis=1)

    def peaks(self, X: Array, poses: NDArray[np.int64] | None = None) -> Array:
        """Exact peak tensions ``(k, n)`` N of designs ``X`` at every pose (or the ``poses`` given)."""
        from exoopt.cable.kernels.peak import peak_faces, peak_tension_designs

        D = self.designs_mm(X)
        idx = np.arange(self.n_poses) if poses is None else np.asarray(poses, np.int64)
        P = np.empty((len(D), self.family.m, 3))
        B = np.empty_like(P)
        for i, d in enumerate(D):
            P[i], B[i] = self.family.points(d)
        ph, th, sg = (np.ascontiguousarray(self.poses[idx, c]) for c in range(3))
        w = np.ascontiguousarray(self.w[idx])
        out = peak_tension_designs(ph, th, sg, P, B, w, self.t_min, peak_faces(P.shape[1]))
        return np.asarray(out, float)

    def holds_peak(self, peak: Array) -> NDArray[np.bool_]:
        """Where a peak tension (N) is within ``t_max`` (relative tolerance `TOL`)."""
        return np.asarray(peak <= self.t_max * (1.0 + TOL))

    def stiff_enough(self, x: Array, poses: NDArray[np.int64]) -> NDArray[np.bool_]:
        """Whether some tensions within the bounds hold the load at ``poses`` with
        ``lambda_min(sym K(T)) >= min_stiffness`` (design ``x``, free variables)."""
        from exoopt.cable.stiffness import stiffness_feasible

        assert self.min_stiffness is not None
        if len(poses) == 0:
            return np.zeros(0, bool)
        lay = self.build_layout(*self.designs_mm(np.asarray(x)[None, :])[0])
        stiff, _ = stiffness_feasible(
            self.R[poses], lay, self.w[poses], self.t_min, self.t_max, self.k_prime, self.min_stiffness * (1 - TOL)
        )
        return np.asarray(stiff)

    def interference_free(self, x: Array, poses: NDArray[np.int64]) -> NDArray[np.bool_]:
        """Whether every cable-arm and cable-cable margin is ``>= 0`` at ``poses`` (exact kernel;
        all True without ``interference = true``)."""
        if self.interference is None or len(poses) == 0:
            return np.ones(len(poses), bool)
        arm, cab = self.interference_margins(x, poses)
        return np.asarray((arm >= -1e-9) & (cab >= -1e-9))

    def interference_margins(self, x: Array, poses: NDArray[np.int64]) -> tuple[Array, Array]:
        """Smallest cable-arm and cable-cable margin (mm) of design ``x`` at ``poses``."""
        from exoopt.cable.interference import margins_batch

        lay = self.build_layout(*self.designs_mm(np.asarray(x)[None, :])[0])
        ph, th, sg = (self.poses[poses, c] for c in range(3))
        return margins_batch(ph, th, sg, lay, self.interference)

    def task_scores(self, X: Array) -> TaskScores:
        """Exact peaks and held poses of designs ``X`` ``(k, n_free)``."""
        X = np.atleast_2d(np.asarray(X, float))
        peak = self.peaks(X)
        held = self.holds_peak(peak)
        for i in range(len(X)):
            if self.interference is not None:
                j = np.flatnonzero(held[i])
                held[i, j] = self.interference_free(X[i], j)
            if self.min_stiffness is not None:
                j = np.flatnonzero(held[i])
                held[i, j] = self.stiff_enough(X[i], j)
        return TaskScores(peak, held)

    def objective_values(self, X: Array, peak_held: Array) -> Array:
        """The objective per design: the expression, or the largest peak over the held poses (N)."""
        if self.expression is None:
            return peak_held
        return self.expression_values(np.atleast_2d(X))

    def key_count(self) -> int:
        """Columns of `evaluate`'s keys, known without evaluating (checked on a resumed checkpoint)."""
        return 2 if self.expression is not None else 1

    def evaluate(self, X: Array) -> Evaluation:
        X = np.atleast_2d(np.asarray(X, float))
        s = self.task_scores(X)
        n = self.n_poses
        if self.n_loads > 1:  # a pose is held when every kept wearer's load is (both extremes)
            m = self.n_task_poses
            held_pct = 100.0 * s.held.reshape(len(X), self.n_loads, m).all(axis=1).sum(axis=1) / m
        else:
            held_pct = 100.0 * s.held.sum(axis=1) / n
        pk = np.where(s.held, s.peak, -np.inf).max(axis=1, initial=-np.inf)
        pk = np.where(np.isfinite(pk), pk, NO_POSE)
        short = np.maximum(0.0, self.n_required - s.held.sum(axis=1)) * (100.0 / n)
        # a continuous guide between equal counts: how far the failing poses' peaks are above t_max
        # (each failing pose adds less than one pose's share, so fewer failing poses always rank first)
        excess = np.where(s.held, 0.0, np.nan_to_num((s.peak - self.t_max) / max(self.t_max, 1e-12), posinf=1e12))
        excess = np.clip(excess, 0.0, None)
        frac = np.where(s.held, 0.0, excess / (1.0 + excess))
        nfail = np.maximum((~s.held).sum(axis=1), 1)
        viol = np.where(short > 0, short + (100.0 / n) * 0.5 * (1.0 + frac.sum(axis=1) / nfail), 0.0)
        obj = self.objective_values(X, pk)
        if self.expression is not None:
            bad = ~np.isfinite(obj)  # not a number: infeasible, never ranked by its value
            viol = np.where(bad, np.inf, viol)
            keys = np.stack([np.where(bad, np.inf, obj), pk], 1)
        else:
            keys = obj[:, None]
        metrics = {
            "held_percent": held_pct,
            "peak_tension": pk,
            "tension_slack": self.t_max - pk,
            "peak_tension_all_poses": s.peak.max(axis=1, initial=-np.inf),
        }
        return Evaluation(keys, viol, obj, metrics)

    def model_dict(self) -> dict[str, Any]:
        return {
            "mechanism": "cable",
            "layout": self.layout_name,
            "poses": self.spec.options.get("poses"),
            "n_poses": self.n_task_poses,
            **({"n_load_cases": self.n_poses} if self.population is not None else {}),
            "load": dict(self.load),
            "required_percent": self.percent,
            "interference": None if self.interference is None else self.interference.to_json(),
        }

    # -- verification -------------------------------------------------------------------------
    def verify(self, x: Array) -> dict[str, Any]:
        """Pose-by-pose verification of one design (free variables) by the exact LP (and SDP):
        `exoopt.optimize.cable.poses.verify_task`."""
        return verify_task(self, x)

    # -- the pipeline and the report (what differs from the other kinds) ------------------------
    def default_settings(self) -> Settings:
        """A short complex search seeds IPOPT, which does the fine work on every pose."""
        return Settings("complex", 24, 10, True, 0, 3, 3, 25.0)

    def allowed_methods(self) -> tuple[str, ...]:
        return tuple(m for m in SCHEMA.methods if m != "nsga2")

    def stage_names(self, settings: Settings) -> list[str]:
        """The global stage, IPOPT with the exchange over poses (``refine`` on), the verification."""
        return [settings.method, *([REFINE_STAGE] if settings.refine else []), VERIFY_STAGE]

    @staticmethod
    def verification_of(stages: list[Any]) -> dict[str, Any] | None:
        """The record of the last verification stage in ``stages`` (None if there is none)."""
        for st in reversed(stages):
            if st.method == "verify" and "verification" in st.extra:
                return dict(st.extra["verification"])
        return None

    def final_check(self, x: Array, stages: list[Any]) -> bool:
        """The verification found at least ``n_required`` poses holding the load."""
        v = self.verification_of(stages)
        return v is not None and int(v["n_held"]) >= self.n_required

    def report(self, stages: list[Any]) -> dict[str, Any]:
        """The ``result.json`` fields of a verified task (degrees at the surface)."""
        v = self.verification_of(stages)
        if v is None:
            return {}
        deg = np.degrees(self.poses)
        n = self.n_task_poses

        def pose(j: int) -> dict[str, Any]:
            out = {
                "index": int(j % n),
                "phi": round(float(deg[j, 0]), 6),
                "theta": round(float(deg[j, 1]), 6),
                "sigma": round(float(deg[j, 2]), 6),
                "peak": v["peak"][j],
            }
            if self.population is not None:
                out["wearer"] = int(self.population.extremes[j // n])
            return out

        out: dict[str, Any] = {
            "peak_tension": v["peak_tension"],
            "smallest_tension_slack": v["smallest_tension_slack"],
            "smallest_tension_slack_pose": pose(v["slack_pose"]),
            "poses_verified": v["n_poses"],
            "poses_held": v["n_held"],
            "poses_required": self.n_required,
        }
        if self.population is not None:
            out.update(self.population.report(v, n))
        if v["lambda_min"] is not None:
            lam = [z for z, h in zip(v["lambda_min"], v["held"], strict=True) if h and z is not None]
            out["lambda_min_smallest"] = min(lam) if lam else None
        if v["failing"]:
            out["failing_poses"] = [pose(j) for j in v["failing"]]
        return out

    def result_section(self, finals: dict[str, Any], margins: dict[str, Any], stages: list[Any]) -> dict[str, Any]:
        """The verification's summary (`report`)."""
        return self.report(stages)

    def margins_report(self, x: Array, ev: Evaluation, feasible: bool) -> dict[str, Any]:
        """For a design that misses the requirement: the share of poses held and every failing pose."""
        if feasible:
            return {}
        v = self.verify(np.asarray(x, float))
        rows = failing_pose_rows(v, np.degrees(self.poses))
        n = self.n_task_poses
        held = np.asarray(v["held"], bool).reshape(self.n_loads, n).all(axis=0)
        if self.population is not None:  # a load case is a pose under one extreme wearer's load
            for row in rows:
                row["wearer"] = int(self.population.extremes[row["index"] // n])
                row["index"] %= n
        return {
            "violations": {
                "wrench_feasible_percent": {"required": self.percent, "achieved": 100.0 * held.sum() / n},
                "failing_poses": rows,
            }
        }

    # -- the result folder ----------------------------------------------------------------------
    def tension_columns(self) -> list[str]:
        """Header of ``tensions.csv`` (with a population: a last column ``wearer``, the extreme
        wearer whose load the row holds)."""
        cols = ["pose", "phi", "theta", "sigma", "held", "peak"] + [f"t{i + 1}" for i in range(self.family.m)]
        cols += ["slack_tmin", "slack_tmax"]
        if self.min_stiffness is not None:
            cols.append("lambda_min")
        if self.interference is not None:
            cols.append("clearance")
        if self.population is not None:
            cols.append("wearer")
        return cols

    def write_result_files(self, result: Any, folder: Path) -> list[Path]:
        """``tensions.csv``: per pose of the verified design (angles in degrees, tensions in N,
        ``lambda_min`` in N m/rad, clearance in mm; empty cells where a pose cannot be held)."""
        from exoopt.csvfiles import write_csv

        v = self.verify(np.asarray(result.x, float))
        rows = tension_rows(v, np.degrees(self.poses), self.t_min, self.t_max)
        if self.population is not None:
            self.population.number_rows(rows, self.n_task_poses)
        path = Path(folder) / "tensions.csv"
        write_csv(path, self.tension_columns(), rows)
        return [path]

    def plot_design(self, x: Array, path: Path) -> Path:
        """``tensions.png``: the tensions along the task, the reference design's peak beside them."""
        from exoopt.plotting import plot_task_tensions

        v = self.verify(np.asarray(x, float))
        ref = np.array([self.reference[n] for n in self.free], float)
        ref_peak = self.peaks(ref[None, :])[0]
        d = self.design_dict(np.asarray(x, float))
        title = f"{self.layout_name} layout r1 {d['r1']:.0f}, r2 {d['r2']:.0f}, d1 {d['d1']:.0f}, d2 {d['d2']:.0f} mm"
        r = self.reference
        label = f"reference {r['r1']:.0f}/{r['r2']:.0f}/{r['d1']:.0f}/{r['d2']:.0f} mm"
        if self.population is not None:
            title += " (poses under the lightest kept wearer, then the heaviest)"
        plot_task_tensions(v["T"], v["held"], self.t_min, self.t_max, path, title, ref_peak, label)
        return path

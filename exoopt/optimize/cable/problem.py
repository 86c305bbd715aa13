"""Cable rehabilitator problems: the four ring dimensions (mm) of a layout family, scored by WMI,
GSCI and (under the arm's weight) the wrench-feasible share ``wfi`` and, with a minimum
stiffness, the stiffness-feasible share ``sfi`` (docs/cable-stiffness.md)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from exoopt.cable.layout import DESIGN_BOUNDS_MM
from exoopt.optimize.cable.schema import CABLE_VARIABLES
from exoopt.optimize.core.expression import Expression, parse_expression
from exoopt.optimize.core.keywords import keyword_constructor
from exoopt.optimize.core.problem import Evaluation, Problem, free_bounds
from exoopt.optimize.core.schema import ProblemError, ProblemSpec
from exoopt.optimize.core.settings import Settings
from exoopt.published import seed001_design

Array = NDArray[np.float64]
DIMENSIONS = tuple(CABLE_VARIABLES)
#: The reference design of a problem file that gives none: Mustafa et al.'s initial design (mm).
CABLE_DEFAULT_DESIGN = dict(zip(DIMENSIONS, seed001_design("initial_3_3"), strict=True))


@keyword_constructor
@dataclass
class CableProblem(Problem):
    """A cable-driven rehabilitator problem over ``r1, r2, d1, d2`` (mm)."""

    family: Any = None
    n: int = 25
    limits: Any = None
    load: Any = None
    expression: Expression | None = None
    interference: Any = None

    mechanism = "cable"
    default_bounds: ClassVar[dict[str, tuple[float, float]] | None] = dict(DESIGN_BOUNDS_MM)
    polish_budget = 160  # a cable design costs ~500 times an exoskeleton design
    design_picture = "workspace.png"

    @classmethod
    def build(cls, spec: ProblemSpec) -> CableProblem:
        from exoopt.cable.design_eval import ArmLoad, layout_builder
        from exoopt.cable.layout import layout_n_n, n_n_count
        from exoopt.cable.workspace import WorkspaceLimits
        from exoopt.csvfiles import read_table, refuse_repeats

        o = spec.options
        where = f"problem file {str(spec.path)!r}" if spec.path else "problem"
        for k in ("tension_stiffness", "k_prime"):
            if k in o and not (k == "k_prime" and "min_stiffness" in o):
                raise ProblemError(
                    f"{where}: {k} is an evaluation option of exoopt cable; optimisation scores "
                    "eq. (3)'s stiffness, and the full K(T) only through sfi (min_stiffness) (remove it)"
                )
        name = o.get("layout", "3-3")
        if name.lower().endswith(".json"):
            raise ProblemError(
                f"{where}: layout = {name!r}: optimisation varies a parametric layout "
                "(3-3, N-N or a configuration name), not a file of points"
            )
        try:
            if "twist" in o:
                count = n_n_count(name)
                if count is None or name == "3-3":
                    raise ProblemError(f"{where}: twist applies to N-N layouts, not {name!r}")
                nk, tw = count, float(o["twist"])
                family: Any = lambda r1, r2, d1, d2: layout_n_n(nk, r1, r2, d1, d2, tw)  # noqa: E731
            else:
                family = name
                layout_builder(name)(*(CABLE_DEFAULT_DESIGN[d] for d in DIMENSIONS))
        except ValueError as exc:
            raise ProblemError(f"{where}: layout = {name!r}: {exc}") from None
        profile = None
        if "profile" in o:
            prof = read_table(spec.resolve(o["profile"]), ("phi", "theta_max"), "profile")
            refuse_repeats(prof, 0, "phi", spec.resolve(o["profile"]), "profile")
            profile = (tuple(prof[:, 0]), tuple(prof[:, 1]))
        tmax = o.get("theta_max", 140.0)
        if not 0.0 < tmax <= 180.0:
            raise ProblemError(f"{where}: theta_max = {tmax:g} must be in (0, 180] degrees")
        limits = WorkspaceLimits(theta_max_deg=tmax, theta_max_profile=profile)
        load = None
        if "arm_mass" in o:
            if o["arm_mass"] < 0 or o.get("arm_com", 150.0) < 0:
                raise ProblemError(f"{where}: arm_mass and arm_com must not be negative")
            load = ArmLoad(
                o["arm_mass"],
                o.get("arm_com", 150.0),
                o.get("tmin", 0.0),
                o.get("tmax", 1000.0),
                o.get("min_stiffness"),
                o.get("k_prime", 1e4),
            )
        if "min_stiffness" in o and load is None:
            raise ProblemError(f"{where}: min_stiffness needs the arm's load (arm_mass, arm_com, tmin, tmax)")
        interference = None
        if o.get("interference", False):
            from exoopt.cable.interference import Interference

            interference = Interference(
                **{k: float(o[k]) for k in ("humerus_length", "humerus_radius", "cable_clearance") if k in o}
            )
        if not spec.objective:
            spec.objective = {"sense": "maximize", "terms": ["wmi"]}
        if "wfi" in spec.objective.get("terms", []) or "wfi" in spec.require:
            if load is None:
                raise ProblemError(f"{where}: wfi needs the arm's load (arm_mass, arm_com, tmin, tmax)")
        if "sfi" in spec.objective.get("terms", []) or "sfi" in spec.require:
            if load is None or load.min_stiffness is None:
                raise ProblemError(
                    f"{where}: sfi needs the arm's load (arm_mass, arm_com, tmin, tmax) and min_stiffness (N m/rad)"
                )
        ref = {d: float(o.get(d, CABLE_DEFAULT_DESIGN[d])) for d in DIMENSIONS}
        free = tuple(d for d in DIMENSIONS if d in spec.bounds)
        if not free:
            raise ProblemError(f"{where}: [bounds] names no variable, so there is nothing to optimise")
        expr = (
            parse_expression(spec.objective["terms"], list(DIMENSIONS))
            if spec.objective["sense"] == "minimize"
            else None
        )
        problem = cls(
            spec,
            DIMENSIONS,
            free,
            *free_bounds(spec.bounds, free),
            ref,
            family=family,
            n=int(o.get("n", 25)),
            limits=limits,
            load=load,
            expression=expr,
            interference=interference,
        )
        problem.check_objective_at_reference()
        return problem

    def scores(self, X: Array) -> Any:
        from exoopt.cable.design_eval import evaluate_designs

        v = self.all_variables(X)
        D = np.stack([v[d] for d in DIMENSIONS], axis=1)
        return evaluate_designs(self.family, D, self.n, self.limits, self.load, self.interference)

    def key_count(self) -> int:
        """Columns of `evaluate`'s keys, known without evaluating (checked on a resumed checkpoint)."""
        if self.expression is not None or self.is_pareto:
            return 2
        return 3 if self.terms[0] != "wmi" else 2

    def evaluate(self, X: Array) -> Evaluation:
        X = np.atleast_2d(np.asarray(X, float))
        s = self.scores(X)
        metrics = {"wmi": np.asarray(s.wmi, float), "gsci": np.asarray(s.gsci, float)}
        if s.wfi is not None:
            metrics["wfi"] = np.asarray(s.wfi, float)
        if s.n_unresolved is not None:
            # poses no tension solve settled (counted as not wrench-feasible, but not known to be infeasible)
            metrics["n_unresolved_poses"] = np.asarray(s.n_unresolved, float)
        if s.sfi is not None:
            metrics["sfi"] = np.asarray(s.sfi, float)
        if s.interference_free is not None:
            metrics["interference_free"] = np.asarray(s.interference_free, float)
        viol = np.zeros(len(X))
        for k, v in self.spec.require.items():
            viol = viol + np.maximum(0.0, v - metrics[k])
        t = self.terms
        if self.expression is not None:
            val = self.expression_values(X)
            bad = ~np.isfinite(val)  # not a number: infeasible, never ranked by its value
            key = np.where(bad, np.inf, val)
            return Evaluation(np.stack([key, -metrics["wmi"]], 1), np.where(bad, np.inf, viol), val, metrics)
        if self.is_pareto:
            return Evaluation(np.stack([-metrics[t[0]], -metrics[t[1]]], 1), viol, metrics[t[0]], metrics)
        first = metrics[t[0]]
        # WMI first, GSCI only between equal WMI (Mustafa et al.); wfi or sfi, then WMI, then GSCI
        keys = [-first] + ([-metrics["wmi"]] if t[0] != "wmi" else []) + [-metrics["gsci"]]
        return Evaluation(np.stack(keys, 1), viol, first, metrics)

    def default_settings(self) -> Settings:
        """The defaults of a cable rehabilitator problem.

        - Mustafa et al.'s modified complex search, four restarts, then a compass search;
        - a front of WMI against GSCI: NSGA-II 100 x 100, then the polish of the WMI end and of
          WMI at GSCI >= g (the complex search, 24 x 25 / 4 = 150 iterations per target, and a
          compass search).
        """
        if self.is_pareto:
            return Settings(
                "nsga2", 100, 100, False, 0, 10, 1, 10.0, front_polish=True, front_population=24, front_generations=25
            )
        return Settings("complex", 40, 25, True, 0, 4, 4, 25.0)

    def front_stages(self, settings: Settings) -> list[str]:
        """The polish of a front of WMI against GSCI (``front_polish``,
        [`exoopt.optimize.cable.front`][exoopt.optimize.cable.front])."""
        return ["cable-front-polish"] if settings.front_polish else []

    def model_dict(self) -> dict[str, Any]:
        return {
            "mechanism": "cable",
            "layout": self.spec.options.get("layout", "3-3"),
            "n": self.n,
            "theta_max_deg": self.limits.theta_max_deg,
            "profile": self.spec.options.get("profile"),
            "interference": None if self.interference is None else self.interference.to_json(),
            "load": None
            if self.load is None
            else {
                "arm_mass_kg": self.load.mass_kg,
                "arm_com_mm": self.load.com_mm,
                "t_min": self.load.t_min,
                "t_max": self.load.t_max,
                "min_stiffness": self.load.min_stiffness,
                "k_prime": self.load.k_prime if self.load.min_stiffness is not None else None,
            },
        }

    def plot_design(self, x: Array, path: Path) -> Path:
        """The workspace of design ``x`` (under the arm's load when the problem has one)."""
        from exoopt.cable.design_eval import layout_builder
        from exoopt.cable.workspace import arm_load, evaluate_workspace
        from exoopt.plotting import plot_cable_workspace

        v = self.design_dict(x)
        layout = layout_builder(self.family)(v["r1"], v["r2"], v["d1"], v["d2"])
        kw: dict[str, Any] = {}
        if self.load is not None:
            load = arm_load(self.load.mass_kg, self.load.com_mm)
            kw = {"load": load, "t_min": self.load.t_min, "t_max": self.load.t_max}
        res = evaluate_workspace(layout, self.n, self.limits, **kw)
        plot_cable_workspace(res, path, layout=layout, limits=self.limits)
        return path


__all__ = ["CABLE_DEFAULT_DESIGN", "DIMENSIONS", "CableProblem"]

"""Exoskeleton problems: the five design angles of the 3R exoskeleton (degrees) and optionally ``eps``,
scored by the ROM of a [`RomModel`][exoopt.exo.RomModel] (or an expression of the angles under
a ROM requirement)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from exoopt.exo.design import BOUNDS_DEG, REFERENCE_DESIGN_DEG
from exoopt.optimize.core.expression import Expression, parse_expression
from exoopt.optimize.core.keywords import keyword_constructor
from exoopt.optimize.core.problem import Evaluation, Problem, free_bounds
from exoopt.optimize.core.schema import ProblemError, ProblemSpec
from exoopt.optimize.core.settings import Settings
from exoopt.optimize.exo.model import build_rom_model
from exoopt.optimize.exo.sample_sets import LARGE_SAMPLES, LargeSet, build_large_set
from exoopt.optimize.exo.schema import EXO_VARIABLES

Array = NDArray[np.float64]


@keyword_constructor
@dataclass
class ExoProblem(Problem):
    """A 3R exoskeleton problem over the five design angles (degrees) and optionally ``eps``."""

    model: Any = None
    expression: Expression | None = None
    _validation: Any = None
    #: The large sample sets built for this problem, by ``(role, n_samples)`` (`large_set`).
    large_sets: dict[tuple[str, int], LargeSet | None] = field(default_factory=dict, repr=False, compare=False)

    mechanism = "exo"
    default_bounds: ClassVar[dict[str, tuple[float, float]] | None] = dict(BOUNDS_DEG)
    polish_budget = 4000
    design_picture = "rom-map.png"

    @property
    def threaded(self) -> bool:
        return bool(self.model.threaded)

    @classmethod
    def build(cls, spec: ProblemSpec, model: Any = None) -> ExoProblem:
        """The problem of a validated spec; ``model`` (a [`RomModel`][exoopt.exo.RomModel]) instead of
        the one the spec describes, when a caller has built it (the command line's grid)."""
        o = spec.options
        names: tuple[str, ...] = (*EXO_VARIABLES, "eps")
        ref = dict(zip(EXO_VARIABLES, o.get("design", REFERENCE_DESIGN_DEG), strict=True))
        ref["eps"] = float(o.get("eps", 0.0))
        bounds = dict(spec.bounds)
        if not spec.objective:
            spec.objective = {"sense": "maximize", "terms": ["rom"]}
        free = tuple(n for n in names if n in bounds)
        if not free:
            raise ProblemError(
                f"problem file {str(spec.path)!r}: [bounds] names no variable, so there is nothing to optimise"
            )
        expr = None
        if spec.objective["sense"] == "minimize":
            expr = parse_expression(spec.objective["terms"], list(EXO_VARIABLES))
        if model is None:
            model = build_rom_model(spec)
        problem = cls(
            spec,
            names,
            free,
            *free_bounds(bounds, free),
            ref,
            model=model,
            expression=expr,
        )
        problem.check_objective_at_reference()
        return problem

    @property
    def required_percent(self) -> float | None:
        return self.spec.require.get("reached_percent")

    @property
    def population(self) -> Any:
        """The [`PopulationModel`][exoopt.exo.population.PopulationModel] of a problem with a
        population (``population = ...``), else None."""
        from exoopt.exo.population import PopulationModel

        return self.model if isinstance(self.model, PopulationModel) else None

    def population_requirements(self) -> dict[str, tuple[Any, float]]:
        """``{name: (statistic, required percent)}`` of a population's ``[require]`` statistics."""
        from exoopt.human.population import PopulationStatistic

        return {k: (PopulationStatistic.parse(k), v) for k, v in self.spec.require.items() if k.startswith("rom_")}

    def validation_model(self) -> Any:
        """The model over an independent sample set (built on first use; None for file samples)."""
        if self._validation is None:
            self._validation = build_rom_model(self.spec, validation=True) or False
        return self._validation or None

    def on_model(self, model: Any) -> ExoProblem:
        """The same problem counted on another model's samples (for searches on a large set)."""
        return dataclasses.replace(self, model=model, _validation=None, large_sets={})

    def large_set(self, role: str, n_samples: int) -> LargeSet | None:
        """The ``role`` set of ``n_samples`` rotations
        ([`build_large_set`][exoopt.optimize.exo.sample_sets.build_large_set]), built once per role and size."""
        key = (role, int(n_samples))
        if key not in self.large_sets:
            self.large_sets[key] = build_large_set(self, role, int(n_samples))
        return self.large_sets[key]

    def designs_rad(self, X: Array) -> tuple[Array, Array]:
        """``(designs (k, 5) rad, eps (k,))`` of a population of free variables."""
        v = self.all_variables(X)
        D = np.radians(np.stack([v[n] for n in EXO_VARIABLES], axis=1))
        return D, v["eps"]

    def rom(self, X: Array, model: Any = None) -> Array:
        """ROM (percent) of each design, shape ``(k,)``."""
        D, eps = self.designs_rad(X)
        m = model if model is not None else self.model
        return np.asarray(m.rom_of_designs(D, eps=eps if "eps" in self.free else None), float)

    def _population_evaluation(self, X: Array) -> tuple[Array, Array, dict[str, Array]]:
        """``(rom, violation, metrics)`` of a population problem: the model's statistic, the summed
        shortfalls of the required statistics, and every statistic reported (percent)."""
        from exoopt.human.population import PopulationStatistic

        pm = self.population
        D, eps = self.designs_rad(X)
        W = pm.wearer_roms(D, eps if "eps" in self.free else None)
        rom = np.asarray(pm.statistic(W), float)
        viol = np.zeros(len(rom))
        metrics = {"rom_percent": rom, "rom_mean": W.mean(1), "rom_min": W.min(1)}
        for k, (stat, req) in self.population_requirements().items():
            v = np.asarray(stat(W), float)
            metrics[k] = v
            viol += np.maximum(0.0, req - v)
        q = PopulationStatistic("quantile", 0.1)
        metrics.setdefault("rom_quantile(0.1)", np.asarray(q(W), float))
        return rom, viol, metrics

    def key_count(self) -> int:
        """Columns of `evaluate`'s keys, known without evaluating (checked on a resumed checkpoint)."""
        return 2 if self.is_pareto or self.expression is not None else 1

    def evaluate(self, X: Array) -> Evaluation:
        X = np.atleast_2d(np.asarray(X, float))
        if self.population is not None:
            rom, viol, metrics = self._population_evaluation(X)
        else:
            rom = self.rom(X)
            req = self.required_percent
            viol = np.maximum(0.0, req - rom) if req is not None else np.zeros(len(rom))
            metrics = {"rom_percent": rom}
        if self.is_pareto:
            eps = self.all_variables(X)["eps"]
            return Evaluation(np.stack([-rom, -eps], 1), viol, rom, {**metrics, "eps": eps})
        if self.expression is not None:
            val = self.expression_values(X)
            bad = ~np.isfinite(val)  # not a number: infeasible, never ranked by its value
            key = np.where(bad, np.inf, val)
            # ties (equal cost) go to the larger ROM
            return Evaluation(np.stack([key, -rom], 1), np.where(bad, np.inf, viol), val, metrics)
        return Evaluation(-rom[:, None], viol, rom, metrics)

    def objective_casadi(self) -> Callable[[Any], Any] | None:
        """The minimised expression as a function of the five design angles in radians (CasADi)."""
        if self.expression is None:
            return None
        expr = self.expression

        def f(d: Any) -> Any:
            values = {n: d[i] * (180.0 / math.pi) for i, n in enumerate(EXO_VARIABLES)}
            return expr.casadi(values)

        return f

    # -- what differs from a cable problem -----------------------------------------------------------
    def default_settings(self) -> Settings:
        """The defaults of an exoskeleton problem, by its objective.

        - a ROM-eps front: NSGA-II 100 x 100, then the eps-constraint polish; the selection set's
          ROM per point;
        - minimise an expression: a GA 200 x 50 with the requirement as a constraint, IPOPT
          refinement, the validation set;
        - maximise ROM: differential evolution, 100 x 500 designs on the training set in three
          independent runs, then their final populations finished on the selection set
          (re-ranked, DE 100 x 40 from them) and the validation set; the IPOPT surrogate and the
          compass searches on the training and the selection set: measured, off.
        """
        if self.is_pareto:
            return Settings(
                "nsga2", 100, 100, False, 0, 10, 1, 10.0, front_polish=True, selection_samples=LARGE_SAMPLES
            )
        if self.sense == "minimize":
            return Settings("ga", 200, 50, True, 0, 6, 3, 10.0, validation_samples=LARGE_SAMPLES)
        return Settings(
            "de",
            100,
            500,
            False,
            0,
            100,
            32,
            10.0,
            polish=False,
            selection_samples=LARGE_SAMPLES,
            validation_samples=LARGE_SAMPLES,
            select_polish=0,
            select_generations=40,
            restarts=3,
        )

    def refinement_stages(self) -> list[str]:
        """IPOPT on the ROM surrogate (maximise ROM), or the exchange method on every margin of
        every required sample (``reached_percent = 100``); none when ``eps`` is searched."""
        if "eps" in self.free or self.population is not None:
            return []
        if self.sense == "maximize":
            return ["refine-rom"]
        if self.required_percent is not None and self.required_percent >= 100.0:
            return ["refine-hard"]
        return []

    def final_stages(self) -> list[str]:
        """The validation on an independent sample set (not when ``eps`` is searched)."""
        return [] if "eps" in self.free else ["validate"]

    def front_stages(self, settings: Settings) -> list[str]:
        """The ε-constraint polish of a ROM-ε front (``front_polish``)."""
        return ["front-polish"] if settings.front_polish and "eps" in self.free else []

    def selection_stages(self, settings: Settings) -> list[str]:
        """The selection stage of a ROM problem with a selection set (``selection_samples`` > 0)."""
        if self.sense != "maximize" or "eps" in self.free or "samples" in self.spec.options:
            return []
        return ["select"] if settings.selection_samples > 0 else []

    def validation_report(self, x: Array, settings: Settings | None = None) -> dict[str, Any]:
        """The sets of [`exoopt.optimize.exo.sample_sets`][exoopt.optimize.exo.sample_sets] and ``x`` on them:
        ``sample_sets`` (each set's method, seed, size, human-feasible count and the ROM of ``x``
        with its binomial standard error), ``selection_rom_percent``, ``validation_rom_percent``
        and ``validation_rom_se`` (empty when ``eps`` is searched; no large set when the samples
        come from a file or its size is 0)."""
        from exoopt.optimize.exo.sample_sets import sample_sets

        if "eps" in self.free:
            return {}
        sets = sample_sets(self, settings, x)
        out: dict[str, Any] = {"sample_sets": sets}
        if "selection" in sets:
            out["selection_rom_percent"] = sets["selection"]["rom_percent"]
        if "validation" in sets:
            out["validation_rom_percent"] = sets["validation"]["rom_percent"]
            out["validation_rom_se"] = sets["validation"]["rom_se"]
        if self.population is not None:
            # a statistic over wearers has no binomial error: the union's count is not its denominator
            for entry in sets.values():
                entry["rom_se"] = None
            if "validation_rom_se" in out:
                out["validation_rom_se"] = None
            out["population"] = self.population_report(x, settings)
        return out

    def population_report(self, x: Array, settings: Settings | None = None) -> dict[str, Any]:
        """The distribution over the wearers of design ``x``'s ROM on each sample set: ``source``,
        ``n_wearers``, ``statistic`` and, per set (``training``, and with ``settings`` the
        ``validation`` set), `exoopt.human.population.summary` with the statistic's ``value``."""
        from exoopt.exo.design import Design
        from exoopt.human.population import summary

        D, _ = self.designs_rad(np.asarray(x, float)[None, :])
        design = Design(*D[0])
        pm = self.population
        out: dict[str, Any] = {
            "source": pm.population.source,
            "n_wearers": pm.n_wearers,
            "statistic": pm.statistic.name,
        }
        models = {"training": pm}
        n = settings.validation_samples if settings is not None else 0
        large = self.large_set("validation", int(n)) if n else None
        if large is not None:
            models["validation"] = large.model
        for role, m in models.items():
            r = m.report(design)
            out[role] = {"value": r["value"], **summary(np.asarray(r["per_wearer"]["rom_percent"]))}
        return out

    def model_dict(self) -> dict[str, Any]:
        m = self.model
        return {
            "mechanism": "exo",
            "mode": m.mode,
            "eps": None if "eps" in self.free else m.eps,
            "clearance": m.clearance_deg,
            "task": m.samples.task_name,
            "n_samples": m.samples.n_samples,
            "n_human": m.samples.n_human,
            "collision": m.collision.to_dict(),
            "constraints": list(m.constraints.names) if m.constraints is not None else None,
            **(
                {"population": {"source": m.population.source, "n_wearers": m.n_wearers, "statistic": m.statistic.name}}
                if self.population is not None
                else {}
            ),
        }

    def margins_report(self, x: Array, ev: Evaluation, feasible: bool) -> dict[str, Any]:
        """``min_margins`` and ``margin_units`` of the design, and its ``violations`` when infeasible."""
        margins, units = self.min_margins(x)
        out: dict[str, Any] = {"min_margins": margins, "margin_units": units}
        if not feasible:
            out["violations"] = self.violation_report(x)
        return out

    def result_section(self, finals: dict[str, Any], margins: dict[str, Any], stages: list[Any]) -> dict[str, Any]:
        """The ROM on the validation and selection sets, the sample sets, the smallest margins."""
        return {
            "validation_rom_percent": finals.get("validation_rom_percent"),
            "validation_rom_se": finals.get("validation_rom_se"),
            "selection_rom_percent": finals.get("selection_rom_percent"),
            **({"sample_sets": finals["sample_sets"]} if finals.get("sample_sets") else {}),
            **({"population": finals["population"]} if finals.get("population") else {}),
            "min_margins": margins.get("min_margins", {}),
            "margin_units": margins.get("margin_units", {}),
        }

    def at_best_possible(self, ev: Evaluation) -> bool:
        """Every human-feasible sample of the task reached (a ROM of 100 %) when maximising."""
        return self.sense == "maximize" and float(ev.metrics["rom_percent"][0]) >= 100.0

    def min_margins(self, x: Array) -> tuple[dict[str, float], dict[str, str]]:
        """Smallest margin per constraint over the samples the design reaches, or, when every
        sample is required (``reached_percent = 100``), over all of them.

        Margins in degrees for angular constraints (``unit == "rad"``), unitless otherwise;
        NaN (``null`` in JSON) when there is no such sample.
        """
        m = self.model
        D, eps = self.designs_rad(np.asarray(x)[None, :])
        e = float(eps[0]) if "eps" in self.free else None
        g = m.margins(D[0], eps=e)
        if self.required_percent is not None and self.required_percent >= 100.0:
            sel = np.ones(m.samples.cols.shape[1], bool)
        else:
            sel = self._reached_mask(D[0], e)
        out: dict[str, float] = {}
        units: dict[str, str] = {}
        for c in m.constraints:
            v = np.asarray(g[c.name], float)[sel]
            deg = c.unit == "rad"
            val = float(np.min(v)) if v.size else float("nan")
            out[c.name] = float(np.degrees(val)) if deg else val
            units[c.name] = "deg" if deg else c.unit
        return out, units

    def _reached_mask(self, d: Array, eps: float | None) -> NDArray[np.bool_]:
        from exoopt.exo.design import Design

        m = self.model if eps is None else self.model.replace(eps=eps)
        return np.asarray(m.classify(Design(*d)) == 0)

    def violation_report(self, x: Array) -> dict[str, Any]:
        """What a design that misses ``reached_percent`` violates: the shortfall and, per constraint,
        how many required samples fail it."""
        from exoopt.exo.design import Design

        if self.population is not None:
            ev = self.evaluate(np.asarray(x, float)[None, :])
            return {
                k: {"required": req, "achieved": float(ev.metrics[k][0])}
                for k, (_, req) in self.population_requirements().items()
            }
        D, _ = self.designs_rad(np.asarray(x)[None, :])
        res = self.model.evaluate(Design(*D[0]))
        return {
            "reached_percent": {"required": self.required_percent, "achieved": float(res.rom_percent)},
            "failures_by_constraint": res.failures_by_constraint,
        }

    def _population_roms(self, x: Array, settings: Settings | None) -> tuple[Any, Array]:
        """``(model, per-wearer ROM)`` of design ``x`` on the validation set when there is one, else
        on the training set."""
        from exoopt.exo.design import Design

        n = settings.validation_samples if settings is not None else 0
        large = self.large_set("validation", int(n)) if n else None
        m: Any = large.model if large is not None else self.population
        D, _ = self.designs_rad(np.asarray(x, float)[None, :])
        return m, np.asarray(m.report(Design(*D[0]))["per_wearer"]["rom_percent"], np.float64)

    def write_result_files(self, result: Any, folder: Path) -> list[Path]:
        """A population problem's ``wearers.csv``: one row per wearer (limits, body sizes given,
        ``n_human``, ``n_reached``, ``rom_percent`` on the training set) for the result's design."""
        if self.population is None:
            return []
        from exoopt.csvfiles import write_csv
        from exoopt.exo.design import Design

        D, _ = self.designs_rad(np.asarray(result.x, float)[None, :])
        header, rows = self.population.per_wearer_rows(Design(*D[0]))
        write_csv(folder / "wearers.csv", header, rows)
        return [folder / "wearers.csv"]

    def extra_pictures(self, result: Any, folder: Path) -> list[Path]:
        """A population problem's ``population.png``: the share of wearers each ROM serves, for the
        result's design and the file's (reference) design, on the validation set (else the training set)."""
        if self.population is None:
            return []
        from exoopt.plotting import plot_population

        x_ref = np.array([self.reference[n] for n in self.free])
        m, ours = self._population_roms(result.x, result.settings)
        _, ref = self._population_roms(x_ref, result.settings)
        where = "validation set" if m is not self.population else "training set"
        stat = self.population.statistic
        q = stat.q if stat.kind == "quantile" and stat.q is not None else 0.1
        plot_population(
            {"optimised design": ours, "file's design": ref},
            folder / "population.png",
            f"{self.describe()}\n{self.population.n_wearers} wearers, {where}",
            quantile=q,
        )
        return [folder / "population.png"]

    # -- finishing pictures ------------------------------------------------------------------------
    def pareto_columns(self) -> list[str]:
        first = ["eps", "rom_percent"]
        return first + [n for n in self.names if n not in first]

    def pareto_axes(self) -> tuple[str, str]:
        return "eps", "rom_percent"

    def pareto_reference_points(self) -> list[tuple[float, float, str]]:
        """Carmichael & Liu's Table 3 designs of the problem's mode under the same model."""
        from exoopt.published import seed000_cases

        pts = []
        for c in seed000_cases():
            if c["task"] != "full" or c["mode"] != self.model.mode:
                continue
            rom = self.model.rom_of_designs(np.radians([c["design"]]), eps=np.array([c["eps"]]))[0]
            pts.append((float(c["eps"]), float(rom), f"Table 3 ε {c['eps']:g}"))
        return pts

    def plot_design(self, x: Array, path: Path) -> Path:
        """The ROM map of design ``x``."""
        from exoopt.exo.design import Design
        from exoopt.plotting import plot_rom_map

        D, eps = self.designs_rad(np.asarray(x)[None, :])
        m = self.model.replace(eps=float(eps[0])) if "eps" in self.free else self.model
        design = Design(*D[0])
        plot_rom_map(m.samples, m.per_sample(design), m.evaluate(design), path)
        return path


__all__ = ["ExoProblem"]

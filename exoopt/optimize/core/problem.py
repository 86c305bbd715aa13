"""The problem object every optimiser takes: variables, bounds, objective, requirements and model.

A [`Problem`][exoopt.optimize.Problem] is built once from a validated [`ProblemSpec`][exoopt.optimize.ProblemSpec]
(``Problem.from_toml(path)``). It holds the evaluation model (an
[`RomModel`][exoopt.exo.RomModel] for the exoskeleton, a cable design evaluator for the
rehabilitator), the free variables with their bounds in surface units (degrees, mm; ``eps``
unitless) and the reference design, and evaluates a whole population at once
(`Problem.evaluate()`): every optimiser minimises the lexicographic keys it returns,
subject to ``violation <= 0``.

Each kind of problem is a subclass in its own module
([`ExoProblem`][exoopt.optimize.ExoProblem],
[`CableProblem`][exoopt.optimize.CableProblem]) and carries what differs between the
mechanisms as methods: its default settings (`Problem.default_settings`), the stages it
allows and runs (`Problem.allowed_methods`, `Problem.stage_names`), its model,
reference and margin reports, and its finishing pictures. A subclass registers itself by its
``mechanism`` when it is defined (`Problem.from_spec` looks it up there), so this module
imports no kind of problem and no kind imports another.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.core.codec import checkpoint_type
from exoopt.optimize.core.keywords import callable_digest, constraint_entry, spec_from_keywords, toml_text
from exoopt.optimize.core.schema import MECHANISMS, ProblemError, ProblemSpec, load_problem
from exoopt.optimize.core.settings import Settings

Array = NDArray[np.float64]


@checkpoint_type
@dataclass
class Evaluation:
    """Objective and requirement figures of a population.

    Attributes
    ----------
    keys : ndarray, shape (k, p)
        Lexicographic keys to minimise (column 0 the primary objective).
    violation : ndarray, shape (k,)
        How far each design is from meeting every requirement (0 = meets them), in the
        requirement's units (percentage points of ROM, or index units).
    objective : ndarray, shape (k,)
        The objective in the user's sense and units (ROM %, WMI, or the expression's value).
    metrics : dict of str to ndarray (k,)
        ``rom_percent`` (exoskeleton) or ``wmi``, ``gsci`` and ``wfi`` (cable).
    """

    keys: Array
    violation: Array
    objective: Array
    metrics: dict[str, Array] = field(default_factory=dict)

    @property
    def f(self) -> Array:
        return self.keys[:, 0]

    def checkpoint_check(self) -> str | None:
        """What makes these figures impossible (read from a checkpoint), or None.

        Violations are never NaN and never negative (an infeasible design's is ``inf``); a design that
        meets its requirements (violation 0) has a finite objective whatever its keys hold; elsewhere
        the objective is NaN only where the violation is ``inf`` or the primary key is not finite (a
        figure undefined at that design), and a key is NaN only where the objective is.
        """
        from exoopt.optimize.core.codec import numeric_problem

        if not isinstance(self.keys, np.ndarray) or self.keys.ndim != 2:
            return "keys are not a table"
        k = len(self.keys)
        problem = (
            numeric_problem("keys", self.keys, 2, nan=True)
            or numeric_problem("violation", self.violation, 1, k)
            or numeric_problem("objective", self.objective, 1, k, nan=True)
        )
        if problem is not None:
            return problem
        if np.any(self.violation < 0):
            return "violation is negative"
        nan = np.isnan(self.objective)
        met = ~np.isfinite(self.objective) & (self.violation == 0)
        if np.any(met):
            v = float(self.objective[met][0])
            return f"objective is {'NaN' if math.isnan(v) else v} at a design that meets its requirements"
        if np.any(np.isnan(self.keys).any(axis=1) & ~nan):
            return "keys hold NaN where the objective is a number"
        if k and self.keys.shape[1] and np.any(nan & ~np.isposinf(self.violation) & np.isfinite(self.keys[:, 0])):
            return "objective is NaN at a design ranked by its figures (a finite violation and primary key)"
        for name, m in self.metrics.items():
            problem = numeric_problem(f"metric {name!r}", m, 1, k, nan=True)
            if problem is not None:
                return problem
        return None


@dataclass
class Problem:
    """Base of the exoskeleton and cable problems (see the module docstring).

    Attributes
    ----------
    spec : ProblemSpec
    names : tuple of str
        Every variable of the design vector, in order (design variables, then ``eps``
        for the exoskeleton).
    free : tuple of str
        The variables searched (those with bounds), in ``names`` order.
    lower, upper : ndarray, shape (len(free),)
        Bounds of the free variables, surface units.
    reference : dict of str to float
        The file's design (held values for the variables not searched).
    """

    spec: ProblemSpec
    names: tuple[str, ...]
    free: tuple[str, ...]
    lower: Array
    upper: Array
    reference: dict[str, float]

    mechanism: ClassVar[str] = "base"
    #: Evaluations of the final compass search (the polish stage) of this kind of problem.
    polish_budget: ClassVar[int] = 4000
    #: File name of the best design's picture in a result folder.
    design_picture: ClassVar[str] = "design.png"
    #: The kinds of problem, by `ProblemSpec.kind` (each
    #: subclass adds itself when it is defined, under its ``kind``, by default its mechanism).
    kinds: ClassVar[dict[str, type[Problem]]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "kind" in cls.__dict__:
            Problem.kinds[cls.__dict__["kind"]] = cls
        elif "mechanism" in cls.__dict__:
            Problem.kinds[cls.mechanism] = cls

    #: Bounds searched by a problem built in code that gives none (surface units).
    default_bounds: ClassVar[dict[str, tuple[float, float]] | None] = None

    # -- construction ---------------------------------------------------------------------------
    @classmethod
    def from_keywords(cls, **keys: Any) -> Problem:
        """The problem of a file's keys given in code (see `keyword_constructor`).

        Raises
        ------
        ProblemError
            As for a file: one line naming the key; also a kind that the keys do not describe.
        """
        spec = spec_from_keywords(cls.mechanism, keys, cls.default_bounds)
        kind = Problem.kinds[spec.kind]
        if kind is not cls:
            raise ProblemError(
                f"problem: these keys describe a {kind.__name__} (kind {spec.kind!r}), not a {cls.__name__}; "
                f"build it with exoopt.{kind.__name__}"
            )
        return kind.build(spec)

    @staticmethod
    def from_toml(path: str | Path) -> Problem:
        """Read, validate and build a problem file."""
        return Problem.from_spec(load_problem(path))

    @staticmethod
    def from_spec(spec: ProblemSpec) -> Problem:
        """The problem of a validated spec, built by the kind of its ``mechanism``.

        The kinds are registered when their modules are imported, which the package
        [`exoopt.optimize`][exoopt.optimize] does before any of its modules can be used.
        """
        return Problem.kinds[spec.kind].build(spec)

    @classmethod
    def build(cls, spec: ProblemSpec) -> Problem:  # pragma: no cover - every kind has its own
        raise NotImplementedError

    # -- variables -----------------------------------------------------------------------------
    @property
    def n_free(self) -> int:
        return len(self.free)

    @property
    def sense(self) -> str:
        return str(self.spec.objective["sense"])

    @property
    def terms(self) -> Any:
        return self.spec.objective["terms"]

    @property
    def is_pareto(self) -> bool:
        return self.sense == "maximize" and len(self.terms) == 2

    @property
    def threaded(self) -> bool:
        """Whether `evaluate()` already runs on every core of this process
        (then the default
        backend keeps populations here rather than paying for worker processes)."""
        return False

    def all_variables(self, X: Array) -> dict[str, Array]:
        """Every variable's value per design: free columns from ``X`` ``(k, n_free)``, the rest held."""
        X = np.atleast_2d(np.asarray(X, float))
        k = X.shape[0]
        out = {n: np.full(k, self.reference[n]) for n in self.names}
        for j, n in enumerate(self.free):
            out[n] = X[:, j]
        return out

    def reference_x(self) -> Array:
        """The reference design's free variables, clipped into the bounds, shape ``(n_free,)``."""
        x = np.array([self.reference[n] for n in self.free], float)
        return np.clip(x, self.lower, self.upper)

    def reference_in_bounds(self) -> bool:
        x = np.array([self.reference[n] for n in self.free], float)
        return bool(np.all((x >= self.lower) & (x <= self.upper)))

    def design_dict(self, x: Array) -> dict[str, float]:
        """Name -> value (surface units) of one design given by its free variables."""
        v = self.all_variables(np.asarray(x, float)[None, :])
        return {n: float(v[n][0]) for n in self.names}

    # -- the minimised expression -------------------------------------------------------------
    def expression_values(self, X: Array) -> Array:
        """The ``minimize`` expression at each design, shape ``(k,)``; NaN or infinite where it is not a number."""
        expr = getattr(self, "expression", None)
        assert expr is not None
        return np.asarray(expr.numpy(self.all_variables(X)), float) * np.ones(len(X))

    def check_objective_at_reference(self) -> None:
        """Refuse a ``minimize`` expression that is not a number at the file's design.

        Raises
        ------
        ProblemError
            Naming the problem file, the expression, its value and the design.
        """
        expr = getattr(self, "expression", None)
        if expr is None:
            return
        values = {n: np.array([float(self.reference[n])]) for n in self.names}
        v = float(np.asarray(expr.numpy(values), float).ravel()[0])
        if not math.isfinite(v):
            design = ", ".join(f"{n} = {self.reference[n]:g}" for n in expr.names) or "its constants"
            raise ProblemError(
                f"problem file {str(self.spec.path)!r}: objective {expr.text!r} is {v!r} at the file's design "
                f"({design}); it must be a number there"
            )

    def check_objective_found(self, objective: float) -> None:
        """Refuse a search whose best design's objective is not a number (none it evaluated was)."""
        expr = getattr(self, "expression", None)
        if expr is not None and not math.isfinite(objective):
            raise ProblemError(
                f"problem file {str(self.spec.path)!r}: objective {expr.text!r} is not a number at any design "
                "the search evaluated (it counts as infeasible); check the expression over the [bounds]"
            )

    # -- evaluation (subclasses) -----------------------------------------------------------------
    def evaluate(self, X: Array) -> Evaluation:  # pragma: no cover - abstract
        raise NotImplementedError

    def describe(self) -> str:
        return self.spec.description or (str(self.spec.path) if self.spec.path else "problem")

    # -- identity and the file ---------------------------------------------------------------------
    def identity_digest(self) -> str:
        """SHA-256 identifying the problem for a checkpoint: of the file's bytes for a problem read
        from a file; for one built in code, of its keys and of every constraint object's code."""
        if self.spec.path is not None and not self.spec.code_constraints:
            from exoopt.fileio import input_digest

            return input_digest(self.spec.path, "problem file")  # a pipe's bytes as read, not read again
        keys = json.dumps(self.spec.raw, sort_keys=True, default=str)
        code = [callable_digest(getattr(c, "margin", c)) for c in self.spec.code_constraints]
        names = [
            f"{getattr(c, 'name', '')}/{getattr(c, 'group', '')}/{getattr(c, 'unit', '')}"
            for c in self.spec.code_constraints
        ]
        return hashlib.sha256(json.dumps([keys, code, names]).encode()).hexdigest()

    def input_digests(self) -> dict[str, str]:
        """SHA-256 of every data file the problem names (``samples``, ``task_file``, ``poses``,
        ``profile``, a ``layout`` file), by ``"KEY file 'PATH'"``, and of the ``.py`` file of every
        module its ``constraints = ["module:function"]`` name, by ``"constraint module 'PATH'"``:
        part of a checkpoint's identity, so a resume after one of them changed is refused naming it.

        Raises
        ------
        ProblemError
            A file that cannot be read (see `exoopt.fileio.read_input()`).
        """
        from exoopt.fileio import MAX_TABLE_BYTES, MAX_TEXT_BYTES, ReadError, input_digest

        out: dict[str, str] = {}
        for key, path in self.spec.input_files().items():
            label = f"{key} file {path!r}"
            try:
                out[label] = input_digest(path, f"{key} file", MAX_TABLE_BYTES)
            except ReadError as exc:
                raise ProblemError(str(exc)) from None
        for path in self.spec.constraint_files():
            label = f"constraint module {path!r}"
            try:
                out[label] = input_digest(path, "constraint module", MAX_TEXT_BYTES)
            except ReadError as exc:
                raise ProblemError(str(exc)) from None
        return out

    def to_toml(self, path: str | Path | None = None) -> str:
        """The problem file of this problem (its keys as given; the default bounds written out),
        written to ``path`` when given (atomically), and returned.

        A constraint given as an object is written as ``"module:function"`` when its function
        is defined at the top level of a ``.py`` file below the folder of ``path`` (the working
        folder without one), the way a problem file names it.

        Raises
        ------
        ProblemError
            A constraint object that a file cannot name (defined elsewhere, in a function, or
            interactively), naming it.
        """
        from exoopt.fileio import atomic_write

        folder = Path(path).resolve().parent if path is not None else Path.cwd().resolve()
        raw = dict(self.spec.raw)
        entries = list(raw.get("constraints", []))
        entries += [constraint_entry(c, folder) for c in self.spec.code_constraints]
        if entries:
            raw["constraints"] = entries
        tables: dict[str, dict[str, Any]] = {
            k: raw.pop(k) for k in ("published", "bounds", "objective", "require", "optimizer") if k in raw
        }
        text = toml_text(raw, tables)
        if path is not None:
            with atomic_write(Path(path), "w", encoding="utf-8") as fh:
                fh.write(text)
        return text

    # -- what differs between kinds (the optimiser asks; it never tests the class) ---------------
    def default_settings(self) -> Settings:  # pragma: no cover - every kind has its own
        """The ``[optimizer]`` defaults of this kind of problem (before the file's table and the overrides)."""
        raise NotImplementedError

    def allowed_methods(self) -> tuple[str, ...]:
        """The global stages this problem takes (``[optimizer] method``)."""
        return tuple(MECHANISMS[self.mechanism].methods)

    def refinement_stages(self) -> list[str]:
        """Names of the refinement stages run after the global stage when ``refine`` is on."""
        return []

    def final_stages(self) -> list[str]:
        """Names of the stages run on the final design without changing it (validation)."""
        return []

    def stage_names(self, settings: Settings) -> list[str]:
        """The pipeline of this problem: keys of `STAGES`, in order.

        A Pareto objective: the global stage and the kind's front stages; otherwise the global
        stage, the refinements (``refine`` on), the compass search (``polish`` on), the kind's
        selection stages; then the final stages.
        """
        if self.is_pareto:
            return [settings.method, *self.front_stages(settings), *self.final_stages()]
        refine = self.refinement_stages() if settings.refine else []
        polish = ["polish"] if settings.polish else []
        return [settings.method, *refine, *polish, *self.selection_stages(settings), *self.final_stages()]

    def front_stages(self, settings: Settings) -> list[str]:
        """Names of the stages run after the global stage of a Pareto objective (none here)."""
        return []

    def selection_stages(self, settings: Settings) -> list[str]:
        """Names of the stages that choose among the candidates on other evidence (none here)."""
        return []

    def model_dict(self) -> dict[str, Any]:  # pragma: no cover - every kind has its own
        """The model in effect, as ``result.json`` reports it."""
        raise NotImplementedError

    def validation_report(self, x: Array, settings: Settings | None = None) -> dict[str, Any]:
        """Figures of design ``x`` on an independent evaluation (none here)."""
        return {}

    def reference_report(self, settings: Settings | None = None) -> dict[str, Any]:
        """The file's design under the same model, with the same figures (``result.json``'s ``reference``)."""
        v = self.all_variables(np.zeros((1, self.n_free)))
        x = np.array([self.reference[n] for n in self.free])
        ev = self.evaluate(x[None, :])
        out: dict[str, Any] = {
            "design": rounded({n: float(v[n][0]) for n in self.names}),
            "objective": float(ev.objective[0]),
            "in_bounds": self.reference_in_bounds(),
            "meets_requirements": bool(ev.violation[0] <= 0),
        }
        out["design"].update(rounded(self.design_dict(x)))
        out.update({k: float(m[0]) for k, m in ev.metrics.items()})
        out.update({k: v for k, v in self.validation_report(x, settings).items() if k != "sample_sets"})
        if not math.isfinite(out["objective"]):  # pragma: no cover
            out["objective"] = None
        return out

    def margins_report(self, x: Array, ev: Evaluation, feasible: bool) -> dict[str, Any]:
        """What the result reports of its design beside the metrics: ``violations`` (what a design
        that misses a requirement misses) and, for kinds that have them, ``min_margins`` and
        ``margin_units``."""
        if feasible:
            return {}
        return {
            "violations": {
                k: {"required": v, "achieved": float(ev.metrics[k][0])}
                for k, v in self.spec.require.items()
                if k in ev.metrics
            }
        }

    def result_section(self, finals: dict[str, Any], margins: dict[str, Any], stages: list[Any]) -> dict[str, Any]:
        """Entries of ``result.json`` only this kind reports (after ``reference``), in order.

        Parameters
        ----------
        finals : dict
            What the final stages (``record = False``, e.g. the validation) reported.
        margins : dict
            `margins_report` of the final design.
        stages : list of StageResult
            The recorded stages.
        """
        return {}

    def at_best_possible(self, ev: Evaluation) -> bool:
        """Whether the single design of ``ev`` reaches the best objective this kind can have
        (then the run's status is ``optimal``); never here."""
        return False

    def final_check(self, x: Array, stages: list[Any]) -> bool:
        """Whether the run's own final check of design ``x`` (e.g. a verification stage in
        ``stages``) confirms it; False makes the status ``infeasible``. True here."""
        return True

    def write_result_files(self, result: Any, folder: Path) -> list[Path]:
        """Files of the result folder only this kind writes (beside ``result.json``, with or
        without pictures); none here."""
        return []

    def extra_pictures(self, result: Any, folder: Path) -> list[Path]:
        """Pictures only this kind draws, beside the design picture (with pictures on); none here."""
        return []

    # -- finishing pictures ------------------------------------------------------------------------
    def pareto_columns(self) -> list[str]:
        """Columns of ``pareto.csv``: the two objectives, then the variables."""
        first = list(self.pareto_axes()[::-1])
        return first + [n for n in self.names if n not in first]

    def pareto_axes(self) -> tuple[str, str]:
        """``(x, y)`` metrics of the Pareto picture."""
        t = [str(v) for v in self.terms]
        return t[1], t[0]

    def pareto_reference_points(self) -> list[tuple[float, float, str]]:
        """Points drawn beside a Pareto front: the file's design."""
        x_name, y_name = self.pareto_axes()
        x = np.array([self.reference[n] for n in self.free])
        ev = self.evaluate(x[None, :])
        return [(float(ev.metrics[x_name][0]), float(ev.metrics[y_name][0]), "reference")]

    def plot_design(self, x: Array, path: Path) -> Path:  # pragma: no cover - every kind has its own
        """Draw design ``x`` (free variables) into ``path``."""
        raise NotImplementedError


def free_bounds(bounds: dict[str, tuple[float, float]], free: tuple[str, ...]) -> tuple[Array, Array]:
    """The ``(lower, upper)`` arrays ``(len(free),)`` of the free variables' bounds, in ``free`` order."""
    return np.array([bounds[d][0] for d in free], float), np.array([bounds[d][1] for d in free], float)


def rounded(d: dict[str, float]) -> dict[str, float]:
    """Values rounded to 10 decimals (the designs of ``result.json``)."""
    return {k: round(float(v), 10) for k, v in d.items()}


__all__ = [
    "Evaluation",
    "Problem",
    "rounded",
]

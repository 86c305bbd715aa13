"""The problem object every optimiser takes: variables, bounds, objective, requirements and model.

A [`Problem`][exoopt.optimize.Problem] is built once from a validated [`ProblemSpec`][exoopt.optimize.ProblemSpec]
(``Problem.from_toml(path)``). It holds the evaluation model (an
[`RomModel`][exoopt.evaluate.RomModel] for the exoskeleton, a cable design evaluator for the
rehabilitator), the free variables with their bounds in surface units (degrees, mm; ``eps``
unitless) and the reference design, and evaluates a whole population at once
(`Problem.evaluate()`): every optimiser minimises the lexicographic keys it returns,
subject to ``violation <= 0``.

Each kind of problem is a subclass in its own module
([`ExoProblem`][exoopt.optimize.ExoProblem],
[`CableProblem`][exoopt.optimize.CableProblem]) and carries what differs between the
mechanisms as methods: its default settings (`Problem.settings_kind`), the stages it
allows and runs (`Problem.allowed_methods`, `Problem.stage_names`), its model,
reference and margin reports, and its finishing pictures. A subclass registers itself by its
``mechanism`` when it is defined (`Problem.from_spec` looks it up there), so this module
imports no kind of problem and no kind imports another.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from exoopt.exo.design import REFERENCE_DESIGN_DEG
from exoopt.optimize.core.schema import CABLE_VARIABLES, METHODS, ProblemError, ProblemSpec, load_problem

if TYPE_CHECKING:
    from exoopt.optimize.core.settings import Settings

Array = NDArray[np.float64]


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

    # -- construction ---------------------------------------------------------------------------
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

    def full(self, X: Array) -> dict[str, Array]:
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
        v = self.full(np.asarray(x, float)[None, :])
        return {n: float(v[n][0]) for n in self.names}

    # -- the minimised expression -------------------------------------------------------------
    def expression_values(self, X: Array) -> Array:
        """The ``minimize`` expression at each design, shape ``(k,)``; NaN or infinite where it is not a number."""
        expr = getattr(self, "expression", None)
        assert expr is not None
        return np.asarray(expr.numpy(self.full(X)), float) * np.ones(len(X))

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

    # -- what differs between kinds (the optimiser asks; it never tests the class) ---------------
    def settings_kind(self) -> str:
        """The row of `DEFAULTS` that gives this problem's defaults."""
        return "pareto" if self.is_pareto else self.mechanism

    def allowed_methods(self) -> tuple[str, ...]:
        """The global stages this problem takes (``[optimizer] method``)."""
        return tuple(METHODS[self.mechanism])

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
        v = self.full(np.zeros((1, self.n_free)))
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

    def result_fields(self, result: Any) -> dict[str, Any]:
        """Entries of ``result.json`` only this kind reports (after ``reference``)."""
        return {}

    def final_check(self, x: Array, stages: list[Any]) -> bool:
        """Whether the run's own final check of design ``x`` (e.g. a verification stage in
        ``stages``) confirms it; False makes the status ``infeasible``. True here."""
        return True

    def write_result_files(self, result: Any, folder: Path) -> list[Path]:
        """Files of the result folder only this kind writes (beside ``result.json``, with or
        without pictures); none here."""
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


class UserMargin:
    """A user's margin function, checked on every call: one clear error instead of a wrong count.

    Called as ``margin(geometry, ops)``. On numpy (``ops.name == "numpy"``) the result
    must be numbers of shape ``()`` or ``(n,)`` for the ``n`` samples of ``geometry``, none
    of them NaN; an exception (or `SystemExit`) raised by the function, or a result of
    another type or shape, is a [`ProblemError`][exoopt.optimize.ProblemError] naming the
    problem file, the constraint entry (module and function), the module's file and what
    went wrong (for NaN, at how many samples).
    """

    def __init__(self, fn: Callable[..., Any], where: str, ref: str, file: str) -> None:
        self.fn = fn
        self.where = where
        self.ref = ref
        self.file = file
        self.__doc__ = fn.__doc__

    def _error(self, what: str) -> ProblemError:
        return ProblemError(f"{self.where}: constraint {self.ref!r} ({self.file}) {what}")

    def __call__(self, geometry: Any, ops: Any) -> Any:
        try:
            out = self.fn(geometry, ops)
        except (Exception, SystemExit) as exc:  # a user's function: report it, do not trace back
            msg = str(exc).splitlines()[0] if str(exc) else ""
            raise self._error(f"raised {type(exc).__name__}" + (f": {msg}" if msg else "")) from None
        if getattr(ops, "name", "") != "numpy":
            return out
        if not isinstance(out, int | float | np.ndarray | np.number | list | tuple) or isinstance(out, bool):
            raise self._error(f"returned a {type(out).__name__}, not numbers")
        try:
            arr = np.asarray(out, dtype=float)
        except (TypeError, ValueError):
            raise self._error(f"returned a {type(out).__name__} that is not numbers") from None
        ref_shape = np.shape(getattr(geometry, "elbow", np.zeros((3, 1))))
        n = int(ref_shape[-1]) if len(ref_shape) >= 2 else 1
        if arr.shape not in ((), (1,), (n,)):
            raise self._error(f"returned an array of shape {arr.shape}; a margin is one number per sample ({n},)")
        bad = int(np.count_nonzero(np.isnan(arr)))
        if bad:
            total = n if arr.ndim else 1
            raise self._error(f"returned NaN at {bad if arr.ndim else total} of {n} samples")
        return out


def _takes_geometry_and_ops(fn: Any) -> bool:
    import inspect

    try:
        inspect.signature(fn).bind(None, None)
    except TypeError:
        return False
    except ValueError:  # no signature (a builtin): let the call tell
        return True
    return True


def load_user_constraints(spec: ProblemSpec) -> list[Any]:
    """The ``constraints = ["module:function"]`` of a problem, resolved from the file's folder.

    The module is a plain dotted name (``my_constraints``, ``pkg.mod``) of a ``.py`` file
    below the problem file's folder (``pkg/mod.py``), and only there: a file that resolves
    (through a link) outside that folder is refused. Importing it runs its code, as running
    a script would. A referenced object that is a
    [`Constraint`][exoopt.constraints.Constraint] is used as it is; a function
    ``margin(geometry, ops)`` becomes a constraint of group ``"user"`` named after the
    function. Either way its margin is checked on every numeric call (`UserMargin`).

    Raises
    ------
    ProblemError
        One line naming the problem file and the entry: no such module, one outside the
        folder, an import that fails or exits, no such function, wrong arguments.
    """
    import dataclasses

    from exoopt.constraints.core import Constraint

    out = []
    where = f"problem file {str(spec.path)!r}"
    for ref in spec.constraints:
        mod_name, attr = (s.strip() for s in ref.split(":"))
        if not all(part.isidentifier() for part in mod_name.split(".")) or not attr.isidentifier():
            raise ProblemError(
                f"{where}: constraints entry {ref!r}: the module must be a plain dotted name below the folder"
            )
        folder = spec.folder.resolve()
        file = spec.folder / (mod_name.replace(".", "/") + ".py")
        if not file.is_file():
            raise ProblemError(f"{where}: constraints entry {ref!r}: no module {str(file)!r}")
        real = file.resolve()
        if not real.is_relative_to(folder):
            raise ProblemError(
                f"{where}: constraints entry {ref!r}: {str(file)!r} leads to {str(real)!r}, "
                "outside the problem file's folder"
            )
        key = f"exoopt_user_constraints.{mod_name}"
        module = sys.modules.get(key)
        if module is None or getattr(module, "__file__", None) != str(file):
            s = importlib.util.spec_from_file_location(key, file)
            assert s is not None and s.loader is not None
            module = importlib.util.module_from_spec(s)
            try:
                s.loader.exec_module(module)
            except SystemExit as exc:
                raise ProblemError(
                    f"{where}: constraints entry {ref!r}: module {str(file)!r} exits when imported "
                    f"(SystemExit({exc.code!r})); a constraint module must only define functions"
                ) from None
            except Exception as exc:  # a user's module: report, do not trace back
                raise ProblemError(
                    f"{where}: constraints entry {ref!r}: importing {str(file)!r} failed: "
                    f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
                ) from None
            sys.modules[key] = module
        obj = getattr(module, attr, None)
        if obj is None:
            raise ProblemError(f"{where}: constraints entry {ref!r}: no {attr!r} in {file.name}")
        if isinstance(obj, Constraint):
            fn = obj.margin
        elif callable(obj):
            fn = obj
        else:
            raise ProblemError(f"{where}: constraints entry {ref!r} is not a constraint")
        if not _takes_geometry_and_ops(fn):
            raise ProblemError(
                f"{where}: constraint {ref!r} ({file}) must take two arguments (geometry, ops), "
                f"like examples/my_constraints.py"
            )
        margin = UserMargin(fn, where, ref, str(file))
        if isinstance(obj, Constraint):
            out.append(dataclasses.replace(obj, margin=margin))
        else:
            out.append(Constraint(attr, "user", margin, "rad", description=(obj.__doc__ or "").strip()))
    return out


def build_rom_model(spec: ProblemSpec, validation: bool = False) -> Any:
    """The [`RomModel`][exoopt.evaluate.RomModel] a problem file describes.

    Built by `exoopt.model_options.ModelOptions`, the builder the command line uses
    too. With ``validation`` the sample set is an independent one of the same size and method
    (the next seed), for the optimiser's optimism; ``None`` when the samples come from a file.
    """
    from exoopt.constraints.exo import default_constraints
    from exoopt.model_options import ModelOptions

    o = dict(spec.options)
    for key in ("task_file", "samples"):
        if key in o:
            o[key] = str(spec.resolve(o[key]))
    where = f"problem file {str(spec.path)!r}" if spec.path else "problem"
    try:
        opts = ModelOptions.from_mapping(o)
        cs = default_constraints(not opts.no_collision)
        user = load_user_constraints(spec)
        for c in user:
            cs = cs.with_constraint(c)
        model = opts.build(cs, validation)
        if user and model is not None and not validation:
            # a user constraint that raises, returns NaN or the wrong shape is refused when the
            # file is read: evaluated once, at the file's design, before any work
            model.margins(np.radians(np.asarray(spec.options.get("design", REFERENCE_DESIGN_DEG), float)))
        return model
    except ProblemError:
        raise
    except ValueError as exc:
        raise ProblemError(f"{where}: {str(exc).splitlines()[0]}") from None


__all__ = [
    "CABLE_VARIABLES",
    "Evaluation",
    "Problem",
    "UserMargin",
    "build_rom_model",
    "load_user_constraints",
    "rounded",
]

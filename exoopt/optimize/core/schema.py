"""The problem-file schema: one strict definition of what a problem file may hold.

A problem file (TOML) describes one design problem:

- top-level **model options**, as the evaluation commands take them (``mode``, ``eps``,
  ``task``, ``samples``, … for the exoskeleton; ``layout``, ``n``, ``arm-mass``, … for the
  cable mechanism) and the **reference design** (``design = [a0x, a0y, a1, a2, a3]`` in
  degrees, or ``r1``, ``r2``, ``d1``, ``d2`` in mm), e.g. a paper's answer;
- ``[bounds]``: ``name = [lower, upper]`` per design variable (degrees or mm; ``eps`` may
  be listed too); a variable not listed is held at its reference value;
- ``[objective]``: ``maximize = "rom"`` / ``"wmi"`` / ``"wfi"`` / ``"sfi"``, ``maximize = ["rom", "eps"]``
  or ``["wmi", "gsci"]`` (a Pareto front), or ``minimize = "<expression>"``;
- ``[require]``: hard requirements (``reached_percent`` for the exoskeleton; ``wmi``,
  ``gsci``, ``wfi``, ``sfi`` minima, ``wrench_feasible_percent`` and ``min_stiffness`` for
  the cable mechanism);
- ``[optimizer]``: any setting of [`Settings`][exoopt.optimize.core.settings.Settings]
  (``method``, ``population``, ``generations``, ``restarts``, ``selection_samples``, …; the
  keys, types and limits are read from its declarations, `OPTIMIZER_KEYS`);
- ``constraints = ["module:function", ...]``: extra per-sample constraints written in
  Python beside the problem file (exoskeleton).

This module is the generic part; each mechanism declares its variables, model options,
objectives, requirements, global methods and value checks in its wing
(``exoopt.optimize.exo.schema``, ``exoopt.optimize.cable.schema``) as a `MechanismSchema`
registered here (`MECHANISMS`).

Every violation (an unknown table or key, a wrong type, a lower bound above the upper, a
bound outside the mechanism's valid range, an unknown variable, objective or constraint
name) raises [`ProblemError`][exoopt.optimize.ProblemError] with one line naming the file and the key.
Keys may be spelt with ``-`` or ``_``.
"""

from __future__ import annotations

import codecs
import math
import os
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from exoopt.optimize.core.settings import OPTIMIZER_KEYS, OPTIMIZER_LIMITS

_NUM = (int, float)
COMMON_OPTIONS: dict[str, Any] = {"description": "str", "mechanism": "str", "published": "table"}
TABLES = ("bounds", "objective", "require", "optimizer")
#: Keys of the optimisation tables (not model options).
OPTIMISATION_KEYS = (*TABLES, "constraints")


class ProblemError(ValueError):
    """A problem file that breaks the schema; the message is one line naming file and key."""


#: Option keys that name data files read by the problem: each file's bytes are part of a
#: checkpoint's identity (`exoopt.optimize.core.problem.Problem.input_digests`).
INPUT_FILE_KEYS = ("samples", "task_file", "poses", "profile", "layout", "population")


@dataclass
class ProblemSpec:
    """A validated problem file (surface units: degrees, mm, percent).

    Attributes
    ----------
    path : Path or None
        The file, or None for a problem built in code.
    mechanism : {"exo", "cable"}
    options : dict
        Model options and reference design, keys with ``_``.
    bounds : dict
        ``name -> (lower, upper)``.
    objective : dict
        ``{"sense": "maximize"|"minimize", "terms": [...]}`` (``terms`` a list of
        objective names, or one expression string when minimising).
    require : dict
    optimizer : dict
    constraints : list of str
        ``"module:function"`` references.
    description : str
    published : dict
        The paper's figures (``[published]``).
    raw : dict
        The problem as it was given (keys with ``_``), before validation: what
        `Problem.to_toml` writes back.
    code_constraints : list
        Constraints given as objects in code ([`Constraint`][exoopt.constraints.Constraint]
        or functions ``margin(geometry, ops)``), beside the ``"module:function"`` references;
        checked like those (`exoopt.optimize.load_user_constraints`).
    """

    path: Path | None
    mechanism: str
    options: dict[str, Any]
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    objective: dict[str, Any] = field(default_factory=dict)
    require: dict[str, float] = field(default_factory=dict)
    optimizer: dict[str, Any] = field(default_factory=dict)
    constraints: list[str] = field(default_factory=list)
    description: str = ""
    published: dict[str, Any] = field(default_factory=dict)
    raw: dict[str, Any] = field(default_factory=dict, repr=False)
    code_constraints: list[Any] = field(default_factory=list, repr=False)

    @property
    def folder(self) -> Path:
        """Folder that relative paths in the file are resolved from."""
        return self.path.parent if self.path is not None else Path.cwd()

    def resolve(self, p: str) -> str:
        """A path named in the file, relative to the file's folder."""
        return p if os.path.isabs(p) else str(self.folder / p)

    def input_files(self) -> dict[str, str]:
        """``{key: path}`` of the data files the problem names (`INPUT_FILE_KEYS`), resolved
        from the file's folder; a ``layout`` counts when it names a ``.json`` file."""
        out: dict[str, str] = {}
        for key in INPUT_FILE_KEYS:
            v = self.options.get(key)
            if isinstance(v, str) and v and (key != "layout" or v.lower().endswith(".json")):
                out[key] = self.resolve(v)
        return out

    def constraint_files(self) -> list[str]:
        """Each ``constraints`` module's ``.py`` file, once, in order, resolved from the file's folder."""
        paths = (str(self.folder / (r.split(":")[0].strip().replace(".", "/") + ".py")) for r in self.constraints)
        return list(dict.fromkeys(paths))

    @property
    def kind(self) -> str:
        """The kind of problem (``Problem.kinds``): the mechanism's, e.g. ``"cable-task"`` for a cable
        problem over a task of poses (``poses = "file.csv"``); else the mechanism."""
        kind_of = MECHANISMS[self.mechanism].kind_of
        return kind_of(self.options) if kind_of is not None else self.mechanism

    @property
    def variables(self) -> dict[str, tuple[float, float]]:
        """Valid range of every design variable of the mechanism."""
        return dict(MECHANISMS[self.mechanism].variables)


@dataclass(frozen=True)
class MechanismSchema:
    """What one mechanism's problem files may hold, declared by its wing of the optimiser
    (``exoopt.optimize.exo.schema``, ``exoopt.optimize.cable.schema``) and registered with
    `register_mechanism`.

    Attributes
    ----------
    name : str
        ``mechanism = NAME`` in a file.
    label : str
        How messages name it ("an exoskeleton option").
    variables : dict of str to (float, float)
        Design variables and their valid ranges (surface units).
    options : dict of str to type
        Model options: key -> expected type (``"number"``, ``"int"``, ``"str"``, ``"bool"``, ``("list", k)``,
        or a function ``(where, key, value) -> value`` that checks it).
    objectives : tuple of str
        What ``maximize = NAME`` may name.
    pareto : tuple of (str, str)
        The fronts ``maximize = [a, b]`` may name.
    methods : tuple of str
        The global stages ``[optimizer] method`` may name.
    require_keys : tuple of str
        The ``[require]`` keys.
    extra_variables : dict of str to (float, float)
        Variables beside the design that ``[bounds]`` may list (the exoskeleton's ``eps``).
    constraints : bool
        Whether ``constraints = ["module:function"]`` applies.
    default : bool
        The mechanism of a file that names none and holds no option of another.
    check_options, check_objective, check_spec : callable or None
        Checks of the option values, of the objective and of the whole spec (one-line `ProblemError`).
    minimize_term : callable or None
        ``(where, text, spec) -> name or None``: a ``minimize`` objective that is a name of the
        mechanism's, not an expression.
    kind_of : callable or None
        ``options -> kind`` (`ProblemSpec.kind`; the mechanism's name when None).
    """

    name: str
    label: str
    variables: dict[str, tuple[float, float]]
    options: dict[str, Any]
    objectives: tuple[str, ...]
    pareto: tuple[tuple[str, str], ...]
    methods: tuple[str, ...]
    require_keys: tuple[str, ...]
    extra_variables: dict[str, tuple[float, float]] = field(default_factory=dict)
    constraints: bool = False
    default: bool = False
    check_options: Callable[[str, dict[str, Any]], None] | None = None
    check_objective: Callable[[str, dict[str, Any], ProblemSpec], None] | None = None
    check_spec: Callable[[str, ProblemSpec], None] | None = None
    minimize_term: Callable[[str, str, ProblemSpec], str | None] | None = None
    kind_of: Callable[[dict[str, Any]], str] | None = None


#: The mechanisms' schemas, by name (`register_mechanism` adds one).
MECHANISMS: dict[str, MechanismSchema] = {}


def register_mechanism(schema: MechanismSchema) -> MechanismSchema:
    """Add a mechanism's schema (its wing does, when imported); returns it."""
    MECHANISMS[schema.name] = schema
    return schema


def mechanism_schema(name: str) -> MechanismSchema:
    """The registered schema of mechanism ``name``."""
    return MECHANISMS[name]


def _where(path: Path | None) -> str:
    return f"problem file {str(path)!r}" if path is not None else "problem"


def _check_type(where: str, key: str, value: Any, kind: Any) -> Any:
    def fail(what: str) -> ProblemError:
        return ProblemError(f"{where}: {key} = {value!r} {what}")

    if kind == "number":
        if isinstance(value, bool) or not isinstance(value, _NUM):
            raise fail("must be a number")
        if not math.isfinite(value):
            raise fail("must be finite")
        return float(value)
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise fail("must be an integer")
        return value
    if kind == "str":
        if not isinstance(value, str):
            raise fail("must be a string")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise fail("must be true or false")
        return value
    if kind == "table":
        if not isinstance(value, dict):
            raise fail("must be a table")
        return value
    if kind == "str_list":
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise fail("must be a list of strings")
        return list(value)
    if callable(kind):  # a wing's own check (the population's, `exoopt.optimize.core.population`)
        return kind(where, key, value)
    if isinstance(kind, tuple) and kind[0] == "list":
        n = kind[1]
        if not isinstance(value, list) or len(value) != n:
            raise fail(f"must be a list of {n} numbers")
        return [_check_type(where, key, v, "number") for v in value]
    raise AssertionError(kind)  # pragma: no cover


def _norm_keys(where: str, table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in table.items():
        nk = k.replace("-", "_")
        if nk in out:
            raise ProblemError(f"{where}: key {prefix + k!r} is given twice")
        out[nk] = v
    return out


def mechanism_of(raw: dict[str, Any], where: str = "problem") -> str:
    """The file's mechanism: ``mechanism`` if given, else the one whose own model keys are present
    (keys no other mechanism has), else the default one."""
    keys = {k.replace("-", "_") for k in raw}
    names = sorted(MECHANISMS, key=lambda n: not MECHANISMS[n].default)  # the default one first
    if "mechanism" in keys:
        m = raw.get("mechanism")
        if m not in MECHANISMS:
            raise ProblemError(f"{where}: mechanism = {m!r} must be " + " or ".join(f'"{n}"' for n in names))
        return str(m)
    for name, schema in MECHANISMS.items():
        others = set().union(*(set(o.options) for n, o in MECHANISMS.items() if n != name))
        if keys & (set(schema.options) - others) and not schema.default:
            return name
    return next(n for n, m in MECHANISMS.items() if m.default)


def read_toml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The parsed TOML of a problem file: UTF-8 text, with or without a byte-order mark.

    Raises
    ------
    ProblemError
        One line naming the file: it cannot be read within the bounds of
        `exoopt.fileio.read_input()` (a device, over 1 MiB, a silent pipe), is binary (holds
        a NUL byte), is not UTF-8 (the first bad byte's offset), is not valid TOML, or is
        nested deeper than `exoopt.fileio.MAX_DEPTH` levels.
    """
    from exoopt.fileio import MAX_DEPTH, ReadError, check_depth, read_input

    p = Path(path)
    where = _where(p)
    try:
        data = read_input(p, "problem file")
    except ReadError as exc:
        raise ProblemError(str(exc)) from None
    if data.startswith(codecs.BOM_UTF8):  # written by some Windows editors; TOML itself has no BOM
        data = data[len(codecs.BOM_UTF8) :]
    if b"\x00" in data:
        raise ProblemError(f"{where} is a binary file, not TOML text")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProblemError(
            f"{where} is not UTF-8 text (byte {exc.start} is 0x{data[exc.start]:02x}); save it as UTF-8"
        ) from None
    try:
        tree = tomllib.loads(text)
        check_depth(tree, where)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemError(f"{where} is not valid TOML: {exc}") from None
    except (ReadError, RecursionError):
        raise ProblemError(f"{where} is nested more than {MAX_DEPTH} levels deep") from None
    except MemoryError:
        raise ProblemError(f"{where} is too large for the memory available") from None
    return tree


def load_problem(path: str | os.PathLike[str]) -> ProblemSpec:
    """Read and validate a problem file (see the module docstring for the schema)."""
    return validate(read_toml(path), Path(path))


def validate(raw: dict[str, Any], path: Path | None = None) -> ProblemSpec:
    """Validate a parsed problem (a dict as TOML gives it)."""
    where = _where(path)
    raw = _norm_keys(where, raw)
    mech = mechanism_of(raw, where)
    schema = MECHANISMS[mech]
    model_keys = schema.options
    options: dict[str, Any] = {}
    spec = ProblemSpec(path, mech, options, raw=dict(raw))
    for key, value in raw.items():
        if key in TABLES:
            if not isinstance(value, dict):
                raise ProblemError(f"{where}: [{key}] must be a table")
            continue
        if key == "constraints":
            if not schema.constraints:
                only = " or ".join(m.label for m in MECHANISMS.values() if m.constraints)
                raise ProblemError(f"{where}: constraints = ... applies to the {only} only")
            if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
                raise ProblemError(f'{where}: constraints = {value!r} must be a list of "module:function" strings')
            for v in value:
                if v.count(":") != 1 or not all(part.strip() for part in v.split(":")):
                    raise ProblemError(f'{where}: constraints entry {v!r} must read "module:function"')
                mod, fn = (part.strip() for part in v.split(":"))
                if not all(part.isidentifier() for part in mod.split(".")) or not fn.isidentifier():
                    raise ProblemError(
                        f"{where}: constraints entry {v!r}: the module must be a plain dotted name of a file "
                        'below the problem file\'s folder ("my_constraints", "pkg.mod") and the function a name'
                    )
            spec.constraints = list(value)
            continue
        if key in COMMON_OPTIONS:
            v = _check_type(where, key, value, COMMON_OPTIONS[key])
            if key == "description":
                spec.description = v
            elif key == "published":
                spec.published = {k: _check_type(where, f"published.{k}", x, "number") for k, x in v.items()}
            continue
        if key not in model_keys:
            other = next((m for m in MECHANISMS.values() if m.name != mech and key in m.options), None)
            hint = f" (a {other.label} option)" if other is not None else ""
            raise ProblemError(f"{where}: unknown key {key!r}{hint}")
        options[key] = _check_type(where, key, value, model_keys[key])
    if schema.check_options is not None:
        schema.check_options(where, options)
    spec.bounds = _bounds(where, mech, _norm_keys(where, raw.get("bounds", {}), "bounds."), options)
    spec.objective = _objective(where, mech, raw.get("objective"), spec)
    spec.require = _require(where, mech, _norm_keys(where, raw.get("require", {})))
    if schema.check_spec is not None:
        schema.check_spec(where, spec)
    spec.optimizer = _optimizer(where, mech, _norm_keys(where, raw.get("optimizer", {})), spec)
    return spec


def _bounds(where: str, mech: str, b: dict[str, Any], options: dict[str, Any]) -> dict[str, tuple[float, float]]:
    valid = {**MECHANISMS[mech].variables, **MECHANISMS[mech].extra_variables}
    out: dict[str, tuple[float, float]] = {}
    for name, v in b.items():
        key = f"bounds.{name}"
        if name not in valid:
            raise ProblemError(f"{where}: {key}: unknown variable {name!r} (known: {', '.join(valid)})")
        lo, hi = _check_type(where, key, v, ("list", 2))
        if lo > hi:
            raise ProblemError(f"{where}: {key}: lower bound {lo:g} is above the upper bound {hi:g}")
        vlo, vhi = valid[name]
        if lo < vlo or hi > vhi:
            raise ProblemError(f"{where}: {key} = [{lo:g}, {hi:g}] is outside the valid range [{vlo:g}, {vhi:g}]")
        out[name] = (lo, hi)
    return out


def _objective(where: str, mech: str, raw: Any, spec: ProblemSpec) -> dict[str, Any]:
    if raw is None:
        return {}
    schema = MECHANISMS[mech]
    o = _norm_keys(where, raw)
    for k in o:
        if k not in ("maximize", "minimize"):
            raise ProblemError(f"{where}: objective.{k}: unknown key (use maximize or minimize)")
    if len(o) != 1:
        raise ProblemError(f"{where}: [objective] needs exactly one of maximize or minimize")
    if "minimize" in o:
        text = o["minimize"]
        if not isinstance(text, str):
            raise ProblemError(f"{where}: objective.minimize = {text!r} must be an expression string")
        from exoopt.optimize.core.expression import ExpressionError, parse_expression

        named = schema.minimize_term(where, text, spec) if schema.minimize_term is not None else None
        if named is not None:
            return {"sense": "minimize", "terms": named}
        names = list(schema.variables)
        try:
            parse_expression(text, names)
        except ExpressionError as exc:
            raise ProblemError(f"{where}: objective.minimize: {exc}") from None
        return {"sense": "minimize", "terms": text}
    m = o["maximize"]
    known = schema.objectives
    if isinstance(m, str):
        if parametrised(m) not in known:
            raise ProblemError(f"{where}: objective.maximize = {m!r} is not one of {', '.join(known)}")
        out = {"sense": "maximize", "terms": [m]}
        if schema.check_objective is not None:
            schema.check_objective(where, out, spec)
        return out
    if isinstance(m, list) and all(isinstance(x, str) for x in m):
        if tuple(m) not in schema.pareto:
            allowed = " or ".join(str(list(p)) for p in schema.pareto)
            raise ProblemError(f"{where}: objective.maximize = {m!r}: a Pareto front is {allowed}")
        out = {"sense": "maximize", "terms": list(m)}
        if schema.check_objective is not None:
            schema.check_objective(where, out, spec)
        return out
    raise ProblemError(f"{where}: objective.maximize = {m!r} must be a name or a list of two names")


def parametrised(name: str) -> str:
    """The schema's spelling of a name with an argument: ``rom_quantile(0.1)`` -> ``rom_quantile(q)``
    (a name without one is itself); the mechanism's checks read the argument."""
    base, paren, _ = name.partition("(")
    return f"{base}(q)" if paren else name


def _require(where: str, mech: str, r: dict[str, Any]) -> dict[str, float]:
    out: dict[str, float] = {}
    for k, v in r.items():
        known = MECHANISMS[mech].require_keys
        if parametrised(k) not in known:
            raise ProblemError(f"{where}: require.{k}: unknown requirement (known: {', '.join(known)})")
        x = _check_type(where, f"require.{k}", v, "number")
        if k == "min_stiffness":
            if not x > 0.0:
                raise ProblemError(f"{where}: require.min_stiffness = {x:g} N m/rad must be positive")
            out[k] = x
            continue
        hi = 100.0 if k in ("reached_percent", "wrench_feasible_percent") or k.startswith("rom_") else 1.0
        if not 0.0 < x <= hi:
            raise ProblemError(f"{where}: require.{k} = {x:g} must be in (0, {hi:g}]")
        out[k] = x
    return out


def _optimizer(where: str, mech: str, o: dict[str, Any], spec: ProblemSpec) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in o.items():
        if k not in OPTIMIZER_KEYS:
            raise ProblemError(f"{where}: optimizer.{k}: unknown key (known: {', '.join(OPTIMIZER_KEYS)})")
        out[k] = _check_type(where, f"optimizer.{k}", v, OPTIMIZER_KEYS[k])
    methods = MECHANISMS[mech].methods
    if "method" in out and out["method"] not in methods:
        raise ProblemError(f"{where}: optimizer.method = {out['method']!r} is not one of {', '.join(methods)}")
    pareto = len(spec.objective.get("terms", [])) == 2 and spec.objective.get("sense") == "maximize"
    if "method" in out and pareto != (out["method"] == "nsga2"):
        raise ProblemError(
            f"{where}: optimizer.method = {out['method']!r}: a Pareto objective takes nsga2 and only it takes nsga2"
        )
    for k, (lo, hi) in OPTIMIZER_LIMITS.items():
        if k in out and out[k] < lo:
            raise ProblemError(f"{where}: optimizer.{k} = {out[k]} must be at least {lo}")
        if k in out and out[k] > hi:
            raise ProblemError(f"{where}: optimizer.{k} = {out[k]} must be at most {hi:,}")
    for k in ("selection_samples", "validation_samples"):
        if out.get(k) == 1:
            raise ProblemError(f"{where}: optimizer.{k} = 1 must be 0 (off) or at least 2")
    if "step" in out and not out["step"] > 0:
        raise ProblemError(f"{where}: optimizer.step = {out['step']:g} must be positive")
    return out

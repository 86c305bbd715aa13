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
  ``gsci``, ``wfi``, ``sfi`` minima for the cable mechanism);
- ``[optimizer]``: ``method``, ``population``, ``generations``, ``starts``, ``refine``,
  ``seed``, ``elite``, ``step``;
- ``constraints = ["module:function", ...]``: extra per-sample constraints written in
  Python beside the problem file (exoskeleton).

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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from exoopt.optimize.core.settings import OPTIMIZER_KEYS, OPTIMIZER_LIMITS

#: Exoskeleton design variables and their valid ranges (degrees) — what the model can mean.
EXO_VARIABLES: dict[str, tuple[float, float]] = {
    "a0x": (-180.0, 180.0),
    "a0y": (-90.0, 90.0),
    "a1": (0.0, 180.0),
    "a2": (0.0, 180.0),
    "a3": (-90.0, 90.0),
}
#: Cable design variables and their valid ranges (mm).
CABLE_VARIABLES: dict[str, tuple[float, float]] = {
    "r1": (1.0, 2000.0),
    "r2": (1.0, 2000.0),
    "d1": (-2000.0, 2000.0),
    "d2": (-2000.0, 2000.0),
}
#: The singularity threshold as a variable (Pareto fronts of ROM against eps).
EPS_RANGE = (0.0, 1.0)

_NUM = (int, float)
#: Model options: key -> expected type ("number", "int", "str", "bool", ("list", k)).
EXO_OPTIONS: dict[str, Any] = {
    "design": ("list", 5),
    "mode": "int",
    "eps": "number",
    "clearance": "number",
    "task": "str",
    "azimuth": ("list", 2),
    "elevation": ("list", 2),
    "task_file": "str",
    "task_radius": "number",
    "samples": "str",
    "sampler": "str",
    "n_samples": "int",
    "seed": "int",
    "no_collision": "bool",
    "no_human_torso": "bool",
    "arm_radius": "number",
    "torso_a": ("list", 3),
    "torso_b": ("list", 3),
    "torso_radius": "number",
    "limits": ("list", 6),
}
CABLE_OPTIONS: dict[str, Any] = {
    "layout": "str",
    "r1": "number",
    "r2": "number",
    "d1": "number",
    "d2": "number",
    "twist": "number",
    "n": "int",
    "theta_max": "number",
    "profile": "str",
    "arm_mass": "number",
    "arm_com": "number",
    "tmin": "number",
    "tmax": "number",
    "tension_stiffness": "bool",
    "k_prime": "number",
    "min_stiffness": "number",
    "interference": "bool",
    "humerus_length": "number",
    "humerus_radius": "number",
    "cable_clearance": "number",
    "poses": "str",
    "moment": ("list", 3),
}
COMMON_OPTIONS: dict[str, Any] = {"description": "str", "mechanism": "str", "published": "table"}
TABLES = ("bounds", "objective", "require", "optimizer")
#: Keys of the optimisation tables (not model options).
OPTIMISATION_KEYS = (*TABLES, "constraints")

EXO_OBJECTIVES = ("rom",)
CABLE_OBJECTIVES = ("wmi", "wfi", "sfi")
PARETO = {"exo": (("rom", "eps"),), "cable": (("wmi", "gsci"),)}
METHODS = {
    "exo": ("de", "ga", "multistart", "grid", "complex", "nsga2"),
    "cable": ("complex", "de", "ga", "multistart", "grid", "nsga2"),
}
REQUIRE_KEYS = {
    "exo": ("reached_percent",),
    "cable": ("wmi", "gsci", "wfi", "sfi", "wrench_feasible_percent", "min_stiffness"),
}
#: Requirements of a cable task of poses (``poses = "file.csv"``) and of the workspace partition.
TASK_REQUIRE_KEYS = ("wrench_feasible_percent", "min_stiffness")
#: The objective of a cable task that is not an expression of the design: the largest cable
#: tension needed at any pose of the task (N).
PEAK_TENSION = "peak_tension"


class ProblemError(ValueError):
    """A problem file that breaks the schema; the message is one line naming file and key."""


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

    @property
    def folder(self) -> Path:
        """Folder that relative paths in the file are resolved from."""
        return self.path.parent if self.path is not None else Path.cwd()

    def resolve(self, p: str) -> str:
        """A path named in the file, relative to the file's folder."""
        return p if os.path.isabs(p) else str(self.folder / p)

    @property
    def kind(self) -> str:
        """The kind of problem (``Problem.kinds``): ``"cable-task"`` for a cable problem over a task of
        poses (``poses = "file.csv"``), else the mechanism."""
        return "cable-task" if self.mechanism == "cable" and "poses" in self.options else self.mechanism

    @property
    def variables(self) -> dict[str, tuple[float, float]]:
        """Valid range of every design variable of the mechanism."""
        return dict(EXO_VARIABLES) if self.mechanism == "exo" else dict(CABLE_VARIABLES)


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
            raise ProblemError(f"{where}: key {prefix}{k!r} is given twice")
        out[nk] = v
    return out


def mechanism_of(raw: dict[str, Any], where: str = "problem") -> str:
    """``"exo"`` or ``"cable"``: from ``mechanism`` if given, else from the model keys present."""
    keys = {k.replace("-", "_") for k in raw}
    if "mechanism" in keys:
        m = raw.get("mechanism", raw.get("mechanism"))
        if m not in ("exo", "cable"):
            raise ProblemError(f'{where}: mechanism = {m!r} must be "exo" or "cable"')
        return str(m)
    cable = keys & (set(CABLE_OPTIONS) - set(EXO_OPTIONS))
    return "cable" if cable else "exo"


def read_toml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The parsed TOML of a problem file: UTF-8 text, with or without a byte-order mark.

    Raises
    ------
    ProblemError
        One line naming the file: it cannot be read, is binary (holds a NUL byte), is not
        UTF-8 (the first bad byte's offset), or is not valid TOML.
    """
    p = Path(path)
    where = _where(p)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ProblemError(f"cannot read problem file {str(p)!r}: {exc.strerror or exc}") from None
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
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemError(f"{where} is not valid TOML: {exc}") from None


def load_problem(path: str | os.PathLike[str]) -> ProblemSpec:
    """Read and validate a problem file (see the module docstring for the schema)."""
    return validate(read_toml(path), Path(path))


def validate(raw: dict[str, Any], path: Path | None = None) -> ProblemSpec:
    """Validate a parsed problem (a dict as TOML gives it)."""
    where = _where(path)
    raw = _norm_keys(where, raw)
    mech = mechanism_of(raw, where)
    model_keys = EXO_OPTIONS if mech == "exo" else CABLE_OPTIONS
    options: dict[str, Any] = {}
    spec = ProblemSpec(path, mech, options)
    for key, value in raw.items():
        if key in TABLES:
            if not isinstance(value, dict):
                raise ProblemError(f"{where}: [{key}] must be a table")
            continue
        if key == "constraints":
            if mech != "exo":
                raise ProblemError(f"{where}: constraints = ... applies to the exoskeleton only")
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
            other = CABLE_OPTIONS if mech == "exo" else EXO_OPTIONS
            hint = f" (a {'cable' if mech == 'exo' else 'exoskeleton'} option)" if key in other else ""
            raise ProblemError(f"{where}: unknown key {key!r}{hint}")
        options[key] = _check_type(where, key, value, model_keys[key])
    _check_options(where, mech, options)
    spec.bounds = _bounds(where, mech, _norm_keys(where, raw.get("bounds", {}), "bounds."), options)
    spec.objective = _objective(where, mech, raw.get("objective"), spec)
    spec.require = _require(where, mech, _norm_keys(where, raw.get("require", {})))
    if mech == "cable":
        _check_task(where, spec)
    spec.optimizer = _optimizer(where, mech, _norm_keys(where, raw.get("optimizer", {})), spec)
    return spec


def _check_options(where: str, mech: str, o: dict[str, Any]) -> None:
    if mech == "exo":
        if "mode" in o and o["mode"] not in (1, 2):
            raise ProblemError(f"{where}: mode = {o['mode']} must be 1 or 2")
        if "eps" in o and not 0.0 <= o["eps"] <= 1.0:
            raise ProblemError(
                f"{where}: eps = {o['eps']:g} must be in [0, 1] (sigma_min of unit columns is at most 1)"
            )
        if "clearance" in o and not 0.0 <= o["clearance"] < 90.0:
            raise ProblemError(f"{where}: clearance = {o['clearance']:g} must be in [0, 90) degrees")
        if "design" in o:
            for name, v in zip(EXO_VARIABLES, o["design"], strict=True):
                lo, hi = EXO_VARIABLES[name]
                if not lo <= v <= hi:
                    raise ProblemError(f"{where}: design {name} = {v:g} deg is outside [{lo:g}, {hi:g}]")
        if "task" in o and o["task"] not in ("full", "A", "B"):
            raise ProblemError(f"{where}: task = {o['task']!r} must be full, A or B (or give azimuth/elevation)")
        for k in ("n_samples",):
            if k in o and o[k] < 2:
                raise ProblemError(f"{where}: {k} = {o[k]} must be at least 2")
    else:
        for k in ("r1", "r2"):
            if k in o and not o[k] > 0:
                raise ProblemError(f"{where}: {k} = {o[k]:g} mm must be positive")
        if "n" in o and not 1 <= o["n"] <= 80:
            raise ProblemError(f"{where}: n = {o['n']} must be between 1 and 80")
        if "tmin" in o and "tmax" in o and o["tmin"] > o["tmax"]:
            raise ProblemError(f"{where}: tmin = {o['tmin']:g} N exceeds tmax = {o['tmax']:g} N")
        if "k_prime" in o and not o["k_prime"] > 0:
            raise ProblemError(f"{where}: k_prime = {o['k_prime']:g} N must be positive")
        geo = {k: o[k] for k in ("humerus_length", "humerus_radius", "cable_clearance") if k in o}
        if geo and not o.get("interference", False):
            raise ProblemError(
                f"{where}: {', '.join(geo)} apply only with interference = true (add it, or remove them)"
            )
        try:
            from exoopt.cable.interference import Interference

            Interference(**geo)
        except ValueError as exc:
            raise ProblemError(f"{where}: {exc}") from None


def _check_task(where: str, spec: ProblemSpec) -> None:
    """A cable problem is either over the workspace partition or over a task of poses."""
    o = spec.options
    task = "poses" in o
    if task:
        for k in ("n", "theta_max", "profile"):
            if k in o:
                raise ProblemError(f"{where}: {k} describes the workspace partition, not a task of poses (remove it)")
        if "min_stiffness" in o:
            raise ProblemError(f"{where}: min_stiffness of a task of poses goes in [require] (min_stiffness = K)")
        if "arm_mass" in o and "moment" in o:
            raise ProblemError(f"{where}: give the load as arm_mass (with arm_com) or as moment, not both")
        if "arm_mass" not in o and "moment" not in o:
            raise ProblemError(f"{where}: poses = {o['poses']!r} needs a load: arm_mass (with arm_com) or moment")
        if "moment" in o and "arm_com" in o:
            raise ProblemError(f"{where}: arm_com belongs to arm_mass, not to moment (remove it)")
        if "tension_stiffness" in o:
            raise ProblemError(f"{where}: tension_stiffness is an evaluation option of exoopt cable (remove it)")
        terms = spec.objective.get("terms")
        if spec.objective and spec.objective["sense"] != "minimize":
            raise ProblemError(
                f"{where}: objective.maximize = {terms!r}: a task of poses minimises an expression of the design "
                'or "peak_tension"'
            )
        if terms == PEAK_TENSION and "min_stiffness" in spec.require:
            raise ProblemError(
                f'{where}: objective.minimize = "peak_tension" with require.min_stiffness is not supported '
                "(the stiffest tensions are not the min-max ones); minimise an expression of the design"
            )
        for k in spec.require:
            if k not in TASK_REQUIRE_KEYS:
                raise ProblemError(
                    f"{where}: require.{k} scores the workspace partition; a task of poses requires "
                    f"{' or '.join(TASK_REQUIRE_KEYS)}"
                )
        if "tmin" in o and o["tmin"] < 0:
            raise ProblemError(f"{where}: tmin = {o['tmin']:g} N must not be negative: a cable can only pull")
        if "tmax" in o and not o["tmax"] > 0:
            raise ProblemError(f"{where}: tmax = {o['tmax']:g} N must be positive")
        if "arm_mass" in o and o["arm_mass"] < 0:
            raise ProblemError(f"{where}: arm_mass = {o['arm_mass']:g} kg must not be negative")
        if "arm_com" in o and o["arm_com"] < 0:
            raise ProblemError(f"{where}: arm_com = {o['arm_com']:g} mm must not be negative")
    else:
        for k in ("moment",):
            if k in o:
                raise ProblemError(f'{where}: {k} is the load of a task of poses (give poses = "file.csv")')
        for k in spec.require:
            if k in TASK_REQUIRE_KEYS:
                raise ProblemError(f'{where}: require.{k} needs a task of poses (poses = "file.csv")')


def _bounds(where: str, mech: str, b: dict[str, Any], options: dict[str, Any]) -> dict[str, tuple[float, float]]:
    valid = dict(EXO_VARIABLES) if mech == "exo" else dict(CABLE_VARIABLES)
    if mech == "exo":
        valid["eps"] = EPS_RANGE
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

        if mech == "cable" and text.strip() == PEAK_TENSION:
            if "poses" not in spec.options:
                raise ProblemError(f'{where}: objective.minimize = "peak_tension" needs a task: poses = "file.csv"')
            return {"sense": "minimize", "terms": PEAK_TENSION}
        names = list(EXO_VARIABLES if mech == "exo" else CABLE_VARIABLES)
        try:
            parse_expression(text, names)
        except ExpressionError as exc:
            raise ProblemError(f"{where}: objective.minimize: {exc}") from None
        return {"sense": "minimize", "terms": text}
    m = o["maximize"]
    known = EXO_OBJECTIVES if mech == "exo" else CABLE_OBJECTIVES
    if isinstance(m, str):
        if m not in known:
            raise ProblemError(f"{where}: objective.maximize = {m!r} is not one of {', '.join(known)}")
        return {"sense": "maximize", "terms": [m]}
    if isinstance(m, list) and all(isinstance(x, str) for x in m):
        if tuple(m) not in PARETO[mech]:
            allowed = " or ".join(str(list(p)) for p in PARETO[mech])
            raise ProblemError(f"{where}: objective.maximize = {m!r}: a Pareto front is {allowed}")
        if mech == "exo" and "eps" not in spec.bounds:
            raise ProblemError(f"{where}: objective.maximize = {m!r} needs eps in [bounds]")
        return {"sense": "maximize", "terms": list(m)}
    raise ProblemError(f"{where}: objective.maximize = {m!r} must be a name or a list of two names")


def _require(where: str, mech: str, r: dict[str, Any]) -> dict[str, float]:
    out: dict[str, float] = {}
    for k, v in r.items():
        if k not in REQUIRE_KEYS[mech]:
            raise ProblemError(f"{where}: require.{k}: unknown requirement (known: {', '.join(REQUIRE_KEYS[mech])})")
        x = _check_type(where, f"require.{k}", v, "number")
        if k == "min_stiffness":
            if not x > 0.0:
                raise ProblemError(f"{where}: require.min_stiffness = {x:g} N m/rad must be positive")
            out[k] = x
            continue
        hi = 100.0 if k in ("reached_percent", "wrench_feasible_percent") else 1.0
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
    if "method" in out and out["method"] not in METHODS[mech]:
        raise ProblemError(f"{where}: optimizer.method = {out['method']!r} is not one of {', '.join(METHODS[mech])}")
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

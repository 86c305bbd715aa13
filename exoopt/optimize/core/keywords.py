"""Problems built in code from the keys of their file, and written back as files.

The spec of keyword arguments (`spec_from_keywords`), the keyword constructor of the kinds
(`keyword_constructor`), the text of a problem file (`toml_text`), the names a file gives to
constraint objects (`constraint_entry`) and the digest of a constraint's code
(`callable_digest`, part of a problem's identity for a checkpoint).
"""

from __future__ import annotations

import hashlib
import inspect
import json
import math
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from exoopt.optimize.core.schema import MECHANISMS, ProblemError, ProblemSpec, validate

Array = NDArray[np.float64]


def constraint_entry(obj: Any, folder: Path) -> str:
    """``"module:name"`` naming a constraint object from a problem file in ``folder``.

    A problem file names a function ``margin(geometry, ops)`` (the constraint of group ``"user"``
    named after it) or a [`Constraint`][exoopt.constraints.Constraint] defined at the top level
    of a ``.py`` file below its folder. So a function, or a Constraint that is what its function
    would give, is named by its function; another Constraint by the module attribute that holds it.

    Raises
    ------
    ProblemError
        Naming the constraint: its module is not a ``.py`` file below ``folder``, its function is
        not defined at a module's top level, or (a Constraint built in code) no top-level name of
        its module holds it.
    """
    fn = getattr(obj, "margin", obj)
    fn = getattr(fn, "fn", fn)  # a checked user margin holds the user's function
    name = str(getattr(obj, "name", getattr(fn, "__name__", repr(obj))))
    qual = str(getattr(fn, "__qualname__", ""))
    module = sys.modules.get(str(getattr(fn, "__module__", "")))
    file = getattr(module, "__file__", None)
    where = f"problem: constraint {name!r} cannot be written to a problem file"
    if not hasattr(obj, "margin") and not qual.isidentifier():
        raise ProblemError(f"{where}: its function {qual or fn!r} is not defined at the top level of a module")
    if file is None:
        raise ProblemError(
            f"{where}: its function is not defined in a file (write it in a .py file beside the problem)"
        )
    real = Path(file).resolve()
    if not real.is_relative_to(folder) or real.suffix != ".py":
        raise ProblemError(f"{where}: its module {str(real)!r} is not a .py file below {str(folder)!r}")
    dotted = ".".join(real.relative_to(folder).with_suffix("").parts)
    attr = qual
    if hasattr(obj, "margin"):  # a Constraint: by its function only when that is what the function gives
        as_function = (
            obj.name == qual
            and obj.group == "user"
            and obj.unit == "rad"
            and not obj.strict
            and obj.scale == 1.0
            and obj.description == (getattr(fn, "__doc__", None) or "").strip()
        )
        if not as_function:
            held = [a for a, v in vars(module).items() if v is obj or (type(v) is type(obj) and _same(v, obj))]
            if not held:
                raise ProblemError(
                    f"{where}: a file names a function (a constraint named after it) or a Constraint defined at "
                    f"the top level of a module; define {name} = Constraint(...) in {real.name}"
                )
            attr = held[0]
    if not attr.isidentifier() or getattr(module, attr, None) is None:
        raise ProblemError(f"{where}: its function {qual or fn!r} is not defined at the top level of {real.name}")
    return f"{dotted}:{attr}"


def _toml_value(v: Any) -> str:
    """One value of a problem file in TOML: a bool, number, string or list of them."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        if not math.isfinite(v):  # pragma: no cover - a validated problem holds finite numbers
            raise ValueError(f"{v!r} is not a number a problem file can hold")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)  # a TOML basic string
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"a problem file cannot hold a {type(v).__name__}")  # pragma: no cover


def toml_text(top: dict[str, Any], tables: dict[str, dict[str, Any]]) -> str:
    """A problem file's text: the top-level keys, then each table (``[bounds]``, ...) in order."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in top.items()]
    for name, table in tables.items():
        lines += ["", f"[{name}]", *(f"{k} = {_toml_value(v)}" for k, v in table.items())]
    return "\n".join(lines) + "\n"


def _same(a: Any, b: Any) -> bool:
    """Two constraints alike in every field, their functions the same user function."""
    fa, fb = getattr(a.margin, "fn", a.margin), getattr(b.margin, "fn", b.margin)
    fields = ("name", "group", "unit", "strict", "scale", "description")
    return fa is fb and all(getattr(a, k) == getattr(b, k) for k in fields)


T = TypeVar("T", bound=type)


def keyword_constructor(cls: T) -> T:
    """Let a kind of problem be built in code from the keys of its file (a class decorator, put
    above ``@dataclass``).

    ``ExoProblem(mode=2, eps=0.0, bounds={"a1": [20, 160]}, optimizer={"population": 60})``
    takes every top-level key of a problem file as a keyword argument (hyphens as underscores;
    ``bounds``, ``objective``, ``require``, ``optimizer`` as dicts; ``constraints`` a list of
    [`Constraint`][exoopt.constraints.Constraint] objects, functions or ``"module:function"``
    strings) and validates them as a file's are, with the same one-line
    [`ProblemError`][exoopt.optimize.ProblemError] and every default of the file; without
    ``bounds`` it searches the kind's `default_bounds`. The dataclass's own constructor (a
    `ProblemSpec` first, as the kinds' ``build`` and `dataclasses.replace` call it) is kept.
    """
    field_init: Any = cls.__init__  # type: ignore[misc]
    kind: Any = cls

    def __init__(self: Any, *args: Any, **kwargs: Any) -> None:  # noqa: N807 - the class's constructor
        if (args and isinstance(args[0], ProblemSpec)) or "spec" in kwargs:
            field_init(self, *args, **kwargs)
            return
        if args:
            raise TypeError(f"{cls.__name__}() takes the keys of a problem file as keyword arguments only")
        built = kind.from_keywords(**kwargs)
        self.__dict__.update(built.__dict__)

    __init__.__doc__ = keyword_constructor.__doc__
    cls.__init__ = __init__  # type: ignore[misc]
    return cls


def callable_digest(fn: Any) -> str:
    """SHA-256 of what a function is: its module, name and source (its byte code where the source
    cannot be read), so that a changed constraint is another problem for a checkpoint."""
    target = getattr(fn, "fn", fn)  # a checked user margin holds the user's function
    parts = [str(getattr(target, "__module__", "")), str(getattr(target, "__qualname__", type(target).__name__))]
    try:
        parts.append(inspect.getsource(target))
    except (OSError, TypeError):
        code = getattr(target, "__code__", None)
        parts.append(repr(code.co_code + repr(code.co_consts).encode()) if code is not None else repr(target))
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()


def _plain(where: str, key: str, value: Any) -> Any:
    """A value given in code as a problem file would hold it: numpy scalars and arrays, tuples
    and mappings become numbers, lists and tables (TOML's types)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(where, f"{key}.{k}", v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return [_plain(where, key, v) for v in value.tolist()]
    if isinstance(value, list | tuple):
        return [_plain(where, key, v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if value is None or isinstance(value, bool | int | float | str):
        return value
    raise ProblemError(f"{where}: {key} = {value!r} is a {type(value).__name__}, not a number, string or list")


def spec_from_keywords(
    mechanism: str, keys: Mapping[str, Any], default_bounds: Mapping[str, tuple[float, float]] | None = None
) -> ProblemSpec:
    """The validated spec of a problem built in code: the keys of its file as keyword arguments.

    Parameters
    ----------
    mechanism : str
        The kind's mechanism (``"exo"``, ``"cable"``).
    keys : mapping
        Every top-level key of a problem file, hyphens as underscores (``arm_mass``); ``bounds``,
        ``objective``, ``require``, ``optimizer`` as mappings; ``constraints`` a list whose items
        are ``"module:function"`` strings (resolved from the working folder, as a file's are from
        its folder) or objects ([`Constraint`][exoopt.constraints.Constraint], functions
        ``margin(geometry, ops)``).
    default_bounds : mapping, optional
        The bounds searched when ``keys`` holds none.

    Raises
    ------
    ProblemError
        One line naming the key, as for a file (``problem: ...``).
    """
    where = "problem"
    raw: dict[str, Any] = {}
    code: list[Any] = []
    for k, v in keys.items():
        if v is None:
            continue
        if k == "constraints":
            if not isinstance(v, list | tuple):
                raise ProblemError(f"{where}: constraints = {v!r} must be a list")
            raw["constraints"] = [c for c in v if isinstance(c, str)]
            code = [c for c in v if not isinstance(c, str)]
            continue
        raw[k] = _plain(where, k, v)
    if raw.get("mechanism", mechanism) != mechanism:
        raise ProblemError(f"{where}: mechanism = {raw['mechanism']!r}, but this kind of problem is {mechanism!r}")
    raw = {"mechanism": mechanism, **{k: v for k, v in raw.items() if k != "mechanism"}}
    if "bounds" not in raw and default_bounds is not None:
        raw["bounds"] = {n: [float(lo), float(hi)] for n, (lo, hi) in default_bounds.items()}
    if code and not MECHANISMS[mechanism].constraints:
        only = " or ".join(m.label for m in MECHANISMS.values() if m.constraints)
        raise ProblemError(f"{where}: constraints = ... applies to the {only} only")
    spec = validate(raw, None)
    spec.code_constraints = code
    return spec

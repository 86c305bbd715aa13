"""Checkpoint and resume of an optimisation run, and a clean stop on SIGINT/SIGTERM.

A run with a checkpoint folder writes its state there atomically after every GA/DE/NSGA-II
generation, every grid block, every multistart start, complex restart and refinement start,
and every finished stage. A checkpoint is data, never code: it is read without
`pickle` and nothing in the folder is ever imported or executed. It is

- ``checkpoint.json``, the manifest: the format number, the identity of the run (the
  problem file's name and SHA-256, the exoopt version, the settings), the finished stages,
  the running stage's state, numpy's global random state, and the name and SHA-256 of
  the arrays file and of every saved block;
- ``checkpoint-<hash>.npz``, the arrays the manifest refers to (``{"$array": "a3"}``),
  read with ``allow_pickle=False``;
- ``blocks/NNNNNN.npz`` (a grid with every design's figures kept): one block's
  evaluation each, with its own small JSON tree inside.

The running stage's state holds what that stage needs to continue: for DE, GA and NSGA-II
the generation, the population (designs, objectives, constraint values and the per-design
data pymoo keeps: rank, crowding, generation of birth), the random generator's
bit-generator state and the evaluation count, the incumbent and the history so far; for
a grid, multistart, complex or refinement stage the results of the blocks or starts that
finished. Only a fixed set of exoopt's own result types
(`exoopt.optimize.search.evolution.StageResult`, [`Evaluation`][exoopt.optimize.Evaluation],
`exoopt.optimize.search.complex.ComplexResult`, ...) can be rebuilt from it, by their
constructors, after a check of their fields.

`Checkpoint.open()` refuses, with a one-line `CheckpointError`, a checkpoint of
another problem file, exoopt version or settings, and one that is damaged: unreadable,
missing fields, a field of the wrong type, a block missing or changed.

`stop_on_signals()` turns SIGINT and SIGTERM into a request to stop: the run stops at
the next checkpoint, after writing it, by raising `Interrupted` (exit status 130 or
143 at the command line), and says on stderr that it is stopping. A second signal stops at
once (`StopNow`; exit status 130 or 143, no traceback).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import importlib
import io
import json
import math
import os
import signal
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from exoopt.fileio import atomic_write

#: Name of the checkpoint's manifest in its folder.
FILE = "checkpoint.json"
#: Layout of the checkpoint (2: JSON manifest and ``.npz`` arrays; 1 was a pickle).
FORMAT = 2
#: Folder of a grid's saved blocks, inside the checkpoint folder.
BLOCKS = "blocks"

_requested: list[int] = []


class CheckpointError(ValueError):
    """A checkpoint that cannot be used (another problem, version or settings; unreadable or damaged)."""


class Interrupted(Exception):  # noqa: N818 - a stop, not an error
    """The run stopped on a signal after writing its checkpoint.

    Attributes
    ----------
    signum : int
    folder : Path or None
        Where the checkpoint is.
    """

    def __init__(self, signum: int, folder: Path | None) -> None:
        super().__init__(f"stopped by signal {signum}")
        self.signum = signum
        self.folder = folder

    @property
    def exit_status(self) -> int:
        """``128 + signum``: 130 for SIGINT, 143 for SIGTERM."""
        return 128 + self.signum


class StopNow(KeyboardInterrupt):
    """A second SIGINT/SIGTERM: stop at once, without waiting for the next checkpoint.

    A `KeyboardInterrupt`, so that it also ends work in progress; the command line
    turns it into exit status ``128 + signum`` without a traceback.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(f"stopped at once by signal {signum}")
        self.signum = signum

    @property
    def exit_status(self) -> int:
        return 128 + self.signum


def request_stop(signum: int = signal.SIGINT) -> None:
    """Ask the running optimisation to stop at its next checkpoint (what the signal handler does)."""
    _requested.append(signum)


def stop_requested() -> int | None:
    """The signal that asked to stop, or None."""
    return _requested[0] if _requested else None


def _signal_name(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:  # pragma: no cover - only SIGINT and SIGTERM are handled
        return str(signum)


@contextlib.contextmanager
def stop_on_signals(announce: bool = True) -> Iterator[None]:
    """SIGINT/SIGTERM during the block request a clean stop; a second one raises `StopNow`.

    With ``announce``, the first signal prints one line on stderr saying the run is
    stopping at its next checkpoint (and that a second signal stops at once).
    """

    def handler(signum: int, frame: Any) -> None:
        if _requested:
            raise StopNow(signum)
        request_stop(signum)
        if announce:
            with contextlib.suppress(Exception):
                sys.stderr.write(
                    f"exoopt: {_signal_name(signum)} received: stopping at the next checkpoint "
                    "(send it again to stop at once)\n"
                )
                sys.stderr.flush()

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    _requested.clear()
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        _requested.clear()


# ---------------------------------------------------------------------------------------------
# the data codec: a JSON tree and named arrays, never pickle
#: exoopt's own types a checkpoint can hold, by name: (module, class). Rebuilt by their
#: constructors from their fields; nothing else can be named.
TYPES: dict[str, tuple[str, str]] = {
    "StageResult": ("exoopt.optimize.core.stage_result", "StageResult"),
    "Evaluation": ("exoopt.optimize.core.problem", "Evaluation"),
    "ComplexResult": ("exoopt.optimize.search.complex", "ComplexResult"),
    "ComplexIteration": ("exoopt.optimize.search.complex", "ComplexIteration"),
}
_ARRAY_KINDS = "biufcU"


def _type_of(obj: Any) -> str | None:
    cls = type(obj)
    for name, (mod, qual) in TYPES.items():
        if cls.__name__ == qual and cls.__module__ == mod:
            return name
    return None


def encode(obj: Any, arrays: dict[str, np.ndarray]) -> Any:
    """``obj`` as a JSON-ready tree; its arrays go into ``arrays`` under the names the tree gives.

    Holds None, bools, integers, floats (non-finite ones tagged), strings, lists, tuples,
    dicts, numeric and string numpy arrays and scalars, and the dataclasses of
    `TYPES`.

    Raises
    ------
    TypeError
        Anything else (a checkpoint is data, not objects).
    """
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        v = float(obj)
        return v if math.isfinite(v) else {"$float": repr(v)}
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind not in _ARRAY_KINDS:
            raise TypeError(f"a checkpoint cannot hold an array of dtype {obj.dtype}")
        name = f"a{len(arrays)}"
        arrays[name] = obj
        return {"$array": name}
    if isinstance(obj, list):
        return [encode(v, arrays) for v in obj]
    if isinstance(obj, tuple):
        return {"$tuple": [encode(v, arrays) for v in obj]}
    if isinstance(obj, dict):
        if all(isinstance(k, str) and not k.startswith("$") for k in obj):
            return {k: encode(v, arrays) for k, v in obj.items()}
        return {"$dict": [[encode(k, arrays), encode(v, arrays)] for k, v in obj.items()]}
    tname = _type_of(obj)
    if tname is not None and dataclasses.is_dataclass(obj):
        fields = {f.name: encode(getattr(obj, f.name), arrays) for f in dataclasses.fields(obj) if f.init}
        return {"$type": tname, "fields": fields}
    raise TypeError(f"a checkpoint cannot hold a {type(obj).__module__}.{type(obj).__qualname__}")


_SIMPLE = {"int": int, "float": (int, float), "str": str, "bool": bool}


def _check_field(cls_name: str, field: dataclasses.Field[Any], value: Any) -> None:
    raw = field.type if isinstance(field.type, str) else getattr(field.type, "__name__", "")
    ann = str(raw).replace(" ", "")
    want: Any = None
    if ann in ("Array", "NDArray") or ann.startswith(("NDArray[", "np.ndarray", "Array[")):
        want = np.ndarray
    elif ann in _SIMPLE:
        want = _SIMPLE[ann]
    elif ann.startswith("list"):
        want = list
    elif ann.startswith("dict"):
        want = dict
    elif ann in TYPES:
        want = _load_type(ann)
    if want is not None and (
        not isinstance(value, want) or (want is not bool and isinstance(value, bool) and ann != "bool")
    ):
        raise CheckpointError(f"field {field.name!r} of a {cls_name} is a {type(value).__name__}, not {ann}")


def _load_type(name: str) -> Any:
    mod, qual = TYPES[name]
    return getattr(importlib.import_module(mod), qual)


def decode(tree: Any, arrays: Any) -> Any:
    """The object `encode()` gave ``tree`` for (``arrays``: a mapping of name to array).

    Raises
    ------
    CheckpointError
        An unknown tag or type, a missing array, or a field missing, unknown or of the wrong type.
    """
    if tree is None or isinstance(tree, bool | int | float | str):
        return tree
    if isinstance(tree, list):
        return [decode(v, arrays) for v in tree]
    if not isinstance(tree, dict):
        raise CheckpointError(f"a value of type {type(tree).__name__}")
    tags = [k for k in tree if k.startswith("$")]
    if not tags:
        return {k: decode(v, arrays) for k, v in tree.items()}
    tag = tags[0]
    body = tree[tag]
    if tag == "$float" and body in ("nan", "inf", "-inf") and len(tree) == 1:
        return float(body)
    if tag == "$array" and isinstance(body, str) and len(tree) == 1:
        if body not in arrays:
            raise CheckpointError(f"array {body!r} is missing")
        return np.asarray(arrays[body])
    if tag == "$tuple" and isinstance(body, list) and len(tree) == 1:
        return tuple(decode(v, arrays) for v in body)
    if tag == "$dict" and isinstance(body, list) and len(tree) == 1:
        out = {}
        for pair in body:
            if not (isinstance(pair, list) and len(pair) == 2):
                raise CheckpointError("a malformed mapping")
            k = decode(pair[0], arrays)
            if not isinstance(k, int | str | float | bool | tuple) and k is not None:
                raise CheckpointError(f"a mapping key of type {type(k).__name__}")
            out[k] = decode(pair[1], arrays)
        return out
    if tag == "$type" and set(tree) == {"$type", "fields"} and isinstance(tree["fields"], dict):
        if body not in TYPES:
            raise CheckpointError(f"unknown type {body!r}")
        cls = _load_type(body)
        fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
        given = tree["fields"]
        missing = [n for n in fields if n not in given]
        unknown = [n for n in given if n not in fields]
        if missing or unknown:
            what = f"missing field {missing[0]!r}" if missing else f"unknown field {unknown[0]!r}"
            raise CheckpointError(f"a {body} with {what}")
        values = {n: decode(v, arrays) for n, v in given.items()}
        for n, v in values.items():
            _check_field(body, fields[n], v)
        return cls(**values)
    raise CheckpointError(f"unknown entry {tag!r}")


def _npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, allow_pickle=False, **arrays)
    return buf.getvalue()


def _read_npz(data: bytes) -> dict[str, np.ndarray]:
    """Every array of an ``.npz`` file's bytes, read without pickle (object arrays refused)."""
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def dump_data(obj: Any) -> bytes:
    """``obj`` as one self-contained ``.npz`` file: its arrays and its JSON tree (entry ``$tree``)."""
    arrays: dict[str, np.ndarray] = {}
    tree = encode(obj, arrays)
    arrays["$tree"] = np.array(json.dumps(tree, allow_nan=False))
    return _npz_bytes(arrays)


def load_data(data: bytes) -> Any:
    """The object of `dump_data()`'s bytes (without pickle).

    Raises
    ------
    CheckpointError
        Not such a file, or a damaged one.
    """
    try:
        arrays = _read_npz(data)
        tree = json.loads(str(arrays.pop("$tree")))
    except CheckpointError:
        raise
    except Exception as exc:
        raise CheckpointError(f"not an exoopt data file ({type(exc).__name__})") from None
    return decode(tree, arrays)


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


# ---------------------------------------------------------------------------------------------
# what each running stage's state must hold (checked when a checkpoint is read)
def _need(ok: bool, what: str) -> None:
    if not ok:
        raise CheckpointError(what)


def _check_done(kind: str, done: Any, item: Callable[[Any], bool], what: str) -> None:
    _need(isinstance(done, dict), f"the {kind} stage's 'done' is not a mapping")
    for k, v in done.items():
        _need(isinstance(k, int) and not isinstance(k, bool) and k >= 0, f"the {kind} stage's 'done' has key {k!r}")
        _need(item(v), f"the {kind} stage's entry {k} is not {what}")


def _is(name: str) -> Callable[[Any], bool]:
    return lambda v: type(v).__name__ == TYPES[name][1] and type(v).__module__ == TYPES[name][0]


_SAMPLE_KEYS = ("n", "x", "cand", "top_x", "top_ev", "stats")
#: Fields of a start's record in the cable NLP stage (`exoopt.optimize.cable.nlp.exchange`).
_NLP_KEYS = ("x", "objective", "feasible", "n_violated", "converged", "solves")
#: Fields of a pymoo algorithm's saved state (see `exoopt.optimize.search.pymoo_state`).
PYMOO_KEYS = ("n_iter", "perc", "n_eval", "random", "X", "F", "G", "H", "CV", "data", "evaluated")


def check_current(current: Any) -> None:
    """Check that a running stage's saved state holds what its stage reads (`CheckpointError` if not)."""
    if current is None:
        return
    _need(isinstance(current, dict), "the running stage's state is not a mapping")
    for key, typ in (("index", int), ("kind", str)):
        _need(key in current, f"the running stage's state has no {key!r}")
        _need(isinstance(current[key], typ), f"the running stage's {key!r} is a {type(current[key]).__name__}")
    kind = current["kind"]
    needs = {
        "ga": ("algorithm", "state", "history"),
        "nsga2": ("algorithm", "state", "history"),
        "sample": ("done",),
        "multistart": ("done",),
        "complex": ("done",),
        "refine": ("done",),
        "front-polish": ("done",),
        "grid": ("done",),
        "cable-nlp": ("done",),
    }.get(kind, ())
    for key in needs:
        _need(key in current, f"the running {kind} stage's state has no {key!r}")
    if kind in ("ga", "nsga2"):
        algo = current["algorithm"]
        _need(isinstance(algo, dict), f"the {kind} stage's algorithm state is not a mapping")
        for key in PYMOO_KEYS:
            _need(key in algo, f"the {kind} stage's algorithm state has no {key!r}")
        _need(isinstance(current["state"], dict), f"the {kind} stage's 'state' is not a mapping")
        _need(isinstance(current["history"], list), f"the {kind} stage's 'history' is not a list")
    elif kind in ("multistart", "refine", "front-polish"):
        _check_done(kind, current["done"], _is("StageResult"), "a stage result")
    elif kind == "complex":
        _check_done(
            kind,
            current["done"],
            lambda v: isinstance(v, tuple) and len(v) == 3 and _is("ComplexResult")(v[0]) and isinstance(v[1], int),
            "a restart's result",
        )
    elif kind == "grid":
        _check_done(kind, current["done"], lambda v: isinstance(v, np.ndarray) and v.ndim == 1, "a block of figures")
    elif kind == "cable-nlp":
        _check_done(
            kind,
            current["done"],
            lambda v: (
                isinstance(v, dict)
                and all(k in v for k in _NLP_KEYS)
                and isinstance(v["x"], list)
                and all(isinstance(z, float) for z in v["x"])
            ),
            "a start's exchange record",
        )
    elif kind == "sample":
        _check_done(
            kind,
            current["done"],
            lambda v: isinstance(v, dict) and all(k in v for k in _SAMPLE_KEYS) and _is("Evaluation")(v["cand"]),
            "a block's summary",
        )


# ---------------------------------------------------------------------------------------------
def problem_digest(path: str | Path | None) -> str:
    """SHA-256 of a problem file's bytes ('' without a file)."""
    if path is None:
        return ""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


_IDENTITY = ("problem", "problem_sha256", "exoopt", "settings")


class Checkpoint:
    """The state of one run in a folder (see the module docstring).

    Attributes
    ----------
    folder : Path
    identity : dict
        ``problem`` (file name), ``problem_sha256``, ``exoopt`` (version), ``settings``.
    stages : list
        Finished stages (`exoopt.optimize.search.evolution.StageResult`), in order.
    current : dict or None
        The running stage's state: ``{"index": i, "kind": ..., ...}`` (data only: see
        `encode()`).
    blocks : dict of int to str
        The saved blocks (``blocks/NNNNNN.npz``) and their SHA-256.
    resumed : bool
        Whether the state came from an earlier run.
    """

    def __init__(self, folder: str | Path, identity: dict[str, Any]) -> None:
        self.folder = Path(folder)
        self.identity = identity
        self.stages: list[Any] = []
        self.current: dict[str, Any] | None = None
        self.blocks: dict[int, str] = {}
        self.resumed = False
        self._numpy_random: Any = None

    @property
    def path(self) -> Path:
        """The manifest, ``folder/checkpoint.json``."""
        return self.folder / FILE

    @classmethod
    def open(
        cls, folder: str | Path, problem_file: str | Path | None, settings: dict[str, Any], resume: bool
    ) -> Checkpoint:
        """A new checkpoint in ``folder``, or (``resume``) the one there, checked against this run.

        Raises
        ------
        CheckpointError
            No checkpoint to resume, an unreadable or damaged one, or one of another problem
            file, exoopt version or settings.
        """
        from exoopt import __version__

        identity: dict[str, Any] = {
            "problem": str(problem_file) if problem_file is not None else None,
            "problem_sha256": problem_digest(problem_file),
            "exoopt": __version__,
            "settings": {k: settings[k] for k in sorted(settings)},
        }
        ck = cls(folder, identity)
        if not resume:
            return ck
        where = f"--resume {str(folder)!r}"
        if not ck.path.is_file():
            old = ck.folder / "checkpoint.pkl"
            if old.is_file():
                raise CheckpointError(
                    f"{where}: checkpoint.pkl is of an earlier exoopt; it is not read "
                    "(a pickle can run code): start again"
                )
            raise CheckpointError(f"{where}: no {FILE} in that folder")
        try:
            manifest = json.loads(ck.path.read_bytes().decode("utf-8"))
        except Exception as exc:  # any unreadable manifest is one line
            raise CheckpointError(f"{where}: {FILE} cannot be read ({type(exc).__name__})") from None
        if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
            raise CheckpointError(f"{where}: {FILE} is not an exoopt checkpoint of this format")
        try:
            data = ck._read(manifest)
        except CheckpointError as exc:
            raise CheckpointError(f"{where}: {FILE} is damaged: {exc}") from None
        old_id = data["identity"]
        if old_id["exoopt"] != __version__:
            raise CheckpointError(
                f"{where}: the checkpoint was written by exoopt {old_id['exoopt']}, this is {__version__}"
            )
        if old_id["problem_sha256"] != identity["problem_sha256"]:
            raise CheckpointError(
                f"{where}: the checkpoint is of another problem file "
                f"({old_id['problem']!r}, not {identity['problem']!r} as it is now)"
            )
        mine: dict[str, Any] = identity["settings"]
        for k, v in mine.items():
            if old_id["settings"].get(k) != v:
                raise CheckpointError(f"{where}: {k} is {old_id['settings'].get(k)!r} in the checkpoint, {v!r} here")
        ck.stages = list(data["stages"])
        ck.current = data["current"]
        ck.blocks = data["blocks"]
        ck._numpy_random = data["numpy_random"]
        ck.resumed = True
        return ck

    def _read(self, manifest: dict[str, Any]) -> dict[str, Any]:
        """The checkpoint's content from its manifest, every field and file checked."""
        for key in ("identity", "stages", "current", "numpy_random", "arrays", "blocks"):
            _need(key in manifest, f"no field {key!r}")
        ref = manifest["arrays"]
        _need(
            isinstance(ref, dict) and isinstance(ref.get("file"), str) and isinstance(ref.get("sha256"), str),
            "field 'arrays' is not {file, sha256}",
        )
        name = ref["file"]
        _need(
            name.startswith("checkpoint-") and name.endswith(".npz") and os.sep not in name and "/" not in name,
            f"arrays file {name!r} is not a checkpoint-*.npz of this folder",
        )
        path = self.folder / name
        _need(path.is_file(), f"its arrays file {name} is missing")
        raw = path.read_bytes()
        _need(_sha256(raw) == ref["sha256"], f"its arrays file {name} has been changed or damaged")
        try:
            arrays = _read_npz(raw)
        except Exception as exc:
            raise CheckpointError(f"its arrays file {name} cannot be read ({type(exc).__name__})") from None
        identity = decode(manifest["identity"], arrays)
        _need(isinstance(identity, dict), "field 'identity' is not a mapping")
        for key in _IDENTITY:
            _need(key in identity, f"the identity has no {key!r}")
        _need(isinstance(identity["settings"], dict), "the identity's settings are not a mapping")
        stages = decode(manifest["stages"], arrays)
        _need(
            isinstance(stages, list) and all(_is("StageResult")(s) for s in stages),
            "field 'stages' is not a list of stages",
        )
        current = decode(manifest["current"], arrays)
        check_current(current)
        blocks = manifest["blocks"]
        _need(isinstance(blocks, dict), "field 'blocks' is not a mapping")
        out_blocks: dict[int, str] = {}
        for key, digest in blocks.items():
            _need(
                isinstance(key, str) and key.isdigit() and len(key) == 6 and isinstance(digest, str),
                f"block entry {key!r}",
            )
            b = int(key)
            bpath = self.block_path(b)
            rel = f"{BLOCKS}/{bpath.name}"
            _need(bpath.is_file(), f"block {rel} is missing")
            _need(_sha256(bpath.read_bytes()) == digest, f"block {rel} has been changed or damaged")
            out_blocks[b] = digest
        return {
            "identity": identity,
            "stages": stages,
            "current": current,
            "blocks": out_blocks,
            "numpy_random": decode(manifest["numpy_random"], arrays),
        }

    def save(self) -> None:
        """Write the checkpoint atomically: the arrays file first, then the manifest naming it."""
        self.folder.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, np.ndarray] = {}
        manifest: dict[str, Any] = {
            "format": FORMAT,
            "identity": encode(self.identity, arrays),
            "stages": encode(self.stages, arrays),
            "current": encode(self.current, arrays),
            "numpy_random": encode(np.random.get_state(), arrays),
            "blocks": {f"{b:06d}": d for b, d in sorted(self.blocks.items())},
        }
        raw = _npz_bytes(arrays)
        digest = _sha256(raw)
        name = f"checkpoint-{digest[:16]}.npz"
        with atomic_write(self.folder / name, "wb") as fh:
            fh.write(raw)
        manifest["arrays"] = {"file": name, "sha256": digest}
        with atomic_write(self.path, "w", encoding="utf-8") as fh:
            fh.write(json.dumps(manifest, allow_nan=False, indent=1))
        for old in self.folder.glob("checkpoint-*.npz"):
            if old.name != name:
                with contextlib.suppress(OSError):
                    old.unlink()

    def block_path(self, b: int) -> Path:
        """Where block ``b`` is saved: ``folder/blocks/NNNNNN.npz``."""
        return self.folder / BLOCKS / f"{b:06d}.npz"

    def save_block(self, b: int, value: Any) -> None:
        """Save block ``b``'s data (see `dump_data()`); the next `save()` records it."""
        raw = dump_data(value)
        path = self.block_path(b)
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_write(path, "wb") as fh:
            fh.write(raw)
        self.blocks[b] = _sha256(raw)

    def load_block(self, b: int) -> Any:
        """Block ``b``'s data, checked against the SHA-256 the manifest recorded.

        Raises
        ------
        CheckpointError
            The block is not recorded, missing, changed or unreadable.
        """
        rel = f"{BLOCKS}/{b:06d}.npz"
        where = f"--resume {str(self.folder)!r}"
        if b not in self.blocks:
            raise CheckpointError(f"{where}: block {rel} is not in the checkpoint")
        path = self.block_path(b)
        try:
            raw = path.read_bytes()
        except OSError:
            raise CheckpointError(f"{where}: block {rel} is missing") from None
        if _sha256(raw) != self.blocks[b]:
            raise CheckpointError(f"{where}: block {rel} has been changed or damaged")
        try:
            return load_data(raw)
        except CheckpointError as exc:
            raise CheckpointError(f"{where}: block {rel}: {exc}") from None

    def restore_random(self) -> None:
        """Put numpy's global generator back where the checkpoint left it (old pymoo versions use it)."""
        state = self._numpy_random
        if state is not None:
            np.random.set_state(state)

    def running(self, index: int, kind: str) -> dict[str, Any] | None:
        """The saved state of stage ``index`` if it was running as ``kind``, else None."""
        c = self.current
        if c is not None and c.get("index") == index and c.get("kind") == kind:
            return c
        return None

    def step(self, current: dict[str, Any]) -> None:
        """Save the running stage's state, then stop if a signal asked to."""
        self.current = current
        self.save()
        self.check_stop()

    def stage_done(self, stage: Any) -> None:
        """Record a finished stage, save, then stop if a signal asked to."""
        self.stages.append(stage)
        self.current = None
        self.save()
        self.check_stop()

    def check_stop(self) -> None:
        s = stop_requested()
        if s is not None:
            raise Interrupted(s, self.folder)


__all__ = [
    "BLOCKS",
    "FILE",
    "FORMAT",
    "Checkpoint",
    "CheckpointError",
    "Interrupted",
    "StopNow",
    "decode",
    "dump_data",
    "encode",
    "load_data",
    "problem_digest",
    "request_stop",
    "stop_on_signals",
    "stop_requested",
]

"""Checkpoint and resume of an optimisation run.

A run with a checkpoint folder writes its state there atomically after every GA/DE/NSGA-II
generation, every grid block, every multistart start, complex restart and refinement start,
and every finished stage. A checkpoint is data, never code: it is read without
`pickle` and nothing in the folder is ever imported or executed. It is

- ``checkpoint.json``, the manifest: the format number, the identity of the run (the
  problem file's name and SHA-256, the SHA-256 of every data file it names, the exoopt
  version, the settings), the finished stages,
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

Each kind of resumable work checks its own saved state (`state_check`, registered beside the
code that writes it); the data codec is `exoopt.optimize.core.codec`. A stop on SIGINT or
SIGTERM (`exoopt.optimize.core.signals.stop_on_signals`) raises `Interrupted` at the next
checkpoint, after writing it.
"""

from __future__ import annotations

import contextlib
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from exoopt.fileio import ReadError, atomic_write, read_input
from exoopt.optimize.core.codec import (
    CheckpointError,
    decode,
    dump_data,
    encode,
    is_type,
    load_data,
    npz_bytes,
    read_npz,
    sha256_hex,
)
from exoopt.optimize.core.signals import Interrupted, stop_requested
from exoopt.optimize.core.state_checks import (  # the registry lives there; its names are re-exported here
    FITS_CHECKS,
    STATE_CHECKS,
    check_current,
    check_done,
    done_of,
    need,
    state_check,
)

#: Name of the checkpoint's manifest in its folder.
FILE = "checkpoint.json"
#: Layout of the checkpoint (2: JSON manifest and ``.npz`` arrays; 1 was a pickle).
FORMAT = 2
#: Folder of a grid's saved blocks, inside the checkpoint folder.
BLOCKS = "blocks"


def problem_digest(path: str | Path | None) -> str:
    """SHA-256 of a problem file's bytes ('' without a file); a pipe's bytes as first read
    (`exoopt.fileio.read_input()`), so ``/dev/stdin`` is hashed on the text the run parsed."""
    if path is None:
        return ""
    from exoopt.fileio import ReadError, input_digest

    try:
        return input_digest(path, "problem file")
    except ReadError as exc:
        raise CheckpointError(str(exc)) from None


#: The largest file of a checkpoint read (the manifest, its arrays, a block), in bytes (1 GiB).
MAX_CHECKPOINT_BYTES = 1 << 30


def _read_file(path: Path) -> bytes:
    """A checkpoint file's bytes through `exoopt.fileio.read_input()` (no device, at most 1 GiB)."""
    return read_input(path, "checkpoint file", MAX_CHECKPOINT_BYTES)


_IDENTITY = ("problem", "problem_sha256", "exoopt", "settings", "inputs")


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
        cls,
        folder: str | Path,
        problem_file: str | Path | None,
        settings: dict[str, Any],
        resume: bool,
        problem_sha256: str | None = None,
        inputs: dict[str, str] | None = None,
    ) -> Checkpoint:
        """A new checkpoint in ``folder``, or (``resume``) the one there, checked against this run.

        ``problem_sha256`` identifies the problem (`Problem.identity_digest`: a problem built in
        code, or one with constraint objects); by default the SHA-256 of ``problem_file``'s bytes.
        ``inputs`` maps each data file of the run (``"samples file 'q.csv'"``) to the SHA-256 of
        its bytes (`Problem.input_digests`): a resume is refused naming the first that changed,
        appeared or went.

        Raises
        ------
        CheckpointError
            No checkpoint to resume, an unreadable or damaged one, or one of another problem
            file, exoopt version or settings.
        """
        from exoopt import __version__

        identity: dict[str, Any] = {
            "problem": str(problem_file) if problem_file is not None else None,
            "problem_sha256": problem_sha256 if problem_sha256 is not None else problem_digest(problem_file),
            "exoopt": __version__,
            "settings": {k: settings[k] for k in sorted(settings)},
            "inputs": dict(sorted((inputs or {}).items())),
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
            manifest = json.loads(_read_file(ck.path).decode("utf-8"))
        except ReadError as exc:
            raise CheckpointError(f"{where}: {exc}") from None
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
            if old_id["problem"] is None and identity["problem"] is None:  # both built in code
                raise CheckpointError(
                    f"{where}: the checkpoint is of another problem (its keys or its constraints' code differ)"
                )
            if old_id["problem"] == identity["problem"]:
                raise CheckpointError(
                    f"{where}: the problem file {identity['problem']!r} has changed since the checkpoint was written "
                    "(its text differs); restore it, or start again without --resume"
                )
            raise CheckpointError(
                f"{where}: the checkpoint is of another problem file "
                f"({old_id['problem']!r}, not {identity['problem']!r} as it is now)"
            )
        for label in sorted(set(old_id["inputs"]) | set(identity["inputs"])):
            if label not in identity["inputs"]:
                raise CheckpointError(f"{where}: the checkpoint's run read the {label}, this one does not")
            if label not in old_id["inputs"]:
                raise CheckpointError(f"{where}: this run reads the {label}, the checkpoint's run did not")
            if old_id["inputs"][label] != identity["inputs"][label]:
                raise CheckpointError(
                    f"{where}: the {label} has changed since the checkpoint was written; restore it, "
                    "or start again without --resume"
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
            need(key in manifest, f"no field {key!r}")
        ref = manifest["arrays"]
        need(
            isinstance(ref, dict) and isinstance(ref.get("file"), str) and isinstance(ref.get("sha256"), str),
            "field 'arrays' is not {file, sha256}",
        )
        name = ref["file"]
        need(
            name.startswith("checkpoint-") and name.endswith(".npz") and os.sep not in name and "/" not in name,
            f"arrays file {name!r} is not a checkpoint-*.npz of this folder",
        )
        path = self.folder / name
        need(path.is_file(), f"its arrays file {name} is missing")
        try:
            raw = _read_file(path)
        except ReadError as exc:
            raise CheckpointError(f"its arrays file {name}: {exc}") from None
        need(sha256_hex(raw) == ref["sha256"], f"its arrays file {name} has been changed or damaged")
        try:
            arrays = read_npz(raw)
        except Exception as exc:
            raise CheckpointError(f"its arrays file {name} cannot be read ({type(exc).__name__})") from None
        identity = decode(manifest["identity"], arrays)
        need(isinstance(identity, dict), "field 'identity' is not a mapping")
        for key in _IDENTITY:
            need(key in identity, f"the identity has no {key!r}")
        need(isinstance(identity["settings"], dict), "the identity's settings are not a mapping")
        need(
            isinstance(identity["inputs"], dict)
            and all(isinstance(k, str) and isinstance(v, str) for k, v in identity["inputs"].items()),
            "the identity's inputs are not a mapping of file to SHA-256",
        )
        need(
            isinstance(identity["problem_sha256"], str) and isinstance(identity["exoopt"], str),
            "the identity's problem_sha256 or exoopt is not text",
        )
        need(
            identity["problem"] is None or isinstance(identity["problem"], str),
            "the identity's problem is not a file name",
        )
        need(isinstance(manifest["stages"], list), "field 'stages' is not a list of stages")
        stages = []
        for i, item in enumerate(manifest["stages"]):
            try:
                stages.append(decode(item, arrays))
            except CheckpointError as exc:
                raise CheckpointError(f"finished stage {i}: {exc}") from None
        need(all(is_type("StageResult")(s) for s in stages), "field 'stages' is not a list of stages")
        current = decode(manifest["current"], arrays)
        check_current(current)
        blocks = manifest["blocks"]
        need(isinstance(blocks, dict), "field 'blocks' is not a mapping")
        out_blocks: dict[int, str] = {}
        for key, digest in blocks.items():
            need(
                isinstance(key, str) and key.isdigit() and len(key) == 6 and isinstance(digest, str),
                f"block entry {key!r}",
            )
            b = int(key)
            bpath = self.block_path(b)
            rel = f"{BLOCKS}/{bpath.name}"
            need(bpath.is_file(), f"block {rel} is missing")
            try:
                braw = _read_file(bpath)
            except ReadError as exc:
                raise CheckpointError(f"block {rel}: {exc}") from None
            need(sha256_hex(braw) == digest, f"block {rel} has been changed or damaged")
            out_blocks[b] = digest
        numpy_random = decode(manifest["numpy_random"], arrays)
        need(
            numpy_random is None
            or (
                isinstance(numpy_random, tuple)
                and len(numpy_random) == 5
                and numpy_random[0] == "MT19937"
                and isinstance(numpy_random[1], np.ndarray)
                and numpy_random[1].shape == (624,)
                and numpy_random[1].dtype.kind in "iu"
            ),
            "field 'numpy_random' is not numpy's random state",
        )
        return {
            "identity": identity,
            "stages": stages,
            "current": current,
            "blocks": out_blocks,
            "numpy_random": numpy_random,
        }

    def check_problem(self, problem: Any) -> None:
        """Refuse a resumed checkpoint whose designs are not of ``problem``, before any work.

        Every finished stage's ``x`` must hold the problem's ``n_free`` values, its elite rows
        as many, and its evaluation the one row of its ``x`` with the objective's number of keys
        (the problem's ``key_count()``, for the kinds of problem that know it); the running
        stage's state is checked by its kind's ``fits`` (`state_check`): a DE, GA or NSGA-II
        population and incumbent of the problem's number of variables, NSGA-II's designs seen
        with its two objectives. Needs only the checkpoint and the
        problem, so a command runs it as soon as both are read.

        Raises
        ------
        CheckpointError
            One line naming the folder, the stage and the field.
        """
        if not self.resumed:
            return
        where = f"--resume {str(self.folder)!r}"
        n = int(problem.n_free)
        for i, st in enumerate(self.stages):
            what = f"{where}: finished stage {i} ({st.method!r})"
            need(st.x.size == n, f"{what}: its x has {st.x.size} values, not the problem's {n}")
            need(
                st.elite.size == 0 or st.elite.shape[1] == n,
                f"{what}: its elite designs have {st.elite.shape[1]} values, not the problem's {n}",
            )
            rows = len(st.evaluation.objective)
            need(rows == 1, f"{what}: its evaluation has {rows} rows, not the one of its x")
            cols, want = st.evaluation.keys.shape[1], getattr(problem, "key_count", lambda: None)()
            need(want is None or cols == want, f"{what}: its evaluation has {cols} keys, not the objective's {want}")
        c = self.current
        if c is not None and c["kind"] in FITS_CHECKS:
            try:
                FITS_CHECKS[c["kind"]](c["kind"], c, problem)
            except CheckpointError as exc:
                raise CheckpointError(f"{where}: {exc}") from None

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
        raw = npz_bytes(arrays)
        digest = sha256_hex(raw)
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
        self.blocks[b] = sha256_hex(raw)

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
            raw = _read_file(path)
        except ReadError:
            raise CheckpointError(f"{where}: block {rel} is missing") from None
        if sha256_hex(raw) != self.blocks[b]:
            raise CheckpointError(f"{where}: block {rel} has been changed or damaged")
        try:
            return load_data(raw)
        except CheckpointError as exc:
            raise CheckpointError(f"{where}: block {rel}: {exc}") from None

    def restore_random(self) -> None:
        """Put numpy's global generator back where the checkpoint left it (old pymoo versions use it)."""
        state = self._numpy_random
        if state is not None:
            try:
                np.random.set_state(state)
            except (TypeError, ValueError) as exc:
                raise CheckpointError(
                    f"--resume {str(self.folder)!r}: numpy's saved random state cannot be used ({type(exc).__name__})"
                ) from None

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
    "FITS_CHECKS",
    "FORMAT",
    "STATE_CHECKS",
    "Checkpoint",
    "CheckpointError",
    "check_current",
    "check_done",
    "done_of",
    "need",
    "problem_digest",
    "state_check",
]

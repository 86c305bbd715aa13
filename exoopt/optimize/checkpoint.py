"""Checkpoint and resume of an optimisation run, and a clean stop on SIGINT/SIGTERM.

A run with a checkpoint folder writes ``checkpoint.pkl`` there atomically after every GA
generation, every grid block, every multistart start and refinement start, and every
finished stage. It holds the finished stages, the running stage's state (the pymoo
algorithm object with its random generator, the incumbent, the history so far; finished
blocks or starts) and the identity of the run: the problem file's content hash, the exoopt
version and the settings. `Checkpoint.open()` refuses a checkpoint of another problem
file, exoopt version or settings with a one-line `CheckpointError`.

`stop_on_signals()` turns SIGINT and SIGTERM into a request to stop: the run stops at
the next checkpoint, after writing it, by raising `Interrupted` (exit status 130 or
143 at the command line). A second signal stops at once.
"""

from __future__ import annotations

import contextlib
import hashlib
import pickle
import signal
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from exoopt.fileio import atomic_write

#: Name of the checkpoint file in its folder.
FILE = "checkpoint.pkl"
#: Layout of the checkpoint file.
FORMAT = 1

_requested: list[int] = []


class CheckpointError(ValueError):
    """A checkpoint that cannot be used (another problem, version or settings; unreadable)."""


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


def request_stop(signum: int = signal.SIGINT) -> None:
    """Ask the running optimisation to stop at its next checkpoint (what the signal handler does)."""
    _requested.append(signum)


def stop_requested() -> int | None:
    """The signal that asked to stop, or None."""
    return _requested[0] if _requested else None


@contextlib.contextmanager
def stop_on_signals() -> Iterator[None]:
    """SIGINT/SIGTERM during the block request a clean stop (a second one raises KeyboardInterrupt)."""

    def handler(signum: int, frame: Any) -> None:
        if _requested:
            raise KeyboardInterrupt
        request_stop(signum)

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    _requested.clear()
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        _requested.clear()


def problem_digest(path: str | Path | None) -> str:
    """SHA-256 of a problem file's bytes ('' without a file)."""
    if path is None:
        return ""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


class Checkpoint:
    """The state of one run in a folder (see the module docstring).

    Attributes
    ----------
    folder : Path
    identity : dict
        ``problem`` (file name), ``problem_sha256``, ``exoopt`` (version), ``settings``.
    stages : list
        Finished stages (`exoopt.optimize.stages.StageResult`), in order.
    current : dict or None
        The running stage's state: ``{"index": i, "kind": ..., ...}``.
    resumed : bool
        Whether the state came from an earlier run.
    """

    def __init__(self, folder: str | Path, identity: dict[str, Any]) -> None:
        self.folder = Path(folder)
        self.identity = identity
        self.stages: list[Any] = []
        self.current: dict[str, Any] | None = None
        self.resumed = False

    @property
    def path(self) -> Path:
        return self.folder / FILE

    @classmethod
    def open(
        cls, folder: str | Path, problem_file: str | Path | None, settings: dict[str, Any], resume: bool
    ) -> Checkpoint:
        """A new checkpoint in ``folder``, or (``resume``) the one there, checked against this run.

        Raises
        ------
        CheckpointError
            No checkpoint to resume, an unreadable one, or one of another problem file,
            exoopt version or settings.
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
        if not ck.path.is_file():
            raise CheckpointError(f"--resume {str(folder)!r}: no {FILE} in that folder")
        try:
            with open(ck.path, "rb") as fh:
                data = pickle.load(fh)
        except Exception as exc:  # any unreadable file is one line
            raise CheckpointError(f"--resume {str(folder)!r}: {FILE} cannot be read ({type(exc).__name__})") from None
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise CheckpointError(f"--resume {str(folder)!r}: {FILE} is not an exoopt checkpoint of this format")
        old = data["identity"]
        if old["exoopt"] != __version__:
            raise CheckpointError(
                f"--resume {str(folder)!r}: the checkpoint was written by exoopt {old['exoopt']}, this is {__version__}"
            )
        if old["problem_sha256"] != identity["problem_sha256"]:
            raise CheckpointError(
                f"--resume {str(folder)!r}: the checkpoint is of another problem file "
                f"({old['problem']!r}, not {identity['problem']!r} as it is now)"
            )
        mine: dict[str, Any] = identity["settings"]
        for k, v in mine.items():
            if old["settings"].get(k) != v:
                raise CheckpointError(
                    f"--resume {str(folder)!r}: {k} is {old['settings'].get(k)!r} in the checkpoint, {v!r} here"
                )
        ck.stages = list(data["stages"])
        ck.current = data["current"]
        ck.resumed = True
        return ck

    def save(self) -> None:
        """Write the checkpoint atomically."""
        import cloudpickle
        import numpy as np

        self.folder.mkdir(parents=True, exist_ok=True)
        data = {
            "format": FORMAT,
            "identity": self.identity,
            "stages": self.stages,
            "current": self.current,
            "numpy_random": np.random.get_state(),
        }
        blob = cloudpickle.dumps(data, protocol=pickle.HIGHEST_PROTOCOL)  # pymoo objects hold closures
        with atomic_write(self.path, "wb") as fh:
            fh.write(blob)

    def restore_random(self) -> None:
        """Put numpy's global generator back where the checkpoint left it (old pymoo versions use it)."""
        import numpy as np

        with open(self.path, "rb") as fh:
            state = pickle.load(fh).get("numpy_random")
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
    "FILE",
    "Checkpoint",
    "CheckpointError",
    "Interrupted",
    "problem_digest",
    "request_stop",
    "stop_on_signals",
    "stop_requested",
]

"""Output files that never hurt what they replace.

`atomic_write()` is the one way exoopt writes a file:

- a regular file (or a new name) is written to a temporary file beside it and renamed into
  place on success, so it is either complete or untouched; the new file gets the permissions
  the umask gives (``0666 & ~umask``), and an existing file keeps its mode;
- a symbolic link is followed: its target is written (the link stays a link);
- a character device or a FIFO (``/dev/null``, ``/dev/stdout``, a named pipe) is written
  directly, never replaced by a regular file;
- ``-`` is standard output;
- an existing regular file without any write permission bit is not replaced (``PermissionError``);
- a write error (a full disk: ``ENOSPC``) propagates as `OSError` after the temporary
  file is removed, so no partial file is left and the old file is untouched.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import stat
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

#: The file name meaning standard output.
STDOUT = "-"


def current_umask() -> int:
    """The process's umask (read without changing it for longer than one call)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def is_stdout(path: str | os.PathLike[str] | None) -> bool:
    """Whether an output file name means standard output (``-``)."""
    return path is not None and os.fspath(path) == STDOUT


def resolve_output(path: str | os.PathLike[str]) -> Path:
    """The file an output name writes to: a symbolic link's final target, else the name itself."""
    p = Path(path)
    return Path(os.path.realpath(p)) if p.is_symlink() else p


@contextlib.contextmanager
def _stdout(mode: str) -> Iterator[IO]:
    stream: IO = sys.stdout.buffer if "b" in mode else sys.stdout
    yield stream
    stream.flush()


@contextlib.contextmanager
def _direct(target: Path, mode: str, name: str, **kwargs: object) -> Iterator[IO]:
    try:
        with open(target, mode, **kwargs) as fh:  # type: ignore[call-overload]
            yield fh
            fh.flush()
    except OSError as exc:
        if exc.filename is None:
            raise OSError(exc.errno, exc.strerror, name) from None
        raise


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w", **kwargs: object) -> Iterator[IO]:
    """Open ``path`` for writing so that an error never leaves it half-written (see the module docstring).

    Parameters
    ----------
    path : str or path-like
        The output file; ``-`` is standard output.
    mode : str
        ``"w"`` (text) or ``"wb"`` (binary).
    **kwargs
        Passed to `open()` (``encoding``, ``newline``).

    Raises
    ------
    OSError
        The file cannot be written (``PermissionError`` for a read-only file, ``ENOSPC`` for
        a full disk); the temporary file is removed and ``path`` is untouched.
    """
    if is_stdout(path):
        with _stdout(mode) as fh:
            yield fh
        return
    target = resolve_output(path)
    try:
        st: os.stat_result | None = os.stat(target)
    except FileNotFoundError:
        st = None
    if st is not None and (stat.S_ISCHR(st.st_mode) or stat.S_ISFIFO(st.st_mode) or stat.S_ISBLK(st.st_mode)):
        with _direct(target, mode, str(path), **kwargs) as fh:
            yield fh
        return
    if st is not None and stat.S_ISREG(st.st_mode) and not st.st_mode & 0o222:
        raise PermissionError(errno.EACCES, "the file is read-only", str(path))
    perm = stat.S_IMODE(st.st_mode) if st is not None else 0o666 & ~current_umask()
    directory = target.parent if str(target.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    try:
        os.fchmod(fd, perm)
        with os.fdopen(fd, mode, **kwargs) as fh:  # type: ignore[call-overload]
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.filename is None:
            raise OSError(exc.errno, exc.strerror, str(path)) from None
        raise


def dumps_json(obj: object) -> str:
    """JSON text in which NaN and infinities (undefined figures, e.g. a ROM over no samples) are ``null``."""

    def clean(o: object) -> object:
        if isinstance(o, float) and not math.isfinite(o):
            return None
        if isinstance(o, dict):
            return {k: clean(v) for k, v in o.items()}
        if isinstance(o, list | tuple):
            return [clean(v) for v in o]
        return o

    return json.dumps(clean(obj), allow_nan=False)

"""A clean stop on SIGINT/SIGTERM.

`stop_on_signals()` turns the first signal into a request to stop at the next checkpoint
(`Interrupted`), a second into `StopNow`.
"""

from __future__ import annotations

import contextlib
import signal
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

_requested: list[int] = []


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

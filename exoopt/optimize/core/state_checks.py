"""What each running stage's saved state must hold, checked when a checkpoint is read.

Each kind of resumable work registers its own check (`state_check`) beside the code that
writes and reads that state; `Checkpoint` runs
them (`check_current` on the state's keys and values, the ``fits`` checks against the problem
resumed). A check raises a one-line `CheckpointError`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from exoopt.optimize.core.codec import CheckpointError


def need(ok: bool, what: str) -> None:
    """Raise `CheckpointError` ``what`` unless ``ok``."""
    if not ok:
        raise CheckpointError(what)


def check_done(kind: str, done: Any, item: Callable[[Any], bool], what: str) -> None:
    """Check a ``done`` mapping of finished work items: non-negative integer keys, each value ``item``."""
    need(isinstance(done, dict), f"the {kind} stage's 'done' is not a mapping")
    for k, v in done.items():
        need(isinstance(k, int) and not isinstance(k, bool) and k >= 0, f"the {kind} stage's 'done' has key {k!r}")
        need(item(v), f"the {kind} stage's entry {k} is not {what}")


#: Kind of a running stage's state -> ``(keys it must hold, check of the state or None)``
#: (`state_check` adds one).
STATE_CHECKS: dict[str, tuple[tuple[str, ...], Callable[[str, dict[str, Any]], None] | None]] = {}


#: Kind of a running stage's state -> check of it against the problem resumed,
#: ``fits(kind, state, problem)`` (`state_check`'s ``fits``; run by `Checkpoint.check_problem`).
FITS_CHECKS: dict[str, Callable[[str, dict[str, Any], Any], None]] = {}


def state_check(
    kind: str,
    needs: tuple[str, ...],
    check: Callable[[str, dict[str, Any]], None] | None = None,
    fits: Callable[[str, dict[str, Any], Any], None] | None = None,
) -> None:
    """Register what a running stage's state of ``kind`` must hold: its keys, then ``check(kind, state)``;
    ``fits(kind, state, problem)`` checks it against the problem resumed (its number of variables)."""
    STATE_CHECKS[kind] = (needs, check)
    if fits is not None:
        FITS_CHECKS[kind] = fits


def check_current(current: Any) -> None:
    """Check that a running stage's saved state holds what its stage reads (`CheckpointError` if not)."""
    if current is None:
        return
    need(isinstance(current, dict), "the running stage's state is not a mapping")
    for key, typ in (("index", int), ("kind", str)):
        need(key in current, f"the running stage's state has no {key!r}")
        ok = isinstance(current[key], typ) and not isinstance(current[key], bool)
        need(ok, f"the running stage's {key!r} is a {type(current[key]).__name__}")
    need(current["index"] >= 0, f"the running stage's 'index' is {current['index']}")
    kind = current["kind"]
    need(kind in STATE_CHECKS, f"the running stage's kind {kind!r} is not one whose state exoopt checks")
    needs, check = STATE_CHECKS[kind]
    for key in needs:
        need(key in current, f"the running {kind} stage's state has no {key!r}")
    if check is not None:
        check(kind, current)


def done_of(what: str, item: Callable[[Any], bool]) -> Callable[[str, dict[str, Any]], None]:
    """A check (for `state_check`) of a state whose ``done`` maps work items to ``what``."""
    return lambda kind, current: check_done(kind, current["done"], item, what)

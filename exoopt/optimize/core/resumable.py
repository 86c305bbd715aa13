"""The one resumable loop: work items over an executor, skipped when a checkpoint holds them, folded in order.

Every stage made of independent work items (multistart starts, complex restarts, IPOPT
refinement starts, the blocks of a sample or grid; ``exoopt grid``'s blocks) runs through
`run_resumable`:

1. the running state of stage ``index`` saved as ``kind`` (if the checkpoint holds one) gives
   the items already done; they are folded first;
2. the others go to the executor (results arrive in any order);
3. each result is folded as soon as every item before it is (so the fold sees items
   ``0, 1, 2, ...`` in order, whatever the backend), then the checkpoint is saved
   (``{"index", "kind", "done"}``), which is also where a requested stop takes effect.

A result that arrives twice (a scheduler re-running the task of a lost worker) is taken once.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, TypeVar

if TYPE_CHECKING:
    from exoopt.optimize.core.checkpoint import Checkpoint
    from exoopt.parallel import Executor

P = TypeVar("P")
I = TypeVar("I")  # noqa: E741
R = TypeVar("R")


def run_resumable(
    fn: Callable[[P, I], R],
    payload: P,
    items: Sequence[I],
    *,
    kind: str,
    index: int = 0,
    executor: Executor | None = None,
    checkpoint: Checkpoint | None = None,
    fold: Callable[[int, R], None] | None = None,
    begin: Callable[[dict[int, R]], None] | None = None,
    arrived: Callable[[int, R], None] | None = None,
    after: Callable[[int, R], None] | None = None,
    restore: Callable[[int, R], R] | None = None,
    saved: Callable[[dict[int, R]], dict[int, Any]] | None = None,
    local: Callable[[I], R] | None = None,
) -> list[R]:
    """Run ``fn(payload, item)`` for every item not already done; the results in item order.

    Parameters
    ----------
    fn : callable
        ``fn(payload, item) -> result``, the work item (picklable for worker processes).
    payload : object
        Sent to the workers once (the problem, a model).
    items : sequence
        The work items; item ``i``'s result is ``done[i]``.
    kind : str
        Name of the running state in the checkpoint (a state of another kind is not resumed).
    index : int
        The stage's number in the checkpoint.
    executor : Executor, optional
        Where the items run (default: this process, in order).
    checkpoint : Checkpoint, optional
        Saved after every result; its running state of ``(index, kind)`` gives the items done.
    fold : callable, optional
        ``fold(i, result)``, called for ``i = 0, 1, 2, ...`` in order, each as soon as it and
        every item before it are done (the resumed ones first).
    begin : callable, optional
        ``begin(done)`` once, after the resumed items are folded and before any item runs.
    arrived : callable, optional
        ``arrived(i, result)`` as a result arrives, before it is recorded or folded.
    after : callable, optional
        ``after(i, result)`` after the checkpoint of a result is saved.
    restore : callable, optional
        ``restore(i, saved_result) -> result`` for each item taken from the checkpoint.
    saved : callable, optional
        ``saved(done) -> what the checkpoint holds as "done"`` (default: ``done`` itself).
    local : callable, optional
        ``local(item) -> result`` runs the items in this process, in order, when there is no
        executor or it has one worker (for work that reports progress as it goes).

    Returns
    -------
    list
        ``[done[0], done[1], ...]``.
    """
    from exoopt.parallel import SerialExecutor

    state = checkpoint.running(index, kind) if checkpoint is not None else None
    done: dict[int, R] = dict(state["done"]) if state is not None else {}
    if restore is not None:
        done = {i: restore(i, r) for i, r in done.items()}
    n_folded = 0

    def advance() -> None:
        nonlocal n_folded
        while n_folded in done:
            if fold is not None:
                fold(n_folded, done[n_folded])
            n_folded += 1

    advance()
    if begin is not None:
        begin(done)
    todo = [i for i in range(len(items)) if i not in done]
    results: Any
    if local is not None and (executor is None or executor.n_workers <= 1):
        results = ((j, local(items[i])) for j, i in enumerate(todo))
    else:
        results = (executor or SerialExecutor()).imap(fn, payload, [items[i] for i in todo])
    for j, r in results:
        i = todo[j]
        if i in done:  # a task run twice after a worker was lost: the first result counts
            continue
        if arrived is not None:
            arrived(i, r)
        done[i] = r
        advance()
        if checkpoint is not None:
            checkpoint.step({"index": index, "kind": kind, "done": saved(done) if saved is not None else done})
        if after is not None:
            after(i, r)
    return [done[i] for i in range(len(items))]


__all__ = ["run_resumable"]

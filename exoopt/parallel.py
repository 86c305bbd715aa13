"""Where evaluations run: in this process, in local worker processes, or on a Dask cluster.

An `Executor` runs ``fn(payload, item)`` for a list of coarse work items (a block of a
population or of a grid, one IPOPT start) and returns the results in the items' order, so a
run gives the same designs, counts and history on every backend. The payload (the problem
with its sample set and model) goes to each worker once, not with every task:

- `SerialExecutor` -- this process;
- `ProcessExecutor` -- a pool of local processes, the payload pickled once and handed
  to each process when the pool starts (``cloudpickle``: problems hold closures);
- `DaskExecutor` -- a Dask distributed scheduler (``tcp://HOST:PORT``) or a local Dask
  cluster of ``N`` workers; the payload is scattered to every worker with
  ``broadcast=True`` and tasks refer to it. A worker lost mid-run: the scheduler re-runs its
  unfinished tasks elsewhere; results are taken once per item, so nothing is lost or counted
  twice.

`make_executor()` turns the ``--scheduler``/``--workers`` options into an executor: by
default local processes over the machine's cores; ``--workers N`` a local Dask cluster of ``N``
workers; ``--scheduler tcp://HOST:PORT`` an existing Dask scheduler.
Work items are functions at module level (picklable by reference). Local processes are
started with ``spawn``: a script that makes a `ProcessExecutor` itself needs the usual
``if __name__ == "__main__":`` guard (the ``exoopt`` command has it).
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import logging
import math
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any

#: Environment variable a worker process reads for its number of kernel threads.
THREADS_ENV = "EXOOPT_WORKER_THREADS"
#: Environment variable: seconds to wait for a Dask scheduler (default 10).
TIMEOUT_ENV = "EXOOPT_SCHEDULER_TIMEOUT"


class SchedulerError(RuntimeError):
    """The Dask scheduler cannot be reached or the cluster cannot start (one line)."""


#: Package name under which problem files' constraint modules are imported (`exoopt.optimize.core.problem`).
USER_MODULES = "exoopt_user_constraints."


def _user_modules_by_value() -> None:
    """Pickle the problem files' constraint modules by value: workers cannot import them by name."""
    import cloudpickle

    for name, module in list(sys.modules.items()):
        if name.startswith(USER_MODULES):
            cloudpickle.register_pickle_by_value(module)


def _limit_threads() -> None:
    """Give this worker process the kernel threads it was started with (numba's ``prange``)."""
    n = os.environ.get(THREADS_ENV)
    if not n:
        return
    import numba

    numba.set_num_threads(max(1, min(int(n), int(numba.config.NUMBA_NUM_THREADS))))  # type: ignore[attr-defined]


class Executor:
    """Runs ``fn(payload, item)`` over work items (see the module docstring).

    Attributes
    ----------
    n_workers : int
        Workers that run items at the same time (1: in this process).
    explicit : bool
        Whether the user chose this backend (then every population is split over the
        workers); the default backend splits only work large enough to pay for it.
    """

    n_workers: int = 1
    explicit: bool = False
    name: str = "serial"

    def imap(self, fn: Callable[[Any, Any], Any], payload: Any, items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """``(index, fn(payload, items[index]))`` for every item, in the order they finish."""
        for i, it in enumerate(items):
            yield i, fn(payload, it)

    def map(self, fn: Callable[[Any, Any], Any], payload: Any, items: Sequence[Any]) -> list[Any]:
        """``[fn(payload, item) for item in items]``, in the items' order."""
        out: list[Any] = [None] * len(items)
        for i, r in self.imap(fn, payload, items):
            out[i] = r
        return out

    def close(self) -> None:
        """Stop the workers this executor started."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def describe(self) -> str:
        return self.name


class SerialExecutor(Executor):
    """Every item in this process, one after the other."""


def block_slices(n: int, executor: Executor | None, min_block: int) -> list[slice]:
    """Split ``n`` designs into coarse blocks for ``executor``.

    Parameters
    ----------
    n : int
        Designs to evaluate.
    executor : Executor or None
        None or a one-worker executor: one block.
    min_block : int
        Smallest block the default backend splits off (the evaluation cost that pays for
        sending a block); a backend the user chose splits down to one design.

    Returns
    -------
    list of slice
        Contiguous, in order, covering ``range(n)``; at most two blocks per worker.
    """
    if executor is None or executor.n_workers <= 1 or n <= 1:
        return [slice(0, n)]
    floor = 1 if executor.explicit else max(1, min_block)
    size = max(math.ceil(n / (2 * executor.n_workers)), floor)
    return [slice(i, min(i + size, n)) for i in range(0, n, size)]


# ------------------------------------------------------------------------------- processes
_PAYLOAD: Any = None


def _init_process(blob: bytes, threads: int) -> None:
    import cloudpickle

    global _PAYLOAD
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops the run, with its checkpoint
    os.environ[THREADS_ENV] = str(threads)
    _limit_threads()
    _PAYLOAD = cloudpickle.loads(blob)


def _run_in_process(fn: Callable[[Any, Any], Any], item: Any) -> Any:
    return fn(_PAYLOAD, item)


class ProcessExecutor(Executor):
    """A pool of ``n_workers`` local processes; the payload goes to each process once, at its start.

    Parameters
    ----------
    n_workers : int, optional
        Default: the machine's cores.
    threads : int, optional
        Kernel threads per process (default: cores / workers, at least 1).
    explicit : bool
        Whether the user asked for this backend (see `Executor`).
    """

    def __init__(self, n_workers: int | None = None, threads: int | None = None, explicit: bool = False) -> None:
        cores = os.cpu_count() or 1
        self.n_workers = max(1, int(n_workers or cores))
        self.threads = max(1, int(threads or cores // self.n_workers))
        self.explicit = explicit
        self.name = f"{self.n_workers} local processes"
        self._pool: cf.ProcessPoolExecutor | None = None
        self._payload_id: int | None = None
        self._payload_ref: Any = None

    def _pool_for(self, payload: Any) -> cf.ProcessPoolExecutor:
        if self._pool is not None and self._payload_id == id(payload):
            return self._pool
        import cloudpickle

        self.close()
        _user_modules_by_value()
        blob = cloudpickle.dumps(payload)
        self._pool = cf.ProcessPoolExecutor(
            self.n_workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_init_process,
            initargs=(blob, self.threads),
        )
        self._payload_id, self._payload_ref = id(payload), payload
        return self._pool

    def imap(self, fn: Callable[[Any, Any], Any], payload: Any, items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        if not items:
            return
        if len(items) == 1 and not self.explicit:  # one item: not worth starting the pool
            yield 0, fn(payload, items[0])
            return
        pool = self._pool_for(payload)
        futures = {pool.submit(_run_in_process, fn, it): i for i, it in enumerate(items)}
        try:
            for f in cf.as_completed(futures):
                yield futures[f], f.result()
        finally:
            for f in futures:
                f.cancel()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool, self._payload_id, self._payload_ref = None, None, None


# ------------------------------------------------------------------------------------ Dask
def _run_on_dask_worker(fn: Callable[[Any, Any], Any], payload: Any, item: Any) -> Any:
    _limit_threads()
    return fn(payload, item)


class DaskExecutor(Executor):
    """Work on a Dask distributed cluster: an existing scheduler, or a local cluster of ``n_workers``.

    Parameters
    ----------
    address : str, optional
        ``tcp://HOST:PORT`` of a running ``dask scheduler``.
    n_workers : int, optional
        Without ``address``: start a local cluster of this many worker processes (one
        thread each; they stop with the executor).
    timeout : float, optional
        Seconds to wait for the scheduler (default: ``$EXOOPT_SCHEDULER_TIMEOUT``, else 10).

    Raises
    ------
    SchedulerError
        ``dask.distributed`` is missing, or the scheduler cannot be reached.
    """

    explicit = True

    def __init__(self, address: str | None = None, n_workers: int | None = None, timeout: float | None = None) -> None:
        if timeout is None:
            timeout = float(os.environ.get(TIMEOUT_ENV, "10"))
        try:
            from distributed import Client, LocalCluster
        except ImportError:  # pragma: no cover - the optional extra
            raise SchedulerError("the Dask backend needs dask[distributed]: pip install 'exoopt[dask]'") from None
        self._cluster: Any = None
        self._scattered: dict[int, tuple[Any, Any]] = {}
        if address is not None:
            try:
                self.client = Client(address, timeout=timeout)
            except (OSError, TimeoutError, ValueError) as exc:
                msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                raise SchedulerError(f"cannot reach the Dask scheduler at {address}: {msg}") from None
            self.name = f"Dask scheduler {address}"
        else:
            n = max(1, int(n_workers or os.cpu_count() or 1))
            cores = os.cpu_count() or 1
            old = os.environ.get(THREADS_ENV)
            os.environ[THREADS_ENV] = str(max(1, cores // n))
            try:
                self._cluster = LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",
                    host="127.0.0.1",
                    silence_logs=logging.ERROR,  # not one Dask warning line per worker at start and stop
                )
            except Exception as exc:  # a cluster that cannot start is one line
                raise SchedulerError(f"cannot start a local Dask cluster of {n} workers: {exc}") from None
            finally:
                if old is None:
                    os.environ.pop(THREADS_ENV, None)
                else:
                    os.environ[THREADS_ENV] = old
            self.client = Client(self._cluster)
            self.name = f"local Dask cluster of {n} workers"

    @property
    def n_workers(self) -> int:  # type: ignore[override]
        """Threads over the cluster's workers now (at least 1)."""
        info = self.client.scheduler_info()
        return max(1, sum(int(w.get("nthreads", 1)) for w in info.get("workers", {}).values()))

    def _payload(self, payload: Any) -> Any:
        hit = self._scattered.get(id(payload))
        if hit is not None:
            return hit[1]
        _user_modules_by_value()
        fut = self.client.scatter(payload, broadcast=True, hash=False)
        self._scattered[id(payload)] = (payload, fut)
        return fut

    def imap(self, fn: Callable[[Any, Any], Any], payload: Any, items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        if not items:
            return
        from distributed import as_completed

        fut = self._payload(payload)
        token = hashlib.sha1(os.urandom(8)).hexdigest()[:12]
        futures = [
            self.client.submit(_run_on_dask_worker, fn, fut, it, key=f"exoopt-{fn.__name__}-{token}-{i}", pure=False)
            for i, it in enumerate(items)
        ]
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for f in as_completed(futures):
                yield index[f.key], f.result()
        finally:
            for f in futures:
                f.release()

    def close(self) -> None:
        self._scattered.clear()
        try:
            self.client.close()
        finally:
            if self._cluster is not None:
                self._cluster.close()
                self._cluster = None


def make_executor(scheduler: str | None, workers: int | None) -> Executor:
    """The backend the ``--scheduler`` and ``--workers`` options name.

    Parameters
    ----------
    scheduler : str or None
        ``None``: local processes over the machine's cores, or with ``workers`` a local Dask
        cluster of that many workers; ``"processes"``: local processes (``workers`` of them
        if given); ``"serial"``: this process; ``"dask"``: a local Dask cluster of
        ``workers`` (default: the cores); ``tcp://HOST:PORT``: an existing Dask scheduler.
    workers : int or None
        Worker count (not with an address: the cluster has its own).

    Raises
    ------
    ValueError
        An unknown scheduler, or ``workers`` with an address or ``serial``.
    SchedulerError
        The scheduler cannot be reached, or the local cluster cannot start.
    """
    if scheduler is None:
        return ProcessExecutor() if workers is None else DaskExecutor(n_workers=workers)
    if scheduler == "processes":
        return ProcessExecutor(workers, explicit=workers is not None)
    if scheduler == "serial":
        if workers is not None:
            raise ValueError(f"--scheduler serial runs in this process; --workers {workers} needs another scheduler")
        return SerialExecutor()
    if scheduler == "dask":
        return DaskExecutor(n_workers=workers)
    if "://" in scheduler:
        if workers is not None:
            raise ValueError(f"--workers {workers}: the scheduler {scheduler} has its own workers")
        return DaskExecutor(address=scheduler)
    raise ValueError(f"--scheduler {scheduler!r} must be serial, processes, dask or tcp://HOST:PORT")


__all__ = [
    "DaskExecutor",
    "Executor",
    "ProcessExecutor",
    "SchedulerError",
    "SerialExecutor",
    "block_slices",
    "make_executor",
]

"""Executors: where runs execute, behind one small interface (``submit``, ``as_completed``).

- :class:`ThreadExecutor`: threads of this process (``spacectl run``; the compiled loop releases the GIL,
  so runs use every core without new processes and share the scenarios already loaded);
- :class:`ProcessExecutor`: a local process pool (sweeps; a ``forkserver`` context on Linux, ``spawn``
  elsewhere: never a plain fork of a process that has numba's threads and caches loaded);
- :class:`DaskExecutor`: a Dask cluster, by scheduler address or an in-process ``LocalCluster``
  (``pip install 'spacectl[dask]'``, the ``distributed`` package).

:func:`run_all` is the one submit / as-completed loop every caller uses, whichever executor it is given.
Work functions sent to the process pool or Dask must be importable module-level functions with
picklable arguments and results.
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import multiprocessing
import os
import sys
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any, TypeVar

__all__ = [
    "DaskExecutor",
    "Executor",
    "ProcessExecutor",
    "ThreadExecutor",
    "cpu_workers",
    "run_all",
]

T = TypeVar("T")
R = TypeVar("R")

LOCAL = "local"  # DaskExecutor's address for a LocalCluster of its own, one process per worker
PRELOAD = ("spacectl.run.worker",)  # imported once by the forkserver, so each worker starts warm


def cpu_workers(requested: int = 0) -> int:
    """``requested`` workers, or one per CPU this process may use when 0."""
    if requested > 0:
        return requested
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


class Executor(ABC):
    """Somewhere to run functions: ``submit(fn, *args)`` gives a future, ``as_completed`` yields them done."""

    workers: int
    in_process: bool = False  # whether the work runs in this process (and may share its objects)

    @abstractmethod
    def submit(self, fn: Callable[..., R], /, *args: Any) -> Any:
        """Start ``fn(*args)``; returns a future whose ``result()`` is its value (or raises its exception)."""

    @abstractmethod
    def as_completed(self, futures: Sequence[Any]) -> Iterator[Any]:
        """The futures in the order they finish."""

    def cancel(self, futures: Sequence[Any]) -> None:
        """Drop the futures not started yet (running ones finish or die with their worker)."""
        for future in futures:
            future.cancel()

    @abstractmethod
    def close(self) -> None:
        """Release the workers."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _PoolExecutor(Executor):
    """An executor over a :mod:`concurrent.futures` pool."""

    pool: cf.Executor

    def submit(self, fn: Callable[..., R], /, *args: Any) -> cf.Future[R]:
        return self.pool.submit(fn, *args)

    def as_completed(self, futures: Sequence[Any]) -> Iterator[Any]:
        return cf.as_completed(futures)

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


class ThreadExecutor(_PoolExecutor):
    """``workers`` threads of this process (0: one per CPU)."""

    in_process = True

    def __init__(self, workers: int = 0) -> None:
        self.workers = cpu_workers(workers)
        self.pool = cf.ThreadPoolExecutor(max_workers=self.workers)


class ProcessExecutor(_PoolExecutor):
    """A local pool of ``workers`` processes (0: one per CPU), started by forkserver (Linux) or spawn."""

    def __init__(self, workers: int = 0) -> None:
        self.workers = cpu_workers(workers)
        method = "forkserver" if sys.platform.startswith("linux") else "spawn"
        context = multiprocessing.get_context(method)
        if method == "forkserver":
            context.set_forkserver_preload(list(PRELOAD))
        self.pool = cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=context)


class DaskExecutor(Executor):
    """A Dask cluster: ``address`` of a running scheduler (``tcp://host:8786``), a cluster object (a
    ``distributed.LocalCluster``, say) that this executor uses but does not close, or ``"local"``: a
    LocalCluster of ``workers`` single-threaded processes (0: one per CPU) that it starts and closes."""

    def __init__(self, address: str | Any, workers: int = 0) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            needs = "the Dask executor needs the distributed package: pip install 'spacectl[dask]'"
            raise RuntimeError(needs) from None
        self.cluster = None
        if address == LOCAL:
            self.cluster = LocalCluster(
                n_workers=cpu_workers(workers),
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
            address = self.cluster
        self.client = Client(address)
        self.workers = max(1, sum(self.client.nthreads().values()))

    def submit(self, fn: Callable[..., R], /, *args: Any) -> Any:
        return self.client.submit(fn, *args, pure=False)

    def as_completed(self, futures: Sequence[Any]) -> Iterator[Any]:
        from distributed import as_completed

        return iter(as_completed(futures))

    def cancel(self, futures: Sequence[Any]) -> None:
        self.client.cancel(list(futures))

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def run_all(
    executor: Executor,
    fn: Callable[[T], R],
    items: Iterable[T],
    done: Callable[[T, R], None] = lambda _item, _result: None,
) -> list[R]:
    """``fn(item)`` for every item on ``executor``; ``done(item, result)`` as each finishes; results in order.

    ``fn`` must not raise for an item it could not do (return an outcome saying so): an exception
    stops the whole batch, and an interrupt (Ctrl-C) cancels what has not started, then propagates.
    """
    items = list(items)
    futures = [executor.submit(fn, item) for item in items]
    index = {f: i for i, f in enumerate(futures)}
    results: dict[int, R] = {}
    try:
        for future in executor.as_completed(futures):
            i = index[future]
            results[i] = future.result()
            done(items[i], results[i])
    except BaseException:
        executor.cancel([f for i, f in enumerate(futures) if i not in results])
        raise
    return [results[i] for i in range(len(items))]

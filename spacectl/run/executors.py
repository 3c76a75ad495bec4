"""Executors: where runs execute, behind one small interface (``submit``, ``finished``, ``cancel``, ``abandon``,
``terminate``, ``close``).

- :class:`ThreadExecutor`: threads of this process (``spacectl run``; the compiled loop releases the GIL,
  so runs use every core without new processes and share the scenarios already loaded);
- :class:`ProcessExecutor`: a local pool of worker processes (sweeps; started by ``forkserver`` on Linux,
  ``spawn`` elsewhere: never a plain fork of a process that has numba's threads and caches loaded);
- :class:`DaskExecutor`: a Dask cluster, by scheduler address or an in-process ``LocalCluster``
  (``pip install 'spacectl[dask]'``, the ``distributed`` package); its workers send the runs back
  (:attr:`Executor.remote`) and this process stores them, so they need no shared file system; asked to
  stop (:meth:`~Executor.abandon`), it sets a ``distributed.Event`` named for it, which each of its tasks
  asks the scheduler about between two chunks of samples, every :data:`ASK_EVERY` seconds at most.

The process pool is spacectl's own, so that what happens to one worker costs its job only:

- a worker that dies (killed, out of memory) fails its own future with :class:`WorkerLost` and is replaced;
  the other workers' jobs go on (a :class:`concurrent.futures.ProcessPoolExecutor` marks itself broken and
  kills every worker instead);
- workers ignore SIGINT and SIGTERM (Ctrl-C reaches the whole process group, systemd signals the whole
  cgroup): the parent decides what the signal means, asks the jobs to stop between two chunks of samples
  (:meth:`~Executor.abandon`, a flag in shared memory) and kills the stragglers (:meth:`~Executor.terminate`);
- each worker watches its parent (a pidfd on Linux) and exits at once when the parent is gone, so no
  worker outlives a parent killed by SIGKILL.

Work functions sent to the process pool or Dask must be importable module-level functions with picklable
arguments and results.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import logging
import math
import multiprocessing
import multiprocessing.connection
import os
import re
import select
import signal
import sys
import threading
import time
import uuid
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

__all__ = [
    "CONNECT_TIMEOUT",
    "LOCAL",
    "DaskExecutor",
    "Executor",
    "ProcessExecutor",
    "ThreadExecutor",
    "WorkerLost",
    "abandon_requested",
    "cpu_workers",
    "scheduler_problem",
    "stop_helpers",
]

R = TypeVar("R")

LOCAL = "local"  # DaskExecutor's address for a LocalCluster of its own, one process per worker
PRELOAD = ("spacectl.run.worker",)  # imported once by the forkserver, so each worker starts warm
CONNECT_TIMEOUT = 5.0  # s: a Dask scheduler that does not answer within this is refused
RECOUNT = 2.0  # s: how often a Dask executor counts the cluster's workers again
ASK_EVERY = 0.25  # s: how often a task on a Dask worker asks the scheduler whether its sweep is abandoned
STOP_WAIT = 5.0  # s: a worker asked to exit (idle) that has not exited by then is killed


def cpu_workers(requested: int = 0) -> int:
    """``requested`` workers, or one per CPU this process may use when 0."""
    if requested > 0:
        return requested
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


class WorkerLost(RuntimeError):  # noqa: N818  (it is what happened, not an error of the caller)
    """The worker process making a job died before it answered (killed, out of memory, crashed)."""

    def __init__(self, pid: int | None, exitcode: int | None) -> None:
        self.pid, self.exitcode = pid, exitcode
        if exitcode is not None and exitcode < 0:
            how = f"killed by {_signal_name(-exitcode)}"
        else:
            how = f"exit status {exitcode}"
        super().__init__(f"its worker process (pid {pid}) died ({how})")


def _signal_name(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


class Executor(ABC):
    """Somewhere to run functions: ``submit(fn, *args)`` gives a future, ``finished`` the ones done."""

    workers: int
    in_process: bool = False  # whether the work runs in this process (and may share its objects)
    remote: bool = False  # whether a worker may be on another machine: its runs come back to be written here

    @abstractmethod
    def submit(self, fn: Callable[..., R], /, *args: Any) -> Any:
        """Start ``fn(*args)``; returns a future whose ``result()`` is its value (or raises its exception)."""

    def finished(self, futures: Sequence[Any], timeout: float) -> list[Any]:
        """The futures of ``futures`` that are done, waiting up to ``timeout`` seconds for the first one."""
        return list(cf.wait(futures, timeout=timeout, return_when=cf.FIRST_COMPLETED).done)

    def cancel(self, futures: Sequence[Any]) -> None:
        """Drop the futures not started yet (running ones finish or die with their worker)."""
        for future in futures:
            future.cancel()

    def abandon(self) -> None:
        """Ask the jobs in progress to stop between two chunks of samples (an executor in this process
        has nothing to do: its jobs poll the stop request themselves)."""
        return

    def terminate(self, futures: Sequence[Any]) -> None:
        """End the jobs of ``futures`` still running, at once (where the executor can)."""
        return

    @abstractmethod
    def close(self) -> None:
        """Release the workers."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class ThreadExecutor(Executor):
    """``workers`` threads of this process (0: one per CPU)."""

    in_process = True

    def __init__(self, workers: int = 0) -> None:
        self.workers = cpu_workers(workers)
        self.pool = cf.ThreadPoolExecutor(max_workers=self.workers)

    def submit(self, fn: Callable[..., R], /, *args: Any) -> cf.Future[R]:
        return self.pool.submit(fn, *args)

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


# -- the process pool -------------------------------------------------------------------------------------


_ABANDON: Any = None  # in a worker process: the pool's shared flag (abandon_requested)
_TASK = threading.local()  # in a Dask worker's thread: the stop request of the task it runs (_dask_task)


def abandon_requested() -> bool:
    """In a worker of a :class:`ProcessExecutor` or a task of a :class:`DaskExecutor`: whether the parent (the
    client) asked the job in progress to stop."""
    if _ABANDON is not None and bool(_ABANDON.value):
        return True
    stop = getattr(_TASK, "stop", None)
    return stop is not None and stop()


def _serve(conn: multiprocessing.connection.Connection, parent: int, abandon: Any) -> None:
    """A worker process: jobs ``(fn, args)`` in, ``(True, result)`` or ``(False, exception)`` out, until
    ``None``, the end of the pipe or the death of ``parent``."""
    global _ABANDON
    for s in (signal.SIGINT, signal.SIGTERM):  # the parent decides what a signal means
        signal.signal(s, signal.SIG_IGN)
    _ABANDON = abandon
    _watch(parent)
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        fn, args = task
        try:
            reply: tuple[bool, Any] = (True, fn(*args))
        except BaseException as exc:
            reply = (False, exc)
        try:
            conn.send(reply)
        except (EOFError, OSError):
            return
        except Exception as exc:  # a result or an exception that does not pickle
            conn.send((False, RuntimeError(f"the result could not be sent back ({type(exc).__name__}: {exc})")))


def _watch(parent: int) -> None:
    """Exit this process at once when ``parent`` ends: a thread blocked on its pidfd (Linux), or, where
    there is none, polling for this process's own parent to change (the parent itself under spawn; the
    forkserver, which ends with the parent, under forkserver)."""
    try:
        fd: int | None = os.pidfd_open(parent)
    except ProcessLookupError:
        os._exit(1)
    except (AttributeError, OSError):
        fd = None
    first = os.getppid()

    def wait() -> None:
        if fd is not None:
            select.select([fd], [], [])
        else:
            while os.getppid() == first:
                time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=wait, name="spacectl-watch-parent", daemon=True).start()


class _Slot:
    """One worker process, its end of the pipe, and the future of the job it is making (None: idle)."""

    def __init__(self, process: Any, conn: multiprocessing.connection.Connection) -> None:
        self.process, self.conn = process, conn
        self.future: cf.Future[Any] | None = None


class ProcessExecutor(Executor):
    """A local pool of ``workers`` processes (0: one per CPU), started when there is work for them, each
    replaced when it dies; a dead worker fails its own job only (:class:`WorkerLost`)."""

    def __init__(self, workers: int = 0) -> None:
        self.workers = cpu_workers(workers)
        method = "forkserver" if sys.platform.startswith("linux") else "spawn"
        self._context = multiprocessing.get_context(method)
        if method == "forkserver":
            self._context.set_forkserver_preload(list(PRELOAD))
        self._abandon: Any = None  # the flag the workers' runs poll, in shared memory made with the first worker
        self._queue: deque[tuple[cf.Future[Any], Callable[..., Any], tuple[Any, ...]]] = deque()
        self._slots: list[_Slot] = []
        self._lock = threading.Lock()
        self._wake_r, self._wake_w = multiprocessing.Pipe(duplex=False)
        self._closing = False
        self._manager: threading.Thread | None = None

    def submit(self, fn: Callable[..., R], /, *args: Any) -> cf.Future[R]:
        future: cf.Future[R] = cf.Future()
        with self._lock:
            if self._closing:
                raise RuntimeError("the process pool is closed")
            self._queue.append((future, fn, args))
            if self._manager is None:
                self._manager = threading.Thread(target=self._manage, name="spacectl-pool", daemon=True)
                self._manager.start()
        self._wake()
        return future

    def abandon(self) -> None:
        with self._lock:
            if self._abandon is not None:
                self._abandon.value = 1

    def terminate(self, futures: Sequence[Any] = ()) -> None:
        """Kill every worker that is making a job (their futures fail with :class:`WorkerLost`)."""
        with self._lock:
            busy = [slot.process for slot in self._slots if slot.future is not None]
        for process in busy:
            _kill(process)

    def close(self) -> None:
        """Drop the jobs not started, wait for those in progress, then end every worker."""
        with self._lock:
            self._closing = True
            for future, _fn, _args in self._queue:
                future.cancel()
            self._queue.clear()
        self._wake()
        try:
            if self._manager is not None:
                self._manager.join()
        except BaseException:
            self.terminate()
            raise
        finally:
            self._stop_workers()

    def _stop_workers(self) -> None:
        with self._lock:
            slots, self._slots = self._slots, []
        for slot in slots:
            with contextlib.suppress(OSError, ValueError):
                slot.conn.send(None)
        deadline = time.monotonic() + STOP_WAIT
        for slot in slots:
            slot.process.join(max(0.0, deadline - time.monotonic()))
            if slot.process.exitcode is None:
                _kill(slot.process)
                slot.process.join()
            slot.conn.close()

    def _wake(self) -> None:
        with contextlib.suppress(OSError, ValueError):
            self._wake_w.send(None)

    def _start(self) -> _Slot:
        if self._abandon is None:
            self._abandon = self._context.RawValue("b", 0)
        conn, child = self._context.Pipe()
        process = self._context.Process(target=_serve, args=(child, os.getpid(), self._abandon), name="spacectl-worker")
        process.start()
        child.close()
        slot = _Slot(process, conn)
        self._slots.append(slot)
        return slot

    def _dispatch(self) -> None:
        """Give the waiting jobs to idle workers, starting workers up to ``workers`` (under the lock)."""
        while self._queue:
            slot = next((s for s in self._slots if s.future is None), None)
            if slot is None:
                if len(self._slots) >= self.workers:
                    return
                slot = self._start()
            future, fn, args = self._queue.popleft()
            if not future.set_running_or_notify_cancel():
                continue
            slot.future = future
            try:
                slot.conn.send((fn, args))
            except OSError:  # the worker died just now: its sentinel says so and fails the future
                pass
            except Exception as exc:  # the job does not pickle: nothing was sent
                slot.future = None
                future.set_exception(exc)

    def _manage(self) -> None:
        """The pool's thread: dispatches jobs, collects answers, notices dead workers."""
        while True:
            with self._lock:
                self._dispatch()
                if self._closing and not self._queue and all(s.future is None for s in self._slots):
                    return
                slots = list(self._slots)
            waitables: list[Any] = [self._wake_r, *(s.conn for s in slots), *(s.process.sentinel for s in slots)]
            ready = set(multiprocessing.connection.wait(waitables, timeout=1.0))
            if self._wake_r in ready:
                while self._wake_r.poll():
                    self._wake_r.recv()
            for slot in slots:
                if slot.conn in ready or slot.process.sentinel in ready:
                    self._collect(slot)

    def _collect(self, slot: _Slot) -> None:
        """An answer from ``slot``'s worker, or its death."""
        try:
            if slot.conn.poll():
                ok, value = slot.conn.recv()
                with self._lock:
                    future, slot.future = slot.future, None
                if future is not None:
                    future.set_result(value) if ok else future.set_exception(value)
                return
        except (EOFError, OSError):
            pass
        except Exception as exc:  # an answer that does not unpickle
            with self._lock:
                future, slot.future = slot.future, None
            if future is not None:
                future.set_exception(RuntimeError(f"the answer could not be read ({type(exc).__name__}: {exc})"))
            return
        slot.process.join(1.0)
        if slot.process.exitcode is None:
            return  # the pipe closed but the process lives on: its sentinel comes next
        with self._lock:
            if slot in self._slots:
                self._slots.remove(slot)
            future, slot.future = slot.future, None
        slot.conn.close()
        if future is not None:
            future.set_exception(WorkerLost(slot.process.pid, slot.process.exitcode))


def stop_helpers() -> None:
    """End this process's multiprocessing helpers (the forkserver, the resource tracker) and reap them, once
    its pools are closed, so that a command leaves no process behind, not even for a moment; they start
    again if a pool needs them (private ``_stop`` methods, present since Python 3.8: skipped if gone)."""
    from multiprocessing import forkserver, resource_tracker

    for helper in (getattr(forkserver, "_forkserver", None), getattr(resource_tracker, "_resource_tracker", None)):
        stop = getattr(helper, "_stop", None)
        if callable(stop):
            with contextlib.suppress(Exception):
                stop()


def _kill(process: Any) -> None:
    with contextlib.suppress(OSError, ValueError, AttributeError):
        process.kill()


# -- Dask -------------------------------------------------------------------------------------------------


_ADDRESS = re.compile(r"tcp://(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(?P<port>[0-9]{1,5})")


def scheduler_problem(address: str) -> str | None:
    """Why ``address`` is not one :class:`DaskExecutor` takes (``tcp://HOST:PORT`` or ``local``), or None."""
    if address == LOCAL:
        return None
    match = _ADDRESS.fullmatch(address)
    if match is None:
        return "expected a Dask scheduler's address, tcp://HOST:PORT, or 'local' for a LocalCluster"
    if not 0 < int(match["port"]) < 65536:
        return f"port {match['port']} is not between 1 and 65535"
    return None


class _Abandoned:
    """On a Dask worker: whether the client set the Event ``name`` (:meth:`DaskExecutor.abandon`), asked of
    the scheduler (a round trip) at most every :data:`ASK_EVERY` seconds, however often it is polled; a
    scheduler that does not answer counts as not asking."""

    def __init__(self, name: str) -> None:
        self.name, self.asked, self.answer = name, -math.inf, False

    def __call__(self) -> bool:
        if not self.answer and time.monotonic() - self.asked >= ASK_EVERY:
            from distributed import Event

            with contextlib.suppress(Exception):
                self.answer = bool(Event(self.name).is_set())
            self.asked = time.monotonic()
        return self.answer


def _dask_task(event: str, fn: Callable[..., R], /, *args: Any) -> R:
    """A task on a Dask worker: ``fn(*args)``, its runs abandoned between two chunks once the Event ``event``
    is set (:func:`abandon_requested`, in this thread only: a worker of several threads runs several tasks)."""
    _TASK.stop = _Abandoned(event)
    try:
        return fn(*args)
    finally:
        _TASK.stop = None


class DaskExecutor(Executor):
    """A Dask cluster: ``address`` of a running scheduler (``tcp://host:8786``, which must answer within
    ``timeout`` seconds), a cluster object (a ``distributed.LocalCluster``, say) that this executor uses but
    does not close, or ``"local"``: a LocalCluster of ``workers`` single-threaded processes (0: one per CPU)
    that it starts and closes. Its workers need not share this machine's file system: they send each run's
    files back and this process writes them (``remote``); a worker lost is Dask's to make its tasks again;
    :meth:`abandon` stops the tasks in progress between two chunks, as in the process pool."""

    remote = True

    def __init__(self, address: str | Any, workers: int = 0, timeout: float = CONNECT_TIMEOUT) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            needs = "the Dask executor needs the distributed package: pip install 'spacectl[dask]'"
            raise RuntimeError(needs) from None
        if isinstance(address, str) and (problem := scheduler_problem(address)) is not None:
            raise ValueError(f"{address}: {problem}")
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
        try:
            self.client = Client(address, timeout=timeout)
        except BaseException:
            if self.cluster is not None:
                self.cluster.close()
            raise
        self._threads, self._counted = max(1, sum(self.client.nthreads().values())), time.monotonic()
        self._event = f"spacectl-abandon-{uuid.uuid4().hex}"  # set by abandon(), read by this executor's tasks

    @property  # type: ignore[override]
    def workers(self) -> int:
        """The cluster's worker threads now (at least 1), asked again every :data:`RECOUNT` seconds: workers
        that join later (a batch queue's, an adaptive cluster's) get jobs too."""
        if time.monotonic() - self._counted > RECOUNT:
            with contextlib.suppress(Exception):  # a scheduler that does not answer: the last count
                self._threads = max(1, sum(self.client.nthreads().values()))
            self._counted = time.monotonic()
        return self._threads

    def submit(self, fn: Callable[..., R], /, *args: Any) -> Any:
        """``fn(*args)`` as a task (keyed by ``fn``'s name, as Dask keys it), abandoned when :meth:`abandon` asks."""
        key = f"{getattr(fn, '__name__', 'task')}-{uuid.uuid4().hex}"
        return self.client.submit(_dask_task, self._event, fn, *args, key=key)

    def abandon(self) -> None:
        """Ask the tasks in progress to stop between two chunks: the Event they poll (:class:`_Abandoned`),
        set in the scheduler; it stays set (a few bytes there) so that a task still loading its law stops too."""
        from distributed import Event

        with contextlib.suppress(Exception):  # a scheduler gone: terminate() and the client's exit end the rest
            Event(self._event, client=self.client).set()

    def finished(self, futures: Sequence[Any], timeout: float) -> list[Any]:
        from distributed import wait

        with contextlib.suppress(TimeoutError):
            wait(list(futures), timeout=timeout, return_when="FIRST_COMPLETED")
        return [f for f in futures if f.done()]

    def cancel(self, futures: Sequence[Any]) -> None:
        self.client.cancel(list(futures))

    def terminate(self, futures: Sequence[Any]) -> None:
        """Cancel the running jobs (a task still running on a worker, loading its law say, goes on until its
        first chunk, where it sees :meth:`abandon`'s Event; its run is dropped)."""
        self.client.cancel(list(futures))

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()

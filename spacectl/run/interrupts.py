"""Ctrl-C and SIGTERM as requests, never as exceptions thrown into running simulations.

While :func:`trapped` is active, SIGINT and SIGTERM only record what was asked; the work polls it:

- the first signal asks that no new run start, while the runs in progress finish (or are abandoned once
  ``grace`` seconds have passed);
- a second one asks that the runs in progress be abandoned at once: the compiled loop checks between two
  chunks of samples (tens of milliseconds, :data:`spacectl.sim.loop.STEPS_PER_CHUNK`) and ends with
  :class:`~spacectl.sim.loop.Interrupted`, so nothing of an abandoned run is written.

The main thread therefore never unwinds while worker threads are inside compiled code (what made two quick
Ctrl-C end in a segmentation fault). Should the work not end within :data:`HARD_STOP` seconds of the
second signal (numba compiling), the process exits at once. The exit status is 128 + the signal number:
130 for SIGINT, 143 for SIGTERM.

A sweep's worker processes ignore both signals (:mod:`spacectl.run.executors`): the parent's request is
carried out for them by the execute loop (:func:`spacectl.run.execute.execute`), which stops submitting,
asks the runs in progress to stop once they are to be abandoned (a flag the workers' runs poll between
chunks; on Dask, an Event in the scheduler that its tasks ask about) and kills the workers still busy
(cancels the Dask tasks) :data:`HARD_STOP` seconds later; then the summary is written.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator

from .exits import interrupted

__all__ = ["GRACE", "StopRequest", "trapped"]

GRACE = 10.0
"""Seconds the runs in progress may go on after the first signal."""

HARD_STOP = 3.0
"""Seconds after the second signal before the process exits whatever its threads are doing (a compile
cannot be stopped between chunks); the store stays sound, since a run appears only complete."""


class StopRequest:
    """What the signals received so far ask for; safe to poll from any thread. With ``hard_stop`` the
    process exits :data:`HARD_STOP` seconds after the second signal if it has not ended by then."""

    def __init__(self, grace: float = GRACE, hard_stop: bool = False) -> None:
        self.grace, self.hard_stop = grace, hard_stop
        self.signals: list[int] = []
        self._first_at: float | None = None

    @property
    def signum(self) -> int | None:
        """The first signal received, if any."""
        return self.signals[0] if self.signals else None

    @property
    def exit_code(self) -> int:
        """The exit status after the first signal (:func:`spacectl.run.exits.interrupted`: 128 + its number,
        130 for SIGINT, 143 for SIGTERM)."""
        return interrupted(self.signum or signal.SIGINT)

    def no_new_runs(self) -> bool:
        """True once any signal came: runs not started yet must not start."""
        return bool(self.signals)

    def abandon(self) -> bool:
        """True once the runs in progress must stop: a second signal, or the grace period is over."""
        if len(self.signals) >= 2:
            return True
        return self._first_at is not None and time.monotonic() - self._first_at > self.grace

    def receive(self, signum: int) -> None:
        self.signals.append(signum)
        if self._first_at is None:
            self._first_at = time.monotonic()
        name = signal.Signals(signum).name
        if len(self.signals) == 1:
            message = (
                f"{name}: no new run starts; the runs in progress finish (at most {self.grace:g} s); "
                "again to abandon them"
            )
        else:
            message = f"{name} again: abandoning the runs in progress (nothing of them is stored)"
        print(message, file=sys.stderr, flush=True)
        if len(self.signals) == 2 and self.hard_stop:
            threading.Thread(target=self._hard_stop, daemon=True).start()

    def _hard_stop(self) -> None:
        time.sleep(HARD_STOP)
        print("still busy (compiling?): exiting now; the store holds only complete runs", file=sys.stderr, flush=True)
        os._exit(self.exit_code)


@contextlib.contextmanager
def trapped(grace: float = GRACE, hard_stop: bool = True) -> Iterator[StopRequest]:
    """Record SIGINT and SIGTERM in a :class:`StopRequest` instead of raising (main thread only; elsewhere
    the request is returned but no handler is installed). ``hard_stop``: exit :data:`HARD_STOP` seconds
    after the second signal whatever the threads do (a sweep's loop ends its workers itself instead)."""
    if threading.current_thread() is not threading.main_thread():
        yield StopRequest(grace)
        return
    request = StopRequest(grace, hard_stop=hard_stop)
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for s in previous:
        signal.signal(s, lambda signum, _frame: request.receive(signum))
    try:
        yield request
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)

"""What ``spacectl run`` shows while it works, on stderr: each run's simulated time, and when it compiles.

On a terminal, a rich live display: a bar per run in progress (simulated time of the run's duration) under
a bar of finished runs. Elsewhere (piped, in CI) plain lines: the compile notice once, then a line per
finished run. ``--quiet`` shows nothing. The callbacks may be called from any worker thread.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable
from types import TracebackType
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..run.worker import Outcome

__all__ = ["RunProgress"]

COMPILE_NOTE = {
    "compiling": "compiling the simulation kernels (once for this environment: about 15 s, a few more per control law)",
    "loading": "loading the compiled kernels",
}


class RunProgress:
    """Progress of ``total`` runs; :meth:`tracker` gives the ``progress(phase, t)`` callback of one run (a
    :class:`spacectl.run.worker.Watcher`)."""

    def __init__(self, total: int, show: bool) -> None:
        self.total, self.show = total, show
        self.live = show and sys.stderr.isatty()
        self._lock = threading.Lock()
        self._noted: set[str] = set()
        self._bar: Any = None
        self._overall: Any = None

    def __enter__(self) -> RunProgress:
        if self.live:
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            columns = (TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[status]}"))
            self._bar = Progress(*columns, TimeElapsedColumn(), console=Console(stderr=True), transient=True)
            self._bar.__enter__()
            self._overall = self._bar.add_task("runs", total=self.total, status=f"0/{self.total} done")
            self._done = 0
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        if self._bar is not None:
            self._bar.__exit__(kind, exc, tb)

    def note(self, text: str) -> None:
        """A line of progress above the live display (or on stderr); none when not ``show``."""
        if self.show:
            self.say(text)

    def say(self, text: str) -> None:
        """A line that must be read, shown or not (an error): above the live display, or on stderr."""
        if self._bar is not None:
            self._bar.console.print(text, markup=False, highlight=False)
        else:
            print(text, file=sys.stderr, flush=True)

    def tracker(self, label: str, duration: float) -> Callable[[str, float], None]:
        """The callback of one run, for :func:`spacectl.sim.loop.closed_loop`'s ``progress``."""
        task: list[Any] = []

        def progress(phase: str, t: float) -> None:
            if not self.show:
                return
            if phase in COMPILE_NOTE:
                with self._lock:
                    first = phase not in self._noted
                    self._noted.add(phase)
                if first and self._bar is None:
                    self.note(f"spacectl: {COMPILE_NOTE[phase]}")
            if self._bar is None:
                return
            status = COMPILE_NOTE.get(phase, f"t = {t:.3g} / {duration:g} s")
            if not task:
                task.append(self._bar.add_task(label, total=duration, status=status))
            self._bar.update(task[0], completed=t, status=status)

        progress.finish = lambda: task and self._bar.remove_task(task[0])  # type: ignore[attr-defined]
        return progress

    def finished(self, tracker: Callable[[str, float], None], outcome: Outcome) -> None:
        """A run is over: its bar goes, the count advances; when not live, a line says how it ended."""
        if self._bar is not None:
            tracker.finish()  # type: ignore[attr-defined]
            with self._lock:
                self._done += 1
                done = self._done
            self._bar.update(self._overall, advance=1, status=f"{done}/{self.total} done")
        elif self.show:
            shown = (
                str(outcome.status) if outcome.wall_time is None else f"{outcome.status} in {outcome.wall_time:.2f} s"
            )
            self.note(f"{outcome.label}: {shown}")

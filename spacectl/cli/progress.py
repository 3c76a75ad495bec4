"""What ``spacectl run`` shows while it works, on stderr: what numba is compiling and for how long, then each
run's simulated time.

The compile notice (:class:`CompileNotice`) listens to numba's compile events (``numba.core.event``), so it
names what is compiled as it is compiled (the validation kernels, a law's closed loop, the function inside
it) with a clock from its first second: on a terminal one line redrawn every second, elsewhere (piped, in
CI) a line when it starts, one every :data:`PLAIN_INTERVAL` seconds and one when it is done; every line fits
the terminal's width. No estimate: how long a cold compile takes depends on the machine and its load
(docs/cli.md gives what it measured). Then, on a terminal, a rich live display: a bar per run in progress
(simulated time of the run's duration) under a bar of finished runs; elsewhere a line per finished run.
``--quiet`` shows nothing. The callbacks may be called from any thread.
"""

from __future__ import annotations

import os
import shutil
import sys
import threading
import time
from collections.abc import Callable
from types import TracebackType
from typing import IO, TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..run.worker import Outcome

__all__ = ["LOADING_NOTE", "PLAIN_INTERVAL", "CompileNotice", "RunProgress", "fit", "terminal_width"]

LOADING_NOTE = "spacectl: loading the compiled kernels"
STATUS = {"compiling": "compiling", "loading": "loading the compiled loop"}
"""A run's status in the live display while its loop is compiled or loaded (before it runs)."""

TICK = 1.0
"""Seconds between two redraws of the notice on a terminal (and between two looks at the clock)."""
PLAIN_INTERVAL = 10.0
"""Seconds between two lines of the notice when stderr is not a terminal."""
_LIVE_COLUMNS = 60
"""Columns the live display's bar, status and clock take beside the notice's text."""
QUIET_AFTER = 1.0
"""Seconds without a compile after which a burst of compiles is over (and said to be)."""


def fit(candidates: list[str], width: int, tail: str = "") -> str:
    """The first of ``candidates`` (most to least detailed) that fits in ``width`` columns with ``tail``
    after it; else the last one cut, with "..." before the tail (which is never cut: the clock)."""
    for text in candidates:
        if len(text) + len(tail) <= width:
            return text + tail
    room = max(0, width - len(tail) - 3)
    return (candidates[-1][:room] + "..." + tail)[: max(width, len(tail))]


def terminal_width(stream: IO[str]) -> int:
    """Columns of the terminal ``stream`` shows on: COLUMNS when set, else the stream's terminal, else
    :func:`shutil.get_terminal_size` (80 when there is none)."""
    columns = os.environ.get("COLUMNS", "")
    if columns.isdigit() and int(columns) > 0:
        return int(columns)
    try:
        return os.get_terminal_size(stream.fileno()).columns
    except (OSError, ValueError, AttributeError):
        return shutil.get_terminal_size().columns


def _label(dispatcher: Any) -> tuple[str, str]:
    """(what a compile builds, the function compiled) for a numba dispatcher: ("the TDE-SMC loop", "run")
    for a law's generated loop, ("the kernels", "mass_matrix") for a kernel's entry, ("", name) otherwise."""
    py_func = getattr(dispatcher, "py_func", None)
    name = getattr(py_func, "__name__", "?")
    module = sys.modules.get(getattr(py_func, "__module__", ""))
    if module is None or not module.__name__.startswith("spacectl_generated_"):
        return "", name
    if (law := getattr(module, "law", None)) is not None:
        from ..control import controller_types

        kind = next((n for n, t in controller_types().items() if t.law is law), getattr(law, "__name__", "?"))
        return f"the {kind.upper().replace('_', '-')} loop", "the loop"
    kernel = getattr(module, "kernel", None)
    return "the kernels", getattr(kernel, "__name__", name)


def _named(name: str) -> bool:
    """Whether a compiled function's name tells a reader something (not numba's ``impl`` of an overload, not
    a private helper, not the loop itself)."""
    return bool(name) and not name.startswith("_") and name not in ("impl", "the loop", "?")


class CompileNotice:
    """Says on ``stream`` what numba compiles while it compiles, with an elapsed clock (see the module
    docstring); a context manager around everything a command does. Shows nothing unless ``show``."""

    def __init__(self, show: bool, stream: IO[str] | None = None) -> None:
        self.show = show
        self.stream = sys.stderr if stream is None else stream
        self.tty = self.stream.isatty()
        self._lock = threading.RLock()
        self._stack: list[tuple[str, str]] = []  # the compiles in progress, outermost first
        self._burst: dict[str, Any] | None = None  # since the first compile of the current burst
        self._drawn = False  # a redrawn line is on the terminal
        self._draw: Callable[[str | None], None] | None = None  # the live display's, when it shows the notice
        self._say: Callable[[str], None] | None = None
        self._done = threading.Event()
        self._listener: Any = None
        self._ticker: threading.Thread | None = None

    def __enter__(self) -> CompileNotice:
        if self.show:
            from numba.core import event

            notice = self

            class _Listener(event.Listener):
                def on_start(self, ev: Any) -> None:
                    notice._started(ev.data.get("dispatcher"))

                def on_end(self, ev: Any) -> None:
                    notice._ended()

            self._listener = _Listener()
            event.register("numba:compile", self._listener)
            self._ticker = threading.Thread(target=self._tick, name="spacectl-compile-notice", daemon=True)
            self._ticker.start()
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        if self._listener is None:
            return
        from numba.core import event

        event.unregister("numba:compile", self._listener)
        self._done.set()
        if self._ticker is not None:
            self._ticker.join()
        with self._lock:
            if kind is not None and self._stack:  # stopped mid-compile (an interrupt): not "compiled"
                self._burst = None
                if self._drawn:
                    self._write("\n")
                    self._drawn = False
            self._finish()

    # -- numba's events (in the compiling thread, under numba's compiler lock: never raise) --------------

    def _started(self, dispatcher: Any) -> None:
        try:
            label = _label(dispatcher)
            with self._lock:
                self._stack.append(label)
                now = time.monotonic()
                if self._burst is None:
                    self._burst = {"start": now, "builds": [], "count": 0, "said": 0.0}
                    first = True
                else:
                    first = False
                burst = self._burst
                burst["count"] += 1
                burst["last"] = now
                outer = next((what for what, _ in self._stack if what), "")
                new = bool(outer) and outer not in burst["builds"]
                if new:
                    burst["builds"].append(outer)
                if first or new:  # a plain line too when it starts on something else (a law's loop)
                    self._show(now, plain=True)
        except Exception:
            pass

    def _ended(self) -> None:
        with self._lock:
            if self._stack:
                self._stack.pop()
            if self._burst is not None:
                self._burst["last"] = time.monotonic()

    # -- the clock ---------------------------------------------------------------------------------------

    def _tick(self) -> None:
        while not self._done.wait(TICK):
            with self._lock:
                burst = self._burst
                if burst is None:
                    continue
                now = time.monotonic()
                if not self._stack and now - burst["last"] >= QUIET_AFTER:
                    self._finish()
                elif self.tty or self._draw is not None:
                    self._show(now, plain=False)
                elif now - burst["start"] - burst["said"] >= PLAIN_INTERVAL:
                    burst["said"] += PLAIN_INTERVAL
                    self._show(now, plain=True)

    def _text(self, now: float, width: int) -> str:
        """The notice as it stands: what is compiled now, then the clock, in ``width`` columns."""
        burst = self._burst
        assert burst is not None
        seconds = int(now - burst["start"])
        outer = next((what for what, _ in self._stack if what), "")
        inner = next((name for _, name in reversed(self._stack) if _named(name)), "")
        what = outer or (burst["builds"][-1] if burst["builds"] else "the kernels")
        still = "still " if not (self.tty or self._draw is not None) and seconds >= PLAIN_INTERVAL else ""
        detail = f"{what}: {inner}" if inner else what
        candidates = [
            f"spacectl: {still}compiling {detail} (first run only, then loaded from the cache)",
            f"spacectl: {still}compiling {detail} (first run only)",
            f"spacectl: {still}compiling {what} (first run only)",
            f"{still}compiling {what} (first run only)",
            f"compiling {what}",
        ]
        return fit(candidates, width, f" ... {seconds} s")

    def _show(self, now: float, plain: bool) -> None:
        """Draw the notice: redrawn in place (a terminal, or the live display), or as a plain line."""
        if self._draw is not None:
            self._draw(self._text(now, terminal_width(self.stream) - _LIVE_COLUMNS))
        elif self.tty:
            self._write("\r" + self._text(now, terminal_width(self.stream) - 1) + "\x1b[K")
            self._drawn = True
        elif plain:
            self._write(self._text(now, terminal_width(self.stream)) + "\n")

    def _finish(self) -> None:
        """The burst is over: say what was compiled and in how long, on a line that stays."""
        burst, self._burst = self._burst, None
        if burst is None:
            return
        seconds = burst["last"] - burst["start"]
        builds = " and ".join(burst["builds"]) or "the kernels"
        count = burst["count"]
        width = terminal_width(self.stream) - (1 if self.tty else 0)
        functions = f" ({count} function{'s' if count != 1 else ''}; later runs load them from the cache)"
        candidates = [f"spacectl: compiled {builds}{functions}", f"spacectl: compiled {builds}", "compiled"]
        text = fit(candidates, width, f" in {seconds:.0f} s")
        if self._draw is not None:
            self._draw(None)
            assert self._say is not None
            self._say(text)
        else:
            self._write(("\r" + text + "\x1b[K" if self._drawn else text) + "\n")
            self._drawn = False

    def _write(self, text: str) -> None:
        try:
            self.stream.write(text)
            self.stream.flush()
        except (OSError, ValueError):  # stderr closed: the notice is not worth a failure
            pass

    def settle(self) -> None:
        """A run has started running: a burst of compiles with none in progress is over now."""
        with self._lock:
            if self._burst is not None and not self._stack:
                self._finish()

    # -- the live display takes the notice over while it shows ------------------------------------------

    def hand_to(self, draw: Callable[[str | None], None] | None, say: Callable[[str], None] | None) -> None:
        """While a live display owns the terminal, the notice is ``draw(text)`` (``draw(None)``: gone) and its
        last line ``say(text)``; ``hand_to(None, None)`` gives the terminal back."""
        with self._lock:
            if draw is not None and self._drawn:
                self._write("\r\x1b[K")
                self._drawn = False
            if draw is None and self._draw is not None:
                self._draw(None)
            self._draw, self._say = draw, say
            if self._burst is not None:
                self._show(time.monotonic(), plain=False)


class RunProgress:
    """Progress of ``total`` runs; :meth:`tracker` gives the ``progress(phase, t)`` callback of one run (a
    :class:`spacectl.run.worker.Watcher`). ``notice``: the command's compile notice, shown in the live
    display while it is live."""

    def __init__(self, total: int, show: bool, notice: CompileNotice | None = None) -> None:
        self.total, self.show, self.notice = total, show, notice
        self.live = show and sys.stderr.isatty()
        self._lock = threading.Lock()
        self._noted: set[str] = set()
        self._bar: Any = None
        self._overall: Any = None
        self._notice_task: Any = None

    def __enter__(self) -> RunProgress:
        if self.live:
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            columns = (TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[status]}"))
            self._bar = Progress(*columns, TimeElapsedColumn(), console=Console(stderr=True), transient=True)
            self._bar.__enter__()
            self._overall = self._bar.add_task("runs", total=self.total, status=f"0/{self.total} done")
            self._done = 0
            if self.notice is not None:
                self.notice.hand_to(self._draw_notice, self.say)
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        if self._bar is not None:
            if self.notice is not None:
                self.notice.hand_to(None, None)
            self._bar.__exit__(kind, exc, tb)

    def _draw_notice(self, text: str | None) -> None:
        """The compile notice as a row of the live display (None: the row goes)."""
        if text is None:
            if self._notice_task is not None:
                self._bar.remove_task(self._notice_task)
                self._notice_task = None
        elif self._notice_task is None:
            self._notice_task = self._bar.add_task(text, total=None, status="")
        else:
            self._bar.update(self._notice_task, description=text)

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
            if phase == "running" and self.notice is not None:
                self.notice.settle()
            if phase == "loading":  # compiling: the compile notice says it
                with self._lock:
                    first = phase not in self._noted
                    self._noted.add(phase)
                if first and self._bar is None:
                    self.note(LOADING_NOTE)
            if self._bar is None:
                return
            status = STATUS.get(phase, f"t = {t:.3g} / {duration:g} s")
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

"""The exit status of every ``spacectl`` command: one table, which the commands exit with, their help says
and the docs are tested against (:func:`help_text`).

``BROKEN`` (a store with broken runs, without ``--skip-broken``) is ``INVALID``: a broken run is bad input.
An interrupt exits 128 + the signal's number, the shell's convention: 130 for SIGINT (Ctrl-C), 143 for
SIGTERM (:func:`interrupted`).
"""

from __future__ import annotations

import signal
from collections.abc import Iterable
from enum import IntEnum

from ..sim.result import Status

__all__ = ["MEANING", "Exit", "for_runs", "help_text", "interrupted", "table"]


class Exit(IntEnum):
    """The exit statuses of ``spacectl``."""

    OK = 0
    FAILED = 1
    INVALID = 2
    BROKEN = 2  # an alias: broken runs in a store are invalid input
    EXISTS = 3
    INTERRUPTED = 128  # + the signal's number


MEANING: dict[Exit, str] = {
    Exit.OK: "ok",
    Exit.FAILED: "a run diverged or failed (or, for check, a value drifted), or an internal error",
    Exit.INVALID: "invalid input (each problem as file:line:column: field: message), or broken runs in a store "
    "(without --skip-broken)",
    Exit.EXISTS: "a run already stored (run, without --force)",
    Exit.INTERRUPTED: "interrupted by Ctrl-C (SIGTERM)",
}
"""What each exit status means, in the words of ``spacectl --help``."""


def interrupted(signum: int) -> int:
    """The exit status after the signal ``signum``: 128 + its number."""
    return Exit.INTERRUPTED + signum


def for_runs(statuses: Iterable[Status]) -> Exit:
    """The exit status of a batch of runs: FAILED when any diverged, failed or was not made; else EXISTS
    when any was already stored (and not replaced); else OK."""
    statuses = set(statuses)
    if statuses - {Status.OK, Status.EXISTS}:
        return Exit.FAILED
    return Exit.EXISTS if Status.EXISTS in statuses else Exit.OK


def table() -> list[tuple[str, str]]:
    """(status as written, meaning) per row: ``("130 (143)", "interrupted by Ctrl-C (SIGTERM)")`` for the
    interrupts, the number for the others."""
    sigint, sigterm = interrupted(signal.SIGINT), interrupted(signal.SIGTERM)
    return [(f"{sigint} ({sigterm})" if code is Exit.INTERRUPTED else str(int(code)), m) for code, m in MEANING.items()]


def help_text() -> str:
    """The table as one sentence, for ``spacectl --help``: ``Exit status: 0 ok; 1 ...; 130 (143) ...``."""
    return "Exit status: " + "; ".join(f"{code} {meaning}" for code, meaning in table()) + "."

"""The contract of bad input, asserted once: a command given a bad file exits 2 with exactly one located line
on stderr (``file:line:column: field: message``, as :class:`spacectl.files.errors.Problem` prints it), no
traceback, nothing on stdout and nothing written.

    problem = refused(cli("validate", path), path)
    assert problem.field == "sensors.noise_scale" and problem.message.startswith("must be at least 0")

:func:`refused` checks the contract and returns the line's parts, so that each test keeps its own
expectation of the message.
"""

from __future__ import annotations

import os
import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

from .cli import Ran

__all__ = ["LOCATED", "Located", "refused"]

LOCATED = re.compile(r"(?P<file>.+?):(?P<line>\d+):(?P<column>\d+): (?P<field>[^:]+): (?P<message>.+)")
"""A located problem: ``file:line:column: field: message`` (the field may be ``<root>``)."""


@dataclass(frozen=True)
class Located:
    """One located line of stderr, in its parts (``text``: the whole line)."""

    file: str
    line: int
    column: int
    field: str
    message: str
    text: str

    @property
    def place(self) -> str:
        """``line:column``, as tests often expect it."""
        return f"{self.line}:{self.column}"


def refused(result: Ran | subprocess.CompletedProcess[str], file: str | os.PathLike[str], *unwritten: Path) -> Located:
    """Assert that ``result`` (``cli(...)``, ``cli.process(...)`` or a :func:`subprocess.run` with text
    output) is the refusal of bad input: exit 2, no traceback, nothing on stdout, exactly one line on stderr,
    located in ``file`` as ``file:line:column: field: message``, and none of the ``unwritten`` paths exists.
    Returns the line's parts."""
    code = result.exit_code if isinstance(result, Ran) else result.returncode
    stdout, stderr = result.stdout or "", result.stderr or ""
    assert code == 2, (code, stdout, stderr)
    assert "Traceback" not in stdout + stderr, stderr
    assert stdout == "", stdout
    lines = stderr.splitlines()
    assert len(lines) == 1, lines
    (text,) = lines
    match = LOCATED.fullmatch(text)
    assert match is not None, f"not a located line (file:line:column: field: message): {text!r}"
    assert match["file"] == os.fspath(file), (match["file"], os.fspath(file))
    written = [p for p in unwritten if p.exists()]
    assert not written, f"written by a refused command: {written}"
    return Located(match["file"], int(match["line"]), int(match["column"]), match["field"], match["message"], text)

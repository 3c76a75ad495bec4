"""``spacectl ARGS`` for a test, the way a user types it, through the ``cli`` fixture (tests/conftest.py):

- ``cli("run", path, "--out", out)``: in this process, through typer's CliRunner (fast; monkeypatches apply);
- ``cli.process("run", path, "--out", out)``: a real process of the installed console script, where the test
  needs one (a fresh interpreter, the command line as stored in provenance, no traceback on the way out);
- ``cli.popen("run", ...)``: a running process, for the tests that send it signals.

The first two give a :class:`Ran`: the exit code, stdout and stderr, whichever way the command ran.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from typer.testing import CliRunner

from spacectl.cli import app  # the package: its import registers every command on the app

SPACECTL = Path(sys.executable).parent / "spacectl"  # the console script installed beside this Python
COMMANDS = tuple(sorted(c.name or c.callback.__name__ for c in app.registered_commands))  # run, sweep, ...
TIMEOUT = 600.0  # s: a generous bound on any command of the suite (a full paper case under load)

Arg = str | Path


@dataclass(frozen=True)
class Ran:
    """What a command did: its exit code, what it printed on each stream and on both (in the order printed for
    an in-process run, stdout then stderr for a process), and, in-process, the exception it ended with (click's
    ``Result.exception``: a SystemExit for an exit with a code, None for a clean exit)."""

    exit_code: int
    stdout: str
    stderr: str
    output: str
    exception: BaseException | None = None


class Cli:
    """Runs ``spacectl ARGS`` (arguments may be paths; each becomes one argument)."""

    script = SPACECTL

    def __call__(self, *args: Arg, env: Mapping[str, str] | None = None, input: str | None = None) -> Ran:
        """In this process; ``env``: variables set for the command's duration (e.g. ``{"COLUMNS": "100"}``)."""
        result = CliRunner().invoke(app, [str(a) for a in args], env=env, input=input)
        return Ran(result.exit_code, result.stdout, result.stderr, result.output, result.exception)

    def process(
        self,
        *args: Arg,
        env: Mapping[str, str] | None = None,
        cwd: Path | None = None,
        timeout: float = TIMEOUT,
        module: bool = False,
    ) -> Ran:
        """In a process of its own, the console script (``module``: ``python -m spacectl.cli`` instead);
        ``env`` replaces the environment as in :func:`subprocess.run`."""
        done = subprocess.run(
            [*self._argv0(module), *map(str, args)], capture_output=True, text=True, env=env, cwd=cwd, timeout=timeout
        )
        return Ran(done.returncode, done.stdout, done.stderr, done.stdout + done.stderr)

    def popen(
        self, *args: Arg, env: Mapping[str, str] | None = None, start_new_session: bool = False
    ) -> subprocess.Popen[str]:
        """Started and left running, stdout and stderr piped as text: the caller signals it (its process group,
        with ``start_new_session``) and communicates."""
        return subprocess.Popen(
            [*self._argv0(False), *map(str, args)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
            start_new_session=start_new_session,
        )

    def _argv0(self, module: bool) -> list[str]:
        return [sys.executable, "-m", "spacectl.cli"] if module else [str(self.script)]

"""The tutorial cannot go stale: every command of docs/study.md runs, in order, in a copy of the scenarios,
and every file it shows is the file shipped in the repository."""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
STUDY = REPO / "docs" / "study.md"
BIN = Path(sys.executable).parent
FENCE = re.compile(r"^```(\w+)(?: +title=\"([^\"]+)\")?\n(.*?)^```$", re.S | re.M)
EXIT = re.compile(r"\s+# exits (\d+)$")
TIMEOUT = 600.0


def blocks(text: str) -> list[tuple[str, str | None, str]]:
    """(language, title, body) of every fenced block, in order."""
    return [(m.group(1), m.group(2), m.group(3)) for m in FENCE.finditer(text)]


def commands(body: str) -> list[tuple[str, list[str]]]:
    """(command, the output lines shown under it) of a console block; a command's lines start with '$ '."""
    out: list[tuple[str, list[str]]] = []
    for line in body.splitlines():
        if line.startswith("$ "):
            out.append((line[2:], []))
        elif out and line.strip():
            out[-1][1].append(line)
    return out


def test_shown_files_are_the_shipped_files() -> None:
    shown = [(title, body) for lang, title, body in blocks(STUDY.read_text()) if title]
    assert shown, "docs/study.md shows no file"
    for title, body in shown:
        assert (REPO / title).read_text() == body, f"docs/study.md shows {title} other than it is"


@pytest.mark.slow
def test_every_command_of_the_tutorial_runs(tmp_path: Path) -> None:
    shutil.copytree(REPO / "scenarios", tmp_path / "scenarios")
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}", "COLUMNS": "100"}
    ran = 0
    for lang, _title, body in blocks(STUDY.read_text()):
        if lang == "console":
            for command, shown in commands(body):
                expected = int(m.group(1)) if (m := EXIT.search(command)) else 0
                command = EXIT.sub("", command)
                done = subprocess.run(
                    shlex.split(command), cwd=tmp_path, env=env, capture_output=True, text=True, timeout=TIMEOUT
                )
                assert done.returncode == expected, f"{command}\n{done.stdout}\n{done.stderr}"
                assert "Traceback" not in done.stderr, command
                for line in shown:  # the output the tutorial shows is what the command prints
                    assert line in done.stdout + done.stderr, f"{command}: {line!r} not printed"
                ran += 1
        elif lang == "python":
            done = subprocess.run(
                [sys.executable, "-c", body], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=TIMEOUT
            )
            assert done.returncode == 0, f"{body}\n{done.stdout}\n{done.stderr}"
            ran += 1
    assert ran >= 8

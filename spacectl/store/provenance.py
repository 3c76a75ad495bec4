"""Provenance of a run: what code, on what machine, from what command, with what scenario, and when.

:func:`provenance` returns a JSON-ready dict (the store writes it as ``provenance.json``). The git commit
and dirty flag are those of the checkout spacectl itself runs from, if it runs from one (an installed copy
has neither); dirty means a tracked or untracked change under the package directory. ``scenario_sha256``
hashes the resolved scenario, robot inline, so it depends on the scenario's content only; ``robot_sha256``
hashes that inline robot and ``robot_file`` names the file it was read from, if any.
"""

from __future__ import annotations

import datetime as _dt
import functools
import hashlib
import json
import os
import platform
import subprocess
import sys
import threading
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

from .._version import __version__

__all__ = [
    "LIBRARIES",
    "canonical_json",
    "git_state",
    "process_facts",
    "provenance",
    "scenario_digest",
    "utc_now",
]

LIBRARIES = ("numpy", "scipy", "numba", "llvmlite", "pydantic", "pyarrow", "pandas")
_PACKAGE_DIR = Path(__file__).resolve().parent
_GIT_TIMEOUT = 10.0


def utc_now() -> str:
    """The current time, UTC, ISO 8601 with microseconds and a ``Z``."""
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def canonical_json(doc: Any) -> str:
    """``doc`` as canonical JSON: sorted keys, no whitespace, UTF-8 text, no NaN/Infinity."""
    return json.dumps(doc, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False, default=_plain)


def scenario_digest(doc: Any) -> str:
    """sha256 (hex) of the canonical JSON of a resolved scenario document (or of a part of one: its robot)."""
    return hashlib.sha256(canonical_json(doc).encode("utf-8")).hexdigest()


def _plain(value: Any) -> Any:
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, _dt.date | _dt.datetime):
        return value.isoformat()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _git(*args: str) -> str | None:
    """stdout of ``git -C <package dir> ARGS``, or None if git is missing, fails or hangs."""
    env = {**os.environ, "GIT_OPTIONAL_LOCKS": "0", "LC_ALL": "C"}  # never take the index lock
    try:
        done = subprocess.run(
            ["git", "-C", str(_PACKAGE_DIR), *args],
            capture_output=True,
            text=True,
            timeout=_GIT_TIMEOUT,
            env=env,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout if done.returncode == 0 else None


@functools.lru_cache(maxsize=1)
def git_state() -> dict[str, Any] | None:
    """``{"commit", "dirty"}`` of the git checkout spacectl runs from, None when it is not in one.

    The package must be tracked by that checkout (a copy installed into a virtualenv that happens to sit
    inside some repository is not "run from a checkout").
    """
    if _git("ls-files", "--error-unmatch", "__init__.py") is None:
        return None
    commit = _git("rev-parse", "HEAD")
    status = _git("status", "--porcelain", "--", ".")
    if commit is None:
        return None
    return {"commit": commit.strip(), "dirty": None if status is None else bool(status.strip())}


@functools.lru_cache(maxsize=1)  # fixed for the life of a process; a sweep worker records it for every run
def _library_versions() -> dict[str, str | None]:
    versions: dict[str, str | None] = {}
    for name in LIBRARIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


@functools.lru_cache(maxsize=1)
def _platform() -> dict[str, Any]:
    return {
        "platform": platform.platform(),
        "system": platform.system(),
        "release": platform.release(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "cpu_count": os.cpu_count(),
    }


_FACTS_LOCK = threading.Lock()


def process_facts() -> tuple[dict[str, Any] | None, dict[str, str | None], dict[str, Any]]:
    """(git state, library versions, platform): fixed for the life of a process, so worked out once (git and
    the package metadata take 10-25 ms); a caller arriving while another thread works them out
    (:func:`spacectl.run.record.prepare_recording`) waits for its answer."""
    with _FACTS_LOCK:
        return git_state(), _library_versions(), _platform()


def provenance(
    resolved_doc: dict,
    *,
    wall_time: float,
    started_at: str,
    compile_time: float | None = None,
    command: Sequence[str] | None = None,
    robot_file: str | os.PathLike[str] | None = None,
) -> dict[str, Any]:
    """The provenance record of one run.

    ``wall_time``: seconds the simulation took; ``compile_time``: seconds spent compiling or loading it
    first; ``started_at``: when the run started (:func:`utc_now`); ``command``: the command line (default
    ``sys.argv``); ``robot_file``: the file the scenario's robot was read from (None: given inline).
    """
    git, libraries, machine = process_facts()
    return {
        "spacectl_version": __version__,
        "git_commit": git["commit"] if git else None,
        "git_dirty": git["dirty"] if git else None,
        "python": {
            "version": platform.python_version(),
            "implementation": platform.python_implementation(),
            "executable": sys.executable,
        },
        "libraries": dict(libraries),
        "platform": dict(machine),
        "command": list(sys.argv if command is None else command),
        "started_at": started_at,
        "wall_time": float(wall_time),
        "compile_time": None if compile_time is None else float(compile_time),
        "scenario_sha256": scenario_digest(resolved_doc),
        "robot_file": None if robot_file is None else os.fspath(robot_file),
        "robot_sha256": scenario_digest(resolved_doc.get("robot")),
    }

"""A file-system audit of a real process (a Dask worker, a spacectl client), for the cluster tests.

Put this folder on ``PYTHONPATH`` and set ``SPACECTL_AUDIT_WATCH`` (a folder) and ``SPACECTL_AUDIT_LOG`` (a
file outside it): Python imports this module at start-up, and every file or folder the process opens,
lists, makes, renames or removes under the watched folder is appended to the log as one JSON line
(``{"event", "path"}``), through Python's audit hooks (PEP 578: ``open`` is raised by ``open()`` and
``os.open`` alike). Without the two variables it does nothing.
"""

from __future__ import annotations

import json
import os
import sys

_WATCH = os.environ.get("SPACECTL_AUDIT_WATCH")
_LOG = os.environ.get("SPACECTL_AUDIT_LOG")
_EVENTS = {"open": 0, "os.listdir": 0, "os.scandir": 0, "os.mkdir": 0, "os.rename": 0, "os.remove": 0, "os.rmdir": 0}


def _install(watch: str, log: str) -> None:
    watch = os.path.realpath(watch)
    fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_APPEND | os.O_CLOEXEC, 0o644)

    def hook(event: str, args: tuple) -> None:
        if event not in _EVENTS or not args:
            return
        path = args[0]
        if not isinstance(path, str | bytes | os.PathLike):
            return
        try:
            path = os.path.realpath(os.fsdecode(path))
        except (TypeError, ValueError):
            return
        if path == watch or path.startswith(watch + os.sep):
            os.write(fd, (json.dumps({"event": event, "path": path}) + "\n").encode())

    sys.addaudithook(hook)


if _WATCH and _LOG:
    _install(_WATCH, _LOG)

"""Atomic writes: a file or a folder is replaced whole or not at all, never left half-written.

What is written goes to a temporary name beside the target, ``.tmp-<host>-<pid>-<name>.<random>`` (a dead
writer's leftovers are known by that name: :func:`spacectl.store.runs.remove_stale_tmp`), is fsynced, then
renamed over the target. Parents are created; a replaced file keeps its permissions, a new one gets the
usual 0o666 minus the umask. The run store's directories use the same names (:mod:`spacectl.store.runs`).
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import secrets
import shutil
import socket
import stat
from collections.abc import Iterator
from pathlib import Path

__all__ = [
    "HOST",
    "TMP_PREFIX",
    "UnusablePathError",
    "folder_problem",
    "fsync",
    "replacing",
    "replacing_dir",
    "tmp_prefix",
    "write_synced",
    "write_text_atomic",
]

TMP_PREFIX = ".tmp-"
HOST = re.sub(r"[^A-Za-z0-9_.]", "_", socket.gethostname())[:64] or "host"
"""This host's name as temporary names carry it (letters, digits, ``_`` and ``.``)."""


class UnusablePathError(OSError):
    """A path to write to that cannot be written (a folder that loops, dangles or is a file, a name too long):
    ``str()`` is one line naming the path and why, which the command line says with exit 2."""


def folder_problem(folder: str | os.PathLike[str]) -> str | None:
    """Why files could not be written in ``folder``, or None: it must be a directory, or creatable in the
    nearest existing one, and writable; a symbolic link that loops or points nowhere, a NUL character or a name
    too long for the file system is said as such."""
    path = Path(folder)
    if "\0" in os.fspath(path):
        return "not a usable path (it holds a NUL character)"
    existing = path
    while not os.path.lexists(existing) and existing != existing.parent:
        existing = existing.parent
    try:
        info = os.stat(existing)  # through symbolic links: one that loops or dangles fails here
    except OSError as exc:
        why = {errno.ELOOP: "loops", errno.ENOENT: "points to nothing"}.get(exc.errno or 0)
        said = f"a symbolic link that {why}" if why and os.path.islink(existing) else (exc.strerror or str(exc))
        return f"{existing} cannot be used: {said}"
    if not stat.S_ISDIR(info.st_mode):
        return f"{existing} is not a directory" if existing == path else f"{existing} is a file, not a directory"
    if not os.access(existing, os.W_OK | os.X_OK):
        return f"{existing} is not writable"
    return _length_problem(existing, path)


def _length_problem(existing: Path, path: Path) -> str | None:
    """Why the folders of ``path`` below ``existing`` could not be created for the length of their names."""
    try:
        name_max, path_max = os.pathconf(existing, "PC_NAME_MAX"), os.pathconf(existing, "PC_PATH_MAX")
    except (OSError, ValueError):
        name_max, path_max = 255, 4096
    for part in path.relative_to(existing).parts if existing != path else ():
        if len(os.fsencode(part)) > name_max:
            return f"a name longer than the {name_max} bytes the file system allows ({part[:40]}...)"
    if len(os.fsencode(os.path.abspath(path))) >= path_max:
        return f"a path longer than the {path_max} bytes the system allows"
    return None


def _writable(path: Path, folder: bool = False) -> None:
    """Raise :class:`UnusablePathError` if ``path`` (a file, or a folder) cannot be written whole."""
    problem = folder_problem(path.parent)
    if problem is None and not folder and path.is_dir():
        problem = "is a directory"
    if problem is not None:
        raise UnusablePathError(f"{path}: {problem}")


def tmp_prefix() -> str:
    """The start of this process's temporary names: ``.tmp-<host>-<pid>-``."""
    return f"{TMP_PREFIX}{HOST}-{os.getpid()}-"


def _temporary(target: Path, kind: str = "") -> Path:
    return target.with_name(f"{tmp_prefix()}{kind}{target.name}.{secrets.token_hex(4)}")


def fsync(path: Path) -> None:
    """Flush a file's or a directory's contents to the disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_synced(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` and fsync it (not atomic on its own)."""
    with path.open("w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())


@contextlib.contextmanager
def replacing(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary path beside ``path`` for the block to write (any writer: text, Parquet, ...); when the
    block ends without an error it is fsynced and renamed over ``path``, otherwise removed."""
    path = Path(path)
    _writable(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    keep = path.stat().st_mode & 0o7777 if path.exists() else None
    tmp = _temporary(path)
    try:
        yield tmp
        fsync(tmp)
        if keep is not None:
            os.chmod(tmp, keep)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Replace ``path`` with ``text`` atomically (see :func:`replacing`); returns the path."""
    with replacing(path) as tmp:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # the umask applies
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
    return Path(path)


@contextlib.contextmanager
def replacing_dir(folder: str | os.PathLike[str]) -> Iterator[Path]:
    """A fresh temporary folder beside ``folder`` for the block to fill; when the block ends without an
    error it takes the place of ``folder`` (the old one renamed aside, then removed), otherwise it is removed."""
    folder = Path(folder)
    _writable(folder, folder=True)
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = _temporary(folder)
    tmp.mkdir()
    try:
        yield tmp
        old = _temporary(folder, "old-")
        if folder.exists():
            os.rename(folder, old)
        os.rename(tmp, folder)
        shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise

"""The shipped names every file argument accepts (``paper:case_c``, :mod:`spacectl.files.shipped`): typer
callbacks that turn a name into the package's file, and the help text that says so."""

from __future__ import annotations

from pathlib import Path

from ..files.shipped import NAME_HELP, ShippedNameError, input_path
from .app import usage_error

__all__ = ["FILE_HELP", "shipped_path", "shipped_paths"]

FILE_HELP = f"a path or a shipped name, {NAME_HELP}"
"""What a file argument is, for the commands' help."""


def shipped_path(value: Path | None) -> Path | None:
    """A typer callback: a shipped name given for a file becomes the package's file (a bad one: one line, exit 2)."""
    if value is None:
        return None
    try:
        return input_path(value)
    except ShippedNameError as exc:
        raise usage_error(str(exc)) from None


def shipped_paths(values: list[Path] | None) -> list[Path] | None:
    """:func:`shipped_path` for an argument that takes several files."""
    return None if values is None else [p for p in map(shipped_path, values) if p is not None]

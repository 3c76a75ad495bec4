"""The files the package carries, wherever it is installed: the shipped scenarios, robots and sweeps (the
repository's ``scenarios/``) and the paper as spacectl reads it (the repository's ``docs/paper.md``).

Both sit in the package's data folder ``spacectl/_data/``, read through :mod:`importlib.resources`: a wheel
holds copies of them (package data), a checkout (and its editable install) symbolic links to the top-level
folders, so an edit of a shipped scenario is seen at once. Files that refer to each other (``extends:``, a
robot path, a sweep's ``scenario:``) do so by relative paths, which resolve inside the package as they do in
the checkout.

A shipped file has a name that every command accepts in place of a path: ``FOLDER:NAME`` is
``scenarios/FOLDER/NAME.yaml``, e.g. ``paper:case_c``, ``robots:paper_dual_arm``, ``sweeps:payload_mc``.
"""

from __future__ import annotations

import os
import re
import shutil
from importlib.resources import files
from pathlib import Path

from .fileio import replacing_dir

__all__ = [
    "NAME_HELP",
    "ShippedNameError",
    "copy_shipped",
    "data_root",
    "input_path",
    "is_shipped_name",
    "paper_text",
    "scenarios_root",
    "shipped_file",
    "shipped_files",
]

NAME_HELP = "FOLDER:NAME for the shipped scenarios/FOLDER/NAME.yaml, e.g. paper:case_c (spacectl examples lists them)"
"""How the commands' help says what a shipped name is."""

_NAME = re.compile(r"(?P<folder>[A-Za-z][\w-]+):(?P<stem>[^/\\]*)")
"""``FOLDER:NAME``: a folder of two characters or more (not a drive letter), no path separator."""


class ShippedNameError(ValueError):
    """A shipped name that names no shipped file; the message is one line that lists what there is."""


def data_root() -> Path:
    """The package's data folder, ``spacectl/_data`` (a zipped install, which has no such folder, is refused)."""
    root = files("spacectl") / "_data"
    if not isinstance(root, Path):
        raise RuntimeError(f"spacectl is installed as {root!r}: its shipped files need an installation on disk")
    return root


def scenarios_root() -> Path:
    """The shipped scenarios' folder: one subfolder per kind (paper, robots, diagnostics, sweeps, ...)."""
    return data_root() / "scenarios"


def paper_text() -> str:
    """The paper as spacectl reads it (``docs/paper.md``): the decoded parameters, conventions, gaps and choices."""
    return (data_root() / "paper.md").read_text(encoding="utf-8")


def shipped_files() -> dict[str, Path]:
    """Every shipped file by its name ``FOLDER:NAME``, in order of the names."""
    found = {f"{p.parent.name}:{p.stem}": p for p in scenarios_root().glob("*/*.yaml")}
    return dict(sorted(found.items()))


def is_shipped_name(text: str) -> bool:
    """Whether a command-line argument is a shipped name (``FOLDER:NAME``) rather than a path."""
    return _NAME.fullmatch(text) is not None


def shipped_file(name: str) -> Path:
    """The file of a shipped name (``paper:case_c`` or ``paper:case_c.yaml``); :class:`ShippedNameError`
    for a name that is not shipped, saying which folders, or which files of the folder, are."""
    match = _NAME.fullmatch(name)
    if match is None:
        raise ShippedNameError(f"{name}: not a shipped name (a name is {NAME_HELP})")
    folder, stem = match["folder"], match["stem"].removesuffix(".yaml")
    shipped = shipped_files()
    if f"{folder}:{stem}" in shipped:
        return shipped[f"{folder}:{stem}"]
    folders = sorted({key.split(":")[0] for key in shipped})
    if folder not in folders:
        raise ShippedNameError(f"{name}: no shipped folder {folder!r} (there are {', '.join(folders)})")
    stems = [key.split(":")[1] for key in shipped if key.startswith(f"{folder}:")]
    raise ShippedNameError(f"{name}: no shipped file {stem!r} in {folder} (it has {', '.join(stems)})")


def input_path(argument: str | os.PathLike[str]) -> Path:
    """A file argument as a path: a shipped name becomes its file in the package, any other text is a path."""
    text = os.fspath(argument)
    return shipped_file(text) if is_shipped_name(text) else Path(text)


def copy_shipped(destination: str | os.PathLike[str]) -> list[Path]:
    """Copy every shipped file into ``destination`` (which must not exist, or be empty), keeping the folders so
    that their relative references still resolve; the folder appears complete or not at all. Returns the
    copies. A ``destination`` that holds anything is a :class:`FileExistsError`."""
    destination = Path(destination)
    if destination.exists() and (not destination.is_dir() or any(destination.iterdir())):
        raise FileExistsError(f"{destination} exists and is not an empty folder: nothing was copied")
    shipped = shipped_files()
    with replacing_dir(destination) as tmp:
        for name, path in shipped.items():
            target = tmp / Path(*name.split(":")).with_suffix(".yaml")
            target.parent.mkdir(exist_ok=True)
            shutil.copyfile(path, target)  # the content only: a copy the user can edit, whatever the package's modes
    return [destination / Path(*name.split(":")).with_suffix(".yaml") for name in shipped]

"""Large JSON files read at C speed, strictly, with the line and column of any value found when a problem
needs it.

:func:`parse_json` parses with :mod:`json` (no node graph of positions is kept: a baseline of 100,000 runs
is hundreds of MB), refusing NaN and Infinity (as non-finite values the schema refuses where it expects
numbers, see :data:`NON_FINITE`), duplicate keys and syntax errors, each as a located problem. The
position of a value is found on demand by :meth:`JsonLocated.position`, which walks the text along the
value's path, skipping every other value with the C decoder: problems are rare, documents large.
"""

from __future__ import annotations

import json
import os
from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import Problem, SpacectlFileError

__all__ = ["NON_FINITE", "JsonLocated", "load_json", "parse_json", "read_head"]

_ROOT = "<root>"
_DECODER = json.JSONDecoder()
_WS = " \t\n\r"
NON_FINITE = "non-finite"
"""The message of a NaN or Infinity, which JSON has no number for (the value is read as the float)."""


def read_head(path: str | os.PathLike[str], size: int) -> bytes:
    """The first ``size`` bytes of a file (fewer if it is shorter); raises :class:`SpacectlFileError`."""
    shown = os.fspath(path)
    _check_file(Path(path), shown)
    try:
        with open(path, "rb") as fh:
            return fh.read(size)
    except OSError as exc:
        raise _fail(shown, (1, 1), f"cannot read file ({exc.strerror or exc})") from None


def load_json(path: str | os.PathLike[str], max_bytes: int) -> JsonLocated:
    """One JSON file of at most ``max_bytes`` whose top level is an object; raises :class:`SpacectlFileError`."""
    shown = os.fspath(path)
    _check_file(Path(path), shown)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(max_bytes + 1)
    except OSError as exc:
        raise _fail(shown, (1, 1), f"cannot read file ({exc.strerror or exc})") from None
    if len(raw) > max_bytes:
        raise _fail(shown, (1, 1), f"file too large (limit {_bytes_text(max_bytes)})")
    try:
        text = raw.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as exc:
        prefix = raw[: exc.start].decode("utf-8")
        raise _fail(shown, _text_pos(prefix, len(prefix)), f"not valid UTF-8 (byte 0x{raw[exc.start]:02x})") from None
    return parse_json(text, shown)


def parse_json(text: str, path: str = "<string>") -> JsonLocated:
    """Parse JSON text as :func:`load_json` does; ``path`` names it in problems."""
    duplicates: list[str] = []

    def pairs(items: list[tuple[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in items:
            if key in out:
                duplicates.append(key)
            else:
                out[key] = value
        return out

    try:
        data = json.loads(text, object_pairs_hook=pairs, parse_constant=float)
    except json.JSONDecodeError as exc:
        raise _fail(path, (exc.lineno, exc.colno), f"invalid JSON: {exc.msg}") from None
    except RecursionError:
        raise _fail(path, (1, 1), "invalid JSON: nested too deeply") from None
    located = JsonLocated(data, text)
    if duplicates:
        pos, where = _first_duplicate(text)
        raise SpacectlFileError([Problem(path, *_text_pos(text, pos), where, "duplicate key")])
    if not isinstance(data, dict):
        raise _fail(path, located.position(()), "the document must be a JSON object")
    return located


@dataclass(frozen=True)
class JsonLocated:
    """Data parsed from JSON and its text, where :meth:`position` finds any value."""

    data: Any
    text: str

    def position(self, loc: Sequence[Hashable], *, key: bool = False) -> tuple[int, int]:
        """1-based (line, column) of the value at ``loc`` (of its key if ``key``); the deepest existing
        ancestor's for a location that does not exist (a missing field: the object that lacks it)."""
        return _text_pos(self.text, _offset(self.text, loc, key))


def _offset(text: str, loc: Sequence[Hashable], key: bool) -> int:
    i = _skip_ws(text, 0)
    for depth, part in enumerate(loc):
        if i >= len(text) or text[i] not in "{[":
            break
        found = _child(text, i, part)
        if found is None:
            break
        key_at, i = found
        if key and depth == len(loc) - 1 and key_at is not None:
            return key_at
    return i


def _child(text: str, i: int, part: Hashable) -> tuple[int | None, int] | None:
    """(offset of the key, offset of the value) of ``part`` in the object or array starting at ``i``."""
    is_object = text[i] == "{"
    i = _skip_ws(text, i + 1)
    index = 0
    while i < len(text) and text[i] not in "}]":
        key_at = None
        if is_object:
            key_at = i
            name, i = _DECODER.raw_decode(text, i)
            i = _skip_ws(text, _skip_ws(text, i) + 1)  # past the colon
            hit = name == part
        else:
            hit = index == part
        if hit:
            return key_at, i
        _, i = _DECODER.raw_decode(text, i)
        i = _skip_ws(text, i)
        if i < len(text) and text[i] == ",":
            i = _skip_ws(text, i + 1)
        index += 1
    return None


def _first_duplicate(text: str) -> tuple[int, str]:
    """Offset and dotted location of the first repeated key (a walk in Python, only on that error; values
    without an object inside are skipped with the C decoder)."""

    def walk(i: int, loc: tuple[str, ...]) -> tuple[int, str] | None:
        if text[i] not in "{[":
            return None
        value, _ = _DECODER.raw_decode(text, i)
        if not _has_object(value):
            return None
        is_object, seen, index = text[i] == "{", set(), 0
        i = _skip_ws(text, i + 1)
        while text[i] not in "}]":
            part = str(index)
            if is_object:
                key_at = i
                part, i = _DECODER.raw_decode(text, i)
                if part in seen:
                    return key_at, ".".join((*loc, part))
                seen.add(part)
                i = _skip_ws(text, _skip_ws(text, i) + 1)
            found = walk(i, (*loc, part))
            if found is not None:
                return found
            _, i = _DECODER.raw_decode(text, i)
            i = _skip_ws(text, i)
            if text[i] == ",":
                i = _skip_ws(text, i + 1)
            index += 1
        return None

    return walk(_skip_ws(text, 0), ()) or (0, _ROOT)


def _has_object(value: Any) -> bool:
    if isinstance(value, dict):
        return True
    return isinstance(value, list) and any(isinstance(v, dict | list) and _has_object(v) for v in value)


def _skip_ws(text: str, i: int) -> int:
    while i < len(text) and text[i] in _WS:
        i += 1
    return i


def _text_pos(text: str, offset: int) -> tuple[int, int]:
    line = text.count("\n", 0, offset) + 1
    return line, offset - text.rfind("\n", 0, offset)


def _check_file(path: Path, shown: str) -> None:
    if not path.is_file():
        reason = "file not found (it is a directory)" if path.is_dir() else "file not found"
        if path.exists() and not path.is_dir():
            reason = "not a regular file"
        raise _fail(shown, (1, 1), reason)


def _bytes_text(n: int) -> str:
    return f"{n / 2**20:.0f} MiB" if n >= 2**20 else f"{n} bytes"


def _fail(path: str, pos: tuple[int, int], message: str) -> SpacectlFileError:
    return SpacectlFileError([Problem(path, *pos, _ROOT, message)])

"""Problems in input files, reported as ``file:line:column: field: message``, all of them at once."""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any, Protocol, TypeVar

from pydantic import BaseModel, TypeAdapter, ValidationError

if TYPE_CHECKING:
    from pydantic_core import ErrorDetails

__all__ = [
    "FILE_MARKERS",
    "Positioned",
    "Problem",
    "SpacectlFileError",
    "Where",
    "check_data",
    "error_locations",
    "exception_line",
    "expect_kind",
    "file_kind",
    "located_where",
    "one_line",
    "problem_at",
    "validate_data",
    "validate_model",
]

ModelT = TypeVar("ModelT", bound=BaseModel)


class Positioned(Protocol):
    """A loaded document and where each of its values is written (:class:`spacectl.files.yamlio.Located` is one)."""

    @property
    def data(self) -> Any: ...

    def position(self, loc: Sequence[Hashable], *, key: bool = False) -> tuple[int, int]:
        """1-based (line, column) of the value at ``loc`` (of its key if ``key``)."""
        ...


Where = Callable[[tuple[Hashable, ...], bool], tuple[str, int, int]]
"""Where a location of a document is written: ``where(loc, key) -> (file, line, column)`` of the value at
``loc`` (of its key if ``key``). One file's :class:`Positioned`, or a chain of files merged by ``extends:``."""

_ROOT = "<root>"
_KEY = "[key]"
_MISSING = {
    "missing",
    "missing_argument",
    "missing_keyword_only_argument",
    "missing_positional_only_argument",
}
_TAG_ERRORS = {"union_tag_invalid", "union_tag_not_found"}
_ON_KEY = {"extra_forbidden", "unexpected_keyword_argument"}  # errors about a key itself, not its value
_COMPARISONS = {
    "greater_than": ("gt", "greater than"),
    "greater_than_equal": ("ge", "at least"),
    "less_than": ("lt", "less than"),
    "less_than_equal": ("le", "at most"),
}
_TYPES = {
    "float_type": "must be a number",
    "float_parsing": "must be a number",
    "int_type": "must be an integer",
    "int_parsing": "must be an integer",
    "int_from_float": "must be a whole number",
    "bool_type": "must be true or false",
    "bool_parsing": "must be true or false",
    "string_type": "must be a string",
    "list_type": "must be a list",
    "tuple_type": "must be a list",
    "dict_type": "must be a mapping",
    "model_type": "must be a mapping",
    "model_attributes_type": "must be a mapping",
    "finite_number": "must be a finite number",
    "none_required": "must be empty (null)",
}


_CONTROL = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029]")


def one_line(text: str) -> str:
    """``text`` with control characters and line breaks escaped as Python writes them (``\\n``, ``\\x00``),
    so that a message is one line on a terminal and in a log whatever a file or a field name holds."""
    return _CONTROL.sub(lambda m: m.group().encode("unicode_escape").decode("ascii"), text)


def exception_line(exc: BaseException) -> str:
    """An unexpected error as one line: ``Type: message`` (whitespace folded, control characters escaped)."""
    return f"{type(exc).__name__}: {one_line(' '.join(str(exc).split())) or 'no details'}"


@dataclass
class Problem:
    """One problem, at a 1-based line and column of a file; ``field`` is the dotted location."""

    path: str
    line: int
    column: int
    field: str
    message: str

    def __str__(self) -> str:
        return one_line(f"{self.path}:{self.line}:{self.column}: {self.field}: {self.message}")


class SpacectlFileError(Exception):
    """An input file has problems; holds every one of them, ``str()`` gives one line per problem."""

    def __init__(self, problems: Sequence[Problem]) -> None:
        self.problems = list(problems)
        super().__init__(self.problems)

    def __str__(self) -> str:
        return "\n".join(str(p) for p in self.problems)


def validate_model(model_cls: type[ModelT], located: Positioned, path: str | os.PathLike[str]) -> ModelT:
    """Validate ``located.data`` as ``model_cls``, then run its ``semantic_problems()`` if it has one.

    Raises :class:`SpacectlFileError` listing every problem, each at the line of the offending value.
    """
    return validate_data(model_cls, located.data, located_where(located, path))


def validate_data(model_cls: type[ModelT], data: Any, where: Where) -> ModelT:
    """:func:`validate_model` for data whose locations ``where`` knows (possibly spread over several files)."""
    model, problems = check_data(model_cls, data, where)
    if problems or model is None:
        raise SpacectlFileError(problems)
    return model


def check_data(model_cls: type[ModelT], data: Any, where: Where) -> tuple[ModelT | None, list[Problem]]:
    """Every problem of ``data`` as ``model_cls`` in one pass, and the model of what is sound in it.

    An unknown field stops no other check: it is reported and left out, and the rest is validated again,
    down to ``semantic_problems()``. Where other problems remain, the model holds the top-level fields
    that are sound and None for the others (:func:`_partial`), so that the checks of a later stage can run
    on those; it is None if nothing is sound.
    """
    problems: list[Problem] = []
    try:
        model = model_cls.model_validate(data)
    except ValidationError as exc:
        problems = _from_pydantic(exc, data, where)
        sound = _without_unknown_fields(exc, data)
        try:
            model = model_cls.model_validate(sound)
        except ValidationError as again:
            return _partial(model_cls, sound, again), _tidy(problems)
    semantic = getattr(model, "semantic_problems", None)
    if callable(semantic):
        problems += [problem_at(where, tuple(loc), message) for loc, message in semantic()]
    return model, _tidy(problems)


def _without_unknown_fields(exc: ValidationError, data: Any) -> Any:
    """A copy of ``data`` without the unknown fields ``exc`` reports."""
    data = _copy(data)
    for err in exc.errors(include_url=False):
        if err["type"] in _ON_KEY:
            loc, _ = _user_loc(err["loc"], data, err["type"])
            parent = data
            for part in loc[:-1]:
                parent = parent[part]
            if loc and isinstance(parent, dict):
                parent.pop(loc[-1], None)
    return data


def _copy(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _copy(v) for k, v in data.items()}
    return [_copy(v) for v in data] if isinstance(data, list) else data


def _partial(model_cls: type[ModelT], data: Any, exc: ValidationError) -> ModelT | None:
    """``model_cls`` built (unvalidated) from the top-level fields of ``data`` that validate, the others None."""
    if not isinstance(data, dict):
        return None
    broken = {err["loc"][0] if err["loc"] else None for err in exc.errors(include_url=False)}
    if None in broken:  # the document as a whole failed (a model validator)
        return None
    strict = model_cls.model_config.get("strict")
    values: dict[str, Any] = {}
    for name, info in model_cls.model_fields.items():
        key = info.alias or name
        if key in broken:
            values[name] = None
        elif key in data:
            annotation = Annotated[(info.annotation, *info.metadata)] if info.metadata else info.annotation
            try:
                values[name] = TypeAdapter(annotation).validate_python(data[key], strict=strict)
            except ValidationError:  # not sound on its own after all: leave it out too
                values[name] = None
        else:
            values[name] = info.get_default(call_default_factory=True)
    return model_cls.model_construct(**values)


def located_where(located: Positioned, path: str | os.PathLike[str]) -> Where:
    """The :data:`Where` of one loaded file."""
    shown = os.fspath(path)

    def where(loc: tuple[Hashable, ...], key: bool) -> tuple[str, int, int]:
        return (shown, *located.position(loc, key=key))

    return where


# -- file kinds --------------------------------------------------------------------------------------

FILE_MARKERS: dict[str, frozenset[str]] = {
    "sweep": frozenset({"grid", "draws", "scenario"}),  # before scenario: a sweep names controllers too
    "scenario": frozenset({"controllers", "trajectory", "extends"}),
    "robot": frozenset({"base", "arms"}),
}
"""Top-level keys that identify a file's kind, in detection order (any one of them is enough)."""


def file_kind(data: Any) -> str | None:
    """The kind of a loaded document by its top-level keys (see :data:`FILE_MARKERS`), None if unknown."""
    keys = set(data) if isinstance(data, dict) else set()
    return next((kind for kind, markers in FILE_MARKERS.items() if keys & markers), None)


def expect_kind(located: Positioned, path: str | os.PathLike[str], expected: str) -> None:
    """Raise one problem if ``located`` is a file of another known kind (a robot file given as a scenario,
    say), rather than the list of what the expected kind misses."""
    kind = file_kind(located.data)
    if kind is None or kind == expected:
        return
    markers = ", ".join(sorted(FILE_MARKERS[kind] & set(located.data)))
    message = f"this is a {kind} file (it has {markers}), not a {expected} file"
    robot = located.data.get("robot")
    if kind == "scenario" and isinstance(robot, str):
        message += f": its robot file is {robot!r}"
    elif kind == "robot":
        message += ": a scenario names its robot file in 'robot:'"
    raise SpacectlFileError([Problem(os.fspath(path), *located.position(()), _ROOT, message)])


# -- pydantic errors -> problems ---------------------------------------------------------------------


def error_locations(exc: ValidationError, data: Any) -> list[tuple[tuple[Hashable, ...], str]]:
    """(user location, short message) of every error in ``exc``, locations relative to ``data``."""
    return [(loc, message) for loc, message, _ in _user_errors(exc, data)]


def _from_pydantic(exc: ValidationError, data: Any, where: Where) -> list[Problem]:
    return [problem_at(where, loc, message, key=key) for loc, message, key in _user_errors(exc, data)]


def _user_errors(exc: ValidationError, data: Any) -> list[tuple[tuple[Hashable, ...], str, bool]]:
    """(user location, message, whether it is about the key) of each error, union noise merged.

    A value that fits no member of a union (``float | list[float]``) gives one type error per member:
    they become one message ("must be a number or a list (got true)"), or none where the value had a
    member's shape and failed inside it (then the errors inside say what is wrong).
    """
    out: list[tuple[tuple[Hashable, ...], str, bool]] = []
    mismatches: dict[tuple[Hashable, ...], list[ErrorDetails]] = {}
    for err in exc.errors(include_url=False):
        loc, on_key = _user_loc(err["loc"], data, err["type"])
        if err["type"] in _TYPES and not on_key and len(err["loc"]) > len(loc):
            mismatches.setdefault(loc, []).append(err)
            continue
        if err["type"] in _TAG_ERRORS:  # a tagged union's tag field is wrong or absent: point at that field
            tag_field = str((err.get("ctx") or {}).get("discriminator", "")).strip("'")
            if tag_field.isidentifier():
                loc = (*loc, tag_field)
        message = f"invalid key: {_message(err)}" if on_key else _message(err)
        out.append((loc, message, on_key or err["type"] in _ON_KEY))
    reported = {loc for loc, _, _ in out}
    for loc, errs in mismatches.items():
        inside = [other for other in (*reported, *mismatches) if other[: len(loc)] == loc and other != loc]
        if loc not in reported and not inside:
            out.append((loc, _type_message([e["type"] for e in errs], errs[0].get("input")), False))
    return out


def _user_loc(loc: Sequence[int | str], data: Any, error_type: str) -> tuple[tuple[Hashable, ...], bool]:
    """The user's path in ``loc``, whether the error is about a mapping key.

    pydantic adds entries of its own (union members such as ``function-after[...]``, tagged-union tags,
    ``[key]``); keep only entries that exist in the data, plus the name of a missing field at the end.
    """
    kept: list[Hashable] = []
    for i, part in enumerate(loc):
        if part == _KEY:
            return tuple(kept), True
        if _has(data, part):
            data = data[part]
            kept.append(part)
        elif error_type in _MISSING and i == len(loc) - 1 and isinstance(data, dict):
            kept.append(part)  # the missing field itself
    return tuple(kept), False


def _has(data: Any, part: int | str) -> bool:
    if isinstance(data, dict):
        return part in data
    return isinstance(data, list) and isinstance(part, int) and 0 <= part < len(data)


def _message(err: ErrorDetails) -> str:
    kind, ctx, value = err["type"], err.get("ctx") or {}, err.get("input")
    if kind in _MISSING or kind == "union_tag_not_found":
        return "missing required field"
    if kind == "union_tag_invalid":
        return f"must be one of {ctx.get('expected_tags')} (got {_short(ctx.get('tag'))})"
    if kind in _ON_KEY:
        return "unknown field"
    if kind in _COMPARISONS:
        if isinstance(value, float) and not math.isfinite(value):
            return "must be a finite number"
        name, words = _COMPARISONS[kind]
        return f"must be {words} {_number(ctx.get(name))} (got {_short(value)})"
    if kind in {"too_short", "too_long"}:
        return _length_message(kind, ctx)
    if kind in {"string_too_short", "string_too_long"}:
        bound = ctx.get("min_length" if kind == "string_too_short" else "max_length")
        if kind == "string_too_short" and bound == 1:
            return "must not be empty"
        return f"must be {'at least' if kind == 'string_too_short' else 'at most'} {bound} characters long"
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected')} (got {_short(value)})"
    if kind == "enum":
        return f"must be one of {ctx.get('expected')} (got {_short(value)})"
    if kind == "string_pattern_mismatch":
        return f"must match the pattern {ctx.get('pattern')!r} (got {_short(value)})"
    if kind in _TYPES:
        return _type_message([kind], value)
    return _strip_prefix(err["msg"])


_NUMERIC = {"float_type", "float_parsing", "int_type", "int_parsing", "finite_number"}


def _is_number_text(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _type_message(kinds: list[str], value: Any) -> str:
    """The message for a value of the wrong type, "must be X or Y (got v)"; strict numbers say why text or
    true is refused."""
    words = " or ".join(dict.fromkeys(_TYPES[k].removeprefix("must be ") for k in kinds))
    if any(k in _NUMERIC for k in kinds):
        if isinstance(value, bool):
            return f"must be {words}, not true or false (got {_short(value)})"
        if isinstance(value, str):
            hint = ": write numbers without quotes" if _is_number_text(value) else ""
            return f"must be {words}, not text (got {_short(value)}{hint})"
    return f"must be {words} (got {_short(value)})"


def _length_message(kind: str, ctx: dict[str, Any]) -> str:
    things = "entry" if str(ctx.get("field_type", "")).lower() == "dictionary" else "item"
    if kind == "too_short":
        bound, words = ctx.get("min_length", 0), "at least"
        if bound == 1:
            return f"must have at least one {things}"
    else:
        bound, words = ctx.get("max_length", 0), "at most"
    plural = "entries" if things == "entry" else "items"
    count = ctx.get("actual_length")
    got = "" if count is None else f" (got {count})"
    return f"must have {words} {bound} {things if bound == 1 else plural}{got}"


def _strip_prefix(msg: str) -> str:
    for prefix in ("Value error, ", "Assertion failed, "):
        msg = msg.removeprefix(prefix)
    if msg.startswith("Input should be "):
        return "must be " + msg.removeprefix("Input should be ")
    return msg[:1].lower() + msg[1:] if msg[1:2].islower() else msg


def _number(x: Any) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def _short(value: Any) -> str:
    """A compact rendering of an offending input, never a whole sub-document."""
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    text = repr(value) if isinstance(value, str) else str(value)
    return text if len(text) <= 40 else text[:37] + "..."


# -- common ------------------------------------------------------------------------------------------


def problem_at(where: Where, loc: tuple[Hashable, ...], message: str, *, key: bool = False) -> Problem:
    """A problem with the value at ``loc`` (with its key if ``key``), placed by ``where``."""
    path, line, column = where(loc, key)
    field = ".".join(str(part) for part in loc) if loc else _ROOT
    return Problem(path, line, column, field, message)


def _tidy(problems: list[Problem]) -> list[Problem]:
    """Drop exact duplicates (union branches can repeat an error) and sort by position (files keep their order)."""
    unique = {(p.path, p.line, p.column, p.field, p.message): p for p in problems}
    files = {path: i for i, path in enumerate(dict.fromkeys(p.path for p in problems))}
    return sorted(unique.values(), key=lambda p: (files[p.path], p.line, p.column))

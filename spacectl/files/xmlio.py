"""Safe XML reading that remembers the line and column of every element (URDF and MJCF robot files).

The file is parsed with the standard library's expat (``xml.parsers.expat``) into a small tree of
:class:`Element` (tag, attributes, children, text, 1-based line and column), the subset of ElementTree's
interface that reading a robot file needs (``get``, ``find``, ``findall``, ``iter``). What makes XML
dangerous is refused before it can cost anything: a document type declaration with entity declarations
(the billion laughs), a DOCTYPE naming an external DTD, external entities (never fetched: no DTD, no
file, no URL is ever opened), more than
:data:`MAX_FILE_BYTES` bytes, :data:`MAX_ELEMENTS` elements or :data:`MAX_DEPTH` levels of nesting. A
syntax error is a located :class:`~spacectl.files.errors.Problem`, so the CLI prints ``file:line:col``
and exits 2.

Why not lxml, urdfdom or yourdfpy: urdfdom (the ROS reader, also inside Pinocchio) refuses files found in
the wild (a revolute joint without ``<limit>``) and its errors carry no line; lxml and yourdfpy are extra
compiled or heavy dependencies for what is here a few hundred elements read once, and neither keeps the
position of every element for the messages. A URDF or an MJCF file is small, and ElementTree-like
reading with lines is all that is needed.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat

from .errors import Problem, SpacectlFileError

__all__ = [
    "MAX_DEPTH",
    "MAX_ELEMENTS",
    "MAX_FILE_BYTES",
    "Element",
    "load_xml",
    "parse_xml_bytes",
]

MAX_FILE_BYTES = 16 * 1024 * 1024  # a robot file is tens of kB; a mesh is never inlined in one
MAX_ELEMENTS = 200_000
MAX_DEPTH = 100

_ROOT = "<root>"


@dataclass(eq=False)
class Element:
    """One XML element: ``tag``, ``attrib``, ``children`` in document order, the text directly inside it
    (stripped), and the 1-based ``line`` and ``column`` of its start tag."""

    tag: str
    attrib: dict[str, str]
    line: int
    column: int
    children: list[Element] = field(default_factory=list)
    text: str = ""

    def get(self, name: str, default: str | None = None) -> str | None:
        """The attribute ``name``, or ``default``."""
        return self.attrib.get(name, default)

    def find(self, tag: str) -> Element | None:
        """The first child named ``tag``, or None."""
        return next((c for c in self.children if c.tag == tag), None)

    def findall(self, tag: str) -> list[Element]:
        """Every child named ``tag``, in document order."""
        return [c for c in self.children if c.tag == tag]

    def iter(self, tag: str | None = None) -> Iterator[Element]:
        """This element and every element below it (named ``tag`` if given), depth first, in document order."""
        stack = [self]
        while stack:
            element = stack.pop()
            if tag is None or element.tag == tag:
                yield element
            stack.extend(reversed(element.children))

    def __iter__(self) -> Iterator[Element]:
        return iter(self.children)

    def __len__(self) -> int:
        return len(self.children)


class _RefusedError(Exception):
    """Raised from an expat handler: the document uses something refused (entities, too many elements)."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


def load_xml(path: str | os.PathLike[str]) -> Element:
    """The root element of the XML file at ``path``; :class:`SpacectlFileError` (one located problem) if it
    cannot be read, is larger than :data:`MAX_FILE_BYTES`, or is not well-formed safe XML."""
    shown = os.fspath(path)
    try:
        with Path(path).open("rb") as stream:
            data = stream.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise SpacectlFileError([Problem(shown, 1, 1, _ROOT, f"cannot read the file: {exc.strerror or exc}")]) from None
    return parse_xml_bytes(data, shown)


def parse_xml_bytes(data: bytes, path: str) -> Element:
    """The root element of the XML document ``data`` (``path`` names it in problems)."""
    if len(data) > MAX_FILE_BYTES:
        message = f"the file is larger than {MAX_FILE_BYTES // (1024 * 1024)} MB: not a robot file"
        raise SpacectlFileError([Problem(path, 1, 1, _ROOT, message)])
    parser = expat.ParserCreate()
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    stack: list[Element] = []
    texts: list[list[str]] = []
    roots: list[Element] = []
    count = 0

    def start(tag: str, attrib: dict[str, str]) -> None:
        nonlocal count
        count += 1
        if count > MAX_ELEMENTS:
            raise _RefusedError(f"more than {MAX_ELEMENTS} elements: not a robot file")
        if len(stack) >= MAX_DEPTH:
            raise _RefusedError(f"elements nested more than {MAX_DEPTH} deep")
        element = Element(tag, dict(attrib), parser.CurrentLineNumber, parser.CurrentColumnNumber + 1)
        (stack[-1].children if stack else roots).append(element)
        stack.append(element)
        texts.append([])

    def end(tag: str) -> None:
        stack.pop().text = "".join(texts.pop()).strip()

    def characters(text: str) -> None:
        if texts:
            texts[-1].append(text)

    def entity_declaration(*_: object) -> None:
        raise _RefusedError("entity declarations are refused (they can expand without bound)")

    def external_entity(*_: object) -> int:
        raise _RefusedError("external entities are refused: nothing outside the file is read")

    def doctype(name: str, system_id: str | None, public_id: str | None, _internal: int) -> None:
        if system_id or public_id:  # its entities would be silently empty in attributes
            raise _RefusedError(f"a DOCTYPE naming an external DTD ({system_id or public_id}) is refused: remove it")

    def skipped_entity(name: str, *_: object) -> None:
        raise _RefusedError(f"entity &{name}; is not defined in the file (external definitions are never read)")

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = characters
    parser.EntityDeclHandler = entity_declaration
    parser.UnparsedEntityDeclHandler = entity_declaration
    parser.ExternalEntityRefHandler = external_entity
    parser.SkippedEntityHandler = skipped_entity
    parser.StartDoctypeDeclHandler = doctype
    try:
        parser.Parse(data, True)
    except _RefusedError as exc:
        line, column = parser.CurrentLineNumber, parser.CurrentColumnNumber + 1
        raise SpacectlFileError([Problem(path, line, column, _ROOT, exc.message)]) from None
    except expat.ExpatError as exc:
        message = f"not well-formed XML: {expat.ErrorString(exc.code)}"
        raise SpacectlFileError([Problem(path, exc.lineno, exc.offset + 1, _ROOT, message)]) from None
    except RecursionError:  # pragma: no cover - MAX_DEPTH stops nesting long before
        raise SpacectlFileError([Problem(path, 1, 1, _ROOT, "elements nested too deep")]) from None
    if not roots:  # pragma: no cover - expat reports "no element found" first
        raise SpacectlFileError([Problem(path, 1, 1, _ROOT, "the file has no XML element")])
    return roots[0]

"""spacectl.files.xmlio: safe XML reading with the line and column of every element."""

from __future__ import annotations

from pathlib import Path

import pytest

from spacectl.files import xmlio
from spacectl.files.errors import SpacectlFileError
from spacectl.files.xmlio import load_xml, parse_xml_bytes


def problems(data: bytes) -> list[str]:
    """The problems parse_xml_bytes reports, as 'line:column: field: message'."""
    with pytest.raises(SpacectlFileError) as info:
        parse_xml_bytes(data, "f.xml")
    return [str(p).removeprefix("f.xml:") for p in info.value.problems]


def test_elements_lines_columns_text() -> None:
    root = parse_xml_bytes(
        b'<?xml version="1.0"?>\n<robot name="r">\n  <link name="a"><mass value="2"/></link>\n'
        b"  <!-- c -->\n <joint name='j' type=\"fixed\"> t </joint>\n</robot>\n",
        "f.xml",
    )
    assert root.tag == "robot" and root.get("name") == "r" and (root.line, root.column) == (2, 1)
    assert [(e.tag, e.line, e.column) for e in root.iter()] == [
        ("robot", 2, 1),
        ("link", 3, 3),
        ("mass", 3, 18),
        ("joint", 5, 2),
    ]
    assert root.find("joint").text == "t" and root.find("joint").get("type") == "fixed"
    assert root.find("nothing") is None and root.get("nothing", "d") == "d"
    assert [e.tag for e in root.findall("link")] == ["link"] and len(root) == 2
    assert [e.get("value") for e in root.iter("mass")] == ["2"]


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        (b"<a>\n <b></a>", "2:7: <root>: not well-formed XML: mismatched tag"),
        (b"", "1:1: <root>: not well-formed XML: no element found"),
        (b"<a>&x;</a>", "1:4: <root>: not well-formed XML: undefined entity"),
        (b'<!DOCTYPE a [<!ENTITY x "yy">]>\n<a>&x;</a>', "1:25: <root>: entity declarations are refused"),
        (b'<!DOCTYPE a [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n<a>&x;</a>', "entity declarations are refused"),
        (b'<!DOCTYPE a SYSTEM "http://example.com/a.dtd">\n<a b="&x;"/>', "external DTD"),
    ],
)
def test_refused_documents_are_one_located_problem(data: bytes, expected: str) -> None:
    (problem,) = problems(data)
    assert expected in problem


def test_limits(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    (deep,) = problems(b"<a>" * (xmlio.MAX_DEPTH + 1) + b"</a>" * (xmlio.MAX_DEPTH + 1))
    assert "nested more than" in deep
    monkeypatch.setattr(xmlio, "MAX_ELEMENTS", 10)
    (many,) = problems(b"<a>" + b"<b/>" * 10 + b"</a>")
    assert "more than 10 elements" in many
    monkeypatch.setattr(xmlio, "MAX_FILE_BYTES", 100)
    big = tmp_path / "big.xml"
    big.write_bytes(b"<a>" + b" " * 100 + b"</a>")
    with pytest.raises(SpacectlFileError, match=r"big.xml:1:1: <root>: the file is larger than"):
        load_xml(big)


def test_unreadable_file(tmp_path: Path) -> None:
    with pytest.raises(SpacectlFileError, match="cannot read the file"):
        load_xml(tmp_path / "missing.xml")

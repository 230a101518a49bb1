"""Careful XML parsing and writing shared by the GPX and KML modules.

:mod:`xml.etree.ElementTree` never fetches external entities, but it does expand
internal ones (the "billion laughs" attack). Route files have no business
declaring either, so a first pass with a bare expat parser rejects any DOCTYPE or
ENTITY declaration (what ``defusedxml`` does), then ElementTree builds the tree.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from xml.parsers import expat

from aheadcover.errors import FileFormatError
from aheadcover.io.inputs import read_input_bytes


class _Forbidden(Exception):
    pass


def _forbid(*_args: object) -> None:
    raise _Forbidden


def parse_xml_file(path: Path, what: str) -> ET.Element:
    """Parse ``path`` safely and return its root element.

    Raises :class:`FileFormatError` for a missing or unreadable file, malformed
    XML, or any DOCTYPE/ENTITY declaration.
    """
    data = read_input_bytes(path, what)
    if not data.strip():
        raise FileFormatError(f"{path}: empty {what} file")
    check = expat.ParserCreate()
    check.StartDoctypeDeclHandler = _forbid
    check.EntityDeclHandler = _forbid
    check.ExternalEntityRefHandler = _forbid  # type: ignore[assignment]
    try:
        check.Parse(data, True)
    except _Forbidden:
        raise FileFormatError(f"{path}: DOCTYPE/ENTITY declarations are not accepted in "
                              f"{what} files") from None
    except expat.ExpatError as exc:
        raise FileFormatError(f"{path} is not well-formed XML: "
                              f"{expat.ErrorString(exc.code)} at line {exc.lineno}") from None
    except (LookupError, ValueError) as exc:  # e.g. <?xml encoding="nan-8"?>
        raise FileFormatError(f"{path} is not readable XML: {exc}") from None
    try:
        return ET.fromstring(data)
    except (ET.ParseError, LookupError, ValueError) as exc:  # pragma: no cover - expat accepted it
        raise FileFormatError(f"{path} is not well-formed XML: {exc}") from None


def local_name(tag: str) -> str:
    """``'{namespace}name'`` → ``'name'``."""
    return tag.rsplit("}", 1)[-1]


def iter_local(root: ET.Element, name: str) -> list[ET.Element]:
    """All descendants (document order) whose local tag name is ``name``."""
    return [e for e in root.iter() if isinstance(e.tag, str) and local_name(e.tag) == name]


def serialise(root: ET.Element) -> str:
    """Indented XML text with an XML declaration."""
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") \
        + "\n"

"""Safe XML reading for the importers: a small element tree with the line and column of
every element, built from expat's events.

No document type declarations (so no entity expansion of any kind, internal or external),
file size, nesting depth and element count limits. Every failure is a located
:class:`~linkc.errors.SourceError`.
"""

from __future__ import annotations

import os
import xml.parsers.expat as expat
from collections.abc import Iterator
from dataclasses import dataclass, field

from linkc.errors import Location, SourceError

MAX_XML_BYTES = 32 * 1024 * 1024
MAX_DEPTH = 256
MAX_ELEMENTS = 1_000_000


@dataclass
class Element:
    """One XML element: ``tag``, attributes (in document order), children, text, and
    where its start tag is."""

    tag: str
    attrib: dict[str, str]
    location: Location
    children: list[Element] = field(default_factory=list)
    text: str = ""

    def find(self, tag: str) -> Element | None:
        return next((c for c in self.children if c.tag == tag), None)

    def findall(self, tag: str) -> list[Element]:
        return [c for c in self.children if c.tag == tag]

    def get(self, name: str, default: str | None = None) -> str | None:
        return self.attrib.get(name, default)

    def iter(self, tag: str | None = None) -> Iterator[Element]:
        if tag is None or self.tag == tag:
            yield self
        for c in self.children:
            yield from c.iter(tag)


class _Builder:
    def __init__(self, name: str, parser: expat.XMLParserType) -> None:
        self.name, self.parser = name, parser
        self.stack: list[Element] = []
        self.root: Element | None = None
        self.count = 0

    def here(self) -> Location:
        return Location(self.name, self.parser.CurrentLineNumber,
                        self.parser.CurrentColumnNumber + 1)

    def start(self, tag: str, attrs: dict[str, str]) -> None:
        self.count += 1
        if self.count > MAX_ELEMENTS:
            raise SourceError(f"more than {MAX_ELEMENTS} XML elements", self.here())
        if len(self.stack) >= MAX_DEPTH:
            raise SourceError(f"XML nested deeper than {MAX_DEPTH} levels", self.here())
        element = Element(tag, dict(attrs), self.here())
        if self.stack:
            self.stack[-1].children.append(element)
        else:
            self.root = element
        self.stack.append(element)

    def end(self, tag: str) -> None:
        self.stack.pop()

    def data(self, text: str) -> None:
        if self.stack:
            self.stack[-1].text += text

    def doctype(self, *args: object) -> None:
        raise SourceError("XML document type declarations (DOCTYPE, entities) are not "
                          "accepted", self.here())


def parse_xml_text(data: bytes | str, name: str) -> Element:
    """The root element of the XML document ``data`` (``name``: its display path)."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    if len(raw) > MAX_XML_BYTES:
        raise SourceError(f"file is larger than the limit of {MAX_XML_BYTES // 2**20} MiB",
                          Location(name, 1, 1))
    parser = expat.ParserCreate()
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    builder = _Builder(name, parser)
    parser.StartElementHandler = builder.start
    parser.EndElementHandler = builder.end
    parser.CharacterDataHandler = builder.data
    parser.StartDoctypeDeclHandler = builder.doctype
    parser.EntityDeclHandler = builder.doctype
    parser.ExternalEntityRefHandler = builder.doctype
    parser.ordered_attributes = False
    try:
        parser.Parse(raw, True)
    except expat.ExpatError as exc:
        raise SourceError(f"not well-formed XML: {expat.ErrorString(exc.code)}",
                          Location(name, exc.lineno, exc.offset + 1)) from None
    if builder.root is None:  # pragma: no cover - expat reports an empty document
        raise SourceError("the file holds no XML element", Location(name, 1, 1))
    return builder.root


def parse_xml_file(path: str | os.PathLike[str]) -> Element:
    """The root element of the XML file at ``path``."""
    name = os.fspath(path)
    try:
        size = os.stat(name).st_size
        if size > MAX_XML_BYTES:
            raise SourceError(f"file is larger than the limit of {MAX_XML_BYTES // 2**20} "
                              "MiB", Location(name, 1, 1))
        with open(name, "rb") as handle:
            data = handle.read(MAX_XML_BYTES + 1)
    except OSError as exc:
        raise SourceError(f"cannot read {name}: {exc.strerror or exc}", Location(name)) from None
    return parse_xml_text(data, name)

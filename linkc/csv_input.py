"""Tables read from CSV files given on the command line (``pose --sets``, ``synth --points``).

The file is read as a regular file only (never blocks on a FIFO or a device, issue 15), at
most :data:`MAX_BYTES`, UTF-8. Blank lines and lines starting with ``#`` are skipped; the
first remaining line is the header naming the columns; every cell is a linkc expression
(``30deg``, ``l1/2``), evaluated by linkc's own parser, never by Python. Errors are located
``FILE:LINE:COLUMN``.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping
from dataclasses import dataclass

from linkc.errors import LinkcError, Location, SourceError, quote

#: the largest CSV input read (bytes)
MAX_BYTES = 64 * 1024 * 1024


@dataclass(frozen=True)
class Row:
    """One data row: its 1-based ``line`` in the file, the raw ``text`` and its cells."""

    line: int
    text: str
    cells: tuple[str, ...]


@dataclass(frozen=True)
class Table:
    """A CSV table: ``path``, the ``header`` (stripped names) and its ``rows``."""

    path: str
    header: tuple[str, ...]
    header_line: int
    rows: tuple[Row, ...]
    header_text: str = ""

    def location(self, row: Row | None, column: int | None = None) -> Location:
        """Where cell ``column`` of ``row`` (or the header) is in the file."""
        if row is None:
            head = Row(self.header_line, self.header_text, self.header)
            return Location(self.path, self.header_line,
                            1 if column is None else _column_of(head, column))
        if column is None:
            return Location(self.path, row.line, 1)
        return Location(self.path, row.line, _column_of(row, column))

    def value(self, row: Row, column: int, known: Mapping[str, float]) -> float:
        """Cell ``column`` of ``row`` evaluated as a linkc expression of ``known`` names
        (a plain literal without the parser: :mod:`linkc.literals`)."""
        from linkc.literals import literal_value

        where = self.location(row, column)
        text = row.cells[column].strip()
        if not text:
            raise SourceError(f"empty value in column {quote(self.header[column])}", where)
        literal = literal_value(text)
        if literal is not None:
            return literal
        from linkc.expr import evaluate, parse_expression

        try:
            return float(evaluate(parse_expression(text, where), dict(known), where))
        except LinkcError as error:
            raise SourceError(diagnostics=error.diagnostics) from None


def _column_of(row: Row, column: int) -> int:
    """1-based column of cell ``column`` in the row's text (best effort for quoted cells)."""
    start = 0
    for i, cell in enumerate(row.cells):
        found = row.text.find(cell, start) if cell else -1
        if i == column:
            return (found if found >= 0 else start) + 1
        if found >= 0:
            start = found + len(cell)
        start = row.text.find(",", start) + 1 if "," in row.text[start:] else start
    return 1


def read_table(path: str, what: str) -> Table:
    """The CSV table at ``path`` (``what`` names it in errors: "sets", "points")."""
    from linkc.source import read_regular_file

    raw = read_regular_file(path, MAX_BYTES + 1, what=f"{what} CSV file")
    if len(raw) > MAX_BYTES:
        raise SourceError(f"the {what} file is larger than {MAX_BYTES:,} bytes",
                          Location(path, 1, 1))
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise SourceError(f"the {what} file is not valid UTF-8", Location(path, line, 1)) from None
    lines = [(i + 1, ln) for i, ln in enumerate(text.splitlines())
             if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise SourceError(f"no header and no rows in the {what} file", Location(path, 1, 1))
    cells: list[tuple[str, ...]] = []
    for number, line in lines:
        try:
            cells.append(tuple(next(csv.reader([line]))))
        except csv.Error as exc:
            raise SourceError(f"not a CSV line: {exc}", Location(path, number, 1)) from None
    header = tuple(h.strip() for h in cells[0])
    parsed = [Row(n, ln, c) for (n, ln), c in zip(lines[1:], cells[1:], strict=True)]
    for i, name in enumerate(header):
        if not name:
            raise SourceError(f"column {i + 1} of the header has no name",
                              Location(path, lines[0][0], 1))
        if name in header[:i]:
            head = Row(lines[0][0], lines[0][1], header)
            raise SourceError(f"column {quote(name)} appears twice in the header",
                              Location(path, lines[0][0], _column_of(head, i)))
    table = Table(path, header, lines[0][0], tuple(parsed), lines[0][1])
    for row in table.rows:
        if len(row.cells) != len(header):
            raise SourceError(f"{len(row.cells)} values for {len(header)} columns",
                              table.location(row))
    return table

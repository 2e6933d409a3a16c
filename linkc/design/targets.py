"""Target points of a synthesis, read from a CSV file.

A header row names the columns: ``x``, ``y`` and optionally ``z`` (0 when absent), and with
timing a column named after the driving variable (its value at that point: a linkc
expression such as ``30deg``, radians by default). Lines starting with ``#`` are comments.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from linkc.errors import ArgumentError, Location, SourceError


def _cell(path: str, line_no: int, line: str, cells: list[str], cols: dict[str, int],
          name: str) -> float:
    """The value of column ``name`` in one row (0 for a missing ``z``)."""
    from linkc.errors import LinkcError
    from linkc.expr import evaluate, parse_expression

    if name not in cols:
        return 0.0
    text = cells[cols[name]]
    where = Location(path, line_no, max(1, line.find(text) + 1 if text else 1))
    try:
        return float(evaluate(parse_expression(text.strip(), where), {}, where))
    except LinkcError as error:
        raise SourceError(diagnostics=error.diagnostics) from None


def read_points(path: str, driver: str | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """``(points (n, 3), driver values (n,) or None)`` from the CSV at ``path``."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ArgumentError(f"`points`: cannot read {path}: {exc.strerror or exc}") from None
    lines = [(i + 1, ln) for i, ln in enumerate(text.splitlines())
             if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise SourceError("no points in the file", Location(path, 1, 1))
    header = [h.strip() for h in next(csv.reader([lines[0][1]]))]
    for need in ("x", "y") + ((driver,) if driver else ()):
        if need not in header:
            raise SourceError(f"the header has no column {need!r} (columns: "
                              f"{', '.join(header)})", Location(path, lines[0][0], 1))
    cols = {name: i for i, name in enumerate(header)}
    points, times = [], []
    for line_no, line in lines[1:]:
        cells = next(csv.reader([line]))
        if len(cells) != len(header):
            raise SourceError(f"{len(cells)} values for {len(header)} columns",
                              Location(path, line_no, 1))
        row = [_cell(path, line_no, line, cells, cols, n) for n in ("x", "y", "z")]
        points.append(row)
        if driver:
            times.append(_cell(path, line_no, line, cells, cols, driver))
    if len(points) < 2:
        raise SourceError("a synthesis needs at least 2 target points", Location(path, 1, 1))
    return np.array(points), (np.array(times) if driver else None)

"""Target points of a synthesis, read from a CSV file.

A header row names the columns: ``x``, ``y`` and optionally ``z`` (0 when absent), and with
timing a column named after the driving variable (its value at that point: a linkc
expression such as ``30deg``, radians by default). Lines starting with ``#`` are comments.
"""

from __future__ import annotations

import numpy as np

from linkc.errors import Location, SourceError, quote


def read_points(path: str, driver: str | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """``(points (n, 3), driver values (n,) or None)`` from the CSV at ``path`` (read by
    :func:`linkc.csv_input.read_table`: a regular file, located errors)."""
    from linkc.csv_input import read_table

    table = read_table(path, "points")
    cols = {name: i for i, name in enumerate(table.header)}
    for need in ("x", "y") + ((driver,) if driver else ()):
        if need not in cols:
            raise SourceError(f"the header has no column {quote(need)} (columns: "
                              f"{', '.join(quote(h) for h in table.header)})",
                              table.location(None))
    points, times = [], []
    for row in table.rows:
        points.append([table.value(row, cols[n], {}) if n in cols else 0.0
                       for n in ("x", "y", "z")])
        if driver:
            times.append(table.value(row, cols[driver], {}))
    if len(points) < 2:
        raise SourceError("a synthesis needs at least 2 target points", Location(path, 1, 1))
    return np.array(points), (np.array(times) if driver else None)

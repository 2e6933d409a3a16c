"""A model file with new values: the YAML text edited in place, value by value, so that
comments, order and layout stay as they were.

Each edited entry (``parameters.NAME``, ``drive.NAME``) is found at its key's recorded
position; its value (a plain or quoted scalar on the key's line, in block or flow style) is
replaced by the new number written by ``repr``, right to left on a line, so that the entries
of one flow mapping (``{r: 2, l: 7}``) keep their positions.
"""

from __future__ import annotations

from collections.abc import Mapping

from linkc.compiler.model import Linkage
from linkc.errors import ArgumentError


def _value_span(line: str, start: int) -> tuple[int, int]:
    """Start and end (exclusive) of the scalar value after the ``:`` at or after ``start``."""
    colon = line.find(":", start)
    if colon < 0:
        raise ValueError("no ':' after the key")
    i = colon + 1
    while i < len(line) and line[i] in " \t":
        i += 1
    if i >= len(line):
        raise ValueError("the value is not on the key's line")
    if line[i] in "'\"":
        end = line.find(line[i], i + 1)
        while end >= 0 and line[i] == "'" and line[end + 1: end + 2] == "'":
            end = line.find("'", end + 2)
        if end < 0:
            raise ValueError("unterminated quoted value")
        return i, end + 1
    if line[i] in "[{|>&*!":
        raise ValueError("the value is not a plain scalar")
    depth, j = 0, i
    while j < len(line):
        ch = line[j]
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
        elif depth == 0 and (ch in ",}" or (ch == "#" and line[j - 1] in " \t")):
            break
        j += 1
    end = j
    while end > i and line[end - 1] in " \t":
        end -= 1
    return i, end


def edited_model(text: str, linkage: Linkage, parameters: Mapping[str, float],
                 drive: Mapping[str, float] | None = None) -> str:
    """``text`` (the model file of ``linkage``) with the simple ``parameters`` and the
    ``drive`` entries set to the given numbers. Parameters whose expressions use an edited
    parameter are written as their values too, so that the file means the same design."""
    from linkc.expr import free_names

    values = dict(parameters)
    current = linkage.parameter_values()
    for name, expr in linkage.resolved.parameters.items():
        if name not in values and free_names(expr) & set(parameters):
            values[name] = current[name]
    edits = [(f"parameters.{n}", v) for n, v in values.items()]
    edits += [(f"drive.{n}", v) for n, v in (drive or {}).items()]
    lines = text.split("\n")
    spans: list[tuple[int, int, int, str]] = []  # (line index, start, end, new text)
    for key, value in edits:
        loc = linkage.locations.get(key)
        if loc is None or loc.line <= 0:
            raise ArgumentError(f"`parameters`: {key} is not written in {linkage.path}")
        name = key.partition(".")[2]
        try:  # spans on the original text: several entries may share a line
            a, b = _value_span(lines[loc.line - 1], loc.column - 1 + len(name))
        except ValueError as exc:
            raise ArgumentError(f"`parameters`: cannot edit {key} at {loc}: {exc}") from None
        spans.append((loc.line - 1, a, b, repr(float(value))))
    for row, a, b, number in sorted(spans, reverse=True):  # right to left on each line
        lines[row] = lines[row][:a] + number + lines[row][b:]
    return "\n".join(lines)

"""``linkc pose --sets FILE.csv``: many poses, one per CSV row, by continuation in row order.

The header names the columns: driving variables and simple parameters of the model, in any
order; every cell is a linkc expression (``30deg``, ``l1/2``) of the model's parameters.
Output: JSON lines on standard output (one pose document per row, with ``"set"``, its row
number from 1), or ``-o F.csv`` (a row per pose: ``set``, the parameter columns, every joint
variable, ``residual``) / ``-o F.jsonl``, written atomically once every row is solved.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

from linkc.errors import SourceError, UsageError, quote

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage
    from linkc.numeric.pose_sets import PoseSet

#: output suffixes of ``-o``
SUFFIXES = (".csv", ".jsonl")


def read_sets(path: str, linkage: Linkage, fixed: dict[str, float]) -> list[PoseSet]:
    """The rows of ``path`` as pose sets; ``fixed`` (``--set``) applies to every row."""
    import difflib

    from linkc.csv_input import read_table
    from linkc.numeric.pose_sets import PoseSet

    table = read_table(path, "sets")
    timed = dict(getattr(linkage.resolved, "time_drive", {}))
    settable = set(linkage.driving_variables) | ({"t"} if timed else set())
    parameters = set(linkage.parameter_names)
    for column, name in enumerate(table.header):
        if name not in settable | parameters:
            close = difflib.get_close_matches(name, sorted(settable | parameters), n=1)
            hint = f"; did you mean {quote(close[0])}?" if close else ""
            raise SourceError(f"column {quote(name)} is neither a driving variable nor a simple "
                              f"parameter of {linkage.name}{hint}", table.location(None, column))
    if not table.rows:
        raise SourceError("the sets file has a header but no rows", table.location(None))
    from linkc.cli.lengths import (
        PARAMETER,
        VARIABLE,
        check_length_text,
        length_parameters,
        length_variables,
    )

    variables, lengths = length_variables(linkage), length_parameters(linkage)
    known = linkage.parameter_values()
    sets = []
    for row in table.rows:
        for i, name in enumerate(table.header):
            role = VARIABLE if name in variables else PARAMETER
            check_length_text(name, row.cells[i], variables | lengths, "column",
                              table.location(row, i), role, SourceError)
        cells = {name: table.value(row, i, known) for i, name in enumerate(table.header)}
        values = {**fixed, **{n: v for n, v in cells.items() if n in settable}}
        params = {n: v for n, v in cells.items() if n in parameters}
        if "t" in values and timed:
            values = _at_time(linkage, timed, values, params, table.location(row))
        sets.append(PoseSet(values, params, table.location(row)))
    return sets


def _at_time(linkage: Linkage, timed: dict, values: dict[str, float],
             params: dict[str, float], where) -> dict[str, float]:
    """The driving values at the row's time ``values["t"]`` (a model whose ``drive:`` uses t):
    its time functions evaluated with the row's parameters (and derived values of them)."""
    import numpy as np

    from linkc.expr import evaluate

    known = {**linkage.parameter_values(), **params}
    p = np.array([known[n] for n in linkage.parameter_names], dtype=float)
    known.update(linkage.derived_values(p))
    known["t"] = values["t"]
    rest = {k: v for k, v in values.items() if k != "t"}
    clash = sorted(set(rest) & set(timed))
    if clash:
        raise SourceError(f"{quote(clash[0])} is a function of the time t in drive: (set t or "
                          f"{quote(clash[0])}, not both)", where)
    return {**rest, **{name: evaluate(e, known, where) for name, e in timed.items()}}


def pose_sets_command(linkage: Linkage, path: str, fixed: dict[str, float],
                      output: str | None, strict: bool) -> None:
    """Solve every row of ``path`` and write the poses (see the module docstring)."""
    from linkc.export.json_out import dumps, pose_document
    from linkc.numeric.pose_sets import solve_pose_sets

    suffix = "" if output is None else output[output.rfind("."):].lower()
    if output is not None and suffix not in SUFFIXES:
        raise UsageError(f"-o must end in .csv or .jsonl, got {output!r}")
    sets = read_sets(path, linkage, fixed)
    poses = solve_pose_sets(linkage, sets, strict=strict)
    if output is None:  # JSON lines, streamed row by row
        for number, pose in enumerate(poses, start=1):
            doc = {"set": number, **pose_document(linkage, pose)}
            sys.stdout.write(dumps(doc, indent=False))
        return
    from linkc.export.atomic import OutputSet

    solved = list(poses)
    if suffix == ".csv":
        text = _csv_text(linkage, sets, solved)
    else:
        text = "".join(dumps({"set": k, **pose_document(linkage, p)}, indent=False)
                       for k, p in enumerate(solved, start=1))
    with OutputSet() as files:
        files.write_text(output, text)
    print(f"wrote {output} ({len(solved)} poses)", file=sys.stderr)


def _csv_text(linkage: Linkage, sets: list[PoseSet], poses: list) -> str:
    """``set``, the parameter columns of the sets, every variable, ``residual``; floats by
    ``repr`` (exact)."""
    import csv
    import io

    params = list(sets[0].parameters) if sets else []
    names = list(poses[0].variables) if poses else []
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["set", *params, *names, "residual"])
    for k, (row, pose) in enumerate(zip(sets, poses, strict=True), start=1):
        writer.writerow([k, *(repr(float(row.parameters[n])) for n in params),
                         *(repr(float(pose.variables[n])) for n in names),
                         repr(float(pose.residual))])
    return buf.getvalue()

"""A solved motion as CSV: one row per frame, the time, every joint variable (radians,
model lengths) and the Ground coordinates of each traced point (columns ``LABEL:x``,
``LABEL:y``, ``LABEL:z``)."""

from __future__ import annotations

import csv
import io
from typing import TYPE_CHECKING

from linkc.export.traces import trace_paths

if TYPE_CHECKING:  # pragma: no cover - typing only
    from pathlib import Path

    from linkc.export.registry import ExportRequest


def _cell(v: float) -> str:
    v = float(v)
    return repr(0.0 if v == 0.0 else v)


def render(request: ExportRequest, path: Path) -> str:
    motion = request.motion
    paths = trace_paths(motion, request.traces)
    names = list(motion.variables[0]) if motion.frame_count else []
    header = ["frame", "time", *names]
    for label in paths:
        header += [f"{label}:{c}" for c in "xyz"]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    for f in range(motion.frame_count):
        row = [str(f), _cell(motion.times[f]), *(_cell(motion.variables[f][n]) for n in names)]
        for points in paths.values():
            row += [_cell(v) for v in points[f]]
        writer.writerow(row)
    return buf.getvalue()

"""JSON documents of the command-line contract (DESIGN.md section 4).

``compile`` -> name, mobility, driving_variables, parameters, links, pairs, loops.
``pose`` -> variables, links (4x4 T_ground_link), residual; a motion -> frames (and traces,
label -> [x, y, z] per frame, in the Ground frame). Output is deterministic:
definition order, floats by ``repr`` with -0.0 written as 0.0.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

import numpy as np

from linkc.compiler.model import Linkage
from linkc.numeric.pose import Pose

if TYPE_CHECKING:  # pragma: no cover - typing only
    from pathlib import Path

    from linkc.export.registry import ExportRequest


def _f(v: float) -> float:
    v = float(v)
    return 0.0 if v == 0.0 else v


def matrix(m: np.ndarray) -> list[list[float]]:
    return [[_f(v) for v in row] for row in np.asarray(m)]


def compile_document(linkage: Linkage, *, equations: bool = True) -> dict[str, Any]:
    """The resolved model as JSON-ready data."""
    from linkc.expr import to_text

    ref = linkage.reference
    values = linkage.variable_values(ref)
    sym = linkage.symbolic if equations else None
    loops = []
    for li, lp in enumerate(linkage.loops):
        entry: dict[str, Any] = {
            "pair": lp.pair,
            "type": lp.joint_type,
            "loop_variables": list(lp.loop_variables),
            "closing_variables": list(lp.closing_variables),
            "equations_generated": len(lp.equations_generated),
            "equations_non_redundant": len(lp.selected),
            "non_redundant": [lp.equations_generated[i].label for i in lp.selected],
            "redundant": [lp.equations_generated[i].label for i in lp.dropped],
            "redundancy_residual": _f(lp.redundancy_residual),
        }
        if sym is not None:
            entry["equations"] = [f"{to_text(e)} = 0" for e in sym.equations(li)]
        loops.append(entry)
    doc: dict[str, Any] = {
        "name": linkage.name,
        "mobility": linkage.mobility,
        "driving_variables": {n: _f(values[n]) for n in linkage.driving_variables},
        "loop_variables": [v for lp in linkage.loops for v in lp.loop_variables],
        "frozen": {n: _f(values[n]) for n in linkage.frozen},
        "parameters": {n: _f(v) for n, v in zip(linkage.parameter_names, ref.p, strict=True)},
        "derived": {n: to_text(e) for n, e in linkage.derived.items()},
        "implicit": list(linkage.implicit.variables) if linkage.implicit else [],
        "units": {"length": linkage.length_unit, "angle": "rad"},
        "ground": linkage.ground,
        "workbench": linkage.workbench,
        "links": list(linkage.links),
        "pairs": [
            {
                "name": p.name,
                "type": p.type,
                "lower": p.lower,
                "upper": p.upper,
                "variables": list(p.variables),
                "loop_closing": p.loop_closing,
                **({"limits": {k: [_f(a), _f(b)] for k, (a, b) in p.limits.items()}}
                   if p.limits else {}),
            }
            for p in linkage.pairs
        ],
        "loops": loops,
        "variables": {n: _f(v) for n, v in values.items()},
    }
    return doc


def pose_document(linkage: Linkage, pose: Pose) -> dict[str, Any]:
    """One pose as JSON-ready data."""
    return {
        "variables": {n: _f(v) for n, v in pose.variables.items()},
        "links": {n: matrix(pose.links[i]) for i, n in enumerate(linkage.links)},
        "residual": _f(pose.residual),
    }


def dumps(doc: Any) -> str:
    """Deterministic JSON text with a trailing newline."""
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"


def render(request: ExportRequest, path: Path) -> str:
    """The registry's JSON renderer: ``{"frames": [pose, ...]}`` of a motion, else the pose
    document; ``request.extra`` adds top-level entries."""
    if request.motion is not None:
        from linkc.export.traces import trace_paths

        motion = request.motion
        doc = {"frames": [pose_document(motion.linkage, motion.pose(f))
                          for f in range(motion.frame_count)]}
        paths = trace_paths(motion, request.traces)
        if paths:
            doc["traces"] = {label: matrix(points) for label, points in paths.items()}
    else:
        doc = pose_document(request.linkage, request.pose)
    doc.update(request.extra)
    return dumps(doc)

"""JSON documents of the command-line contract (DESIGN.md section 4).

``compile`` -> name, mobility, driving_variables, parameters, links, pairs, loops.
``pose`` -> variables, links (4x4 T_ground_link), residual; a motion -> frames (and traces,
label -> [x, y, z] per frame, in the Ground frame). Output is deterministic:
definition order, floats in their shortest round-trip form (exact: parsing gives the same
float back) with -0.0 written as 0.0. Documents are written by orjson (numpy arrays directly,
no per-float Python formatting); a NaN or infinity is an error, never ``null``.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np

from linkc.compiler.model import Linkage
from linkc.errors import SolveError
from linkc.export.streamed import StreamedText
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
    from linkc.symbolic.loop_text import loop_equation_text

    ref = linkage.reference
    values = linkage.variable_values(ref)
    texts = loop_equation_text(linkage) if equations else None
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
            "redundancy_residual": (None if lp.redundancy_residual is None
                                    else _f(lp.redundancy_residual)),
        }
        if texts is not None:
            intermediates, eqs = texts[li]
            entry["intermediates"] = [{"name": s.name, "expr": to_text(e)}
                                      for s, e in intermediates]
            entry["equations"] = [f"{to_text(e)} = 0" for e in eqs]
        loops.append(entry)
    doc: dict[str, Any] = {
        "name": linkage.name,
        "mobility": linkage.mobility,
        "driving_variables": {n: _f(values[n]) for n in linkage.driving_variables},
        "loop_variables": [v for lp in linkage.loops for v in lp.loop_variables],
        "closing_variables": [v for lp in linkage.loops for v in lp.closing_variables],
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
    m = linkage.resolved
    if m.actuated is not None:  # only when the model names them (issue 17)
        doc["actuated"] = list(m.actuated)
    if m.drive_by is not None:
        doc["drive_by"] = {"link": m.drive_by.link, "base": m.drive_by.base}
    return doc


def pose_document(linkage: Linkage, pose: Pose) -> dict[str, Any]:
    """One pose as JSON-ready data."""
    return {
        "variables": {n: _f(v) for n, v in pose.variables.items()},
        "links": {n: matrix(pose.links[i]) for i, n in enumerate(linkage.links)},
        "residual": _f(pose.residual),
    }


def motion_frames(motion, start: int = 0, stop: int | None = None) -> list[dict[str, Any]]:
    """The pose document of frames ``start:stop`` (default: every frame) of ``motion``, link
    transforms as numpy (4, 4) views of one (F, L, 4, 4) array (-0.0 written as 0.0)."""
    links = motion.linkage.links
    stop = motion.frame_count if stop is None else stop
    t = np.ascontiguousarray(motion.link_transforms[start:stop], dtype=float) + 0.0
    residuals = motion.residuals[start:stop]
    return [{"variables": {n: _f(v) for n, v in variables.items()},
             "links": dict(zip(links, t[f], strict=True)), "residual": _f(residuals[f])}
            for f, variables in enumerate(motion.variables[start:stop])]


#: frames serialised per piece of a streamed motion document
STREAM_BLOCK = 256
#: the frames key of a motion document whose frames are written as a stream
_EMPTY_FRAMES = '{\n  "frames": []'


def streamed_motion(motion, rest: dict[str, Any]) -> StreamedText | None:
    """The motion document ``{"frames": [...], **rest}`` as pieces of text made while it is
    written, ``STREAM_BLOCK`` frames each: the same bytes as :func:`dumps` of the whole
    document, never the whole text in memory. Every number is checked finite first (so the
    stream cannot fail once started); None when one is not (:func:`dumps` then names it)."""
    import orjson

    if not _frames_finite(motion):
        return None
    text = dumps({"frames": [], **rest})  # checks the rest
    head, tail = '{\n  "frames": [\n', "\n  ]" + text[len(_EMPTY_FRAMES):]
    option = orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_INDENT_2

    def pieces() -> Iterator[str]:
        yield head
        for start in range(0, motion.frame_count, STREAM_BLOCK):
            block = orjson.dumps(motion_frames(motion, start, start + STREAM_BLOCK),
                                 option=option)
            # "[\n  {...},\n  {...}\n]": the items, indented one level more (inside "frames")
            items = b"  " + block[2:-2].replace(b"\n", b"\n  ")
            yield ("" if start == 0 else ",\n") + items.decode()
        yield tail

    return StreamedText(pieces)


def _frames_finite(motion) -> bool:
    """Every number the frames of ``motion`` write is finite."""
    return bool(np.isfinite(motion.link_transforms).all() and np.isfinite(motion.residuals).all()
                and all(np.isfinite(list(v.values())).all() for v in motion.variables))


def dumps(doc: Any, *, indent: bool = True) -> str:
    """Deterministic JSON text with a trailing newline (indented by 2, or one line with
    ``indent=False``). Values may be numpy arrays. A NaN or infinity (JSON has none) is a
    :class:`SolveError` naming where it is in the document."""
    import orjson

    option = orjson.OPT_SERIALIZE_NUMPY | (orjson.OPT_INDENT_2 if indent else 0)
    try:
        data = orjson.dumps(doc, option=option)
    except orjson.JSONEncodeError:  # an integer beyond 64 bits: the standard library's
        data = json.dumps(doc, indent=2 if indent else None, allow_nan=False,
                          default=_plain).encode()
    # orjson writes a NaN or infinity as null: only a document with a null can hold one
    where = _non_finite(doc, "") if b"null" in data else None
    if where is not None:
        raise SolveError(f"a result is not a finite number ({where}); are the inputs too "
                         "large?")
    return data.decode() + "\n"


def _plain(value: Any) -> Any:
    """numpy values for the standard library's encoder (the rare fallback)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot write {type(value).__name__} as JSON")


def _non_finite(node: Any, path: str) -> str | None:
    """JSON path of the first NaN or infinity in ``node``."""
    import math

    stack = [(node, path)]
    while stack:
        item, where = stack.pop()
        if isinstance(item, float) and not math.isfinite(item):
            return where or "the document"
        if isinstance(item, np.ndarray) and item.dtype.kind == "f":
            bad = np.argwhere(~np.isfinite(item))
            if bad.size:
                return f"{where}" + "".join(f"[{int(i)}]" for i in bad[0])
        if isinstance(item, dict):
            stack.extend((v, f"{where}.{k}" if where else str(k))
                         for k, v in reversed(list(item.items())))
        elif isinstance(item, list | tuple):
            stack.extend((v, f"{where}[{i}]") for i, v in reversed(list(enumerate(item))))
    return None


def render(request: ExportRequest, path: Path) -> str | StreamedText:
    """The registry's JSON renderer: ``{"frames": [pose, ...]}`` of a motion, else the pose
    document; ``request.extra`` adds top-level entries. A motion for standard output
    (``-``) is streamed (:func:`streamed_motion`)."""
    if request.motion is not None:
        from linkc.export.traces import trace_paths

        motion = request.motion
        rest: dict[str, Any] = {}
        paths = trace_paths(motion, request.traces)
        if paths:
            rest["traces"] = {label: np.asarray(points, dtype=float) + 0.0
                              for label, points in paths.items()}
        rest.update(request.extra)
        if str(path) == "-" and motion.frame_count > 0 and "frames" not in rest:
            streamed = streamed_motion(motion, rest)
            if streamed is not None:
                return streamed
        return dumps({"frames": motion_frames(motion), **rest})
    doc = pose_document(request.linkage, request.pose)
    doc.update(request.extra)
    return dumps(doc)

"""Traced points of a solved motion as data: their labels, paths and dead points.

A trace's label is ``LINK:x,y,z`` with the point's LLRF coordinates written as short
numbers (``link2:0,5,0``), the key of ``traces`` in ``animate --json`` and the stem of its
CSV columns. Paths are in the Ground frame, model units.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from linkc.numeric.motion import Motion, TracePoint

#: Smallest singular value of the scaled loop Jacobian below which a frame is a dead point.
DEAD_SIGMA = 1e-3


def _num(v: float) -> str:
    v = float(v)
    return "0" if v == 0 else f"{v:.12g}"


def trace_label(trace: TracePoint) -> str:
    """``LINK:x,y,z``."""
    return f"{trace.link}:{','.join(_num(v) for v in trace.point)}"


def motion_traces(motion: Motion, extra: Sequence[TracePoint] = ()) -> list[TracePoint]:
    """The motion's own ``trace:`` points, then ``extra`` (duplicates dropped)."""
    out: list[TracePoint] = []
    seen: set[str] = set()
    for tr in (*motion.spec.traces, *extra):
        label = trace_label(tr)
        if label not in seen:
            seen.add(label)
            out.append(tr)
    return out


def trace_paths(motion: Motion, extra: Sequence[TracePoint] = ()) -> dict[str, np.ndarray]:
    """Label -> (F, 3) Ground positions of every traced point over the motion's frames."""
    return {trace_label(tr): motion.trace_points(tr) for tr in motion_traces(motion, extra)}


def dead_frames(motion: Motion) -> list[int]:
    """Frames at dead points: where the loop Jacobian's smallest singular value (scaled)
    has a local minimum below :data:`DEAD_SIGMA`, and the last frame of a motion cut short
    at a lock (``--allow-partial``)."""
    lk = motion.linkage
    u = lk.unknown_index
    out: set[int] = set()
    if u.size and motion.frame_count:
        _, jac = lk.system(motion.p)(motion.x)
        sv = np.linalg.svd(jac[:, :, u] * lk.col_scale[u], compute_uv=False)[:, -1]
        for f in range(sv.size):
            left = sv[f - 1] if f > 0 else np.inf
            right = sv[f + 1] if f + 1 < sv.size else np.inf
            if sv[f] < DEAD_SIGMA and sv[f] <= left and sv[f] <= right:
                out.add(f)
    if not motion.complete and motion.frame_count:
        out.add(motion.frame_count - 1)
    return sorted(out)

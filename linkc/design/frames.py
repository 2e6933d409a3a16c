"""The motion of many designs: every frame of a motion spec solved for each design row.

Each design starts from its assembled reference state, reaches the frame of the motion
nearest its drive values, then marches forward to the last frame and backward to the first
(:func:`linkc.design.march.march`), so that the frames reached are the part of the motion
that its assembly branch can reach from the reference. Frames are then visited outward
from that start, checked (a false root ends the row's motion in that direction) and handed
to the measures with every variable's value (closing rotational variables unwrapped along
the motion) and the link transforms.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from linkc.design.batch import Bound
from linkc.design.march import march


@dataclass
class Frames:
    """Solved frames of R designs over a motion of F frames: ``x`` (R, F, n) (NaN where not
    reached), ``start`` the frame each march starts from, ``locked_up`` / ``locked_down``
    (R,) the motion stopped before its last / first frame, ``lock_up`` / ``lock_down``
    (R, n) the states where it stopped."""

    x: np.ndarray
    start: int
    locked_up: np.ndarray
    locked_down: np.ndarray
    lock_up: np.ndarray
    lock_down: np.ndarray


@dataclass
class FrameData:
    """What the measures see of frame ``frame`` for design rows ``rows`` (r,): ``x``
    (r, n), link transforms ``t`` (r, L, 4, 4), ``variables`` (name -> (r,)) and the
    ``direction`` of the visit (+1 forward from the start frame, -1 backward)."""

    frame: int
    rows: np.ndarray
    x: np.ndarray
    t: np.ndarray
    variables: dict[str, np.ndarray]
    direction: int


def start_frame(bound: Bound, drivers: np.ndarray) -> int:
    """The frame of ``drivers`` (F, m) nearest the model's drive values (scaled)."""
    lk = bound.lk
    di = lk.driving_index
    ref = lk.reference.x[di]
    dist = np.max(np.abs((drivers - ref) / lk.col_scale[di]), axis=1, initial=0.0)
    return int(np.argmin(dist))


def solve_frames(bound: Bound, x_ref: np.ndarray, ok: np.ndarray, drivers: np.ndarray
                 ) -> Frames:
    """March every assembled design (``ok``) of ``bound`` from its reference ``x_ref``
    (R, n) over the motion frames ``drivers`` (F, m)."""
    lk = bound.lk
    di = lk.driving_index
    rows, n = x_ref.shape
    nf = drivers.shape[0]
    f0 = start_frame(bound, drivers)
    out = np.full((rows, nf, n), np.nan)
    up = np.zeros(rows, dtype=bool)
    down = np.zeros(rows, dtype=bool)
    lock_up = np.full((rows, n), np.nan)
    lock_down = np.full((rows, n), np.nan)
    sel = np.nonzero(ok)[0]
    start = x_ref[sel]
    ref = lk.reference.x[di]
    if sel.size and not np.array_equal(drivers[f0], ref):
        nodes = np.broadcast_to(np.stack([ref, drivers[f0]]), (sel.size, 2, di.size))
        w = march(bound, start, sel, np.ascontiguousarray(nodes), np.ones(sel.size, int))
        reached = w.reached == 2
        stuck = sel[~reached]
        up[stuck] = down[stuck] = True
        lock_up[stuck] = lock_down[stuck] = w.lock_x[~reached]
        sel, start = sel[reached], w.x[reached, 1]
    if sel.size == 0:
        return Frames(out, f0, up, down, lock_up, lock_down)
    fw, bw = drivers[f0:], drivers[f0::-1]
    k = max(fw.shape[0], bw.shape[0])
    nodes = np.empty((2 * sel.size, k, di.size))
    nodes[: sel.size] = _padded(fw, k)
    nodes[sel.size:] = _padded(bw, k)
    counts = np.r_[np.full(sel.size, fw.shape[0] - 1), np.full(sel.size, bw.shape[0] - 1)]
    w = march(bound, np.concatenate([start, start]), np.concatenate([sel, sel]), nodes,
              counts)
    half = sel.size
    out[sel, f0:] = w.x[:half, : fw.shape[0]]
    out[sel, f0::-1] = w.x[half:, : bw.shape[0]]
    up[sel], down[sel] = w.locked[:half], w.locked[half:]
    lock_up[sel], lock_down[sel] = w.lock_x[:half], w.lock_x[half:]
    return Frames(out, f0, up, down, lock_up, lock_down)


def _padded(path: np.ndarray, k: int) -> np.ndarray:
    """``path`` (j, m) extended to k nodes by repeating its last node."""
    if path.shape[0] >= k:
        return path[:k]
    return np.concatenate([path, np.repeat(path[-1:], k - path.shape[0], axis=0)])


def visit(bound: Bound, frames: Frames, visitor: Callable[[FrameData], None],
          need_variables: bool = True) -> np.ndarray:
    """Call ``visitor`` for every reached frame, outward from the start frame (forward,
    then backward); a frame that is a false root (see :meth:`Bound.invalid`) ends its
    row's motion in that direction. Returns the (R, F) mask of the frames visited."""
    lk = bound.lk
    rows_all, nf, _ = frames.x.shape
    visited = np.zeros((rows_all, nf), dtype=bool)
    f0 = frames.start
    unwrap = _unwrapped(lk) if need_variables else []
    start_values: dict[str, np.ndarray] = {}
    for direction, order in ((1, range(f0, nf)), (-1, range(f0 - 1, -1, -1))):
        alive = np.isfinite(frames.x[:, f0, 0]) & (visited[:, f0] | (direction == 1))
        prev = {k: v.copy() for k, v in start_values.items()}
        for f in order:
            rows = np.nonzero(alive & np.isfinite(frames.x[:, f, 0]))[0]
            alive &= np.isfinite(frames.x[:, f, 0])
            if rows.size == 0:
                break
            x = frames.x[rows, f]
            t, es = bound.forward(x, rows)
            bad = bound.invalid(x, rows, es)
            if bad.any():
                alive[rows[bad]] = False
                keep = ~bad
                rows, x, t = rows[keep], x[keep], t[keep]
                es = [e[keep] for e in es]
                if rows.size == 0:
                    continue
            visited[rows, f] = True
            values = bound.variables(x, es) if need_variables else {}
            for name in unwrap:
                v = values[name]
                if f == f0:
                    start_values.setdefault(name, np.full(rows_all, np.nan))[rows] = v
                    prev.setdefault(name, np.full(rows_all, np.nan))[rows] = v
                    continue
                last = prev[name][rows]
                v = v + 2.0 * np.pi * np.round((last - v) / (2.0 * np.pi))
                prev[name][rows] = v
                values[name] = v
            visitor(FrameData(f, rows, x, t, values, direction))
    return visited


def _unwrapped(lk) -> list[str]:
    """The loop-closing pairs' rotational variables (given in (-pi, pi] by the loop pose):
    unwrapped along the motion."""
    from linkc import joint_types

    out = []
    for lp in lk.loops:
        pair = lk.pairs[lp.pair_index]
        kinds = joint_types.get(pair.type).freedoms
        for kind, v in zip(kinds, pair.variables, strict=True):
            if kind == "R" and v in lp.closing_variables:
                out.append(v)
    return out

"""Where the closed form's branch stops along a path of driver (or parameter) values.

A path is sampled at positions t = 0 .. K (the frames of a motion, or evenly spaced points
of a segment or a turn); between two samples it is the straight line the numeric march
follows. The numeric march steps continuously, so it locks at a dead point anywhere on the
path, also between sampled frames. The closed-form path matches that definition: the
interval (k, k + 1) is *blocked* when the branch is not real at either end, or when one of
its margins (:mod:`linkc.design.closed`) dips below zero in between. A dip between samples
shows as a discrete local minimum of the sampled margin (or a minimum next to an end of
the path); where the parabola through the three samples around it comes within
:data:`DIP_SAFETY` second differences of zero, a golden-section search over the two
neighbouring intervals finds the margin's minimum and tells whether it is negative. (A
margin that wiggles more than once between two samples is beyond this; so it is for the
march's step control.) Dead points (the first point where the branch stops) are found by
bisection on the branch's reality between the last real sample and the first point that
is not. Every row is independent of the others.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from linkc.design.closed import ClosedModel, Evaluation

#: refine a sampled local minimum of a margin whose parabola comes this close to zero
#: (in units of its second difference)
DIP_SAFETY = 4.0
#: golden-section iterations (the bracket of two intervals shrinks to 2 * 0.618**48 ~ 2e-10)
GOLDEN_ITER = 48
#: bisection iterations locating a dead point (to ~1e-16 of an interval)
BISECT_ITER = 56

#: ``env_at(rows (k,), t (k,))``: the evaluation environment at path positions ``t`` of
#: design rows ``rows``
EnvAt = Callable[[np.ndarray, np.ndarray], dict[str, Any]]

_GOLD = (np.sqrt(5.0) - 1.0) / 2.0


def blocked_intervals(model: ClosedModel, ev: Evaluation, shape: tuple[int, int],
                      env_at: EnvAt, active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(blocked (R, K), dip (R, K))`` of a path sampled at K + 1 positions for R rows
    (``ev`` evaluated there; only ``active`` rows are refined): blocked intervals, and the
    position of a margin's negative minimum inside an interval (NaN where none)."""
    ok = np.broadcast_to(ev.ok, shape)
    blocked = ~ok[:, :-1] | ~ok[:, 1:]
    dip = np.full(blocked.shape, np.nan)
    for j, margin in enumerate(ev.margins):
        if np.ndim(margin) < 2 or np.shape(margin)[1] == 1:
            continue  # the same all along the path
        m = np.broadcast_to(margin, shape)
        rows, lo, hi = _candidates(m, ok, active)
        if rows.size == 0:
            continue
        t, value = _golden(model, env_at, j, rows, lo, hi)
        neg = ~(value >= 0.0)
        k = np.clip(np.floor(t).astype(np.intp), 0, shape[1] - 2)
        blocked[rows[neg], k[neg]] = True
        dip[rows[neg], k[neg]] = t[neg]
    return blocked, dip


def _candidates(m: np.ndarray, ok: np.ndarray, active: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows and brackets ``[lo, hi]`` (positions) where margin ``m`` (R, K + 1) may dip
    below zero between real samples (see the module docstring)."""
    n = m.shape[1]
    if n < 2:
        empty = np.zeros(0)
        return np.zeros(0, dtype=np.intp), empty, empty
    if n == 2:  # one interval: no parabola; search it
        rows = np.nonzero(active & ok[:, 0] & ok[:, 1])[0]
        return rows, np.zeros(rows.size), np.ones(rows.size)
    a, b, c = m[:, :-2], m[:, 1:-1], m[:, 2:]
    inner = (b <= a) & (b <= c)
    inner[:, 0] |= a[:, 0] < b[:, 0]  # a minimum next to an end of the path
    inner[:, -1] |= c[:, -1] < b[:, -1]
    r, k = np.nonzero(inner)
    a, b, c = a[r, k], b[r, k], c[r, k]
    good = ok[r, k] & ok[r, k + 1] & ok[r, k + 2] & active[r]
    with np.errstate(all="ignore"):
        d2 = a - 2.0 * b + c
        vertex = (a - c) / (2.0 * d2)  # relative to the middle sample
        low = b - (c - a) ** 2 / (8.0 * d2)
    near = good & (d2 > 0.0) & (low < DIP_SAFETY * d2) & (np.abs(vertex) <= 1.0)
    lo = np.where(vertex < 0.0, k, k + 1).astype(float)
    # an interior minimum: both intervals; next to an end: the interval of the vertex
    both = (b <= a) & (b <= c)
    hi = lo + 1.0
    lo = np.where(both, k, lo)
    hi = np.where(both, k + 2, hi)
    return r[near], lo[near], hi[near]


def _margin_at(model: ClosedModel, env_at: EnvAt, j: int, rows: np.ndarray,
               t: np.ndarray) -> np.ndarray:
    ev = model.evaluate(env_at(rows, t))
    v = np.broadcast_to(ev.margins[j], rows.shape).astype(float)
    return np.where(np.isnan(v), -np.inf, v)


def _golden(model: ClosedModel, env_at: EnvAt, j: int, rows: np.ndarray, lo: np.ndarray,
            hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position and value of the minimum of margin ``j`` over ``[lo, hi]`` per row."""
    a, b = lo.copy(), hi.copy()
    c = b - _GOLD * (b - a)
    d = a + _GOLD * (b - a)
    fc, fd = _margin_at(model, env_at, j, rows, c), _margin_at(model, env_at, j, rows, d)
    for _ in range(GOLDEN_ITER):
        left = fc < fd
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        nc = np.where(left, b - _GOLD * (b - a), d)
        nd = np.where(left, c, a + _GOLD * (b - a))
        fresh = np.where(left, nc, nd)
        f_new = _margin_at(model, env_at, j, rows, fresh)
        fd, fc = np.where(left, fc, f_new), np.where(left, f_new, fd)
        c, d = nc, nd
    t = np.where(fc < fd, c, d)
    return t, np.minimum(fc, fd)


def reach(blocked: np.ndarray, start: int) -> tuple[np.ndarray, np.ndarray]:
    """First and last sample (R,) reached from sample ``start`` without crossing a
    blocked interval."""
    k = blocked.shape[1]
    rows = blocked.shape[0]
    hi, lo = np.full(rows, k), np.zeros(rows, dtype=np.intp)
    if start < k:
        fw = blocked[:, start:]
        hi = start + np.where(fw.any(axis=1), np.argmax(fw, axis=1), k - start)
    if start > 0:
        bw = blocked[:, :start][:, ::-1]
        lo = start - np.where(bw.any(axis=1), np.argmax(bw, axis=1), start)
    return lo, hi


def stop_point(model: ClosedModel, env_at: EnvAt, dip: np.ndarray, rows: np.ndarray,
               last: np.ndarray, way: int) -> np.ndarray:
    """Positions (r,) where the branch stops after the last reached samples ``last`` of
    ``rows`` going ``way`` (+1 / -1): bisection between ``last`` and the next sample, or
    the negative minimum of a margin inside that interval."""
    interval = last if way > 0 else last - 1
    inside = dip[rows, interval]
    a = last.astype(float)
    b = np.where(np.isfinite(inside), inside, (last + way).astype(float))
    for _ in range(BISECT_ITER):
        mid = 0.5 * (a + b)
        real = np.broadcast_to(model.evaluate(env_at(rows, mid)).ok, rows.shape)
        a = np.where(real, mid, a)
        b = np.where(real, b, mid)
    return 0.5 * (a + b)

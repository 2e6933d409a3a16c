"""Exact rank and the choice of equations and loop variables (ALGORITHMS.md, "Loop closure").

Jacobians here are scaled loop-closure Jacobians sampled at generic configurations; rows are
closure equations, columns coordinates.
"""

from __future__ import annotations

import numpy as np

RANK_TOL = 1e-8  # relative singular-value tolerance for rank decisions
#: a loop-variable candidate is acceptable when its conditioning is at least this fraction
#: of the best candidate's; among acceptable ones the latest in definition order wins
WELL_CONDITIONED = 0.2


def rank(a: np.ndarray) -> int:
    """Numerical rank: singular values above ``RANK_TOL * max(s_max, 1)``."""
    if a.size == 0:
        return 0
    sv = np.linalg.svd(a, compute_uv=False)
    return int(np.sum(sv > RANK_TOL * max(sv[0], 1.0)))


def pick_rows(jac: np.ndarray, prev: list[int], cand: list[int], cols, count: int) -> list[int]:
    """``count`` rows of ``cand`` independent of each other and of ``prev``: greedy pivoting
    (the row with the largest component outside the span of the rows taken so far, as in
    column-pivoted QR of the transposed candidate rows)."""
    if count <= 0:
        return []
    a = jac[np.ix_(cand, cols)].astype(float)
    if prev:
        q, _ = np.linalg.qr(jac[np.ix_(prev, cols)].T)
        a = a - (a @ q) @ q.T
    chosen: list[int] = []
    for _ in range(min(count, len(cand))):
        norms = np.linalg.norm(a, axis=1)
        norms[chosen] = -1.0
        k = int(np.argmax(norms))
        chosen.append(k)
        if norms[k] > 0:
            v = a[k] / norms[k]
            a = a - np.outer(a @ v, v)
    return sorted(cand[i] for i in chosen)


def conditioning(jacs: list[np.ndarray], rows: list[int], cols: list[int]) -> float:
    """The worst normalised smallest singular value of ``J[rows, cols]`` over the samples."""
    worst = np.inf
    for j in jacs:
        a = j[np.ix_(rows, cols)]
        norm = max(np.linalg.norm(a), 1e-300)
        sv = np.linalg.svd(a / norm, compute_uv=False)
        worst = min(worst, sv[-1] if sv.size else 0.0)
    return float(worst)


def pick_columns(jacs: list[np.ndarray], rows: list[int], unknown: list[int], cands: list[int],
                 count: int, *, ordered: bool) -> list[int]:
    """Choose ``count`` loop-variable columns from ``cands`` so that the selected rows are
    well conditioned in ``unknown + chosen`` at every sampled pose. ``ordered``: take the
    user's candidates in order, skipping those that do not add rank; otherwise greedily
    take the latest candidate whose smallest singular value is within WELL_CONDITIONED of the
    best one (the manual's "last first", but never an ill-conditioned or idle column)."""
    chosen: list[int] = []
    remaining = list(cands)
    while len(chosen) < count and remaining:
        if ordered:
            c = remaining.pop(0)
            if conditioning(jacs, rows, unknown + chosen + [c]) > 1e-6:
                chosen.append(c)
            continue
        scores = [conditioning(jacs, rows, unknown + chosen + [c]) for c in remaining]
        best = max(scores)
        if best <= 1e-6:
            break
        pick = max(i for i, s in enumerate(scores) if s >= WELL_CONDITIONED * best)
        chosen.append(remaining.pop(pick))
    return chosen


class Incremental:
    """Loops analysed one after the other at one sampled configuration, in time linear in
    the number of loops.

    ``jac`` (m, n) is the scaled closure Jacobian there; ``free`` the columns that may move.
    The state is an orthonormal basis ``N`` of the null space of the rows selected so far,
    over the free columns they touch (untouched columns are free), and the sensitivities
    ``G`` of the unknowns chosen so far to the touched driving columns (``dU = G dD`` with
    the selected rows held at zero). New rows are tested against the earlier ones through
    ``N`` (their component outside the earlier rows' span), new unknowns through their
    effective columns ``J_c + J_U G_c`` (the Schur complement), so no step works on the
    whole Jacobian.
    """

    def __init__(self, jac: np.ndarray, free: np.ndarray) -> None:
        self.jac = jac
        self.free = np.zeros(jac.shape[1], dtype=bool)
        self.free[np.asarray(free, dtype=int)] = True
        self.tpos: dict[int, int] = {}  # touched column -> row of N
        self.null = np.zeros((0, 0))
        self.unknown: list[int] = []
        self.sens: dict[int, np.ndarray] = {}  # touched driving column -> dU/dc

    def columns(self, rows: list[int]) -> list[int]:
        """The free columns the rows use."""
        sub = self.jac[rows]
        return [int(c) for c in np.nonzero(np.any(sub != 0.0, axis=0) & self.free)[0]]

    def projected(self, rows: list[int]) -> np.ndarray:
        """The rows in null-space coordinates (g, d + new): their part outside the span of
        the rows added so far, isometrically."""
        cols = self.columns(rows)
        old = [c for c in cols if c in self.tpos]
        new = [c for c in cols if c not in self.tpos]
        a = self.jac[np.ix_(rows, old)] @ self.null[[self.tpos[c] for c in old]] if old \
            else np.zeros((len(rows), self.null.shape[1]))
        return np.hstack([a, self.jac[np.ix_(rows, new)]])

    def add_rows(self, rows: list[int]) -> None:
        """Add (independent) rows: the null space shrinks to their kernel."""
        if not rows:
            return
        cols = self.columns(rows)
        new = [c for c in cols if c not in self.tpos]
        b = self.projected(rows)
        d, s = self.null.shape[1], len(new)
        ext = np.zeros((self.null.shape[0] + s, d + s))
        ext[: self.null.shape[0], :d] = self.null
        ext[self.null.shape[0]:, d:] = np.eye(s)
        for c in new:
            self.tpos[c] = len(self.tpos)
        _, sv, vt = np.linalg.svd(b)
        r = rank(b) if sv.size else 0
        self.null = ext @ vt[r:].T

    def effective(self, rows: list[int], c: int) -> np.ndarray:
        """The rows' change per unit of column ``c`` with the earlier rows held closed."""
        col = self.jac[rows, c].astype(float)
        g = self.sens.get(c)
        if g is not None and self.unknown:
            col = col + self.jac[np.ix_(rows, self.unknown)] @ g
        return col

    def add_unknowns(self, rows: list[int], chosen: list[int]) -> None:
        """``chosen`` columns become the unknowns solving ``rows`` (already added): update
        the sensitivities of the remaining touched driving columns."""
        if not chosen:
            return
        s = np.column_stack([self.effective(rows, c) for c in chosen])
        touched = set(self.sens) | set(self.columns(rows))
        drivers = sorted(c for c in touched if c not in chosen and c not in self.unknown
                         and self.free[c])
        old_gc = np.column_stack([self.sens.get(c, np.zeros(len(self.unknown)))
                                  for c in chosen]) if self.unknown else None
        out: dict[int, np.ndarray] = {}
        for c in drivers:
            try:
                gc = -np.linalg.solve(s, self.effective(rows, c))
            except np.linalg.LinAlgError:
                gc = -np.linalg.lstsq(s, self.effective(rows, c), rcond=None)[0]
            gu = self.sens.get(c, np.zeros(len(self.unknown)))
            if old_gc is not None:
                gu = gu + old_gc @ gc
            out[c] = np.concatenate([gu, gc])
        self.unknown = self.unknown + list(chosen)
        self.sens = out


def local_conditioning(states: list[Incremental], rows: list[int], cols: list[int]) -> float:
    """The worst normalised smallest singular value of the rows' effective columns."""
    worst = np.inf
    for st in states:
        a = np.column_stack([st.effective(rows, c) for c in cols])
        norm = max(np.linalg.norm(a), 1e-300)
        sv = np.linalg.svd(a / norm, compute_uv=False)
        worst = min(worst, sv[-1] if sv.size else 0.0)
    return float(worst)


def greedy_rows(a: np.ndarray, count: int, taken: np.ndarray | None = None) -> list[int]:
    """``count`` rows of ``a`` independent of each other and of the rows ``taken``: the row
    with the largest component outside the span chosen so far, as column-pivoted QR."""
    a = a.astype(float).copy()
    if taken is not None and taken.size:
        q, _ = np.linalg.qr(taken.T)
        a = a - (a @ q) @ q.T
    chosen: list[int] = []
    for _ in range(min(count, a.shape[0])):
        norms = np.linalg.norm(a, axis=1)
        norms[chosen] = -1.0
        k = int(np.argmax(norms))
        chosen.append(k)
        if norms[k] > 0:
            v = a[k] / norms[k]
            a = a - np.outer(a @ v, v)
    return sorted(chosen)


def pick_loop_columns(states: list[Incremental], rows: list[int], cands: list[int],
                      count: int, *, ordered: bool) -> list[int]:
    """``count`` loop-variable columns from ``cands`` for the loop's ``rows`` (see
    :func:`pick_columns`, whose rule this applies to the effective columns)."""
    chosen: list[int] = []
    remaining = list(cands)
    while len(chosen) < count and remaining:
        if ordered:
            c = remaining.pop(0)
            if local_conditioning(states, rows, chosen + [c]) > 1e-6:
                chosen.append(c)
            continue
        scores = [local_conditioning(states, rows, chosen + [c]) for c in remaining]
        best = max(scores)
        if best <= 1e-6:
            break
        pick = max(i for i, s in enumerate(scores) if s >= WELL_CONDITIONED * best)
        chosen.append(remaining.pop(pick))
    return chosen

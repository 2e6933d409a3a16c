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

"""The ``mobility`` measure: coordinates less the rank of the full closure Jacobian."""

from __future__ import annotations

import copy

import numpy as np

from linkc.design.batch import Bound

#: Rank tolerance of the mobility measure (relative to the largest singular value).
RANK_TOL = 1e-8


def mobility(bound: Bound, x: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """Coordinates (less frozen ones) minus the rank of every generated closure equation's
    and implicit equation's Jacobian at the assembled pose (NaN where it does not)."""
    from linkc.compiler.constraints import generated_rows

    lk = bound.lk
    out = np.full(x.shape[0], np.nan)
    sel = np.nonzero(ok)[0]
    if sel.size == 0:
        return out
    view = copy.copy(lk.kernel)
    mats, scalars = lk.kernel.constants_batch(bound.P[sel])
    view.constants = lambda p: ([mats[:, i] for i in range(mats.shape[1])],  # type: ignore
                                scalars.T)
    rows = [generated_rows(lp.joint_type, lk.length_scale) for lp in lk.loops]
    _, jac, _ = view.closure(x[sel, : lk.n_tree], None, rows)
    jac = np.concatenate([jac, np.zeros(jac.shape[:2] + (len(lk.coordinates) - lk.n_tree,))],
                         axis=2)
    if lk.implicit is not None:
        _, ji = lk.implicit.fn(x[sel], bound.P[sel].T)
        jac = np.concatenate([jac, ji], axis=1)
    free = [i for i, c in enumerate(lk.coordinates) if c not in lk.frozen]
    a = jac[:, :, free] * lk.col_scale[free]
    if a.shape[1] == 0:
        out[sel] = len(free)
        return out
    sv = np.linalg.svd(a, compute_uv=False)
    rank = np.sum(sv > RANK_TOL * np.maximum(1.0, sv[:, :1]), axis=1)
    out[sel] = len(free) - rank
    return out

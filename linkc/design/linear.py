"""Linear algebra of many small square systems, one per design (row).

The loop Jacobian of a planar or spherical loop has two or three unknowns; for those,
Cramer's rule over the rows is several times faster than a stacked LAPACK solve (whose cost
per matrix is mostly call overhead). Rows whose determinant vanishes (or larger systems)
take the pseudo-inverse path of :func:`linkc.numeric.core.stacked_solve`.
"""

from __future__ import annotations

import numpy as np

from linkc.numeric.core import DenseLinear, stacked_solve

#: Largest system solved by Cramer's rule.
CRAMER_MAX = 3


def small_solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``X`` with ``a X = b`` for ``a`` (N, k, k) and ``b`` (N, k) or (N, k, q)."""
    k = a.shape[1]
    vector = b.ndim == 2
    bb = b[:, :, None] if vector else b
    if k == 0 or a.shape[0] == 0:
        return np.zeros(b.shape)
    if k > CRAMER_MAX or a.shape[2] != k:
        return _fallback(a, bb, vector)
    if k == 1:
        det = a[:, 0, 0]
        out = bb / np.where(det == 0.0, 1.0, det)[:, None, None]
    elif k == 2:
        a00, a01, a10, a11 = a[:, 0, 0], a[:, 0, 1], a[:, 1, 0], a[:, 1, 1]
        det = a00 * a11 - a01 * a10
        inv = 1.0 / np.where(det == 0.0, 1.0, det)
        b0, b1 = bb[:, 0], bb[:, 1]
        out = np.stack([(a11 * inv)[:, None] * b0 - (a01 * inv)[:, None] * b1,
                        (a00 * inv)[:, None] * b1 - (a10 * inv)[:, None] * b0], axis=1)
    else:
        c = _cofactors3(a)
        det = a[:, 0, 0] * c[:, 0, 0] + a[:, 0, 1] * c[:, 0, 1] + a[:, 0, 2] * c[:, 0, 2]
        inv = 1.0 / np.where(det == 0.0, 1.0, det)
        out = np.einsum("nji,njq->niq", c, bb) * inv[:, None, None]
    bad = (det == 0.0) | ~np.all(np.isfinite(out), axis=(1, 2))
    if bad.any():
        out[bad] = _fallback(a[bad], bb[bad], False)
    return out[:, :, 0] if vector else out


def _cofactors3(a: np.ndarray) -> np.ndarray:
    """Cofactor matrices (N, 3, 3) of (N, 3, 3) matrices: ``inv(a) = C^T / det``."""
    c = np.empty_like(a)
    for i in range(3):
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        for j in range(3):
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            c[:, i, j] = a[:, i1, j1] * a[:, i2, j2] - a[:, i1, j2] * a[:, i2, j1]
    return c


def _fallback(a: np.ndarray, b: np.ndarray, vector: bool) -> np.ndarray:
    if b.shape[2] == 1:
        out = stacked_solve(a, b[:, :, 0])[:, :, None]
    else:
        out = np.stack([stacked_solve(a, b[:, :, q]) for q in range(b.shape[2])], axis=2)
    return out[:, :, 0] if vector else out


class SmallLinear(DenseLinear):
    """:class:`DenseLinear` whose solves use :func:`small_solve`."""

    def newton_step(self, jac: np.ndarray, f: np.ndarray) -> np.ndarray:
        return small_solve(jac[:, :, self.unknown] * self.su, -f)

    def gains(self, jac: np.ndarray) -> np.ndarray:
        ju = jac[:, :, self.unknown]
        jd = jac[:, :, self.driving]
        if jd.shape[2] == 0 or ju.shape[2] == 0:
            return np.zeros((jac.shape[0], ju.shape[2], jd.shape[2]))
        return small_solve(ju, jd)

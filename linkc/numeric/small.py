"""Stacked linear algebra of many small square systems (one per frame), in closed form.

A planar or spherical loop has two or three unknowns; for such (N, k, k) stacks, Cramer's
rule over the rows is several times faster than a stacked LAPACK solve (whose cost per
matrix is mostly call overhead), and the sign of the determinant follows from the same
pivoting LAPACK's LU uses. Rows whose determinant vanishes, larger systems and non-square
ones take the general paths of :mod:`linkc.numeric.core` (pseudo-inverse where singular).

Numpy only (the compiler may use it).
"""

from __future__ import annotations

import numpy as np

from linkc.numeric.core import DenseLinear, orientation, stacked_solve

#: Largest system solved by Cramer's rule.
CRAMER_MAX = 3
#: Fewest rows for the closed forms: below, numpy's per-call overhead makes one LAPACK call
#: cheaper (and single poses, such as the steps of a sequential march, stay LAPACK's).
CRAMER_ROWS = 16


def small_solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``X`` with ``a X = b`` for ``a`` (N, k, k) and ``b`` (N, k) or (N, k, q)."""
    k = a.shape[1]
    vector = b.ndim == 2
    bb = b[:, :, None] if vector else b
    if k == 0 or a.shape[0] == 0:
        return np.zeros(b.shape)
    if k > CRAMER_MAX or a.shape[2] != k or a.shape[0] < CRAMER_ROWS:
        return _fallback(a, bb, vector)
    if k == 1:
        det = a[:, 0, 0]
        out = bb / np.where(det == 0.0, 1.0, det)[:, None, None]
    elif k == 2:
        a00, a01, a10, a11 = a[:, 0, 0], a[:, 0, 1], a[:, 1, 0], a[:, 1, 1]
        det = a00 * a11 - a01 * a10
        inv = 1.0 / np.where(det == 0.0, 1.0, det)
        b0, b1 = bb[:, 0], bb[:, 1]
        out = np.empty(bb.shape)
        out[:, 0] = (a11 * inv)[:, None] * b0 - (a01 * inv)[:, None] * b1
        out[:, 1] = (a00 * inv)[:, None] * b1 - (a10 * inv)[:, None] * b0
    else:
        c = _cofactors3(a)
        det = a[:, 0, 0] * c[:, 0, 0] + a[:, 0, 1] * c[:, 0, 1] + a[:, 0, 2] * c[:, 0, 2]
        inv = 1.0 / np.where(det == 0.0, 1.0, det)
        out = np.einsum("nji,njq->niq", c, bb) * inv[:, None, None]
    bad = det == 0.0
    if not np.all(np.isfinite(out)):
        bad |= ~np.all(np.isfinite(out), axis=(1, 2))
    if bad.any():
        out[bad] = _fallback(a[bad], bb[bad], False)
    return out[:, :, 0] if vector else out


def small_orientation(a: np.ndarray) -> np.ndarray:
    """sign(det a) of stacked square matrices a (N, k, k) (as :func:`core.orientation`):
    for k <= 2 from the pivots of the partially pivoted LU that LAPACK computes (0 where a
    pivot vanishes or an entry is not finite), else by :func:`core.orientation`."""
    if a.ndim != 3 or a.shape[1] != a.shape[2] or a.shape[1] > 2 or a.shape[1] == 0 or \
            a.shape[0] < CRAMER_ROWS:
        return orientation(a)
    with np.errstate(all="ignore"):
        if a.shape[1] == 1:
            out = np.sign(a[:, 0, 0])
        else:
            a00, a01, a10, a11 = a[:, 0, 0], a[:, 0, 1], a[:, 1, 0], a[:, 1, 1]
            keep = np.abs(a00) >= np.abs(a10)  # LAPACK's pivot: the first largest
            piv = np.where(keep, a00, a10)
            low = np.where(keep, a10, a00)
            top = np.where(keep, a01, a11)
            rest = np.where(keep, a11, a01)
            u11 = rest - (low * (1.0 / np.where(piv == 0.0, 1.0, piv))) * top
            out = np.sign(piv) * np.sign(u11) * np.where(keep, 1.0, -1.0)
    return np.where(np.isfinite(out), out, 0.0)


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


def closed_form(a: np.ndarray) -> bool:
    """True when the stack ``a`` (N, k, k) is solved by the closed forms here: square,
    k <= :data:`CRAMER_MAX` and at least :data:`CRAMER_ROWS` rows."""
    return a.shape[1] == a.shape[2] and 0 < a.shape[1] <= CRAMER_MAX and \
        a.shape[0] >= CRAMER_ROWS


class SmallLinear(DenseLinear):
    """:class:`DenseLinear` whose solves and orientations of many small square systems are
    the closed forms above (others as :class:`DenseLinear`'s, operation for operation)."""

    def newton_step(self, jac: np.ndarray, f: np.ndarray) -> np.ndarray:
        a = jac[:, :, self.unknown]
        if not closed_form(a):
            return super().newton_step(jac, f)
        return small_solve(a * self.su, -f)

    def gains(self, jac: np.ndarray) -> np.ndarray:
        ju = jac[:, :, self.unknown]
        jd = jac[:, :, self.driving]
        if jd.shape[2] == 0 or not closed_form(ju):
            return super().gains(jac)
        return small_solve(ju, jd)

    def orientation(self, jac: np.ndarray) -> np.ndarray:
        a = jac[:, :, self.unknown]
        return small_orientation(a) if closed_form(a) else super().orientation(jac)

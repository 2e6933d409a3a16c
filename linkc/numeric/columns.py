"""Many frames of a small square pose system, one array per coordinate (column layout).

The batched Newton of :mod:`linkc.numeric.core` works on rows: ``x`` (N, n), the Jacobian
packed as (N, m, n), unknown columns gathered, solved rows scattered back. For a planar or
spherical loop (up to :data:`COLUMNS_MAX` unknowns) over thousands of frames that packing
costs more than the arithmetic: numpy gathers and scatters rows of 2-D arrays about ten times
slower than it takes from 1-D arrays. Here the generated kernel's outputs are used as they
come, one (N,) array per closure row and Jacobian entry; Newton steps, sign(det J_u) and
the tangent gains ``J_u^-1 J_d`` are Cramer's rule on those arrays. Frames where J_u is
singular (or a value is not finite) come out unconverged; the caller takes them through the
general path.

Numpy only.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from linkc.numeric.single import SquareLayout, square_unknowns

#: Largest number of unknowns solved by Cramer's rule over columns.
COLUMNS_MAX = 3

Column = np.ndarray
Entries = list[list[Column]]


def usable(linkage) -> bool:
    """Generated, square, at most COLUMNS_MAX unknowns, no implicit equations."""
    return 0 < square_unknowns(linkage) <= COLUMNS_MAX


def _det(a: Entries) -> Column:
    k = len(a)
    if k == 1:
        return a[0][0]
    if k == 2:
        return a[0][0] * a[1][1] - a[0][1] * a[1][0]
    return (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]))


def cramer(a: Entries, b: list[Column]) -> tuple[list[Column], Column]:
    """``x`` with ``a x = b`` per frame and det(a): a k x k of (N,) columns, b k columns
    (NaN where det(a) vanishes)."""
    k = len(a)
    det = _det(a)
    inv = 1.0 / np.where(det == 0.0, np.nan, det)
    out = []
    for i in range(k):
        ai = [[b[r] if c == i else a[r][c] for c in range(k)] for r in range(k)]
        out.append(_det(ai) * inv)
    return out, det


def _sign(det: Column) -> Column:
    """sign(det J_u) per frame (0 where singular or not finite)."""
    return np.where(np.isfinite(det), np.sign(det), 0.0)


@dataclass
class Corrected:
    """Frames corrected by :meth:`ColumnSystem.newton`: the unknowns ``x`` (k columns),
    ``converged`` (N,), J_u and J_d (at x, or at the guess after a quick step), how far
    each frame ``moved`` from its guess (scaled) and its ``orientation`` sign(det J_u)."""

    x: list[Column]
    converged: Column
    ju: Entries
    jd: Entries
    moved: Column
    orientation: Column


class ColumnSystem(SquareLayout):
    """The pose system of ``linkage`` at its reference parameters, over columns."""

    def __init__(self, linkage) -> None:
        super().__init__(linkage, linkage.reference.p)
        self.kernel = self.batch_kernel
        self.reference = linkage.reference.x

    def evaluate(self, x: list[Column | float], n: int) -> tuple[list[Column], Entries,
                                                                 Entries]:
        """F (m columns), J_u (m x k) and J_d (m x d) at coordinate columns ``x`` (n of
        them, arrays of ``n`` frames or floats)."""
        out = self.kernel(x, self.c, self.s)

        def col(i: int) -> Column:
            v = out[i] if i >= 0 else 0.0
            return v if isinstance(v, np.ndarray) else np.full(n, float(v))

        return ([col(r) for r in range(self.m)],
                [[col(i) for i in row] for row in self.ju],
                [[col(i) for i in row] for row in self.jd])

    def coordinates(self, unknown: list[Column], driving: list[Column]) -> list:
        """All coordinate columns: the unknowns and drivers given, the others (frozen)
        at their reference values."""
        x: list = [float(v) for v in self.reference]
        for c, v in zip(self.u, unknown, strict=True):
            x[c] = v
        for c, v in zip(self.d, driving, strict=True):
            x[c] = v
        return x

    def newton(self, guess: list[Column], driving: list[Column], tol: float,
               max_iter: int, max_step: float, accept_step: float = 0.0) -> Corrected:
        """Newton from the unknowns ``guess`` at drivers ``driving`` (columns of N frames):
        every frame steps until max |F| < ``tol`` at its point (J there; converged frames
        stop moving), steps longer than ``max_step`` (scaled) shortened, at most
        ``max_iter`` steps. ``accept_step > 0``: a frame whose first step is at most that
        long (scaled) is done after it (J the one before it: the error after such a step is
        of the order of its square); the others go on as a subset."""
        n = guess[0].shape[0]
        x = [g.copy() for g in guess]
        f, ju, jd = self.evaluate(self.coordinates(x, driving), n)
        if accept_step:
            return self._first_step(x, driving, f, ju, jd, guess, tol, max_iter, max_step,
                                    accept_step)
        for it in range(max_iter + 1):
            res = np.abs(f[0])
            for r in f[1:]:
                res = np.maximum(res, np.abs(r))
            todo = ~(res < tol)
            if it == max_iter or not todo.any():
                break
            dx, _ = cramer(ju, [-v for v in f])
            big = np.abs(dx[0]) / self.su[0]
            for i, v in enumerate(dx[1:], 1):
                big = np.maximum(big, np.abs(v) / self.su[i])
            shrink = np.where(todo, np.minimum(1.0, max_step / np.maximum(big, 1e-300)), 0.0)
            for i, v in enumerate(dx):
                x[i] += v * shrink
            f, ju, jd = self.evaluate(self.coordinates(x, driving), n)
        return self._corrected(x, ~todo, ju, jd, guess)

    def _first_step(self, x, driving, f, ju, jd, guess, tol, max_iter, max_step,
                    accept_step) -> Corrected:
        """:meth:`newton` with ``accept_step``, from F and J at ``x``."""
        dx, _ = cramer(ju, [-v for v in f])
        big = np.abs(dx[0]) / self.su[0]
        for i, v in enumerate(dx[1:], 1):
            big = np.maximum(big, np.abs(v) / self.su[i])
        small = big <= accept_step
        if small.all():  # every frame at once
            return self._corrected([v + d for v, d in zip(x, dx, strict=True)],
                                   np.ones(small.shape, dtype=bool), ju, jd, guess)
        rest = np.flatnonzero(~small)
        shrink = np.minimum(1.0, max_step / np.maximum(big[rest], 1e-300))
        sub = self.newton([v[rest] + d[rest] * shrink for v, d in zip(x, dx, strict=True)],
                          [d[rest] for d in driving], tol, max(max_iter - 1, 0), max_step)
        out = [np.where(small, v + d, 0.0) for v, d in zip(x, dx, strict=True)]
        for full, part in zip(out, sub.x, strict=True):
            full[rest] = part
        converged = small.copy()
        converged[rest] = sub.converged
        merged = []
        for m, m_sub in ((ju, sub.ju), (jd, sub.jd)):
            merged.append([[np.array(e) for e in row] for row in m])
            for row, row_sub in zip(merged[-1], m_sub, strict=True):
                for full, part in zip(row, row_sub, strict=True):
                    full[rest] = part
        return self._corrected(out, converged, merged[0], merged[1], guess)

    def _corrected(self, x: list[Column], converged: Column, ju: Entries, jd: Entries,
                   guess: list[Column]) -> Corrected:
        moved = np.abs(x[0] - guess[0]) / self.su[0]
        for i in range(1, len(x)):
            moved = np.maximum(moved, np.abs(x[i] - guess[i]) / self.su[i])
        return Corrected(x, converged, ju, jd, moved, _sign(_det(ju)))

    @staticmethod
    def gains(ju: Entries, jd: Entries) -> np.ndarray:
        """Tangent gains ``G = J_u^-1 J_d`` (N, k, d)."""
        k, d = len(ju), len(jd[0]) if jd else 0
        n = ju[0][0].shape[0]
        out = np.empty((n, k, d))
        for j in range(d):
            cols, _ = cramer(ju, [row[j] for row in jd])
            for i in range(k):
                out[:, i, j] = cols[i]
        return out


_SYSTEMS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def for_linkage(linkage) -> ColumnSystem:
    """The linkage's :class:`ColumnSystem` (built once per linkage)."""
    system = _SYSTEMS.get(linkage)
    if system is None:
        system = _SYSTEMS[linkage] = ColumnSystem(linkage)
    return system

"""One frame of a small square pose system on Python floats: the sequential march's steps.

A step of the sequential continuation (tangent prediction, a few Newton iterations, the
orientation and tangent gains of the accepted point) works on one frame at a time; on
1-element numpy arrays every operation costs microseconds of call overhead, while the
generated kernel's float path evaluates a four-bar's closure rows and Jacobian in about one.
For square systems of up to :data:`SINGLE_MAX` unknowns without implicit equations the march
runs here on lists: Newton steps by Gaussian elimination with partial pivoting (as LAPACK's
LU), sign(det J_u) from the same pivots, gains ``J_u^-1 J_d`` from the same factors. The
numbers are the same iteration as :func:`linkc.numeric.core.newton`'s plain batched Newton
(each step accepted, at most ``max_step`` scaled), to rounding.

Numpy only for the inputs and the false-root check of non-planar loops.
"""

from __future__ import annotations

import math
import operator
import weakref

import numpy as np

from linkc.compiler.codegen import Generated, kernel_functions
from linkc.compiler.folding import FoldError, fold_constants
from linkc.numeric.core import CROSSING_TOL

#: Largest number of unknowns marched on floats (elimination is cubic in it).
SINGLE_MAX = 6

Matrix = list[list[float]]


def square_unknowns(linkage) -> int:
    """The number of unknowns of ``linkage``'s pose system when it is generated, square (one
    closure row per unknown) and without implicit equations, else 0."""
    ps = linkage.pose_system
    k = len(linkage.unknown_index)
    square = (ps is not None and linkage.implicit is None and ps.m == k
              and len(linkage.coordinates) == ps.n_tree)
    return k if square else 0


def usable(linkage) -> bool:
    """Whether ``linkage``'s pose system can be marched here: generated, square, at most
    SINGLE_MAX unknowns, no implicit equations."""
    return 0 < square_unknowns(linkage) <= SINGLE_MAX


class SquareLayout:
    """Where the generated pose system of ``linkage`` at parameters ``p`` keeps what a
    square solve needs: its constants ``c``, ``s``; rows ``m``; unknown and driving columns
    ``u``, ``d`` and their scales ``su``, ``sd``; the output index of each J_u and J_d entry
    (``ju``, ``jd``: m lists, -1 where the entry is structurally zero); the kernel's float
    and numpy functions with ``c`` and ``s`` folded in (``scalar_kernel``, ``batch_kernel``:
    :func:`linkc.compiler.folding.fold_constants`, the same values)."""

    def __init__(self, linkage, p: np.ndarray) -> None:
        ps = linkage.pose_system
        mats, scalars = linkage.kernel.constants(p)
        self.c, self.s = Generated.bind(mats, scalars)
        self.m = ps.m
        self.u = [int(i) for i in linkage.unknown_index]
        self.d = [int(i) for i in linkage.driving_index]
        self.su = [float(linkage.col_scale[i]) for i in self.u]
        self.sd = [float(linkage.col_scale[i]) for i in self.d]
        where = {(int(r), int(c)): self.m + e for e, (r, c) in enumerate(ps.pattern)}
        self.ju = [[where.get((r, c), -1) for c in self.u] for r in range(self.m)]
        self.jd = [[where.get((r, c), -1) for c in self.d] for r in range(self.m)]
        self.scalar_kernel, self.batch_kernel = _folded(ps.system, self.c, self.s)


#: the folded kernels of a generated system, per constants (the float and the column layouts
#: of one linkage share them)
_FOLDED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _folded(system: Generated, c: list[float], s: list[float]) -> tuple:
    """``(scalar, batch)`` functions of ``system`` with ``c`` and ``s`` folded in (its own
    functions when its source cannot be folded)."""
    known = _FOLDED.setdefault(system, {})
    key = (tuple(c), tuple(s))
    if key not in known:
        try:
            known[key] = kernel_functions(fold_constants(system._scalar.source, c, s))
        except FoldError:
            known[key] = system._scalar, system._batch
    return known[key]


class Singular(Exception):
    """J_u lost rank (or a value overflowed) at a frame: the caller takes numpy's path."""


def _lu(a: Matrix) -> tuple[Matrix, list[int], float]:
    """LU factors of the square ``a`` (copied) with partial pivoting (the first largest
    pivot, as LAPACK): ``(lu, permutation, sign of the permutation)``."""
    k = len(a)
    lu = [list(row) for row in a]
    perm = list(range(k))
    sign = 1.0
    for j in range(k):
        p = j
        big = abs(lu[j][j])
        for i in range(j + 1, k):
            if abs(lu[i][j]) > big:
                p, big = i, abs(lu[i][j])
        if not big > 0.0 or big == math.inf:
            raise Singular
        if p != j:
            lu[j], lu[p] = lu[p], lu[j]
            perm[j], perm[p] = perm[p], perm[j]
            sign = -sign
        piv = lu[j][j]
        row_j = lu[j]
        for i in range(j + 1, k):
            row = lu[i]
            f = row[j] / piv
            row[j] = f
            for c in range(j + 1, k):
                row[c] -= f * row_j[c]
    return lu, perm, sign


def _solve(lu: Matrix, perm: list[int], b: list[float]) -> list[float]:
    """``x`` with ``a x = b`` from :func:`_lu`'s factors of ``a``."""
    k = len(lu)
    y = [b[p] for p in perm]
    for i in range(k):
        row = lu[i]
        for c in range(i):
            y[i] -= row[c] * y[c]
    for i in range(k - 1, -1, -1):
        row = lu[i]
        for c in range(i + 1, k):
            y[i] -= row[c] * y[c]
        y[i] /= row[i]
    return y


def _newton_step(ju: Matrix, su: list[float], f: list[float]) -> list[float]:
    """The scaled step ``y``: ``J_u (y * su) = -f`` (two unknowns by Cramer's rule)."""
    if len(su) == 2:
        (a, b), (c, d) = ju
        a, c = a * su[0], c * su[0]
        b, d = b * su[1], d * su[1]
        det = a * d - b * c
        if det == 0.0:
            raise Singular
        return [(b * f[1] - d * f[0]) / det, (c * f[0] - a * f[1]) / det]
    scaled = [[a * s for a, s in zip(row, su, strict=True)] for row in ju]
    lu, perm, _ = _lu(scaled)
    return _solve(lu, perm, [-v for v in f])


def _orientation_and_gains_2(ju: Matrix, jd: Matrix) -> tuple[float, Matrix]:
    """:meth:`SingleFrame.orientation_and_gains` for two unknowns: the operations of
    :func:`_lu` and :func:`_solve` written out (the same numbers)."""
    (a00, a01), (a10, a11) = ju
    sign, swap = 1.0, abs(a10) > abs(a00)
    if swap:
        a00, a01, a10, a11 = a10, a11, a00, a01
        sign = -1.0
    big = abs(a00)
    if not big > 0.0 or big == math.inf:
        raise Singular
    f = a10 / a00
    u11 = a11 - f * a01
    big = abs(u11)
    if not big > 0.0 or big == math.inf:
        raise Singular
    sign = sign if a00 > 0.0 else -sign
    sign = sign if u11 > 0.0 else -sign
    top, bottom = jd
    if swap:
        top, bottom = bottom, top
    row0, row1 = [], []
    for y0, y1 in zip(top, bottom, strict=True):
        y1 = (y1 - f * y0) / u11
        row0.append((y0 - a01 * y1) / a00)
        row1.append(y1)
    return sign, [row0, row1]


class Stuck(Exception):
    """The march could not go past ``reached`` (0..1) of its step; ``x`` there."""

    def __init__(self, reached: float, x: list[float]) -> None:
        super().__init__(reached)
        self.reached, self.x = reached, x


def _row_getter(row: list[int]):
    """``out -> tuple(out[i] for i in row)``."""
    if len(row) >= 2:
        return operator.itemgetter(*row)
    if row:
        i = row[0]
        return lambda out: (out[i],)
    return lambda out: ()


class SingleFrame(SquareLayout):
    """The pose system of ``linkage`` at parameters ``p`` on one frame of floats."""

    def __init__(self, linkage, p: np.ndarray) -> None:
        super().__init__(linkage, p)
        self.kernel = self.scalar_kernel
        #: one getter per row of J_u and of J_d (its entries as a tuple)
        self._rows = tuple(tuple(map(_row_getter, m)) for m in (self.ju, self.jd))
        self.linkage, self.p = linkage, p
        self.static_bad = (bool(linkage.false_roots(linkage.reference.x[None], p)[0])
                           if linkage.static_false_roots else None)

    def evaluate(self, x: list[float]) -> tuple[list[float], Matrix, Matrix]:
        """Closure rows F (m,), J_u (m, k) and J_d (m, number of drivers) at coordinates
        ``x`` (n,)."""
        out = self.kernel(x, self.c, self.s)
        out.append(0.0)  # what the -1 of a structurally zero entry reads
        ju, jd = self._rows
        return out[: self.m], [g(out) for g in ju], [g(out) for g in jd]

    def newton(self, x: list[float], tol: float, max_iter: int, max_step: float
               ) -> tuple[list[float], float, tuple[Matrix, Matrix]]:
        """Plain Newton from ``x`` (each step accepted, shortened to ``max_step`` scaled):
        ``(x, max |F|, (J_u, J_d) at x)``; ``inf`` residual when it did not converge."""
        x = x[:]
        u, su = self.u, self.su
        f, ju, jd = self.evaluate(x)
        res = max(map(abs, f))
        for _ in range(max_iter):
            if not res >= tol or res == math.inf:
                break
            dx = _newton_step(ju, su, f)
            big = max(map(abs, dx))
            if not big < math.inf:
                raise Singular
            shrink = min(1.0, max_step / max(big, 1e-300))
            for i, c in enumerate(u):
                x[c] += dx[i] * shrink * su[i]
            f, ju, jd = self.evaluate(x)
            res = max(map(abs, f))
        return x, (res if res < tol else math.inf), (ju, jd)

    def false_root(self, x: list[float]) -> bool:
        if self.static_bad is not None:
            return self.static_bad
        return bool(self.linkage.false_roots(np.array([x]), self.p)[0])

    @staticmethod
    def orientation_and_gains(state: tuple[Matrix, Matrix]) -> tuple[float, Matrix]:
        """sign(det J_u) and the tangent gains ``G = J_u^-1 J_d`` (k, d) from ``(J_u,
        J_d)``."""
        ju, jd = state
        if len(ju) == 2:
            return _orientation_and_gains_2(ju, jd)
        lu, perm, sign = _lu(ju)
        for i in range(len(lu)):
            sign = sign if lu[i][i] > 0.0 else -sign
        cols = [_solve(lu, perm, [row[j] for row in jd]) for j in range(len(jd[0]))]
        return sign, [[col[i] for col in cols] for i in range(len(ju))]

    def at(self, x: list[float]) -> tuple[Matrix, Matrix]:
        """The Jacobian state at ``x`` (for :meth:`orientation_and_gains`)."""
        return self.evaluate(x)[1:]


def march(frame, x: list[float], d0: list[float], d1: list[float], gain: Matrix,
          curve: list[float], sign: float, tol: float, max_halvings: int
          ) -> tuple[list[float], float, Matrix]:
    """One step of the sequential continuation on ``frame`` (a :class:`SingleFrame`, or
    the motion solver's numpy rows: ``u``, ``d``, ``su``, ``sd``, ``newton(x, tol,
    max_iter, max_step) -> (x, residual, state)``, ``orientation_and_gains(state)``,
    ``at(x) -> state``, ``false_root(x)``): from ``x`` (drivers ``d0``, tangent gains
    ``gain``) to drivers ``d1`` by tangent prediction (plus the curvature estimate
    ``curve`` over the whole step), Newton correction and step halving. A corrected point
    must converge, stay near its prediction (half the predicted move), keep sign(det J_u)
    ``sign`` (unless it moved less than CROSSING_TOL: a smooth pass through a singular
    point) and be no false root. Returns ``(x, sign, gains)`` at ``d1``; raises
    :class:`Stuck` (or :class:`Singular`, from the float frame)."""
    u, su = frame.u, frame.su
    delta = [b - a for a, b in zip(d0, d1, strict=True)]
    dscale = max((abs(v / s) for v, s in zip(delta, frame.sd, strict=True)), default=0.0)

    def tangent_of(g: Matrix) -> list[float]:
        return [-sum(gi * dv for gi, dv in zip(row, delta, strict=True)) for row in g]

    tangent = tangent_of(gain)
    s, h, halvings = 0.0, 1.0, 0
    best: tuple[float, Matrix] | None = None
    while s < 1.0:
        s_new = min(1.0, s + h)
        hs = s_new - s
        guess = x[:]
        for i, c in enumerate(frame.d):
            guess[c] = d0[i] + s_new * delta[i]
        pred = [t * hs + 0.5 * cv * hs * hs for t, cv in zip(tangent, curve, strict=True)]
        for i, c in enumerate(u):
            guess[c] += pred[i]
        xn, res, state = frame.newton(guess, tol, 10, 0.5)
        dist = max((abs((xn[c] - guess[c]) / su[i]) for i, c in enumerate(u)), default=0.0)
        size = max(max((abs(v / s_) for v, s_ in zip(pred, su, strict=True)), default=0.0),
                   dscale * hs)
        if res < tol and dist <= min(0.5, 0.5 * size + 1e-9):
            new_sign, g = frame.orientation_and_gains(state)
            if (new_sign == sign or new_sign == 0.0 or sign == 0.0 or dist < CROSSING_TOL) \
                    and not frame.false_root(xn):
                x, s, best = xn, s_new, (new_sign, g)
                sign = new_sign if new_sign != 0.0 else sign
                new_tangent = tangent_of(g)
                curve = [(a - b) / hs for a, b in zip(new_tangent, tangent, strict=True)]
                tangent = new_tangent
                h = min(2.0 * h, 1.0)
                halvings = 0
                continue
        halvings += 1
        h *= 0.5
        if halvings > max_halvings or h < 0.5**max_halvings:
            raise Stuck(s, x)
    if best is None:  # nothing to move
        best = frame.orientation_and_gains(frame.at(x))
    return x, best[0], best[1]


_FRAMES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def for_linkage(linkage) -> SingleFrame:
    """The :class:`SingleFrame` of ``linkage`` at its reference parameters (built once per
    linkage: motions are solved there)."""
    frame = _FRAMES.get(linkage)
    if frame is None:
        frame = _FRAMES[linkage] = SingleFrame(linkage, linkage.reference.p)
    return frame

"""Symbolic subproblems of serial-arm inverse kinematics (Paden-Kahan 1-3; Elias & Wen,
"IK-Geo", arXiv 2211.05737, subproblem 4) as ordered solution steps.

A :class:`Derivation` collects the steps of one closed form: named *intermediates* (single
branch steps, template ``"let"``, that later steps use by name) and one step per unknown
(template ``"SP1"``, ``"SP3"``, ``"SP4"``, ...). The steps are
:class:`~linkc.symbolic.pattern_solve.Step` objects, so the result plugs into the template
solver's machinery (branches, conditions, :mod:`linkc.symbolic.program`). Vectors are 3-tuples
of sympy expressions; a rotation ``R(k, t)`` about a unit axis ``k`` acts as
``c v + s (k x v) + (1 - c)(k . v) k`` with ``c, s = cos t, sin t``.

Solutions (angles by ``atan2``):

- SP1 ``R(k, t) p = q``: ``t = atan2(k . (p x q), p . q - (k . p)(k . q))``;
- SP4 ``h . R(k, t) p = d``, i.e. ``a cos t + b sin t = c`` with ``a = h . (p - (k . p) k)``,
  ``b = h . (k x p)``, ``c = d - (h . k)(k . p)``:
  ``t = atan2(b, a) +- atan2(sqrt(a^2 + b^2 - c^2), c)``, real iff ``a^2 + b^2 >= c^2``;
- SP3 ``|R(k, t) p1 + p2| = delta`` is SP4 with ``h = p2``,
  ``d = (delta^2 - |p1|^2 - |p2|^2) / 2``;
- a prismatic distance ``|p + t h| = delta`` (unit ``h``):
  ``t = -(p . h) +- sqrt((p . h)^2 - |p|^2 + delta^2)``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import sympy as sp

from .pattern_solve import Condition, Step

Vec = tuple[sp.Expr, sp.Expr, sp.Expr]
ZERO: Vec = (sp.Integer(0), sp.Integer(0), sp.Integer(0))


def add(u: Vec, v: Vec) -> Vec:
    return (u[0] + v[0], u[1] + v[1], u[2] + v[2])


def sub(u: Vec, v: Vec) -> Vec:
    return (u[0] - v[0], u[1] - v[1], u[2] - v[2])


def scale(k: sp.Expr, v: Vec) -> Vec:
    return (k * v[0], k * v[1], k * v[2])


def dot(u: Vec, v: Vec) -> sp.Expr:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def cross(u: Vec, v: Vec) -> Vec:
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def tidy(expr: sp.Expr) -> sp.Expr:
    """Expanded form (the expressions here are polynomials in a few symbols)."""
    return sp.expand(expr)


def tidy_vec(v: Vec) -> Vec:
    return (tidy(v[0]), tidy(v[1]), tidy(v[2]))


def matvec(m: sp.MatrixBase, v: Vec) -> Vec:
    """``m[:3, :3] @ v``."""
    return tuple(m[i, 0] * v[0] + m[i, 1] * v[1] + m[i, 2] * v[2] for i in range(3))


def tmatvec(m: sp.MatrixBase, v: Vec) -> Vec:
    """``m[:3, :3].T @ v``."""
    return tuple(m[0, i] * v[0] + m[1, i] * v[1] + m[2, i] * v[2] for i in range(3))


def rotate(k: Vec, c: sp.Expr, s: sp.Expr, v: Vec) -> Vec:
    """``R(k, t) v`` for a unit axis ``k`` with ``c, s = cos t, sin t`` (expanded)."""
    kv = dot(k, v)
    kxv = cross(k, v)
    return tidy_vec(tuple(c * v[i] + s * kxv[i] + (1 - c) * kv * k[i] for i in range(3)))


def rotation_matrix(k: Vec, c: sp.Expr, s: sp.Expr) -> sp.Matrix:
    """The 3x3 matrix of ``R(k, t)`` (unit ``k``)."""
    cols = [rotate(k, c, s, e) for e in ((1, 0, 0), (0, 1, 0), (0, 0, 1))]
    return sp.Matrix(3, 3, lambda i, j: cols[j][i])


class DegenerateStep(ValueError):
    """A subproblem that has no solution for any target (its coefficients vanish
    identically: an axis along the vector it should turn)."""


def _trivial(expr: sp.Expr) -> bool:
    return bool(expr.is_Number or expr.is_Symbol or (-expr).is_Symbol)


class Derivation:
    """The ordered steps of one closed form (intermediates and subproblem steps).

    ``reserved``: names the intermediates must not take (the model's symbols); intermediates
    are named ``k1, k2, ...`` in order, skipping reserved names.
    """

    def __init__(self, reserved: Iterable[str] = ()) -> None:
        self.reserved = set(reserved)
        self.steps: list[Step] = []
        self._counter = 0
        self._trig: dict[sp.Symbol, tuple[sp.Expr, sp.Expr]] = {}

    # -- names ----------------------------------------------------------------------------

    def fresh(self) -> sp.Symbol:
        """The next free intermediate name."""
        while True:
            self._counter += 1
            name = f"k{self._counter}"
            if name not in self.reserved:
                return sp.Symbol(name, real=True)

    def let(self, expr: sp.Expr, note: str = "") -> sp.Expr:
        """A named intermediate for ``expr`` (numbers and plain symbols are returned as they
        are)."""
        expr = tidy(expr)
        if _trivial(expr):
            return expr
        sym = self.fresh()
        self.steps.append(Step("let", (sym,), (), (((sym, expr),),), (), (), note))
        return sym

    def let_vec(self, v: Vec, note: str = "") -> Vec:
        return tuple(self.let(c, note) for c in v)

    def _coefficients(self, values: Sequence[sp.Expr]) -> tuple[list, list[sp.Expr]]:
        """Coefficient symbols for the non-trivial ``values`` (step-local intermediates)."""
        pairs, out = [], []
        for value in values:
            value = tidy(value)
            if _trivial(value):
                out.append(value)
                continue
            sym = self.fresh()
            pairs.append((sym, value))
            out.append(sym)
        return pairs, out

    # -- angles ---------------------------------------------------------------------------

    def trig(self, q: sp.Symbol, sign: int = 1) -> tuple[sp.Expr, sp.Expr]:
        """``(cos, sin)`` of ``sign * q`` for a solved angle: the symbols its step assigns
        (no trigonometric call is evaluated for them)."""
        c, s_ = self._trig[q]
        return c, sign * s_

    def _trig_names(self, q: sp.Symbol) -> tuple[sp.Symbol, sp.Symbol]:
        names = []
        for f in ("cos", "sin"):
            name = f"{f}_{q.name}"
            sym = sp.Symbol(name, real=True) if name not in self.reserved else self.fresh()
            self.reserved.add(sym.name)
            names.append(sym)
        self._trig[q] = (names[0], names[1])
        return names[0], names[1]

    # -- subproblem steps -----------------------------------------------------------------

    def cos_sin_equation(self, unknown: sp.Symbol, a: sp.Expr, b: sp.Expr, c: sp.Expr,
                         template: str, note: str) -> None:
        """``a cos t + b sin t = c``: two branches (the ``+`` root first). Each branch
        assigns ``cos t = (a c -+ b e) / r2``, ``sin t = (b c +- a e) / r2`` (``e =
        sqrt(a^2 + b^2 - c^2)``, ``r2 = a^2 + b^2``) and ``t = atan2(sin t, cos t)``."""
        ka, kb, kc = self.let(a), self.let(b), self.let(c)
        disc = ka**2 + kb**2 - kc**2
        radius = tidy(ka**2 + kb**2)
        if radius.is_number and radius == 0:
            raise DegenerateStep(f"{note}: a cos t + b sin t has a = b = 0")
        pairs, (ke, kr) = self._coefficients((sp.sqrt(disc), radius))
        cs, ss = self._trig_names(unknown)
        branches = tuple(((cs, (ka * kc - sign * kb * ke) / kr),
                          (ss, (kb * kc + sign * ka * ke) / kr),
                          (unknown, sp.atan2(ss, cs))) for sign in (1, -1))
        conditions = [Condition("real", disc, template)]
        if not (radius.is_number and radius != 0):
            conditions.append(Condition("nonzero", radius, template))
        self.steps.append(Step(template, (unknown,), tuple(pairs), branches, tuple(conditions),
                               (), note))

    def sp4(self, unknown: sp.Symbol, h: Vec, p: Vec, k: Vec, d: sp.Expr, note: str,
            template: str = "SP4") -> None:
        """``h . R(k, t) p = d`` for ``t`` (``k`` unit)."""
        kp = dot(k, p)
        a = dot(h, sub(p, scale(kp, k)))
        b = dot(h, cross(k, p))
        c = d - dot(h, k) * kp
        self.cos_sin_equation(unknown, a, b, c, template, note)

    def sp3(self, unknown: sp.Symbol, p1: Vec, p2: Vec, k: Vec, delta_squared: sp.Expr,
            note: str) -> None:
        """``|R(k, t) p1 + p2|^2 = delta_squared`` for ``t``."""
        d = (delta_squared - dot(p1, p1) - dot(p2, p2)) / 2
        self.sp4(unknown, p2, p1, k, d, note, template="SP3")

    def sp1(self, unknown: sp.Symbol, k: Vec, p: Vec, q: Vec, note: str,
            template: str = "SP1") -> None:
        """``R(k, t) p = q`` for ``t`` (one branch; degenerate when ``p`` is along ``k``):
        ``x = p . q - (k . p)(k . q)``, ``y = k . (p x q)``, ``t = atan2(y, x)``."""
        kx = self.let(dot(p, q) - dot(k, p) * dot(k, q))
        ky = self.let(dot(k, cross(p, q)))
        size = tidy(kx**2 + ky**2)
        if size.is_number and size == 0:
            raise DegenerateStep(f"{note}: the vector to turn lies on the axis")
        pairs, (rho,) = self._coefficients((sp.sqrt(size),))
        cs, ss = self._trig_names(unknown)
        conditions = []
        if not (size.is_number and size != 0):
            conditions.append(Condition("nonzero", size, template))
        self.steps.append(Step(template, (unknown,), tuple(pairs),
                               (((cs, kx / rho), (ss, ky / rho),
                                 (unknown, sp.atan2(ky, kx))),), tuple(conditions), (), note))

    def line_distance(self, unknown: sp.Symbol, p: Vec, h: Vec, delta_squared: sp.Expr,
                      note: str) -> None:
        """``|p + t h|^2 = delta_squared`` for a length ``t`` (unit ``h``): two branches."""
        kb = self.let(dot(p, h))
        kc = self.let(dot(p, p) - delta_squared)
        disc = kb**2 - kc
        pairs, (ke,) = self._coefficients((sp.sqrt(disc),))
        branches = tuple(((unknown, -kb + sign * ke),) for sign in (1, -1))
        self.steps.append(Step("SP3P", (unknown,), tuple(pairs), branches,
                               (Condition("real", disc, "SP3P"),), (), note))

    def linear(self, unknown: sp.Symbol, a: sp.Expr, b: sp.Expr, note: str) -> None:
        """``a t = b`` for ``t``."""
        ka, kb = self.let(a), self.let(b)
        conditions = () if (ka.is_number and ka != 0) else (Condition("nonzero", ka, "LIN"),)
        self.steps.append(Step("LIN", (unknown,), (), (((unknown, tidy(kb / ka)),),),
                               conditions, (), note))

    def assign(self, unknown: sp.Symbol, expr: sp.Expr, note: str) -> None:
        """``unknown = expr`` (e.g. the last of three parallel joints by subtraction)."""
        self.steps.append(Step("SUM", (unknown,), (), (((unknown, tidy(expr)),),), (), (),
                               note))

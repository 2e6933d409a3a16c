"""Planar rigid transforms, 2-vectors and exact angles for the planar solver.

A :class:`PT` maps a link's plane coordinates into its reference's (rotation by ``theta``
about the plane normal, counter-clockwise, then the offset); a :class:`View` is a free pair
seen between the two composites it joins (joint points, angle relation, slide direction).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .derivation import tidy

Vec = tuple[sp.Expr, sp.Expr]


# --- planar rigid transforms -----------------------------------------------------------------


@dataclass(frozen=True)
class PT:
    """Planar rigid transform ``x -> R(theta) x + (x, y)``; ``c``, ``s`` = cos, sin theta.
    ``exact``: theta is a plain angle expression (no intermediate), so cos/sin stay trig."""

    theta: sp.Expr
    c: sp.Expr
    s: sp.Expr
    x: sp.Expr
    y: sp.Expr
    exact: bool = True

    @staticmethod
    def rotation(theta: sp.Expr) -> PT:
        return PT(theta, sp.cos(theta), sp.sin(theta), sp.Integer(0), sp.Integer(0))

    @staticmethod
    def translation(p: Vec) -> PT:
        return PT(sp.Integer(0), sp.Integer(1), sp.Integer(0), p[0], p[1])

    def rotate(self, v: Vec) -> Vec:
        return (self.c * v[0] - self.s * v[1], self.s * v[0] + self.c * v[1])

    def apply(self, p: Vec) -> Vec:
        r = self.rotate(p)
        return (self.x + r[0], self.y + r[1])

    def then(self, other: PT) -> PT:
        """``self ∘ other`` (other's frame expressed in self's reference)."""
        theta = self.theta + other.theta
        if self.exact and other.exact:
            c, s = sp.cos(theta), sp.sin(theta)
        else:
            c = self.c * other.c - self.s * other.s
            s = self.s * other.c + self.c * other.s
        x, y = self.apply((other.x, other.y))
        return PT(theta, c, s, x, y, self.exact and other.exact)

    def inverse(self) -> PT:
        x, y = PT(-self.theta, self.c, -self.s, 0, 0, self.exact).rotate((-self.x, -self.y))
        return PT(-self.theta, self.c, -self.s, x, y, self.exact)

    def turned(self, angle: sp.Expr) -> PT:
        """The same origin, rotated further by the exact ``angle``."""
        return PT(self.theta, self.c, self.s, 0, 0, self.exact).then(PT.rotation(angle))


def _sub(a: Vec, b: Vec) -> Vec:
    return (a[0] - b[0], a[1] - b[1])


def _add(a: Vec, b: Vec) -> Vec:
    return (a[0] + b[0], a[1] + b[1])


def _scale(k: sp.Expr, a: Vec) -> Vec:
    return (k * a[0], k * a[1])


def _dot(a: Vec, b: Vec) -> sp.Expr:
    return a[0] * b[0] + a[1] * b[1]


def _cross(a: Vec, b: Vec) -> sp.Expr:
    return a[0] * b[1] - a[1] * b[0]


def pangle(c: sp.Expr, s: sp.Expr) -> sp.Expr:
    """An exact angle with cosine ``c`` and sine ``s`` (``atan2(s, c)`` when no plainer
    form is recognised: ``(cos e, sin e) -> e``, quarter turns and reflections of it)."""
    c, s = tidy(c, True), tidy(s, True)
    args = sorted({f.args[0] for f in (c + s).atoms(sp.sin, sp.cos)}, key=sp.default_sort_key)
    for e in args:  # also numbers: (cos(pi/9), sin(pi/9)) is pi/9, not atan(tan(pi/9))
        for sign in (1, -1):
            for quarter in range(4):
                phi = sign * e + quarter * sp.pi / 2
                if (sp.expand(sp.expand_trig(c - sp.cos(phi))) == 0
                        and sp.expand(sp.expand_trig(s - sp.sin(phi))) == 0):
                    return tidy(phi)
    if c.is_number and s.is_number:
        return tidy(sp.atan2(s, c))
    return sp.atan2(s, c)


@dataclass(frozen=True)
class View:
    """A free pair between composites ``I`` (its lower link's) and ``J``: joint points
    ``PI``/``PJ`` in the composites' frames; ``theta_J - theta_I = kappa + sigma q'`` (R) or
    ``kappa`` (T, slide direction ``u`` in I's frame)."""

    pair: int
    name: str
    kind: str
    I: int  # noqa: E741 - the lower composite
    J: int
    PI: Vec
    PJ: Vec
    kappa: sp.Expr
    sigma: int
    u: Vec
    variable: str
    offset: sp.Expr

    def point(self, comp: int) -> Vec:
        return self.PI if comp == self.I else self.PJ

    def other(self, comp: int) -> int:
        return self.J if comp == self.I else self.I

"""Spherical units in closed form (every rotation axis through one point).

Only orientations matter: each link's rotation ``R`` (3x3, in the unit's reference link's
frame); a rotational pair between composites I and J reads ``R_J = R_I F Rz(q') G`` with
constant ``F``, ``G``. The unit's dyads are spherical RRR dyads: the known axes ``a`` (of the
first pair, on a known composite) and the second known composite's pair, whose rotation
``phi`` carries the middle axis ``b(phi)``; the link between them keeps the angle ``alpha``
between its two axes: ``a . b(phi) = cos alpha``, the spherical four-bar's input/output
equation ``A cos phi + B sin phi = C``, so ``phi = atan2(B, A) +- acos(C / sqrt(A^2 + B^2))``
(written algebraically as cos and sin of phi). The first link then turns about ``a`` until its
middle axis is ``b`` (Paden-Kahan subproblem 1). Every joint variable follows from the
composites' rotations: ``Rz(q') = F^T R_I^T R_J G^T``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from linkc.expr import symbol

from .derivation import Derivation, tidy
from .structure import (
    Dyad,
    NotSolvable,
    Structure,
    Unit,
    dyad_order,
    reference_link,
    rerooted_path,
    unit_pairs,
)

EZ = sp.Matrix([0, 0, 1])


def _rz(c: sp.Expr, s: sp.Expr) -> sp.Matrix:
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@dataclass(frozen=True)
class SphericalView:
    """Free pair ``pair`` between composites ``I`` (lower) and ``J``:
    ``R_J = R_I F Rz(q + offset) G``."""

    pair: int
    name: str
    I: int  # noqa: E741
    J: int
    F: sp.Matrix
    G: sp.Matrix
    variable: str
    offset: sp.Expr

    def axis(self, comp: int) -> sp.Matrix:
        """The joint axis in composite ``comp``'s frame."""
        return self.F * EZ if comp == self.I else self.G.T * EZ

    def oriented(self, start: int) -> tuple[sp.Matrix, sp.Matrix, int]:
        """``(F', G', sign)`` with ``R_other = R_start F' Rz(sign q') G'``."""
        if start == self.I:
            return self.F, self.G, 1
        return self.G.T, self.F.T, -1


class SphericalPlan:
    """The branch-independent part of a spherical unit; :meth:`run` derives one branch."""

    def __init__(self, st: Structure, unit: Unit) -> None:
        self.st, self.unit = st, unit
        self.ref = reference_link(st, unit)
        for k in unit_pairs(st, unit, self.ref):
            f = st.forms[k]
            if f is None or f.kinds not in ("", "R"):
                raise NotSolvable(f"pair {st.linkage.pairs[k].name!r} is "
                                  f"{st.linkage.pairs[k].type}: a spherical unit is solved for "
                                  "rotational pairs only")
        edges = st.linkage.graph.edges
        self.ground = st.composite_of[0]
        ground = st.composites[self.ground]
        self.rel: dict[int, sp.Matrix] = {}
        for k in unit.pairs:
            for link in (edges[k].lower, edges[k].upper):
                if st.composite_of[link] == self.ground:
                    self.rel[link] = self._chain(rerooted_path(st, ground, self.ref, link))
        for c in unit.composites:
            comp = st.composites[c]
            for m in comp.members:
                self.rel[m] = self._chain(comp.path(m))
        self.views = {k: self._view(k) for k in unit.pairs}
        self.dyads, left = dyad_order(st, unit, list(unit.pairs))
        if left:
            names = ", ".join(repr(st.linkage.links[m]) for c in left
                              for m in st.composites[c].members)
            raise NotSolvable(f"links {names} are not a chain of spherical dyads")

    def _rotation(self, pair: int) -> sp.Matrix:
        f = self.st.forms[pair]
        m = f.left[:3, :3]
        for motion, v, off in f.motions:
            q = symbol(v) + off
            m = m * _rz(sp.cos(q), sp.sin(q))
            assert motion.kind == "R" and motion.axis == 2
        return m * f.right[:3, :3]

    def _chain(self, steps) -> sp.Matrix:
        out = sp.eye(3)
        for pair, a, _ in steps:
            r = self._rotation(pair)
            out = out * (r if a == self.st.forms[pair].lower else r.T)
        return out.applyfunc(lambda e: tidy(e, True))

    def _view(self, k: int) -> SphericalView:
        st, f = self.st, self.st.forms[k]
        fm = (self.rel[f.lower] * f.left[:3, :3]).applyfunc(lambda e: tidy(e, True))
        gm = (f.right[:3, :3] * self.rel[f.upper].T).applyfunc(lambda e: tidy(e, True))
        _, variable, offset = f.motions[0]
        return SphericalView(k, f.name, st.composite_of[f.lower], st.composite_of[f.upper],
                             fm, gm, variable, offset)

    def structure(self) -> list[dict]:
        names = self.st.linkage.links
        return [{"dyad": n, "type": "spherical RRR",
                 "links": [[names[m] for m in self.st.composites[c].members]
                           for c in (dy.first, dy.second)],
                 "pairs": [self.st.linkage.pairs[k].name for k in dy.pairs]}
                for n, dy in enumerate(self.dyads, 1)]

    def _label(self, comp: int) -> str:
        names = self.st.linkage.links
        return "+".join(names[m] for m in self.st.composites[comp].members)

    def _let_matrix(self, d: Derivation, m: sp.Matrix, what: str) -> sp.Matrix:
        return sp.Matrix(3, 3, lambda i, j: d.let(m[i, j], f"R[{i + 1},{j + 1}] of {what}"))

    def _let_vector(self, d: Derivation, v: sp.Matrix, what: str) -> sp.Matrix:
        return sp.Matrix([d.let(v[i], f"{'xyz'[i]} of {what}") for i in range(3)])

    def run(self, d: Derivation) -> None:
        poses: dict[int, sp.Matrix] = {self.ground: sp.eye(3)}
        for n, dy in enumerate(self.dyads, 1):
            self._dyad(d, poses, dy, n)
        for k in self.unit.pairs:
            v = self.views[k]
            m = v.F.T * poses[v.I].T * poses[v.J] * v.G.T
            d.outputs[v.variable] = tidy(sp.atan2(tidy(m[1, 0]), tidy(m[0, 0])) - v.offset)

    def _dyad(self, d: Derivation, poses: dict[int, sp.Matrix], dy: Dyad, n: int) -> None:
        v1, v12, v2 = (self.views[k] for k in dy.pairs)
        (k1, k2), u1, u2 = dy.known, dy.first, dy.second
        la, lb = self._label(u1), self._label(u2)
        a = self._let_vector(d, poses[k1] * v1.axis(k1), f"the axis of pair {v1.name!r}")
        f2, g2, _ = v2.oriented(k2)
        w = self._let_vector(d, f2.T * poses[k2].T * a, f"the axis of pair {v1.name!r} in the "
                             f"joint frame of pair {v2.name!r}")
        v = (g2 * v12.axis(u2)).applyfunc(tidy)
        cos_alpha = tidy(v1.axis(u1).dot(v12.axis(u1)))
        big_a = d.let(w[0] * v[0] + w[1] * v[1], f"dyad {n}: A of A cos(phi) + B sin(phi) = C")
        big_b = d.let(w[1] * v[0] - w[0] * v[1], f"dyad {n}: B of A cos(phi) + B sin(phi) = C")
        big_c = d.let(cos_alpha - w[2] * v[2], f"dyad {n}: C of A cos(phi) + B sin(phi) = C")
        r2 = d.let(big_a**2 + big_b**2, f"dyad {n}: A^2 + B^2")
        d.require("nonzero", r2, f"dyad {n} is degenerate: the axes of pairs {v1.name!r} and "
                  f"{v2.name!r} coincide")
        disc = d.let(r2 - big_c**2, f"dyad {n}: A^2 + B^2 - C^2")
        d.require("real", disc, f"dyad {n} cannot close: |C| > sqrt(A^2 + B^2)")
        sg = 1 if d.choose(f"dyad {n} (spherical RRR): phi = atan2(B, A) + (+) or - (-) "
                           f"acos(C / sqrt(A^2 + B^2)), phi the turn of pair {v2.name!r}",
                           ("+", "-")) == 0 else -1
        root = d.let(sg * sp.sqrt(disc), f"dyad {n}: signed sqrt(A^2 + B^2 - C^2)")
        cphi = d.let((big_a * big_c - big_b * root) / r2, f"dyad {n}: cos(phi)")
        sphi = d.let((big_b * big_c + big_a * root) / r2, f"dyad {n}: sin(phi)")
        poses[u2] = self._let_matrix(d, poses[k2] * f2 * _rz(cphi, sphi) * g2, f"link {lb}")
        b = self._let_vector(d, poses[u2] * v12.axis(u2), f"the axis of pair {v12.name!r}")
        f1, g1, _ = v1.oriented(k1)
        p = (g1 * v12.axis(u1)).applyfunc(tidy)
        q = self._let_vector(d, f1.T * poses[k1].T * b, f"the axis of pair {v12.name!r} in the "
                             f"joint frame of pair {v1.name!r}")
        n1 = tidy(p[0] ** 2 + p[1] ** 2)
        d.require("nonzero", n1, f"dyad {n} is degenerate: link {la}'s axes coincide")
        cpsi = d.let((p[0] * q[0] + p[1] * q[1]) / n1, f"dyad {n}: cos of the turn of pair "
                     f"{v1.name!r}")
        spsi = d.let((p[0] * q[1] - p[1] * q[0]) / n1, f"dyad {n}: sin of the turn of pair "
                     f"{v1.name!r}")
        poses[u1] = self._let_matrix(d, poses[k1] * f1 * _rz(cpsi, spsi) * g1, f"link {la}")

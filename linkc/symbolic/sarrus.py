"""Two planar limbs between a known link and a plate (the Sarrus linkage) in closed form.

Recognised structurally: the unit is one loop of rotational pairs, split at a *plate* into a
*driven limb* of two free pairs and a *free limb* of three, the axes of each limb parallel
(same sense) and the two limbs' planes not parallel; moved through a few driver values with
the numeric solver, the plate keeps its orientation ``R0`` (recognised exactly), so the sum of
each limb's angles is fixed. A limb from the reference link to the plate is
``A0 Rz(f1) B1 Rz(f2) B2 ...`` (``f = +-(q + offset)``, ``Bi`` turns about z by ``gi`` and
shifts by ``ti``, in the first axis' frame). Driven limb: the plate's position is
``p = c0 + F Rz(f1) t1`` (``c0`` known from ``R0``). Free limb: the plate's position in its
first axis' frame ``w`` has a fixed height ``w_z = t1_z + t2_z``, a plane ``nA . p = h``; with
``m = F^T nA``: ``A cos f1 + B sin f1 = D`` (``A = m_x t1_x + m_y t1_y``, ``B = m_y t1_x -
m_x t1_y``, ``D = h - nA . c0 - m_z t1_z``; the first choice). Then ``w``'s planar part is a
two-link inverse problem: ``|w - Rz(f1) t1| = |t2|`` (the same equation, the second choice),
``f1 + g1 + f2`` aims ``t2`` at ``w - Rz(f1) t1``; each limb's last angle completes its sum.
"""

from __future__ import annotations

import sympy as sp

from linkc.compiler.joints import symbolic_motion
from linkc.expr import symbol

from .derivation import Derivation, tidy
from .platform import PlatformPlan
from .structure import NotSolvable, Structure, Unit, reference_link

METHOD = "planar limbs"
AXIS_TOL = 1e-9


class SarrusPlan:
    """The branch-independent part; :meth:`run` derives one branch (see the module doc)."""

    method = "sarrus"
    _transform = PlatformPlan._transform
    _chain = PlatformPlan._chain
    _relative_poses = PlatformPlan._relative_poses
    _platform_rotation = PlatformPlan._platform_rotation
    _orientation = PlatformPlan._orientation

    def __init__(self, st: Structure, unit: Unit) -> None:
        self.st, self.unit = st, unit
        self.ref = reference_link(st, unit)
        self.ground = st.composite_of[0]
        pairs, comps = self._loop()
        self.limbs = self._split(pairs, comps)
        self.rel = self._relative_poses()
        self.r0 = self._orientation()

    # ----------------------------------------------------------------- recognition
    def _ends(self, k: int) -> tuple[int, int]:
        e = self.st.linkage.graph.edges[k]
        return self.st.composite_of[e.lower], self.st.composite_of[e.upper]

    def _loop(self) -> tuple[list[int], list[int]]:
        """The unit's pairs in loop order from the known link, and the composites between."""
        st, unit = self.st, self.unit
        why = "not two planar limbs (one loop of five plain revolutes from a known link)"
        if len(unit.pairs) != 5 or len(unit.composites) != 4:
            raise NotSolvable(why)
        for k in unit.pairs:
            f = st.forms[k]
            if f is None or f.kinds != "R" or f.motions[0][0].axis != 2 \
                    or f.motions[0][0].coefficient != 1.0:
                raise NotSolvable(why)
        start = [k for k in unit.pairs if self.ground in self._ends(k)]
        if len(start) != 2:
            raise NotSolvable(why)
        pairs, comps, at = [start[0]], [], self.ground
        while True:
            a, b = self._ends(pairs[-1])
            at = b if a == at else a
            if at == self.ground:
                break
            nxt = [k for k in unit.pairs if at in self._ends(k) and k != pairs[-1]]
            if len(nxt) != 1 or at in comps:
                raise NotSolvable(why)
            comps.append(at)
            pairs.append(nxt[0])
        if len(pairs) != 5:
            raise NotSolvable(why)
        return pairs, comps

    def _split(self, pairs: list[int], comps: list[int]) -> list[list[tuple[int, int, int]]]:
        """[driven limb, free limb] as (pair, from link, to link) steps from the known link,
        choosing the plate where each limb's axes are parallel."""
        for i in (2, 3):
            limbs = [self._steps(pairs[:i]), self._steps(pairs[i:][::-1])]
            if all(self._parallel(limb) for limb in limbs) and \
                    not self._parallel([limbs[0][0], limbs[1][0]], either_sense=True):
                self.platform = comps[i - 1]
                return sorted(limbs, key=len)
        raise NotSolvable("not two planar limbs: no split of the loop into a limb of two and "
                          "a limb of three parallel revolutes, the limbs not parallel")

    def _steps(self, pairs: list[int]) -> list[tuple[int, int, int]]:
        edges = self.st.linkage.graph.edges
        out, at = [], self.ground
        for k in pairs:
            e = edges[k]
            lo, up = self.st.composite_of[e.lower], self.st.composite_of[e.upper]
            out.append((k, e.lower, e.upper) if lo == at else (k, e.upper, e.lower))
            at = up if lo == at else lo
        return out

    def _parallel(self, limb, either_sense: bool = False) -> bool:
        """The pairs' axes parallel (the same sense unless ``either_sense``)."""
        import numpy as np

        axes = [self.st.joint_frame(k)[:3, 2] for k, _, _ in limb]
        dots = [float(np.dot(axes[0], a)) for a in axes]
        return all(abs((abs(c) if either_sense else c) - 1.0) < AXIS_TOL for c in dots)

    # ----------------------------------------------------------------- derivation
    def structure(self) -> list[dict]:
        lk = self.st.linkage
        names = lk.links
        plate = [names[m] for m in self.st.composites[self.platform].members]
        return [{"type": METHOD, "plate": plate,
                 "links": [names[m] for _, _, b in limb for m in
                           self.st.composites[self.st.composite_of[b]].members
                           if names[m] not in plate],
                 "pairs": [lk.pairs[k].name for k, _, _ in limb]} for limb in self.limbs]

    def _step(self, k: int, a: int) -> tuple[sp.Matrix, int, sp.Matrix]:
        """Pair ``k`` from link ``a``: ``pre Rz(s (q + offset)) post``."""
        from linkc.compiler.transforms import rigid_inverse

        f = self.st.forms[k]
        if a == f.lower:
            return f.left, 1, f.right
        return rigid_inverse(f.right), -1, rigid_inverse(f.left)

    def _inside(self, entry: int, exit_: int | None) -> sp.Matrix:
        """``T_entry_exit`` inside one unknown composite (exit None: its representative)."""
        from linkc.compiler.transforms import rigid_inverse

        m = rigid_inverse(self.rel[entry])
        return m if exit_ is None else m * self.rel[exit_]

    def _factors(self, limb) -> tuple[sp.Matrix, list[int], list[sp.Matrix]]:
        """``A0`` (reference link -> first axis), signs, ``[B1, B2, ...]`` of a limb."""
        steps = [self._step(k, a) for k, a, _ in limb]
        a0 = self.rel[limb[0][1]] * steps[0][0]
        bs = []
        for j, (_, _, post) in enumerate(steps):
            nxt = (self._inside(limb[j][2], limb[j + 1][1]) * steps[j + 1][0]
                   if j + 1 < len(steps) else self._inside(limb[j][2], None))
            b = (post * nxt).applyfunc(tidy)
            if j + 1 < len(steps) and (tidy(b[2, 2]) != 1 or b[0, 2] != 0 or b[1, 2] != 0):
                raise NotSolvable(f"pair {self.st.linkage.pairs[limb[j + 1][0]].name!r}: its "
                                  "axis is not its limb's first axis (same sense) exactly")
            bs.append(b)
        return a0.applyfunc(tidy), [s for _, s, _ in steps], bs

    def _total(self, d: Derivation, a0: sp.Matrix, last: sp.Matrix, what: str) -> sp.Expr:
        """The limb's summed turn: the rotation of ``A0^-1 R0 Blast^-1`` about z."""
        r = (a0[:3, :3].T * self.r0 * last[:3, :3].T).applyfunc(tidy)
        if tidy(r[2, 2]) != 1:
            raise NotSolvable("the plate's orientation is not a turn about a limb's axis")
        return d.let(sp.atan2(r[1, 0], r[0, 0]), f"summed turn of {what}")

    def _output(self, d: Derivation, k: int, s: int, phi: sp.Expr) -> None:
        (_, v, off), = self.st.forms[k].motions
        d.outputs[v] = tidy(s * phi - off)

    @staticmethod
    def _gamma(b: sp.Matrix) -> sp.Expr:
        return tidy(sp.atan2(b[1, 0], b[0, 0]))

    def _coefficients(self, d: Derivation, m, t, rhs, what: str):
        """``A, B, D, A^2 + B^2`` of ``m . Rz(f) t = rhs`` (xy parts), with its conditions."""
        a = d.let(m[0] * t[0] + m[1] * t[1], f"cosine coefficient of {what}")
        b = d.let(m[1] * t[0] - m[0] * t[1], f"sine coefficient of {what}")
        c = d.let(rhs, f"right-hand side of {what}'s equation A cos + B sin = D")
        h2 = d.let(a**2 + b**2, f"A^2 + B^2 of {what}")
        d.require("nonzero", h2, f"{what}: degenerate equation (limbs parallel or a link on "
                  "its axis)")
        d.require("real", h2 - c**2, f"{what}: the limbs cannot reach each other")
        return a, b, c, h2

    def _equation(self, d: Derivation, m, t, rhs, what: str) -> sp.Expr:
        """``f`` with ``m . Rz(f) t = rhs`` (xy parts; two branches, the choice)."""
        a, b, c, h2 = self._coefficients(d, m, t, rhs, what)
        s = 1 if d.choose(f"the angle of {what}: atan2(B, A) + or - acos(D / sqrt(A^2 + "
                          "B^2))", ("+", "-")) == 0 else -1
        return d.let(sp.atan2(b, a) + s * sp.acos(c / sp.sqrt(h2)), f"turn of {what}")

    def _vanishes(self, expr: sp.Expr) -> bool:
        """``expr`` (parameters and drivers) is zero at the reference and at shifted drivers."""
        lk = self.st.linkage
        scale = max(1.0, lk.length_scale) ** 2
        for shift in (0.0, 0.13, -0.21, 0.37):
            subs = {symbol(k): v + (shift if k in lk.driving_variables else 0.0)
                    for k, v in self.st.reference_values.items()}
            if abs(complex(sp.N(expr.xreplace(subs)))) > 1e-9 * scale:
                return False
        return True

    def _folded(self, d: Derivation, fd, bd2, tot_d, fa, t12z, e, t1) -> sp.Matrix | None:
        """The plate's position folding the free limb onto its first axis (``w_xy = 0``, a
        fixed point, reference frame) when it is on the driven limb's circle at every
        driver value (then one root of the driven equation is that singular position, with
        the free limb's first angle undetermined), else None."""
        u = (fd[:3, :3].T * (fa[:3, 3] + fa[:3, 2] * t12z - e - fd[:3, 3])
             - symbolic_motion(self.st.forms[self.limbs[0][0][0]].motions[0][0], tot_d)[:3, :3]
             * bd2[:3, 3])
        gaps = [u[0]**2 + u[1]**2 - t1[0]**2 - t1[1]**2, u[2] - t1[2]]
        for step in reversed(d.steps):
            gaps = [g.xreplace({step.symbol: step.expr}) for g in gaps]
        return u if all(self._vanishes(g) for g in gaps) else None

    def _other_root(self, d: Derivation, m, u, rhs, fold: sp.Matrix, what: str) -> sp.Expr:
        """The driven equation's root other than the folded one ``f0`` (the angle of
        ``fold``, the folded position in the driven limb's frame, against ``u``): ``f =
        2 atan2(B, A) - f0``, analytic through the flat position where the two meet."""
        a, b, _, _ = self._coefficients(d, m, u, rhs, what)
        v = [d.let(fold[i], f"{'xy'[i]} of the folded plate in the frame of {what}")
             for i in range(2)]
        f0 = d.let(sp.atan2(v[1], v[0]) - sp.atan2(u[1], u[0]), f"folded turn of {what}")
        d.note(f"{what}: the other root of its equation folds the free limb onto its first "
               "axis (a singular position with a free angle, not an assembly mode)")
        return d.let(2 * sp.atan2(b, a) - f0, f"turn of {what}")

    def run(self, d: Derivation) -> None:
        names = [p.name for p in self.st.linkage.pairs]
        (ka, kb), (k1, k2, k3) = ([k for k, _, _ in limb] for limb in self.limbs)
        fd, sd, (bd1, bd2) = self._factors(self.limbs[0])
        fa, sa, (ba1, ba2, ba3) = self._factors(self.limbs[1])
        tot_d = self._total(d, fd, bd2, f"the limb of {names[ka]!r}")
        tot_a = self._total(d, fa, ba3, f"the limb of {names[k1]!r}")
        # the plate position from the driven limb: p = c0 + F Rz(f1) t1
        rz = symbolic_motion(self.st.forms[ka].motions[0][0], tot_d)[:3, :3]
        c0 = fd[:3, 3] + fd[:3, :3] * rz * bd2[:3, 3]
        c0 = sp.Matrix([d.let(c0[i], f"{'xyz'[i]} of the plate's fixed offset") for i in range(3)])
        e = self.r0 * (-(ba3[:3, :3].T * ba3[:3, 3]))
        n_a = fa[:3, 2]
        t1, t2 = ba1[:3, 3], ba2[:3, 3]
        m = (fd[:3, :3].T * n_a).applyfunc(tidy)
        u = bd1[:3, 3]
        rhs = t1[2] + t2[2] - n_a.dot(c0 + e - fa[:3, 3]) - m[2] * u[2]
        fold = self._folded(d, fd, bd2, tot_d, fa, t1[2] + t2[2], e, u)
        if fold is None:
            f1 = self._equation(d, m, u, rhs, f"pair {names[ka]!r}")
        else:
            f1 = self._other_root(d, m, u, rhs, fold, f"pair {names[ka]!r}")
        self._output(d, ka, sd[0], f1)
        self._output(d, kb, sd[1], tot_d - f1 - self._gamma(bd1))
        rot = symbolic_motion(self.st.forms[ka].motions[0][0], f1)[:3, :3]
        p = c0 + fd[:3, :3] * rot * u
        w = fa[:3, :3].T * (p + e - fa[:3, 3])
        w = sp.Matrix([d.let(w[i], f"{'xy'[i]} of the plate in the frame of pair "
                             f"{names[k1]!r}") for i in range(2)])
        g1 = self._equation(d, w, t1, (w[0]**2 + w[1]**2 + t1[0]**2 + t1[1]**2 - t2[0]**2
                                       - t2[1]**2) / 2, f"pair {names[k1]!r}")
        v = w - symbolic_motion(self.st.forms[k1].motions[0][0], g1)[:2, :3] * t1
        psi = d.let(sp.atan2(v[1], v[0]) - sp.atan2(t2[1], t2[0]),
                    f"direction of the link after pair {names[k2]!r}")
        self._output(d, k1, sa[0], g1)
        self._output(d, k2, sa[1], psi - g1 - self._gamma(ba1))
        self._output(d, k3, sa[2], tot_a - psi - self._gamma(ba2))

"""A rod on a rocker (the spatial RSSR four-bar) in closed form.

Recognised structurally: the unit has two unknown composites, a *rod* joined to a known link
by a spherical pair (the rod its upper link, the spin ``psi`` of ``Rz(theta) Rx(phi)
Rz(psi)`` a driving or frozen variable, the pair in the spanning tree) and a *rocker* turning
about a fixed axis (a rotational pair to a known link), the two joined by a spherical pair.
In the reference link's frame the rod's known end ``P`` and its rocker end
``Q(q) = C + M Rz(q) u`` keep the rod's length ``L``: ``|Q(q) - P| = L``, which is
``A cos(q) + B sin(q) = D`` with ``w = M^T (P - C)``, ``A = w_x u_x + w_y u_y``,
``B = w_y u_x - w_x u_y``, ``D = (|u|^2 + |w|^2 - L^2) / 2 - w_z u_z``:
``q = atan2(B, A) +- acos(D / sqrt(A^2 + B^2))`` (the first choice). The rod then aims its
end-to-end vector ``e`` (rod frame) at ``Q - P``: with ``g = Rz(psi) e`` and ``z`` the target
in the pair's joint frame, ``Rx(phi) g`` must have ``z``'s third component:
``phi = atan2(g_y, g_z) +- acos(z_z / sqrt(g_y^2 + g_z^2))`` (the second choice: the rod
turned about its aim), then ``theta`` turns ``Rx(phi) g`` onto ``z`` about the first axis.
The rocker-rod pair's angles follow from the relative rotation of its links (``phi`` in
[0, pi] when it closes the loop, as the numeric solver reports it; else with the sign of the
model's assembly). The rod may instead hang from the rocker (the rocker-rod pair in the
spanning tree, the rod its upper link with its spin given, the pair to the known link closing
the loop): the rod is then aimed from the rocker's end at ``P`` by the rocker-rod pair, and
the known pair's angles follow from the rotations.
"""

from __future__ import annotations

import sympy as sp

from linkc.compiler.joints import symbolic_motion
from linkc.expr import symbol

from .derivation import Derivation, tidy
from .platform import PlatformPlan
from .structure import NotSolvable, Structure, Unit, reference_link

METHOD = "rod on a rocker"


class RodRockerPlan:
    """The branch-independent part; :meth:`run` derives one branch (see the module doc)."""

    method = "rssr"
    # the pair transforms, chains and relative poses are those of the platform plan
    _transform = PlatformPlan._transform
    _chain = PlatformPlan._chain
    _relative_poses = PlatformPlan._relative_poses
    _centre = PlatformPlan._centre

    def __init__(self, st: Structure, unit: Unit) -> None:
        self.st, self.unit = st, unit
        self.ref = reference_link(st, unit)
        self.ground = st.composite_of[0]
        if len(unit.composites) != 2 or len(unit.pairs) != 3:
            raise NotSolvable("not a rod on a rocker (two unknown links: a rod on a spherical "
                              "pair and a rocker on a rotational pair, joined spherically)")
        self.knee = self._between()
        self.rocker_pair = self._to_ground("R", "rotational")
        self.rod_pair = self._to_ground("RRR", "spherical")
        self.rocker = self._unknown_end(self.rocker_pair)
        self.rod = self._unknown_end(self.rod_pair)
        if self.rocker == self.rod:
            raise NotSolvable("not a rod on a rocker: one link carries both known pairs")
        self._check_forms()
        self.aim = self._aim_pair()
        self.far = self.knee if self.aim == self.rod_pair else self.rod_pair
        self.rel = self._relative_poses()
        self.sigma = self._far_sign()

    # ----------------------------------------------------------------- recognition
    def _ends(self, k: int) -> tuple[int, int]:
        e = self.st.linkage.graph.edges[k]
        return self.st.composite_of[e.lower], self.st.composite_of[e.upper]

    def _between(self) -> int:
        inner = [k for k in self.unit.pairs if self.ground not in self._ends(k)]
        if len(inner) != 1 or self.st.forms[inner[0]] is None \
                or self.st.forms[inner[0]].kinds != "RRR" \
                or self.st.linkage.pairs[inner[0]].type != "spherical":
            raise NotSolvable("not a rod on a rocker: the two unknown links are not joined by "
                              "one spherical pair")
        return inner[0]

    def _to_ground(self, kinds: str, what: str) -> int:
        found = [k for k in self.unit.pairs if k != self.knee and self.st.forms[k] is not None
                 and self.st.forms[k].kinds == kinds]
        if len(found) != 1:
            raise NotSolvable(f"not a rod on a rocker: no single {what} pair to a known link")
        return found[0]

    def _unknown_end(self, k: int) -> int:
        a, b = self._ends(k)
        return b if a == self.ground else a

    def _check_forms(self) -> None:
        st = self.st
        fr = st.forms[self.rocker_pair]
        (m, _, _), = fr.motions
        if m.kind != "R" or m.axis != 2 or m.coefficient != 1.0:
            raise NotSolvable(f"pair {fr.name!r}: not a plain rotation about its z axis")
        for f in (st.forms[self.rod_pair], st.forms[self.knee]):
            if [(mm.kind, mm.axis, mm.coefficient) for mm, _, _ in f.motions] != \
                    [("R", 2, 1.0), ("R", 0, 1.0), ("R", 2, 1.0)]:
                raise NotSolvable(f"pair {f.name!r}: not the Rz Rx Rz spherical pair")

    def _aims(self, k: int) -> bool:
        """Whether spherical pair ``k`` can aim the rod: in the spanning tree, on the rod,
        one of its outer angles given (a driving or frozen variable), the other two
        unknown."""
        st, f = self.st, self.st.forms[k]
        known = [v in st.known_variables for v in f.variables]
        return (self.rod in (st.composite_of[f.upper], st.composite_of[f.lower])
                and known in ([False, False, True], [True, False, False])
                and not st.linkage.pairs[k].loop_closing)

    def _aim_pair(self) -> int:
        """The pair that aims the rod: the one to the known link, else the rocker's."""
        for k in (self.rod_pair, self.knee):
            if self._aims(k):
                return k
        fs, fk = self.st.forms[self.rod_pair], self.st.forms[self.knee]
        raise NotSolvable(f"rod pair {fs.name!r} (or the rocker's {fk.name!r}): one of its "
                          "outer angles must be a driving or frozen variable (the rod's spin), "
                          "the other two unknown, the pair in the spanning tree")

    def _far_sign(self) -> int:
        """+1 when the rod's other spherical pair (the one not aiming it) closes the loop,
        else its middle angle's sign in the model's assembly."""
        lk = self.st.linkage
        pair = lk.pairs[self.far]
        phi = lk.variable_values(lk.reference)[pair.variables[1]]
        return -1 if (not pair.loop_closing and phi < 0) else 1

    # ----------------------------------------------------------------- derivation
    def structure(self) -> list[dict]:
        lk = self.st.linkage
        names = lk.links
        return [{"type": METHOD,
                 "links": [names[m] for c in (self.rod, self.rocker)
                           for m in self.st.composites[c].members],
                 "pairs": [lk.pairs[k].name for k in (self.rod_pair, self.knee,
                                                       self.rocker_pair)]}]

    def _vector(self, d: Derivation, v: sp.Matrix, what: str) -> sp.Matrix:
        return sp.Matrix([d.let(v[i], f"{'xyz'[i]} of {what}") for i in range(3)])

    def _point(self, link: int, local: sp.Matrix) -> sp.Matrix:
        """A point of a ground-composite link in the reference link's frame."""
        return (self.rel[link] * sp.Matrix([*local, 1]))[:3, 0].applyfunc(tidy)

    def _local(self, link: int, local: sp.Matrix, to: int) -> sp.Matrix:
        """A point of ``link`` in the frame of ``to``, a member of the same composite."""
        from linkc.compiler.transforms import rigid_inverse

        m = rigid_inverse(self.rel[to]) * self.rel[link]
        return (m * sp.Matrix([*local, 1]))[:3, 0].applyfunc(tidy)

    def _knee_centre(self, comp: int, to: int, pair: int | None = None) -> sp.Matrix:
        """The centre of ``pair`` (default the rocker-rod pair) on its side in composite
        ``comp``, in the frame of ``to`` (a member of ``comp``)."""
        pair = self.knee if pair is None else pair
        f = self.st.forms[pair]
        upper = self.st.composite_of[f.upper] == comp
        return self._local(f.upper if upper else f.lower, self._centre(pair, upper), to)

    def _rocker_frame(self) -> tuple[sp.Matrix, sp.Matrix, int, sp.Matrix]:
        """``M`` (4x4: reference link -> the rocker pair's rotating frame), the sign of the
        pair's variable in the angle, the rocker's link on the pair, and that link's pose in
        the rotating frame after the rotation (4x4)."""
        from linkc.compiler.transforms import rigid_inverse

        f = self.st.forms[self.rocker_pair]
        if self.st.composite_of[f.upper] == self.rocker:
            return self.rel[f.lower] * f.left, 1, f.upper, f.right
        return (self.rel[f.upper] * rigid_inverse(f.right), -1, f.lower,
                rigid_inverse(f.left))

    def run(self, d: Derivation) -> None:
        st = self.st
        lk = st.linkage
        fr, fs = st.forms[self.rocker_pair], st.forms[self.rod_pair]
        m, sign, on_pair, after = self._rocker_frame()
        m = m.applyfunc(tidy)
        centre = self._knee_centre(self.rocker, on_pair)
        u = (after * sp.Matrix([*centre, 1]))[:3, 0].applyfunc(tidy)
        known_lower = st.composite_of[fs.lower] == self.ground
        p = self._vector(d, self._point(fs.lower if known_lower else fs.upper,
                                        self._centre(self.rod_pair, not known_lower)),
                         f"the centre of pair {fs.name!r}")
        w = self._vector(d, m[:3, :3].T * (p - m[:3, 3]),
                         f"that centre in the axis frame of pair {fr.name!r}")
        fa = st.forms[self.aim]
        rod_upper = st.composite_of[fa.upper] == self.rod
        rod_link, known_link = (fa.upper, fa.lower) if rod_upper else (fa.lower, fa.upper)
        far_end = self._knee_centre(self.rod, rod_link, self.far)
        e = (far_end - self._centre(self.aim, rod_upper)).applyfunc(tidy)
        length2 = tidy(e.dot(e))
        a = d.let(w[0] * u[0] + w[1] * u[1], f"cosine coefficient of {fr.name!r}'s equation")
        b = d.let(w[1] * u[0] - w[0] * u[1], f"sine coefficient of {fr.name!r}'s equation")
        c = d.let((u.dot(u) + w.dot(w) - length2) / 2 - w[2] * u[2],
                  f"right-hand side of {fr.name!r}'s equation A cos + B sin = D")
        h2 = d.let(a**2 + b**2, "A^2 + B^2")
        d.require("nonzero", h2, f"the centre of pair {fs.name!r} is on the axis of pair "
                  f"{fr.name!r}")
        d.require("real", h2 - c**2, "the rod cannot reach the rocker's circle")
        s = 1 if d.choose(f"the angle of pair {fr.name!r}: atan2(B, A) + or - acos(D / "
                          "sqrt(A^2 + B^2))", ("+", "-")) == 0 else -1
        alpha = d.let(sp.atan2(b, a) + s * sp.acos(c / sp.sqrt(h2)),
                      f"the turn of pair {fr.name!r}'s rotating frame")
        q = tidy(sign * alpha - fr.motions[0][2])
        d.outputs[fr.motions[0][1]] = q
        rz = symbolic_motion(fr.motions[0][0], alpha)
        q_point = self._vector(d, (m * rz * sp.Matrix([*u, 1]))[:3, 0],
                               f"the centre of pair {lk.pairs[self.knee].name!r}")
        rocker_rot = (m * rz * after)[:3, :3]
        poses = {self.rocker: (rocker_rot, on_pair)}
        # from the known end at the rocker's, or (the rod hanging from the rocker) back at P
        target = q_point - p if self.aim == self.rod_pair else p - q_point
        rod_rot = self._aim(d, target, e, self._rotation_of(known_link, poses))
        poses[self.rod] = (rod_rot, rod_link)
        self._knee_angles(d, poses)

    def _aim(self, d: Derivation, target: sp.Matrix, e: sp.Matrix, known: sp.Matrix
             ) -> sp.Matrix:
        """The aiming pair's two unknown angles turning ``e`` (rod frame) along ``target``
        (reference frame), ``known`` the rotation of the pair's other link in the reference
        frame; the rod link's rotation in the reference frame. From the known link the pair
        is ``Rz(a) Rx(b) Rz(c)`` (its angles, negated and reversed when the rod is the lower
        link), ``c`` or ``a`` given."""
        fs = self.st.forms[self.aim]
        if self.st.composite_of[fs.upper] == self.rod:
            frame, tail = known * fs.left[:3, :3], fs.right[:3, :3]
            seq = [(m, v, off, 1) for m, v, off in fs.motions]
        else:
            frame, tail = known * fs.right[:3, :3].T, fs.left[:3, :3].T
            seq = [(m, v, off, -1) for m, v, off in reversed(fs.motions)]
        frame = frame.applyfunc(tidy)
        if seq[2][1] in self.st.known_variables:
            angles = self._aim_first(d, target, e, frame, tail, seq)
        else:
            angles = self._aim_last(d, target, e, frame, tail, seq)
        rot = frame
        for (motion, _, _, _), value in zip(seq, angles, strict=True):
            rot = rot * symbolic_motion(motion, value)[:3, :3]
        return rot * tail

    @staticmethod
    def _angle(entry) -> sp.Expr:
        """The turn of a given angle of the aiming pair (its sign and offset applied)."""
        _, v, off, sign = entry
        return sign * (symbol(v) + off)

    @staticmethod
    def _output(d: Derivation, entry, value: sp.Expr) -> None:
        _, v, off, sign = entry
        d.outputs[v] = tidy(sign * value - off)

    def _aim_first(self, d: Derivation, target, e, frame, tail, seq) -> tuple:
        """The last turn given: ``Rz(theta) Rx(phi) g = z`` with ``g = Rz(psi) tail e``."""
        name = self.st.forms[self.aim].name
        psi = self._angle(seq[2])
        g = (symbolic_motion(seq[2][0], psi)[:3, :3] * tail * e).applyfunc(tidy)
        z = self._vector(d, frame.T * target, f"the rod's aim in the joint frame of {name!r}")
        r2 = tidy(g[1] ** 2 + g[2] ** 2)
        d.require("nonzero", r2, f"the rod of pair {name!r} lies along its first axis")
        d.require("real", r2 - z[2] ** 2, f"the rod of pair {name!r} cannot reach its aim")
        s = 1 if d.choose(f"the middle angle of pair {name!r}: atan2(g_y, g_z) + or - "
                          "acos(z_z / |g_yz|) (the rod turned half a turn about its aim)",
                          ("+", "-")) == 0 else -1
        phi = d.let(self._tilt(g) + s * sp.acos(z[2] / sp.sqrt(r2)),
                    f"middle angle of pair {name!r}")
        hx = tidy(g[0])
        hy = d.let(g[1] * sp.cos(phi) - g[2] * sp.sin(phi),
                   f"y of the rod's vector after the middle turn of {name!r}")
        theta = d.let(sp.atan2(hx * z[1] - hy * z[0], hx * z[0] + hy * z[1]),
                      f"first angle of pair {name!r}")
        self._output(d, seq[0], theta)
        self._output(d, seq[1], phi)
        return theta, phi, psi

    def _aim_last(self, d: Derivation, target, e, frame, tail, seq) -> tuple:
        """The first turn given: ``Rx(phi) Rz(theta) g = w`` with ``g = tail e`` and
        ``w = Rz(a)^T frame^T target``: ``phi = -atan2(w_y, w_z) +- acos(g_z / |w_yz|)``,
        then ``theta`` turns ``g`` onto ``Rx(-phi) w`` about the last axis."""
        name = self.st.forms[self.aim].name
        first = self._angle(seq[0])
        turned = (frame * symbolic_motion(seq[0][0], first)[:3, :3]).applyfunc(tidy)
        g = (tail * e).applyfunc(tidy)
        w = self._vector(d, turned.T * target, f"the rod's aim after the given turn of "
                         f"{name!r}")
        r2 = d.let(w[1] ** 2 + w[2] ** 2, f"|w_yz|^2 of the rod's aim in {name!r}")
        d.require("nonzero", r2, f"the rod's aim lies along the middle axis of pair {name!r}")
        d.require("real", r2 - g[2] ** 2, f"the rod of pair {name!r} cannot reach its aim")
        s = 1 if d.choose(f"the middle angle of pair {name!r}: -atan2(w_y, w_z) + or - "
                          "acos(g_z / |w_yz|) (the rod turned half a turn about its aim)",
                          ("+", "-")) == 0 else -1
        phi = d.let(-sp.atan2(w[1], w[2]) + s * sp.acos(g[2] / sp.sqrt(r2)),
                    f"middle angle of pair {name!r}")
        hy = d.let(w[1] * sp.cos(phi) + w[2] * sp.sin(phi),
                   f"y of the rod's aim before the middle turn of {name!r}")
        hx = w[0]
        theta = d.let(sp.atan2(g[0] * hy - g[1] * hx, g[0] * hx + g[1] * hy),
                      f"last angle of pair {name!r}")
        self._output(d, seq[1], phi)
        self._output(d, seq[2], theta)
        return first, phi, theta

    def _tilt(self, g: sp.Matrix) -> sp.Expr:
        """``atan2(g_y, g_z)``; 0 or pi when ``g_y`` is 0 (the rod along the last axis)."""
        if g[1] != 0:
            return sp.atan2(g[1], g[2])
        return sp.Integer(0) if float(self.st.numeric(sp.Matrix([g[2]]))[0, 0]) > 0 else sp.pi

    def _rotation_of(self, link: int, poses) -> sp.Matrix:
        comp = self.st.composite_of[link]
        if comp == self.ground:
            return self.rel[link][:3, :3]
        rot, on = poses[comp]
        return rot * self.rel[on][:3, :3].T * self.rel[link][:3, :3]

    def _knee_angles(self, d: Derivation, poses) -> None:
        """Euler angles of the rod's other spherical pair (the rocker-rod pair, or the known
        link's when the rocker's aims the rod) from its links' rotations (ZXZ)."""
        f = self.st.forms[self.far]
        jm = (f.left[:3, :3].T * self._rotation_of(f.lower, poses).T
              * self._rotation_of(f.upper, poses) * f.right[:3, :3].T)
        jm = sp.Matrix(3, 3, lambda r, c: d.let(jm[r, c], f"R[{r + 1},{c + 1}] of pair "
                                                f"{f.name!r}") if (r, c) in
                       ((2, 2), (0, 2), (1, 2), (2, 0), (2, 1)) else 0)
        sg = self.sigma
        angles = (sp.atan2(sg * jm[0, 2], -sg * jm[1, 2]), sg * sp.acos(jm[2, 2]),
                  sp.atan2(sg * jm[2, 0], sg * jm[2, 1]))
        for (_, v, off), value in zip(f.motions, angles, strict=True):
            if v not in self.st.known_variables:
                d.outputs[v] = tidy(value - off)

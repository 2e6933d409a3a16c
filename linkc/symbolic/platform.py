"""A translational platform on spherical-spherical rods (the Delta robot) in closed form.

Recognised structurally and numerically: every unknown composite but one (the *platform*) is
a *rod* with two spherical pairs, one to a known link and one to the platform; moved through
a few driver values with the numeric solver, the platform keeps its orientation (parallelogram
legs), which is then recognised exactly (``R0``). Its position ``p`` is the intersection of
three spheres: rod ``j`` keeps its length ``r_j`` between its known centre ``A_j`` and the
platform's ``p + R0 c_j``, so ``|p - s_j| = r_j`` with ``s_j = A_j - R0 c_j`` (two solutions,
the one choice). Each rod's direction is then known; its spherical pair's Euler angles
``Rz(theta) Rx(phi) Rz(psi)`` follow with its spin ``psi`` given (a driving variable); every
other spherical pair's angles come from the relative rotation of its links. The two Euler
solutions of a spherical pair (``phi`` and ``-phi``: the link turned half a turn about the
pair's last axis) are taken as in the model's assembly; closing pairs as the numeric solver
reports them (``phi`` in [0, pi]).
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from linkc.compiler.joints import symbolic_motion
from linkc.expr import symbol

from .derivation import Derivation, tidy
from .structure import NotSolvable, Structure, Unit, reference_link, rerooted_path

TRANSLATION_TOL = 1e-8


class PlatformPlan:
    """The branch-independent part; :meth:`run` derives one branch (see the module doc)."""

    def __init__(self, st: Structure, unit: Unit) -> None:
        self.st, self.unit = st, unit
        lk = st.linkage
        edges = lk.graph.edges
        self.ref = reference_link(st, unit)
        self.ground = st.composite_of[0]
        free = {c: [k for k in unit.pairs if c in (st.composite_of[edges[k].lower],
                                                    st.composite_of[edges[k].upper])]
                for c in unit.composites}
        bad = [k for k in unit.pairs if lk.pairs[k].type != "spherical"]
        if bad:
            raise NotSolvable(f"not a platform on rods: pair {lk.pairs[bad[0]].name!r} is "
                              f"{lk.pairs[bad[0]].type}, not spherical")
        rods = [c for c, ks in free.items() if len(ks) == 2 and any(
            self.ground in (st.composite_of[edges[k].lower], st.composite_of[edges[k].upper])
            for k in ks)]
        others = [c for c in unit.composites if c not in rods]
        if len(others) != 1 or len(rods) < 3:
            raise NotSolvable("not a platform on rods (one link held by three or more "
                              "spherical-spherical rods to known links)")
        self.platform = others[0]
        self.rods = [self._rod(c, free[c]) for c in rods]
        self.rel = self._relative_poses()
        self.r0 = self._orientation()
        self.spheres = self._spheres()
        self.sigma = self._signs()

    # ----------------------------------------------------------------- recognition
    def _rod(self, comp: int, pairs: list[int]) -> tuple[int, int, int]:
        """(rod composite, pair to the known link, pair to the platform)."""
        st = self.st
        edges = st.linkage.graph.edges
        known = next(k for k in pairs if self.ground in (st.composite_of[edges[k].lower],
                                                          st.composite_of[edges[k].upper]))
        other = next(k for k in pairs if k != known)
        if self.platform not in (st.composite_of[edges[other].lower],
                                 st.composite_of[edges[other].upper]):
            raise NotSolvable("not a platform on rods: a rod's second pair is not on the "
                              "platform")
        f = st.forms[known]
        if st.composite_of[f.upper] != comp or f.variables[2] not in st.known_variables \
                or any(v in st.known_variables for v in f.variables[:2]):
            raise NotSolvable(f"rod pair {f.name!r}: the rod must be its upper link, with "
                              "the spin (last angle) a driving variable")
        if len(st.composites[comp].members) != 1:
            raise NotSolvable("not a platform on rods: a rod is made of several links")
        return comp, known, other

    def _transform(self, pair: int) -> sp.Matrix:
        f = self.st.forms[pair]
        m = f.left
        for motion, v, off in f.motions:
            m = m * symbolic_motion(motion, symbol(v) + off)
        return m * f.right

    def _chain(self, steps) -> sp.Matrix:
        from linkc.compiler.transforms import rigid_inverse

        out = sp.eye(4)
        for pair, a, _ in steps:
            t = self._transform(pair)
            out = out * (t if a == self.st.forms[pair].lower else rigid_inverse(t))
        return out.applyfunc(tidy)

    def _relative_poses(self) -> dict[int, sp.Matrix]:
        st = self.st
        edges = st.linkage.graph.edges
        ground = st.composites[self.ground]
        rel: dict[int, sp.Matrix] = {}
        for k in self.unit.pairs:
            for link in (edges[k].lower, edges[k].upper):
                if st.composite_of[link] == self.ground:
                    rel[link] = self._chain(rerooted_path(st, ground, self.ref, link))
        for c in self.unit.composites:
            comp = st.composites[c]
            for m in comp.members:
                rel[m] = self._chain(comp.path(m))
        return rel

    def _platform_rotation(self, x: np.ndarray) -> np.ndarray:
        from linkc.compiler.model import State

        lk = self.st.linkage
        t = lk.link_transforms(State(x, lk.reference.p))
        rep = self.st.composites[self.platform].representative
        return (np.linalg.inv(t[self.ref]) @ t[rep])[:3, :3]

    def _orientation(self) -> sp.Matrix:
        """The platform's constant rotation in the reference link's frame, exact."""
        from linkc.errors import SolveError
        from linkc.numeric.pose import solve_pose

        lk = self.st.linkage
        r0 = self._platform_rotation(lk.reference.x)
        moved = 0
        for step in (0.05, -0.08, 0.11):
            values = {n: float(lk.reference.x[lk.index[n]]) + step * (1 + i % 3)
                      for i, n in enumerate(lk.driving_variables)}
            try:
                x = solve_pose(lk, values).state.x
            except SolveError:
                continue
            moved += 1
            if np.abs(self._platform_rotation(x) - r0).max() > TRANSLATION_TOL:
                raise NotSolvable("the platform turns when the drivers move: its pose is a "
                                  "general forward-kinematics problem (six distances), "
                                  "without a closed form here")
        if not moved:
            raise NotSolvable("the platform could not be moved to test its orientation")
        exact = sp.Matrix(3, 3, lambda i, j: sp.nsimplify(
            round(float(r0[i, j]), 12), [sp.sqrt(2), sp.sqrt(3)], tolerance=1e-10))
        if np.abs(np.array(exact.evalf(), dtype=float) - r0).max() > 1e-9 or \
                (exact.T * exact - sp.eye(3)).applyfunc(sp.nsimplify) != sp.zeros(3, 3):
            raise NotSolvable("the platform's constant orientation is not an exact rotation")
        return exact

    def _centre(self, pair: int, upper: bool) -> sp.Matrix:
        f = self.st.forms[pair]
        if not upper:
            return f.left[:3, 3]
        return -f.right[:3, :3].T * f.right[:3, 3]

    def _spheres(self) -> list[int]:
        """Three rods whose sphere centres ``s_j`` are distinct and not on one line."""
        st = self.st
        points = []
        for j in range(len(self.rods)):
            points.append(st.numeric(self._sphere_centre(j))[:, 0])
        scale = st.linkage.length_scale
        chosen = [0]
        for j in range(1, len(points)):
            if len(chosen) == 1 and np.linalg.norm(points[j] - points[0]) > 1e-6 * scale:
                chosen.append(j)
            elif len(chosen) == 2:
                a, b = points[chosen[1]] - points[0], points[j] - points[0]
                if np.linalg.norm(np.cross(a, b)) > 1e-6 * scale**2:
                    chosen.append(j)
                    return chosen
        raise NotSolvable("the rods' sphere centres are on one line: the platform's "
                          "position is not fixed by three spheres")

    def _sphere_centre(self, j: int) -> sp.Matrix:
        """``s_j = A_j - R0 c_j`` (reference link's frame)."""
        st = self.st
        _, known, plat = self.rods[j]
        fk, fp = st.forms[known], st.forms[plat]
        a = self.rel[fk.lower] * sp.Matrix([*self._centre(known, False), 1])
        on_platform = fp.upper if st.composite_of[fp.upper] == self.platform else fp.lower
        local = self._centre(plat, on_platform == fp.upper)
        c = self.rel[on_platform] * sp.Matrix([*local, 1])
        return (a[:3, 0] - self.r0 * c[:3, 0]).applyfunc(tidy)

    def _signs(self) -> dict[int, int]:
        """Per spherical tree pair with unknown angles: the sign of its middle angle in the
        model's assembly (+1 for closing pairs, as the numeric solver reports them)."""
        lk = self.st.linkage
        values = lk.variable_values(lk.reference)
        out = {}
        for k in self.unit.pairs:
            phi = lk.pairs[k].variables[1]
            out[k] = -1 if (not lk.pairs[k].loop_closing and values[phi] < 0) else 1
        return out

    # ----------------------------------------------------------------- derivation
    def structure(self) -> list[dict]:
        lk = self.st.linkage
        names = lk.links
        return [{"type": "translational platform on spherical-spherical rods",
                 "platform": [names[m] for m in self.st.composites[self.platform].members],
                 "rods": [[lk.pairs[a].name, lk.pairs[b].name] for _, a, b in self.rods],
                 "spheres": [lk.pairs[self.rods[j][1]].name for j in self.spheres],
                 "orientation": [[str(e) for e in row] for row in self.r0.tolist()]}]

    def _vector(self, d: Derivation, v: sp.Matrix, what: str) -> sp.Matrix:
        return sp.Matrix([d.let(v[i], f"{'xyz'[i]} of {what}") for i in range(3)])

    def run(self, d: Derivation) -> None:
        p = self._position(d)
        poses = {self.platform: (self.r0, p)}
        for comp, known, _ in self.rods:
            poses[comp] = self._rod_rotation(d, comp, known, p)
        for k in self.unit.pairs:
            self._angles(d, k, poses)

    def _position(self, d: Derivation) -> sp.Matrix:
        """The three-sphere intersection (the one choice)."""
        lk = self.st.linkage
        s, r2 = [], []
        for j in self.spheres:
            _, known, plat = self.rods[j]
            name = lk.pairs[known].name
            s.append(self._vector(d, self._sphere_centre(j), f"the sphere centre of rod "
                                  f"{name!r}"))
            r2.append(d.let(self._rod_length2(j), f"squared length of rod {name!r}"))
        ex = s[1] - s[0]
        dd = d.let(ex.dot(ex), "squared distance of the first two sphere centres")
        d.require("nonzero", dd, "the first two sphere centres coincide")
        dist = d.let(sp.sqrt(dd), "distance of the first two sphere centres")
        ux = self._vector(d, ex / dist, "the unit vector from the first centre to the second")
        v3 = s[2] - s[0]
        i = d.let(ux.dot(v3), "the third centre along that unit vector")
        ey = v3 - i * ux
        ey2 = d.let(ey.dot(ey), "squared distance of the third centre from that line")
        d.require("nonzero", ey2, "the three sphere centres are on one line")
        j = d.let(sp.sqrt(ey2), "distance of the third centre from the first two's line")
        uy = self._vector(d, ey / j, "the second in-plane unit vector")
        uz = self._vector(d, ux.cross(uy), "the normal of the centres' plane")
        x = d.let((r2[0] - r2[1] + dd) / (2 * dist), "platform position along the first axis")
        y = d.let((r2[0] - r2[2] + i**2 + j**2) / (2 * j) - i * x / j,
                  "platform position along the second axis")
        z2 = d.let(r2[0] - x**2 - y**2, "squared height over the centres' plane")
        d.require("real", z2, "the rods cannot reach: the three spheres do not meet")
        sg = 1 if d.choose("the platform on the + or - side of the plane of the three sphere "
                           "centres (along the normal of first -> second, first -> third)",
                           ("+", "-")) == 0 else -1
        z = d.let(sg * sp.sqrt(z2), "signed height of the platform over the centres' plane")
        return self._vector(d, s[0] + x * ux + y * uy + z * uz, "the platform's origin")

    def _rod_length2(self, j: int) -> sp.Expr:
        st = self.st
        _, known, plat = self.rods[j]
        a = self._centre(known, True)
        fp = st.forms[plat]
        c = self._centre(plat, st.composite_of[fp.upper] == self.rods[j][0])
        return tidy((a - c).dot(a - c))

    def _rod_rotation(self, d: Derivation, comp: int, known: int, p: sp.Matrix
                      ) -> tuple[sp.Matrix, sp.Matrix]:
        """The rod's rotation from its direction and given spin; its origin (unused)."""
        st = self.st
        f = st.forms[known]
        name = f.name
        j = next(i for i, r in enumerate(self.rods) if r[1] == known)
        plat = self.rods[j][2]
        a_rod = self._centre(known, True)
        fp = st.forms[plat]
        c_rod = self._centre(plat, st.composite_of[fp.upper] == comp)
        axis = f.right[:3, :3].T * sp.Matrix([0, 0, 1])  # the pair's last axis, rod frame
        along = (c_rod - a_rod).applyfunc(tidy)
        if (axis.cross(along)).applyfunc(sp.simplify) != sp.zeros(3, 1):
            raise NotSolvable(f"rod pair {name!r}: its last axis is not along the rod")
        sign = 1 if float(st.numeric(axis.T * along)[0, 0]) > 0 else -1
        a_world = self.rel[f.lower] * sp.Matrix([*self._centre(known, False), 1])
        c_world = self.r0 * (self.rel[self._platform_end(plat)] * sp.Matrix(
            [*self._centre(plat, self._platform_end(plat) == fp.upper), 1]))[:3, 0] + p
        length = sp.sqrt(self._rod_length2(j))
        frame = (self.rel[f.lower][:3, :3] * f.left[:3, :3]).applyfunc(tidy)
        zj = self._vector(d, frame.T * (sign * (c_world - a_world[:3, 0]) / length),
                          f"the direction of rod pair {name!r}'s last axis in its joint frame")
        sg = self.sigma[known]
        phi = d.let(sg * sp.acos(zj[2]), f"middle angle of pair {name!r}")
        theta = d.let(sp.atan2(sg * zj[0], -sg * zj[1]), f"first angle of pair {name!r}")
        psi = symbol(f.motions[2][1]) + f.motions[2][2]
        rot = frame
        for motion, value in zip((m for m, _, _ in f.motions), (theta, phi, psi), strict=True):
            rot = rot * symbolic_motion(motion, value)[:3, :3]
        rot = rot * f.right[:3, :3]
        rot = sp.Matrix(3, 3, lambda r, c: d.let(rot[r, c], f"R[{r + 1},{c + 1}] of the rod "
                                                 f"of pair {name!r}"))
        d.outputs[f.motions[0][1]] = tidy(theta - f.motions[0][2])
        d.outputs[f.motions[1][1]] = tidy(phi - f.motions[1][2])
        return rot, p

    def _platform_end(self, pair: int) -> int:
        f = self.st.forms[pair]
        return f.upper if self.st.composite_of[f.upper] == self.platform else f.lower

    def _rotation_of(self, link: int, poses) -> sp.Matrix:
        comp = self.st.composite_of[link]
        if comp == self.ground:
            return self.rel[link][:3, :3]
        return poses[comp][0] * self.rel[link][:3, :3]

    def _angles(self, d: Derivation, k: int, poses) -> None:
        """Euler angles of spherical pair ``k`` from its links' rotations (ZXZ)."""
        f = self.st.forms[k]
        if f.motions[0][1] in d.outputs:
            return
        jm = (f.left[:3, :3].T * self._rotation_of(f.lower, poses).T
              * self._rotation_of(f.upper, poses) * f.right[:3, :3].T)
        jm = sp.Matrix(3, 3, lambda r, c: d.let(jm[r, c], f"R[{r + 1},{c + 1}] of pair "
                                                f"{f.name!r}") if (r, c) in
                       ((2, 2), (0, 2), (1, 2), (2, 0), (2, 1)) else 0)
        sg = self.sigma[k]
        angles = (sp.atan2(sg * jm[0, 2], -sg * jm[1, 2]), sg * sp.acos(jm[2, 2]),
                  sp.atan2(sg * jm[2, 0], sg * jm[2, 1]))
        for (_, v, off), value in zip(f.motions, angles, strict=True):
            if v not in self.st.known_variables:
                d.outputs[v] = tidy(value - off)

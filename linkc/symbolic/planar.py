"""Planar units in closed form: projection onto the plane, Assur dyads, joint variables.

Every link of a planar unit gets an exact in-plane basis ``(e1, e2, n)`` in its own LLRF
(``n``: the common axis direction, exact from a rotational marker's z-axis). Each pair becomes
a planar relation between the bases of its links: a rotation ``alpha + sigma (beta + q)``
about the joint point (``sigma`` = +1 when the marker's z-axis is +n), a slide along ``u``
with constant relative angle, or a rigid offset. Links joined by known pairs form composites
with exact relative transforms (:class:`PT`). The unit's dyads (:func:`dyad_order`) are then
solved from the known composite outwards, each by a circle/line intersection written
symbolically (``parameters stay symbols``); finally every pair's joint variable follows from
the composites' poses (difference of angles; projection on the slide for a prismatic pair).

Coordinates are those of the unit's reference link (:func:`reference_link`) projected on its
basis; angles are measured counter-clockwise about n (radians), lengths in model units.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import sympy as sp

from linkc.expr import symbol

from .derivation import Derivation, tidy
from .planar_dyads import dyad_type, recover, solve_dyad
from .planar_transforms import PT, Vec, View, _add, _scale, pangle
from .structure import (
    Dyad,
    Geometry,
    NotSolvable,
    Structure,
    Unit,
    dyad_order,
    reference_link,
    rerooted_path,
    unit_pairs,
)

if TYPE_CHECKING:
    from collections.abc import Sequence

# --- exact planes of the links ----------------------------------------------------------------


def plane_basis(n: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """Exact right-handed ``(e1, e2, n)``: ``e1`` is x for n = +-z, y for n = +-x, z for
    n = +-y, else the coordinate axis least aligned with n, projected on the plane."""
    vals = [abs(float(x)) for x in n]
    small = [v < 1e-12 for v in vals]
    if small[0] and small[1]:
        k = 0
    elif small[1] and small[2]:
        k = 1
    elif small[0] and small[2]:
        k = 2
    else:
        k = min(range(3), key=lambda i: (vals[i], i))
    axis = sp.Matrix([1 if i == k else 0 for i in range(3)])
    e1 = axis - n * axis.dot(n)
    e1 = (e1 / sp.sqrt(e1.dot(e1))).applyfunc(lambda e: tidy(sp.radsimp(e)))
    e2 = n.cross(e1).applyfunc(lambda e: tidy(sp.radsimp(e)))
    return e1, e2, n


def link_frames(st: Structure, links: Sequence[int], pairs: Sequence[int],
                normal: np.ndarray) -> dict[int, tuple[sp.Matrix, sp.Matrix, sp.Matrix]]:
    """Exact in-plane basis of every link in ``links`` (raises :class:`NotSolvable`)."""
    numeric = {b: st.link_poses[b][:3, :3].T @ normal for b in links}
    exact: dict[int, sp.Matrix] = {}
    for k in pairs:
        f = st.forms[k]
        if f is None or f.kinds not in ("R", "TTR", "RT"):
            continue
        for b, vec in ((f.lower, f.left[:3, 2]), (f.upper, f.right[2, :3].T)):
            if b in numeric and b not in exact:
                cand = _exact_direction(st, sp.Matrix(vec), numeric[b])
                if cand is not None:
                    exact[b] = cand
    changed = True
    while changed:
        changed = False
        for k in pairs:
            f = st.forms[k]
            if f is None or f.kinds not in ("", "T"):
                continue
            rel = f.left[:3, :3] * f.right[:3, :3]  # upper coordinates -> lower coordinates
            for known, other, m in ((f.lower, f.upper, rel.T), (f.upper, f.lower, rel)):
                if known in exact and other in numeric and other not in exact:
                    found = _exact_direction(st, m * exact[known], numeric[other])
                    if found is not None:
                        exact[other] = found
                        changed = True
    for b in links:
        if b not in exact:
            raise NotSolvable(f"the plane normal in link {st.linkage.links[b]!r} depends on "
                              "parameters (no rotational marker fixes it exactly)")
    return {b: plane_basis(exact[b]) for b in links}


def _exact_direction(st: Structure, vec: sp.Matrix, target: np.ndarray) -> sp.Matrix | None:
    """``+-vec`` (simplified, free of parameters) when it is numerically ``target``."""
    vec = vec.applyfunc(lambda e: tidy(e, True))
    if vec.free_symbols:
        vec = vec.applyfunc(sp.simplify)
        if vec.free_symbols:
            return None
    value = np.array([float(e) for e in vec])
    for sign in (1, -1):
        if np.allclose(sign * value, target, atol=1e-9):
            return (sign * vec).applyfunc(tidy)
    return None


# --- planar pairs ------------------------------------------------------------------------------


@dataclass(frozen=True)
class PlanarPair:
    """Pair ``index`` in the planes of its links. ``kind``: "R" rotation, "T" slide, "F"
    fixed, "PL" planar. Upper angle = lower angle + ``alpha + sigma (beta + q')`` (R, PL)
    or + ``delta`` (T, F); the joint point is ``a_lower`` (+ ``q' u`` for T) in the lower
    link and ``a_upper`` in the upper; ``q' = q + offset``."""

    index: int
    kind: str
    a_lower: Vec
    a_upper: Vec
    alpha: sp.Expr = sp.Integer(0)
    sigma: int = 1
    beta: sp.Expr = sp.Integer(0)
    delta: sp.Expr = sp.Integer(0)
    u: Vec = (sp.Integer(0), sp.Integer(0))

    def relation(self, st: Structure) -> PT:
        """Transform from the lower link's plane to the upper link's (variables as symbols)."""
        f = st.forms[self.index]
        q = [symbol(v) + off for _, v, off in f.motions]
        back = PT.translation((-self.a_upper[0], -self.a_upper[1]))
        if self.kind == "R":
            turn = self.alpha + self.sigma * (self.beta + q[0])
            return PT.translation(self.a_lower).then(PT.rotation(turn)).then(back)
        if self.kind == "T":
            start = _add(self.a_lower, _scale(q[0], self.u))
            return PT.translation(start).then(PT.rotation(self.delta)).then(back)
        if self.kind == "F":
            return PT.translation(self.a_lower).then(PT.rotation(self.delta)).then(back)
        x_axis = PT.rotation(self.alpha).rotate((sp.Integer(1), sp.Integer(0)))
        y_axis = PT.rotation(self.alpha + self.sigma * sp.pi / 2).rotate((1, 0))
        start = _add(self.a_lower, _add(_scale(q[0], x_axis), _scale(q[1], y_axis)))
        turn = self.alpha + self.sigma * (self.beta + q[2])
        return PT.translation(start).then(PT.rotation(turn)).then(back)


def planar_pair(st: Structure, frames, k: int) -> PlanarPair:
    """The planar relation of pair ``k`` between its links' bases."""
    f = st.forms[k]
    (e1i, e2i, ni), (e1j, e2j, _) = frames[f.lower], frames[f.upper]
    rl, tl = f.left[:3, :3], f.left[:3, 3]
    rr, tr = f.right[:3, :3], f.right[:3, 3]
    xj = -rr.T * tr

    def plane_i(v: sp.Matrix) -> Vec:
        return (tidy(e1i.dot(v), True), tidy(e2i.dot(v), True))

    a_lower, a_upper = plane_i(tl), (tidy(e1j.dot(xj), True), tidy(e2j.dot(xj), True))
    if f.kinds in ("R", "TTR", "RT"):  # RT: cylindrical, its slide out of the plane
        sigma = 1 if float(st.numeric(ni.T * rl[:, 2])[0, 0]) > 0 else -1
        alpha = pangle(*plane_i(rl[:, 0]))
        v = rr * e1j
        beta = pangle(v[0], v[1])
        return PlanarPair(k, "PL" if f.kinds == "TTR" else "R", a_lower, a_upper, alpha, sigma,
                          beta)
    w = rl * rr * e1j
    delta = pangle(*plane_i(w))
    if f.kinds == "T":
        return PlanarPair(k, "T", a_lower, a_upper, delta=delta, u=plane_i(rl[:, 2]))
    return PlanarPair(k, "F", a_lower, a_upper, delta=delta)


# --- the plan of one unit ------------------------------------------------------------------------


class PlanarPlan:
    """Everything about a planar unit that does not depend on the branch; :meth:`run` derives
    one branch. Raises :class:`NotSolvable` when the unit is not a chain of dyads."""

    def __init__(self, st: Structure, unit: Unit, geometry: Geometry) -> None:
        self.st, self.unit = st, unit
        edges = st.linkage.graph.edges
        self.ref = reference_link(st, unit)
        pairs = unit_pairs(st, unit, self.ref)
        links = sorted({i for k in pairs for i in (edges[k].lower, edges[k].upper)}
                       | {self.ref})
        frames = link_frames(st, links, pairs, geometry.normal)
        self.normal_in_reference = frames[self.ref][2]
        self.planar = {k: planar_pair(st, frames, k) for k in pairs}
        self.ground = st.composite_of[0]
        ground = st.composites[self.ground]
        self.rel: dict[int, PT] = {}
        for k in unit.pairs:
            for link in (edges[k].lower, edges[k].upper):
                if st.composite_of[link] == self.ground:
                    self.rel[link] = self._chain(rerooted_path(st, ground, self.ref, link))
        for c in unit.composites:
            comp = st.composites[c]
            for m in comp.members:
                self.rel[m] = self._chain(comp.path(m))
        for k in unit.pairs:
            if self.planar[k].kind == "PL":
                raise NotSolvable(f"pair {st.linkage.pairs[k].name!r} is a free planar pair "
                                  "(it constrains nothing in the plane)")
        self.heights = _Heights(st, unit, pairs, frames, self.ref)
        self.views = {k: self._view(k) for k in unit.pairs}
        self.dyads, left = dyad_order(st, unit, list(unit.pairs))
        if left:
            names = ", ".join(repr(st.linkage.links[m]) for c in left
                              for m in st.composites[c].members)
            raise NotSolvable(f"links {names} are not a chain of dyads (Assur groups of "
                              "class II): an Assur group of a higher class (a triad: no closed "
                              "form by circle and line intersections) or an over- or "
                              "under-constrained group")
        for n, dy in enumerate(self.dyads, 1):
            if dyad_type(self, dy) == "PPP":
                raise NotSolvable(f"dyad {n} is PPP: three slides leave its position free")

    def _chain(self, steps) -> PT:
        out = PT(sp.Integer(0), sp.Integer(1), sp.Integer(0), sp.Integer(0), sp.Integer(0))
        for pair, a, _ in steps:
            rel = self.planar[pair].relation(self.st)
            out = out.then(rel if a == self.st.forms[pair].lower else rel.inverse())
        return out

    def _view(self, k: int) -> View:
        st, pp, f = self.st, self.planar[k], self.st.forms[k]
        ri, rj = self.rel[f.lower], self.rel[f.upper]
        kappa = ri.theta - rj.theta + (pp.alpha + pp.sigma * pp.beta if pp.kind == "R"
                                       else pp.delta)
        u = PT.rotation(ri.theta).rotate(pp.u) if pp.kind == "T" else pp.u
        _, variable, offset = f.motions[0]
        return View(k, f.name, pp.kind, st.composite_of[f.lower], st.composite_of[f.upper],
                    tuple(map(tidy, ri.apply(pp.a_lower))), tuple(map(tidy,
                                                                      rj.apply(pp.a_upper))),
                    tidy(kappa), pp.sigma, tuple(map(tidy, u)), variable, offset)

    def structure(self) -> list[dict]:
        """The dyads in solve order: type, links and pairs (for the JSON record)."""
        names = self.st.linkage.links
        out = []
        for n, dy in enumerate(self.dyads, 1):
            out.append({
                "dyad": n, "type": dyad_type(self, dy),
                "links": [[names[m] for m in self.st.composites[c].members]
                          for c in (dy.first, dy.second)],
                "pairs": [self.st.linkage.pairs[k].name for k in dy.pairs],
            })
        return out

    def run(self, d: Derivation) -> None:
        """Derive one branch into ``d`` (its outputs: every variable of the unit's pairs)."""
        poses: dict[int, PT] = {self.ground: PT(sp.Integer(0), sp.Integer(1), sp.Integer(0),
                                                sp.Integer(0), sp.Integer(0))}
        for n, dy in enumerate(self.dyads, 1):
            solve_dyad(self, d, poses, dy, n)
        recover(self, d, poses)
        self.heights.run(d)


class _Heights:
    """The slides of cylindrical pairs along the plane normal (kinds ``RT``). Every link's
    origin has a height ``h`` along n; a pair from link i to j (``left J right``) gives
    ``h_j - h_i = n_i . t_left + m . t_right + m_z s`` (``m = R_left^T n_i``, ``s`` its
    slide along its z-axis; the turn keeps the height). Heights follow the spanning tree
    from the reference link; each closing pair repeats one, a linear equation that gives
    the slides. Raises :class:`NotSolvable` where they are not determined that way."""

    def __init__(self, st: Structure, unit: Unit, pairs, frames, ref: int) -> None:
        self.st = st
        self.slides = [k for k in unit.pairs if st.forms[k].kinds == "RT"]
        self.equations: list[sp.Expr] = []
        if not self.slides:
            return
        from .structure import turns_and_slides_along_z

        lk = st.linkage
        if not all(turns_and_slides_along_z(st.forms[k]) for k in self.slides):
            raise NotSolvable("a cylindrical pair is not a turn and a slide along one z-axis")
        edges = [k for k in pairs if not lk.pairs[k].loop_closing]
        height = {ref: sp.Integer(0)}
        changed = True
        while changed:
            changed = False
            for k in edges:
                f = st.forms[k]
                for a, b, sign in ((f.lower, f.upper, 1), (f.upper, f.lower, -1)):
                    if a in height and b not in height:
                        lo = f.lower
                        step = self._step(k, frames[lo][2])
                        height[b] = height[a] + sign * step
                        changed = True
        for k in pairs:
            if not lk.pairs[k].loop_closing:
                continue
            f = st.forms[k]
            if f.lower not in height or f.upper not in height:
                raise NotSolvable(f"the heights of pair {f.name!r}'s links along the plane "
                                  "normal do not follow from the unit's own pairs")
            eq = height[f.upper] - height[f.lower] - self._step(k, frames[f.lower][2])
            self.equations.append(eq)
        self.unknowns = [symbol(st.forms[k].motions[1][1]) for k in self.slides
                         if st.forms[k].motions[1][1] not in st.known_variables]
        self.solution = sp.solve(self.equations, self.unknowns, dict=True)
        if len(self.solution) != 1 or set(self.solution[0]) != set(self.unknowns):
            raise NotSolvable("the slides of the cylindrical pairs along the plane normal are "
                              "not determined by the loops")

    def _step(self, k: int, n_lower: sp.Matrix) -> sp.Expr:
        f = self.st.forms[k]
        m = f.left[:3, :3].T * n_lower
        step = n_lower.dot(f.left[:3, 3]) + m.dot(f.right[:3, 3])
        if f.kinds == "RT":
            _, v, off = f.motions[1]
            step += m[2] * (symbol(v) + off)
        return tidy(step)

    def run(self, d: Derivation) -> None:
        """The slides' values into ``d.outputs`` (constants of the parameters)."""
        if not self.slides:
            return
        for s, value in self.solution[0].items():
            d.outputs[str(s)] = tidy(value)


__all__ = ["PT", "Dyad", "NotSolvable", "PlanarPlan", "View", "pangle"]

"""Structure of a linkage's loops before any template: rigid composites and solve units.

Every pair is written ``T_lower_upper = left · J(q + offset) · right`` (:class:`PairForm`).
A pair is *known* when it is fixed or all its variables are driving (or frozen) variables;
links joined by known pairs form rigid *composites* (union-find). The composite holding the
ground is known; every other composite is unknown. Pairs with unknown variables (loop
variables, closing-pair variables) are *free*. Unknown composites joined to each other by
free pairs form one *unit*; different units meet only at the ground composite, so they are
solved independently and their branches combine as a product.

Geometry is recognised numerically at the model's reference state (parameter values and
assembled pose): :func:`classify` tells whether a unit is planar (every rotation axis parallel
to one direction n, every slide perpendicular to it) or spherical (every rotation axis through
one point), with tolerances relative to the model's size. The symbolic derivation is left to
:mod:`linkc.symbolic.planar` and :mod:`linkc.symbolic.spherical`.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
import sympy as sp

from linkc.compiler.joints import Motion
from linkc.expr import as_expr

if TYPE_CHECKING:
    from linkc.compiler.model import Linkage

#: relative tolerance of the numeric structure tests (directions; positions times the
#: model's length scale)
GEOMETRY_TOL = 1e-8


class NotSolvable(Exception):
    """A unit has no closed form by one method; the message says why."""


@dataclass(frozen=True, eq=False)
class PairForm:
    """Pair ``index`` (0 = Base) as ``left · J · right``; ``motions`` are the elementary
    motions of J with their variable and constant offset (JointPose, DH constants)."""

    index: int
    name: str
    type: str
    lower: int  # link index
    upper: int
    left: sp.Matrix
    motions: tuple[tuple[Motion, str, sp.Expr], ...]
    right: sp.Matrix

    @property
    def variables(self) -> tuple[str, ...]:
        return tuple(v for _, v, _ in self.motions)

    @property
    def kinds(self) -> str:
        """``"R"``, ``"T"``, ``"TTR"`` ...: the motions' kinds."""
        return "".join(m.kind for m, _, _ in self.motions)


def pair_forms(linkage: Linkage) -> list[PairForm | None]:
    """:class:`PairForm` of every pair (None where the motions are not contiguous)."""
    from linkc.compiler.pairs import base_pair, pair_factors
    from linkc.symbolic.ik import clean_numbers

    model = linkage.resolved
    out: list[PairForm | None] = []
    for k, pair in enumerate([base_pair(model), *model.pairs]):
        left, right = sp.eye(4), sp.eye(4)
        motions: list[tuple[Motion, str, sp.Expr]] = []
        ok = True
        for f in pair_factors(pair, True):
            if f.matrix is not None:
                if motions:
                    right = right * f.matrix
                else:
                    left = left * f.matrix
            elif right != sp.eye(4):
                ok = False
            else:
                offset = sp.Integer(0) if f.offset is None else as_expr(f.offset)
                motions.append((f.motion, f.variable, clean_numbers(offset)))
        edge = linkage.graph.edges[k]
        out.append(PairForm(k, linkage.pairs[k].name, linkage.pairs[k].type, edge.lower,
                            edge.upper, clean_numbers(left), tuple(motions),
                            clean_numbers(right)) if ok else None)
    return out


@dataclass(eq=False)
class Composite:
    """Links rigidly joined by known pairs; ``tree`` maps each member but the representative
    to (pair index, parent member) of a breadth-first tree from ``representative``."""

    index: int
    members: tuple[int, ...]
    representative: int
    tree: dict[int, tuple[int, int]]
    known: bool

    def path(self, link: int) -> list[tuple[int, int, int]]:
        """(pair, from link, to link) steps from the representative to ``link``."""
        steps = []
        while link != self.representative:
            pair, parent = self.tree[link]
            steps.append((pair, parent, link))
            link = parent
        return steps[::-1]


@dataclass(eq=False)
class Unit:
    """Unknown composites joined by free pairs, with the free pairs to the known composite."""

    index: int
    composites: tuple[int, ...]  # unknown composites, ascending
    pairs: tuple[int, ...]  # free pairs touching them, ascending
    unknowns: tuple[str, ...]  # loop variables among those pairs' variables
    closing: tuple[str, ...]  # closing-pair variables among them
    loops: tuple[int, ...]  # loops with a loop variable here or closed by a pair here


@dataclass(eq=False)
class Structure:
    """Composites and units of a linkage (see the module docstring)."""

    linkage: Linkage
    forms: list[PairForm | None]
    known_variables: frozenset[str]
    composite_of: list[int]  # per link
    composites: list[Composite]
    free_pairs: tuple[int, ...]
    units: list[Unit] = field(default_factory=list)

    @cached_property
    def reference_values(self) -> dict[str, float]:
        """Parameter, derived and variable values of the reference state."""
        return self.linkage.expression_values()

    @cached_property
    def link_poses(self) -> np.ndarray:
        """``T_ground_link`` (L, 4, 4) at the reference state."""
        return self.linkage.link_transforms(self.linkage.reference)

    def numeric(self, m: sp.Matrix) -> np.ndarray:
        """A parameter-dependent matrix at the reference parameter values."""
        from linkc.expr import symbol

        subs = {symbol(k): v for k, v in self.reference_values.items()}
        return np.array(sp.Matrix(m).xreplace(subs).evalf(), dtype=float)

    def joint_frame(self, pair: int) -> np.ndarray:
        """World pose (4, 4) of pair ``pair``'s joint frame before its motions (reference)."""
        f = self.forms[pair]
        assert f is not None
        return self.link_poses[f.lower] @ self.numeric(f.left)


def analyse(linkage: Linkage) -> Structure:
    """Composites and units of ``linkage``."""
    forms = pair_forms(linkage)
    known = frozenset((*linkage.driving_variables, *linkage.frozen))
    n = len(linkage.links)
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    free: list[int] = []
    for k, p in enumerate(linkage.pairs):
        edge = linkage.graph.edges[k]
        if all(v in known for v in p.variables) and forms[k] is not None:
            a, b = find(edge.lower), find(edge.upper)
            if a != b:
                parent[max(a, b)] = min(a, b)
        else:
            free.append(k)
    roots = sorted({find(i) for i in range(n)})
    composite_of = [roots.index(find(i)) for i in range(n)]
    composites = [_composite(linkage, forms, c, [i for i in range(n) if composite_of[i] == c],
                             known, composite_of) for c in range(len(roots))]
    st = Structure(linkage, forms, known, composite_of, composites,
                   tuple(k for k in free if composite_of[linkage.graph.edges[k].lower]
                         != composite_of[linkage.graph.edges[k].upper]))
    st.units = _units(st)
    return st


def _composite(linkage: Linkage, forms, c: int, members: list[int], known, composite_of
               ) -> Composite:
    rep = members[0]
    tree: dict[int, tuple[int, int]] = {}
    seen = {rep}
    queue = deque([rep])
    edges = linkage.graph.edges
    while queue:
        link = queue.popleft()
        for k, e in enumerate(edges):
            if not (all(v in known for v in linkage.pairs[k].variables) and forms[k] is not None):
                continue
            if link not in (e.lower, e.upper):
                continue
            other = e.upper if e.lower == link else e.lower
            if other in seen:
                continue
            seen.add(other)
            tree[other] = (k, link)
            queue.append(other)
    return Composite(c, tuple(members), rep, tree, composite_of[0] == c)


def _units(st: Structure) -> list[Unit]:
    lk = st.linkage
    edges = lk.graph.edges
    ground = st.composite_of[0]
    unknown = [c.index for c in st.composites if c.index != ground]
    parent = {c: c for c in unknown}

    def find(i: int) -> int:
        while parent[i] != i:
            i = parent[i]
        return i

    for k in st.free_pairs:
        a, b = st.composite_of[edges[k].lower], st.composite_of[edges[k].upper]
        if a != ground and b != ground and find(a) != find(b):
            ra, rb = find(a), find(b)
            parent[max(ra, rb)] = min(ra, rb)
    groups: dict[int, list[int]] = {}
    for c in unknown:
        groups.setdefault(find(c), []).append(c)
    loop_of = {v: i for i, lp in enumerate(lk.loops) for v in lp.loop_variables}
    closing_of = {lp.pair_index: i for i, lp in enumerate(lk.loops)}
    units = []
    for comps in sorted(groups.values()):
        pairs = tuple(k for k in st.free_pairs
                      if st.composite_of[edges[k].lower] in comps
                      or st.composite_of[edges[k].upper] in comps)
        variables = [v for k in pairs for v in lk.pairs[k].variables if v not in st.known_variables]
        unknowns = tuple(v for v in variables if v in loop_of)
        closing = tuple(v for v in variables if v not in loop_of)
        loops = sorted({loop_of[v] for v in unknowns} | {closing_of[k] for k in pairs
                                                          if k in closing_of})
        units.append(Unit(len(units), tuple(comps), pairs, unknowns, closing, tuple(loops)))
    return units


# --- numeric recognition ----------------------------------------------------------------------


@dataclass(frozen=True)
class Geometry:
    """What a unit is, numerically: ``kind`` "planar" (``normal``: world unit vector),
    "spherical" (``centre``: world point) or "spatial" (``reason`` says why neither)."""

    kind: str
    normal: np.ndarray | None = None
    centre: np.ndarray | None = None
    reason: str = ""


def unit_pairs(st: Structure, unit: Unit, reference: int) -> list[int]:
    """Pairs whose geometry the unit's solution uses: its free pairs, the known pairs inside
    its composites and those on the paths from ``reference`` to its boundary links."""
    edges = st.linkage.graph.edges
    out = set(unit.pairs)
    for c in unit.composites:
        out |= {k for k, _ in st.composites[c].tree.values()}
    ground = st.composites[st.composite_of[0]]
    for k in unit.pairs:
        for link in (edges[k].lower, edges[k].upper):
            if st.composite_of[link] == ground.index:
                out |= {pair for pair, _, _ in rerooted_path(st, ground, reference, link)}
    return sorted(out)


def rerooted_path(st: Structure, comp: Composite, root: int, link: int
                  ) -> list[tuple[int, int, int]]:
    """(pair, from, to) steps inside composite ``comp`` from member ``root`` to ``link``."""
    up = comp.path(root)
    down = comp.path(link)
    n = 0
    while n < min(len(up), len(down)) and up[n] == down[n]:
        n += 1
    back = [(pair, b, a) for pair, a, b in reversed(up[n:])]
    return back + down[n:]


def classify(st: Structure, unit: Unit, reference: int) -> Geometry:
    """Planar, spherical or spatial, at the reference state (see :class:`Geometry`)."""
    axes: list[tuple[str, np.ndarray, np.ndarray]] = []  # (pair name, point, direction)
    slides: list[tuple[str, np.ndarray]] = []
    for k in unit_pairs(st, unit, reference):
        f = st.forms[k]
        if f is None:
            return Geometry("spatial", reason=f"pair {st.linkage.pairs[k].name!r} has no "
                            "single joint frame")
        if f.kinds not in ("", "R", "T", "TTR") and not turns_and_slides_along_z(f):
            return Geometry("spatial", reason=f"pair {f.name!r} is {f.type}, which is "
                            "neither a rotation nor a slide of one plane")
        if not f.motions:
            continue
        frame = st.joint_frame(k)
        if f.kinds == "T":
            slides.append((f.name, frame[:3, 2]))
        else:
            axes.append((f.name, frame[:3, 3], frame[:3, 2]))
    if not axes:
        return Geometry("spatial", reason="it has no rotational pair")
    planar = _planar(axes, slides)
    along = [st.forms[k].name for k in unit_pairs(st, unit, reference)
             if st.forms[k] is not None and turns_and_slides_along_z(st.forms[k])]
    if planar.kind == "planar" or slides:
        return planar
    if along:
        return Geometry("spatial", reason=f"{planar.reason}, and pair {along[0]!r} slides "
                        "along its axis")
    return _spherical(axes, st.linkage.length_scale, planar.reason)


def turns_and_slides_along_z(f: PairForm) -> bool:
    """A cylindrical pair: a turn about its marker's z-axis and a slide along it (in a
    planar unit: a rotation of the plane, the slide leaving the plane's motion alone)."""
    return [(m.kind, m.axis, m.coefficient) for m, _, _ in f.motions] == [("R", 2, 1.0),
                                                                           ("T", 2, 1.0)]


def _planar(axes, slides) -> Geometry:
    n = axes[0][2] / np.linalg.norm(axes[0][2])
    for name, _, d in axes[1:]:
        if np.linalg.norm(np.cross(n, d)) > GEOMETRY_TOL:
            return Geometry("spatial", reason=f"the axes of pairs {axes[0][0]!r} and "
                            f"{name!r} are not parallel")
    for name, d in slides:
        if abs(float(n @ d)) > GEOMETRY_TOL:
            return Geometry("spatial", reason=f"the slide of pair {name!r} is not "
                            f"perpendicular to the axis of pair {axes[0][0]!r}")
    return Geometry("planar", normal=n)


def _spherical(axes, scale: float, why_not_planar: str) -> Geometry:
    """The point nearest to every axis line; spherical if each passes within tolerance."""
    a = np.zeros((3, 3))
    b = np.zeros(3)
    for _, p, d in axes:
        proj = np.eye(3) - np.outer(d, d)
        a += proj
        b += proj @ p
    centre = np.linalg.lstsq(a, b, rcond=None)[0]
    for name, p, d in axes:
        r = (centre - p) - d * float(d @ (centre - p))
        if np.linalg.norm(r) > GEOMETRY_TOL * scale:
            return Geometry("spatial", reason=f"{why_not_planar}, and the axis of pair "
                            f"{name!r} does not pass through the point the others meet at")
    return Geometry("spherical", centre=centre)


def tree_lca(linkage: Linkage, links: list[int]) -> int:
    """The lowest common ancestor of ``links`` in the spanning tree."""
    g = linkage.graph
    paths = [g.path(i) for i in links]
    n = 0
    while all(len(p) > n for p in paths) and len({p[n] for p in paths}) == 1:
        n += 1
    return g.tree[paths[0][n - 1]].child if n else 0


def reference_link(st: Structure, unit: Unit) -> int:
    """The known link the unit's geometry is expressed in: the tree ancestor of all its links
    when that is in the ground composite, else its first boundary link."""
    edges = st.linkage.graph.edges
    ground = st.composite_of[0]
    links = sorted({i for c in unit.composites for i in st.composites[c].members}
                   | {i for k in unit.pairs for i in (edges[k].lower, edges[k].upper)})
    lca = tree_lca(st.linkage, links)
    if st.composite_of[lca] == ground:
        return lca
    return next(i for i in links if st.composite_of[i] == ground)


# --- Assur groups of class II -----------------------------------------------------------------


@dataclass(frozen=True)
class Dyad:
    """Two unknown composites ``first``/``second`` joined by pair ``pairs[1]``, each joined to a
    known composite by one pair: ``pairs[0]`` (``known[0]``-``first``) and ``pairs[2]``
    (``second``-``known[1]``)."""

    first: int
    second: int
    pairs: tuple[int, int, int]
    known: tuple[int, int]


def dyad_order(st: Structure, unit: Unit, constraints: list[int]
               ) -> tuple[list[Dyad], list[int]]:
    """Dyads of ``unit`` in dependency order (from the known composite outwards), joined by
    the ``constraints`` pairs; the second list holds the composites left unsolved (an Assur
    group of a higher class, or an over- or under-constrained one). Deterministic: the dyad
    whose joining pair comes first in definition order is taken first."""
    edges = st.linkage.graph.edges

    def ends(k: int) -> tuple[int, int]:
        return st.composite_of[edges[k].lower], st.composite_of[edges[k].upper]

    known = {st.composite_of[0]}
    remaining = set(unit.composites)
    order: list[Dyad] = []
    while remaining:
        found = None
        for k12 in constraints:
            a, b = ends(k12)
            if a not in remaining or b not in remaining or a == b:
                continue
            if sum(set(ends(k)) == {a, b} for k in constraints) != 1:
                continue
            ja = [k for k in constraints if a in ends(k) and set(ends(k)) - {a} <= known]
            jb = [k for k in constraints if b in ends(k) and set(ends(k)) - {b} <= known]
            if len(ja) == 1 and len(jb) == 1:
                ka = next(c for c in ends(ja[0]) if c != a)
                kb = next(c for c in ends(jb[0]) if c != b)
                found = Dyad(a, b, (ja[0], k12, jb[0]), (ka, kb))
                break
        if found is None:
            break
        order.append(found)
        known |= {found.first, found.second}
        remaining -= {found.first, found.second}
    return order, sorted(remaining)

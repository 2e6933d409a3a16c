"""The body tree that robot description formats (MJCF, URDF, SDFormat) are written from.

A compiled :class:`~linkc.compiler.model.Linkage` at one state becomes a tree of bodies:
one body per link (its frame is the link's LLRF) and, for a pair of several freedoms, one
massless intermediate body ``<pair>__<variable>`` after each of its joints but the last.
Every joint variable is one 1-DoF joint named after the variable. The spanning tree is the
body tree; the pairs it leaves out (the *cuts*) are :class:`Closure` records, written by
each format in its own way. A format that cannot express some pair type as a cut
(``closable``) gets another pair of the same loop cut instead (:func:`choose_cuts`).

Frames are numbers at the exported state: ``T_world_body`` (4x4) in output lengths
(``scale`` times model units: metres when the model states ``units:``, else the model's own
numbers). Joint axes are lines in their body's coordinates; a joint's ``value`` is the joint
variable's value at the state (radians, or output lengths), so a body's pose at joint value
``q`` is ``T_parent_body(value) · screw(point, axis, q - value)``.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from linkc.errors import LinkcError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage, PairInfo, State
    from linkc.compiler.resolved import ResolvedPair

#: Metres per model length unit (``units: {length: ...}``).
METRES = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254, "ft": 0.3048}
#: largest disagreement (relative to the length scale) between the body tree's frames and
#: the linkage's own link transforms before the export is refused as an internal error
FRAME_TOL = 1e-9


@dataclass(frozen=True)
class Joint:
    """A 1-DoF joint moving its body: ``kind`` ``"R"`` (hinge) or ``"T"`` (slide) about or
    along the line through ``point`` with unit direction ``axis`` (body coordinates, output
    lengths); ``value`` at the exported state; ``limits`` (min, max) or None."""

    name: str
    kind: str
    point: np.ndarray
    axis: np.ndarray
    value: float
    limits: tuple[float, float] | None
    pair: str
    variable: str = ""

    @property
    def mimics(self) -> str | None:
        """The joint this one copies (its variable's first joint), or None."""
        return self.variable if self.variable and self.variable != self.name else None


@dataclass(frozen=True)
class Body:
    """One body: ``link`` is the linkc link it is (None for an intermediate body),
    ``parent`` the index of its parent body (-1 for the root), ``frame`` ``T_world_body``
    at the state. ``joint`` moves it relative to its parent; None for a body fixed to its
    parent by the pair ``pair`` (the root has neither)."""

    name: str
    link: str | None
    parent: int
    frame: np.ndarray
    joint: Joint | None
    pair: str

    def relative(self, parent: Body) -> np.ndarray:
        """``T_parent_body`` at the state."""
        return rigid_inverse(parent.frame) @ self.frame


@dataclass(frozen=True)
class Closure:
    """A cut pair: its joint markers in the lower and upper link bodies (4x4, body
    coordinates, output lengths). The markers coincide as the pair's type demands (origins
    for a rotational or spherical pair, z-axes for a rotational one, ...) at every
    assembled pose. ``chain``: the pair as bodies and joints hanging on the lower body,
    the last one being the upper link (for formats that write the cut as joints)."""

    pair: str
    type: str
    lower: str
    upper: str
    lower_marker: np.ndarray
    upper_marker: np.ndarray
    variables: tuple[str, ...]
    chain: tuple[Body, ...]


@dataclass(frozen=True)
class RobotTree:
    """Bodies (parents first; body 0 is the root, the Ground link, merged with the
    workbench when the placement is the identity), the cuts, and ``scale`` (output
    lengths per model unit; ``unit`` names the output unit, ``""`` when it is the model's
    own). ``link_body``: every link's body index."""

    name: str
    bodies: tuple[Body, ...]
    closures: tuple[Closure, ...]
    link_body: dict[str, int]
    scale: float
    unit: str
    drivers: tuple[str, ...]

    def index(self, name: str) -> int:
        return next(i for i, b in enumerate(self.bodies) if b.name == name)

    def children(self, index: int) -> list[int]:
        return [i for i, b in enumerate(self.bodies) if b.parent == index]

    def joints(self) -> list[Joint]:
        return [b.joint for b in self.bodies if b.joint is not None]

    def path(self, index: int) -> list[int]:
        """Body indices from the root's child down to ``index``."""
        out = []
        while index > 0:
            out.append(index)
            index = self.bodies[index].parent
        return out[::-1]


# ----------------------------------------------------------------------------- maths
def rigid_inverse(t: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform."""
    out = np.eye(4)
    out[:3, :3] = t[:3, :3].T
    out[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return out


def motion_matrix(kind: str, axis: int, value: float) -> np.ndarray:
    """4x4 elementary motion about/along local axis ``axis`` (0, 1, 2) by ``value``."""
    m = np.eye(4)
    if kind == "T":
        m[axis, 3] = value
        return m
    c, s = np.cos(value), np.sin(value)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def screw(kind: str, point: np.ndarray, axis: np.ndarray, value: float) -> np.ndarray:
    """4x4 rotation by ``value`` about the line (``point``, ``axis``), or translation by
    ``value`` along ``axis``."""
    m = np.eye(4)
    if kind == "T":
        m[:3, 3] = value * axis
        return m
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    r = np.eye(3) + np.sin(value) * k + (1 - np.cos(value)) * (k @ k)
    m[:3, :3] = r
    m[:3, 3] = point - r @ point
    return m


def length_scale(linkage: Linkage) -> tuple[float, str]:
    """(output lengths per model unit, output unit): metres when the model states
    ``units:``, else the model's own numbers (1, "")."""
    if "units" in linkage.locations:
        return METRES[linkage.length_unit], "m"
    return 1.0, ""


def _scaled(t: np.ndarray, scale: float) -> np.ndarray:
    out = np.array(t, dtype=float)
    out[:3, 3] *= scale
    return out


# ----------------------------------------------------------------------------- pairs
@dataclass(frozen=True)
class _Step:
    """A numeric tree-step factor: a constant matrix, or a motion of ``variable``."""

    matrix: np.ndarray | None
    kind: str = ""
    axis: int = 2
    variable: str = ""
    sign: float = 1.0
    offset: float = 0.0


def resolved_pair(linkage: Linkage, index: int) -> ResolvedPair:
    """The resolved pair of ``linkage.pairs[index]`` (0: the Base pair)."""
    from linkc.compiler.pairs import base_pair

    if index == 0:
        return base_pair(linkage.resolved)
    pair = linkage.resolved.pairs[index - 1]
    if pair.name != linkage.pairs[index].name:  # pragma: no cover - a compiler invariant
        raise RuntimeError(f"pair order: {pair.name!r} is not {linkage.pairs[index].name!r}")
    return pair


def pair_steps(linkage: Linkage, index: int, forward: bool,
               values: dict[str, float]) -> list[_Step]:
    """The factors of pair ``index`` traversed ``forward`` (lower -> upper) or back, in
    numbers (model units) with ``values`` of the parameters, derived names and variables."""
    import sympy

    from linkc.compiler.pairs import pair_factors
    from linkc.expr import as_expr, symbol

    pair = resolved_pair(linkage, index)
    subs = {symbol(k): v for k, v in values.items()}
    out = []
    seen: set[str] = set()
    for f in pair_factors(pair, forward):
        if f.matrix is not None:
            out.append(_Step(np.array(sympy.Matrix(f.matrix).xreplace(subs).evalf(),
                                      dtype=float)))
            continue
        motion = f.motion
        if motion.coefficient != 1.0 or f.variable in seen:
            raise LinkcError(f"pair {pair.name!r}: a {pair.type} pair (one variable driving "
                             "several motions) cannot be written as 1-DoF joints",
                             linkage.pairs[index].location)
        seen.add(f.variable)
        offset = 0.0 if f.offset is None else float(as_expr(f.offset).xreplace(subs))
        out.append(_Step(None, motion.kind, motion.axis, f.variable, f.sign, offset))
    return out


def _merged(steps: Sequence[_Step]) -> list[tuple[np.ndarray, _Step | None]]:
    """[(constant before motion 1, motion 1), ..., (constant after the last, None)]."""
    out: list[tuple[np.ndarray, _Step | None]] = []
    acc = np.eye(4)
    for s in steps:
        if s.matrix is not None:
            acc = acc @ s.matrix
        else:
            out.append((acc, s))
            acc = np.eye(4)
    out.append((acc, None))
    return out


def chain_bodies(linkage: Linkage, index: int, forward: bool, parent: int,
                 parent_frame: np.ndarray, child: str, values: dict[str, float],
                 scale: float, taken: set[str] | None = None) -> list[Body]:
    """The bodies of one tree step (pair ``index``, hanging on body ``parent`` whose frame
    is ``parent_frame``, output lengths) ending with the link ``child``'s body: one per
    motion, intermediate ones named ``<pair>__<variable>``; one fixed body for a pair
    without freedoms. Parent indices of the intermediates count on from ``parent`` as if
    the bodies were appended in order (the caller appends them so). ``taken``: variables
    that already have a joint (updated)."""
    info = linkage.pairs[index]
    groups = _merged(pair_steps(linkage, index, forward, values))
    frame = parent_frame @ _scaled(groups[0][0], scale)
    bodies: list[Body] = []
    if len(groups) == 1:
        return [Body(child, child, parent, frame, None, info.name)]
    last = len(groups) - 2
    for k, (_, step) in enumerate(groups[:-1]):
        assert step is not None
        value = values[step.variable]
        amount = step.sign * (value + step.offset)
        frame = frame @ _scaled(motion_matrix(step.kind, step.axis, amount), scale)
        after = _scaled(groups[k + 1][0], scale)
        axis = np.zeros(3)
        axis[step.axis] = step.sign
        point = np.zeros(3)
        if k == last:
            inv = rigid_inverse(after)
            point, axis = inv[:3, 3].copy(), inv[:3, :3] @ axis
            frame = frame @ after
        factor = scale if step.kind == "T" else 1.0
        lim = info.limits.get(step.variable)
        limits = None if lim is None else (lim[0] * factor, lim[1] * factor)
        name = step.variable
        if taken is not None:
            name = f"{info.name}__{name}" if name in taken else name
            taken.add(step.variable)
        joint = Joint(name, step.kind, point, axis, value * factor, limits, info.name,
                      step.variable)
        body = child if k == last else f"{info.name}__{step.variable}"
        owner = parent if k == 0 else -1  # intermediates: fixed up by the caller
        bodies.append(Body(body, child if k == last else None, owner, frame, joint, info.name))
        if k < last:
            frame = frame @ after
    return bodies


# ----------------------------------------------------------------------------- cuts
def tree_steps(linkage: Linkage, cuts: set[int]) -> list[tuple[int, int, int, bool]]:
    """(pair, parent link, child link, forward) of the spanning tree that leaves out the
    pairs ``cuts``: breadth first from Ground, children in pair definition order."""
    edges = linkage.graph.edges
    adjacency: dict[int, list[int]] = {i: [] for i in range(len(linkage.links))}
    for e in edges:
        if e.pair not in cuts:
            adjacency[e.lower].append(e.pair)
            adjacency[e.upper].append(e.pair)
    seen, queue, steps = {0}, deque([0]), []
    while queue:
        link = queue.popleft()
        for k in adjacency[link]:
            e = edges[k]
            other = e.upper if e.lower == link else e.lower
            if other not in seen:
                seen.add(other)
                steps.append((k, link, other, e.lower == link))
                queue.append(other)
    return steps


def _cycle(linkage: Linkage, cuts: set[int], pair: int) -> list[int]:
    """Pairs of the tree (without ``cuts``) on the path between ``pair``'s two links."""
    steps = tree_steps(linkage, cuts)
    up = {child: (k, parent) for k, parent, child, _ in steps}

    def path(link: int) -> list[tuple[int, int]]:
        out = []
        while link in up:
            k, parent = up[link]
            out.append((k, link))
            link = parent
        return out

    e = linkage.graph.edges[pair]
    a, b = path(e.lower), path(e.upper)
    common = {k for k, _ in a} & {k for k, _ in b}
    return [k for k, _ in a if k not in common] + [k for k, _ in b if k not in common]


def choose_cuts(linkage: Linkage, closable: Callable[[PairInfo], bool],
                prefer: Sequence[str], fmt: str) -> set[int]:
    """The pairs to cut: the linkage's loop-closing pairs, except that one the format
    cannot close is swapped for a pair of its loop that it can (of the first type in
    ``prefer`` available, the last defined), carrying no driving variable."""
    cuts = set(linkage.graph.closing)
    drivers = set(linkage.driving_variables) | set(linkage.frozen)
    for c in linkage.graph.closing:
        info = linkage.pairs[c]
        if closable(info):
            continue
        candidates = [k for k in _cycle(linkage, cuts, c) if k != 0
                      and closable(linkage.pairs[k])
                      and not drivers & set(linkage.pairs[k].variables)]
        if not candidates:
            raise LinkcError(f"pair {info.name!r} closes a loop that {fmt} cannot close: "
                             f"no pair of the loop is of a type {fmt} closes "
                             f"({', '.join(prefer)}) and free of driving variables",
                             info.location)
        rank = {t: i for i, t in enumerate(prefer)}
        best = min(candidates, key=lambda k: (rank[linkage.pairs[k].type], -k))
        cuts.discard(c)
        cuts.add(best)
    return cuts


# ----------------------------------------------------------------------------- the tree
def build_tree(linkage: Linkage, state: State, *, closable: Callable[[PairInfo], bool]
               | None = None, prefer: Sequence[str] = (), fmt: str = "",
               merge: bool | None = None) -> RobotTree:
    """The body tree of ``linkage`` at ``state`` (see the module docstring). ``merge``:
    whether the workbench is the root body itself (None: when the placement is the
    identity); a merged workbench needs the identity placement."""
    scale, unit = length_scale(linkage)
    values = linkage.expression_values(state)
    cuts = (choose_cuts(linkage, closable, prefer, fmt) if closable is not None
            else set(linkage.graph.closing))
    steps = tree_steps(linkage, cuts)
    identity = bool(np.allclose(pair_steps_matrix(linkage, values), np.eye(4), atol=1e-15))
    if merge is None:
        merge = identity
    elif merge and not identity:
        raise LinkcError(f"{fmt}: the workbench {linkage.workbench!r} is the world body, so "
                         "the placement must be the identity", linkage.location_of("placement"))
    ground, workbench = linkage.ground, linkage.workbench
    bodies = [Body(workbench if merge else ground, ground, -1, np.eye(4), None, "")]
    link_body = {ground: 0}
    if merge:
        link_body[workbench] = 0
        steps = steps[1:]
    taken: set[str] = set()
    for k, parent_link, child_link, forward in steps:
        parent = link_body[linkage.links[parent_link]]
        new = chain_bodies(linkage, k, forward, parent, bodies[parent].frame,
                           linkage.links[child_link], values, scale, taken)
        for j, body in enumerate(new):
            owner = parent if j == 0 else len(bodies) - 1
            bodies.append(Body(body.name, body.link, owner, body.frame, body.joint, body.pair))
        link_body[linkage.links[child_link]] = len(bodies) - 1
    _check_frames(linkage, state, bodies, link_body, scale)
    closures = tuple(_closure(linkage, k, values, scale, link_body, bodies)
                     for k in sorted(cuts))
    names = [b.name for b in bodies] + [b.name for c in closures for b in c.chain[:-1]]
    clash = sorted({n for n in names if names.count(n) > 1})
    if clash:
        raise LinkcError(f"body name {clash[0]!r} is used twice: a link is named like the "
                         "intermediate body <pair>__<variable> of a pair of several freedoms; "
                         "rename the link", linkage.location_of("name"))
    return RobotTree(linkage.name, tuple(bodies), closures, link_body, scale, unit,
                     tuple(linkage.driving_variables))


def pair_steps_matrix(linkage: Linkage, values: dict[str, float]) -> np.ndarray:
    """The Base pair's transform Ground -> Workbench (the placement), model units."""
    out = np.eye(4)
    for s in pair_steps(linkage, 0, True, values):
        out = out @ s.matrix
    return out


def _closure(linkage: Linkage, k: int, values: dict[str, float], scale: float,
             link_body: dict[str, int], bodies: list[Body]) -> Closure:
    info = linkage.pairs[k]
    pair = resolved_pair(linkage, k)
    if pair.dh is None:
        lower_marker = _scaled(_numeric(pair.lower_marker, values), scale)
        upper_marker = _scaled(_numeric(pair.upper_marker, values), scale)
    else:  # the DH factors before and after the joint's motion
        groups = _merged(pair_steps(linkage, k, True, values))
        lower_marker = _scaled(groups[0][0], scale)
        upper_marker = rigid_inverse(_scaled(groups[-1][0], scale))
    lo, up = link_body[info.lower], link_body[info.upper]
    chain = chain_bodies(linkage, k, True, lo, bodies[lo].frame, info.upper, values, scale)
    fixed = [Body(b.name, b.link, lo if j == 0 else -1, b.frame, b.joint, b.pair)
             for j, b in enumerate(chain)]
    return Closure(info.name, info.type, bodies[lo].name, bodies[up].name, lower_marker,
                   upper_marker, tuple(info.variables), tuple(fixed))


def _numeric(matrix, values: dict[str, float]) -> np.ndarray:
    """A resolved 4x4 sympy matrix in numbers at ``values``."""
    import sympy

    from linkc.expr import symbol

    subs = {symbol(k): v for k, v in values.items()}
    return np.array(sympy.Matrix(matrix).xreplace(subs).evalf(), dtype=float)


def _check_frames(linkage: Linkage, state: State, bodies: list[Body],
                  link_body: dict[str, int], scale: float) -> None:
    """The tree's link frames must be the linkage's own (an internal invariant)."""
    transforms = linkage.link_transforms(state)
    tol = FRAME_TOL * max(1.0, linkage.length_scale * scale)
    for i, name in enumerate(linkage.links):
        expected = _scaled(transforms[i], scale)
        got = bodies[link_body[name]].frame
        if not np.allclose(got, expected, atol=tol, rtol=0):  # pragma: no cover - a bug
            raise RuntimeError(f"robot tree: the frame of {name!r} differs from the "
                               f"linkage's by {np.abs(got - expected).max():.3g}")

"""Loop-closure equations for people: built from the kernel's structure, in linear size.

Each loop's equations are entries of the relative pose ``E = inv(A) · B`` of its closing
pair's joint markers, ``A`` and ``B`` the markers' frames relative to the loop's common
ancestor link. Expanding ``A`` and ``B`` into sums over every tree step (as sympy does for a
product of matrices) makes each equation carry every earlier angle and grows without bound
along chains; instead every link frame on the loop's paths is a *named intermediate* built
from its parent's names and one tree step:

- planar frames (rotations about one common z axis) are an absolute angle and a position:
  ``a_link2 = a_link1 + theta2``, ``x_link2 = x_link1 + l1*cos(a_link1)``;
- other frames are their nine rotation entries and three position entries.

Angles in radians; the names cannot clash with the model's (they start with a letter and
use the link's name, made unique).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

import sympy

if TYPE_CHECKING:
    from linkc.compiler.model import Linkage


@dataclass
class _Frame:
    """A link frame relative to the loop's common ancestor: ``angle`` for a planar frame
    (rotation Rz(angle)), else the rotation ``r`` (3x3); the position ``p`` (3)."""

    angle: sympy.Expr | None
    r: sympy.Matrix | None
    p: list[sympy.Expr]

    def rotation(self) -> sympy.Matrix:
        if self.angle is None:
            return self.r
        c, s = sympy.cos(self.angle), sympy.sin(self.angle)
        return sympy.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _z_angle(r: sympy.Matrix) -> sympy.Expr | None:
    """The angle of ``r`` when it is a rotation about z (``Rz(angle)``), else None."""
    if any(r[i, j] != 0 for i, j in ((0, 2), (1, 2), (2, 0), (2, 1))) or r[2, 2] != 1:
        return None
    c, s = r[0, 0], r[1, 0]
    if isinstance(c, sympy.cos) and isinstance(s, sympy.sin) and c.args == s.args:
        return c.args[0]
    if c.is_number and s.is_number:
        angle = sympy.atan2(s, c)
        return angle if (sympy.cos(angle) - c).equals(0) else None
    return None


class _Names:
    """Intermediate names, unique and distinct from the model's names."""

    def __init__(self, taken: set[str]) -> None:
        self.taken = set(taken)

    def new(self, prefix: str, link: str) -> sympy.Symbol:
        base = f"{prefix}_{re.sub(r'[^A-Za-z0-9_]', '_', link)}"
        name, k = base, 1
        while name in self.taken:
            name, k = f"{base}_{k}", k + 1
        self.taken.add(name)
        return sympy.Symbol(name, real=True)


class _LoopText:
    def __init__(self, linkage: Linkage, names: _Names) -> None:
        self.lk = linkage
        self.names = names
        self.intermediates: list[tuple[sympy.Symbol, sympy.Expr]] = []

    def named(self, prefix: str, link: str, expr: sympy.Expr) -> sympy.Expr:
        """``expr`` itself when it is short (a number or a name), else a new name for it."""
        if expr.is_number or expr.is_Symbol:
            return expr
        sym = self.names.new(prefix, link)
        self.intermediates.append((sym, expr))
        return sym

    def step(self, frame: _Frame, t: sympy.Matrix, link: str) -> _Frame:
        """The child's frame from its parent's and the tree step ``t`` (4x4)."""
        rs, ps = t[:3, :3], [t[i, 3] for i in range(3)]
        rot = frame.rotation()
        p = [self.named(f"{ax}", link, frame.p[i] + sum((rot[i, k] * ps[k] for k in range(3)),
                                                         sympy.Integer(0)))
             for i, ax in enumerate("xyz")]
        step_angle = _z_angle(rs) if frame.angle is not None else None
        if step_angle is not None:
            return _Frame(self.named("a", link, frame.angle + step_angle), None, p)
        r = rot * rs
        entries = sympy.Matrix(3, 3, lambda i, j: self.named(f"r{i + 1}{j + 1}", link, r[i, j]))
        return _Frame(None, entries, p)

    def path_frames(self, steps: list[int], start: _Frame) -> _Frame:
        lk, sym = self.lk, self.lk.symbolic
        frame = start
        for k in steps:
            frame = self.step(frame, sym.step_transform(k), lk.graph.links[lk.graph.tree[k].child])
        return frame

    def marker_frame(self, frame: _Frame, marker: sympy.Matrix) -> _Frame:
        """The frame of a joint marker given in the link's frame."""
        rot = frame.rotation()
        p = [frame.p[i] + sum((rot[i, k] * marker[k, 3] for k in range(3)), sympy.Integer(0))
             for i in range(3)]
        step = _z_angle(marker[:3, :3]) if frame.angle is not None else None
        if step is not None:
            return _Frame(frame.angle + step, None, p)
        return _Frame(None, rot * marker[:3, :3], p)

    def equations(self, loop: int) -> list[sympy.Expr]:
        lk = self.lk
        lp = lk.loops[loop]
        pair = lk.resolved.pairs[lp.pair_index - 1]
        down_lower, down_upper = lk.graph.loop_path(lp.pair_index)
        origin = _Frame(sympy.Integer(0), None, [sympy.Integer(0)] * 3)
        fa = self.path_frames(down_lower, origin)
        fb = self.path_frames(down_upper, origin)
        a = self.marker_frame(fa, sympy.Matrix(pair.lower_marker))
        b = self.marker_frame(fb, sympy.Matrix(pair.upper_marker))
        dp = [b.p[k] - a.p[k] for k in range(3)]
        if a.angle is not None and b.angle is not None:
            # planar: E = [Rz(b - a), Rz(-a) (pB - pA)]
            rel = _Frame(b.angle - a.angle, None, []).rotation()
            back = _Frame(-a.angle, None, []).rotation()
            return [rel[q.i, q.j] if q.j < 3 else
                    sum((back[q.i, k] * dp[k] for k in range(3)), sympy.Integer(0))
                    for q in (lp.equations_generated[i] for i in lp.selected)]
        ra, rb = a.rotation(), b.rotation()
        out = []
        for i in lp.selected:
            q = lp.equations_generated[i]
            other = [rb[k, q.j] for k in range(3)] if q.j < 3 else dp
            out.append(sum((ra[k, q.i] * other[k] for k in range(3)), sympy.Integer(0)))
        return out


def loop_equation_text(linkage: Linkage) -> list[tuple[list[tuple[sympy.Symbol, sympy.Expr]],
                                                       list[sympy.Expr]]]:
    """Per loop: its named intermediates (in order) and its non-redundant equations (each
    ``= 0``) in terms of them."""
    taken = set(linkage.coordinates) | set(linkage.parameter_names) | set(linkage.derived)
    taken |= set(linkage.variables)
    names = _Names(taken)
    out = []
    for loop in range(len(linkage.loops)):
        text = _LoopText(linkage, names)
        eqs = text.equations(loop)
        used = set().union(*(e.free_symbols for e in eqs)) if eqs else set()
        out.append((_needed(text.intermediates, used), eqs))
    return out


def _needed(intermediates: list[tuple[sympy.Symbol, sympy.Expr]], used: set
            ) -> list[tuple[sympy.Symbol, sympy.Expr]]:
    """The intermediates the equations need (directly or through other intermediates)."""
    need = set(used)
    keep = []
    for sym, expr in reversed(intermediates):
        if sym in need:
            keep.append((sym, expr))
            need |= expr.free_symbols
    return keep[::-1]

"""Symbolic view of a compiled linkage (sympy): link transforms and loop equations.

Built on first use (``Linkage.symbolic``); the numeric kernels never depend on it. Joint
variables and parameters appear as symbols (``linkc.expr.symbol``); derived parameters are
kept as their own symbols for readability (``derived_substitution`` expands them).
"""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING

import sympy

from linkc.compiler.constraints import generated_equations
from linkc.compiler.pairs import base_pair, expand_derived, pair_factors
from linkc.compiler.transforms import rigid_inverse
from linkc.joint_types import symbolic_motion

if TYPE_CHECKING:
    from linkc.compiler.model import Linkage


class SymbolicLinkage:
    """Symbolic transforms of one linkage."""

    def __init__(self, linkage: Linkage) -> None:
        self.linkage = linkage
        model = linkage.resolved
        self._pairs = [base_pair(model), *model.pairs]
        self._steps: dict[int, sympy.Matrix] = {}

    @cached_property
    def derived_substitution(self) -> dict[sympy.Symbol, sympy.Expr]:
        """Derived parameter symbol -> expression in simple parameters."""
        return expand_derived(self.linkage.derived)

    def step_transform(self, step: int) -> sympy.Matrix:
        """``T_parent_child`` of tree step ``step`` (4x4, cached; callers must not mutate)."""
        if step not in self._steps:
            self._steps[step] = self._step_transform(step)
        return self._steps[step]

    def _step_transform(self, step: int) -> sympy.Matrix:
        from linkc.expr import symbol

        st = self.linkage.graph.tree[step]
        m = sympy.eye(4)
        for f in pair_factors(self._pairs[st.pair], st.forward):
            if f.matrix is not None:
                m = m * f.matrix
            else:
                value = symbol(f.variable) + (f.offset if f.offset is not None else 0)
                m = m * symbolic_motion(f.motion, value if f.sign > 0 else -value)
        return m

    @cached_property
    def link_transforms(self) -> dict[str, sympy.Matrix]:
        """``T_ground_link`` of every link."""
        g = self.linkage.graph
        out: dict[int, sympy.Matrix] = {0: sympy.eye(4)}
        for k, st in enumerate(g.tree):
            out[st.child] = out[st.parent] * self.step_transform(k)
        return {g.links[i]: out[i] for i in range(len(g.links))}

    def chain(self, base: str, end: str) -> list[sympy.Matrix]:
        """Per-step transforms from link ``base`` to link ``end`` along the tree (base must
        be an ancestor of end); their product is ``T_base_end``."""
        g = self.linkage.graph
        li = self.linkage.link_index
        a, b = g.path(li[base]), g.path(li[end])
        if b[: len(a)] != a:
            raise ValueError(f"{base!r} is not on the tree path from the ground to {end!r}")
        return [self.step_transform(k) for k in b[len(a):]]

    def _marker_frames(self, loop: int) -> tuple[sympy.Matrix, sympy.Matrix]:
        """``(T_c_lower · M_lower, T_c_upper · M_upper)`` with c the common ancestor of the
        loop's two links (so only the loop's own pairs appear)."""
        lk = self.linkage
        lp = lk.loops[loop]
        pair = self._pairs[lp.pair_index]
        down_lower, down_upper = lk.graph.loop_path(lp.pair_index)
        a = sympy.eye(4)
        for k in down_lower:
            a = a * self.step_transform(k)
        b = sympy.eye(4)
        for k in down_upper:
            b = b * self.step_transform(k)
        return a * sympy.Matrix(pair.lower_marker), b * sympy.Matrix(pair.upper_marker)

    def relative_pose(self, loop: int) -> sympy.Matrix:
        """``E = inv(T_c_lower · M_lower) · T_c_upper · M_upper`` of loop ``loop``."""
        a, b = self._marker_frames(loop)
        return rigid_inverse(a) * b

    def generated_equations(self, loop: int) -> list[sympy.Expr]:
        """All generated closure equations of loop ``loop`` (each ``expr == 0``): the
        entries ``E[i, j]``, computed one by one (``RA[:, i] · RB[:, j]``, or
        ``RA[:, i] · (pB - pA)`` for positions) rather than as a full matrix product."""
        a, b = self._marker_frames(loop)
        out = []
        for q in generated_equations(self.linkage.loops[loop].joint_type):
            other = b[:3, q.j] if q.j < 3 else b[:3, 3] - a[:3, 3]
            out.append(sum((a[k, q.i] * other[k] for k in range(3)), sympy.Integer(0)))
        return out

    def equations(self, loop: int) -> list[sympy.Expr]:
        """The non-redundant closure equations of loop ``loop``."""
        gen = self.generated_equations(loop)
        return [gen[i] for i in self.linkage.loops[loop].selected]

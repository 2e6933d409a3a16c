"""Tree-step factors of kinematic pairs, the Base pair and derived-parameter expansion.

Shared by the compiler (numeric kernels) and the symbolic view (sympy transforms); it sits
below both. ``T_parent_child`` of a tree step is a product of constant matrices and
elementary motions; forward (lower -> upper) it is ``M_lower · J(q + pose) · inv(M_upper)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from linkc.compiler.joints import JOINT_MOTIONS, Motion, symbolic_motion
from linkc.compiler.resolved import ResolvedModel, ResolvedPair
from linkc.compiler.transforms import rigid_inverse
from linkc.expr import as_expr


def _is_identity(m: sympy.Matrix) -> bool:
    return all((m[i, j] - (1 if i == j else 0)) == 0 for i in range(4) for j in range(4))


@dataclass
class _SymFactor:
    """A tree-step factor before numbering: constant matrix or motion."""

    matrix: sympy.Matrix | None = None
    motion: Motion | None = None
    variable: str = ""
    sign: float = 1.0
    offset: sympy.Expr | None = None


def pair_factors(pair: ResolvedPair, forward: bool) -> list[_SymFactor]:
    """Factors of ``T_parent_child`` for a tree pair traversed forward (lower -> upper)
    or backward. Forward: ``M_lower · J(q + pose) · inv(M_upper)``."""
    from linkc.expr import symbol

    out: list[_SymFactor] = []
    if pair.dh is not None:
        var = pair.variables[0]
        q = symbol(var)
        pose = pair.pose.get(var, sympy.Integer(0))
        dh = pair.dh
        tail = (symbolic_motion(Motion("T", 0), dh.a) * symbolic_motion(Motion("R", 0), dh.alpha))
        if pair.type == "rotational":
            out = [
                _SymFactor(motion=Motion("R", 2), variable=var, offset=dh.theta - q + pose),
                _SymFactor(matrix=symbolic_motion(Motion("T", 2), dh.d) * tail),
            ]
        else:
            out = [
                _SymFactor(matrix=symbolic_motion(Motion("R", 2), dh.theta)),
                _SymFactor(motion=Motion("T", 2), variable=var, offset=dh.d - q + pose),
                _SymFactor(matrix=tail),
            ]
    else:
        out.append(_SymFactor(matrix=sympy.Matrix(pair.lower_marker)))
        for motion, var in zip(JOINT_MOTIONS[pair.type], pair.variables, strict=True):
            out.append(_SymFactor(motion=motion, variable=var, offset=pair.pose.get(var)))
        out.append(_SymFactor(matrix=rigid_inverse(sympy.Matrix(pair.upper_marker))))
    if not forward:
        rev: list[_SymFactor] = []
        for f in reversed(out):
            if f.matrix is not None:
                rev.append(_SymFactor(matrix=rigid_inverse(f.matrix)))
            else:
                rev.append(_SymFactor(motion=f.motion, variable=f.variable, sign=-f.sign,
                                      offset=f.offset))
        out = rev
    return [f for f in out if f.matrix is None or not _is_identity(f.matrix)]


def expand_derived(derived: dict[str, sympy.Expr]) -> dict[sympy.Symbol, sympy.Expr]:
    """Derived parameter symbol -> its expression in simple parameters only (``derived`` is
    in dependency order, so each may use the ones before it)."""
    from linkc.expr import symbol

    out: dict[sympy.Symbol, sympy.Expr] = {}
    for name, expr in derived.items():
        out[symbol(name)] = as_expr(expr).xreplace(out)
    return out


def base_pair(model: ResolvedModel) -> ResolvedPair:
    """The Base pair Ground -> Workbench carrying the placement (PlaceLinkage)."""
    return ResolvedPair(
        name="Base-0", type="fixed", variables=(), lower=model.ground, upper=model.workbench,
        lower_marker=model.placement, upper_marker=sympy.ImmutableMatrix(sympy.eye(4)),
        location=model.location_of("placement"),
    )

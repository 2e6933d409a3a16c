"""Tree-step factors of kinematic pairs, the Base pair and derived-parameter expansion.

Shared by the compiler (numeric kernels) and the symbolic view (sympy transforms); it sits
below both. ``T_parent_child`` of a tree step is a product of constant matrices and
elementary motions; forward (lower -> upper) it is ``M_lower · J(q + pose) · inv(M_upper)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from linkc import joint_types
from linkc.compiler.resolved import ResolvedModel, ResolvedPair
from linkc.compiler.transforms import rigid_inverse
from linkc.errors import CompileError
from linkc.expr import as_expr
from linkc.joint_types import DH_FACTORS, Motion, symbolic_motion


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
    joint = joint_types.get(pair.type, pair.location)
    out: list[_SymFactor] = []
    if pair.dh is not None:
        out = _dh_factors(pair, joint)
    else:
        out.append(_SymFactor(matrix=sympy.Matrix(pair.lower_marker)))
        for k, motion in joint.motions:
            var = pair.variables[k]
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


def _product(mats: list[sympy.Matrix]) -> sympy.Matrix:
    """``mats[0] · (mats[1] · (...))`` (right to left)."""
    out = mats[-1]
    for m in reversed(mats[:-1]):
        out = m * out
    return out


def _dh_factors(pair: ResolvedPair, joint: joint_types.JointType) -> list[_SymFactor]:
    """Factors of a DH pair ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``: the parameter that carries
    the joint variable (the type's ``dh_parameter``) becomes the motion, offset by the rest
    of its expression and the JointPose; the others are constant matrices."""
    from linkc.expr import symbol

    moving = joint.dh_parameter
    if moving is None:
        raise CompileError(f"pair {pair.name!r}: a {joint.name} pair has no "
                           "Denavit-Hartenberg form", pair.location)
    var = pair.variables[0]
    k = [name for name, _ in DH_FACTORS].index(moving)
    before = [symbolic_motion(m, getattr(pair.dh, n)) for n, m in DH_FACTORS[:k]]
    after = [symbolic_motion(m, getattr(pair.dh, n)) for n, m in DH_FACTORS[k + 1:]]
    offset = getattr(pair.dh, moving) - symbol(var) + pair.pose.get(var, sympy.Integer(0))
    out = [_SymFactor(matrix=_product(before))] if before else []
    out.append(_SymFactor(motion=joint.motions[0][1], variable=var, offset=offset))
    if after:
        out.append(_SymFactor(matrix=_product(after)))
    return out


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

"""Loop-closure constraint rows of each pair type, in well-conditioned forms.

For a loop-closing pair the relative pose of its joint markers is ``E = inv(A) · B``
(A: lower marker in Ground, B: upper marker in Ground). The pair is closed when E lies in
the joint's motion set. The *generated* equations are entries of E whose Jacobian has full
rank at the solution (``E[0,2] = E[1,2] = 0`` for aligned z-axes, never ``E[2,2] = 1``,
which is a double root). Those forms admit spurious roots (an axis flipped by pi), which
:func:`spurious` detects after solving. The *full* forms add the entries that exclude the
spurious roots; they are used for the least-squares assembly. The equations of each type
are in its record (:mod:`linkc.joint_types`); this module turns them into kernel rows.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from linkc.compiler.kinematics import ClosureRow
from linkc.joint_types import Equation, get

if TYPE_CHECKING:
    import numpy as np

__all__ = ["Equation", "full_rows", "generated_equations", "generated_rows", "spurious"]


def generated_equations(joint_type: str) -> tuple[Equation, ...]:
    """The generated closure equations of ``joint_type`` (error if it cannot close loops)."""
    joint = get(joint_type)
    if joint.generated is None:
        raise ValueError(f"a {joint.name} pair has no closure equations")
    return joint.generated


def _rows(eqs: Sequence[Equation], length_scale: float) -> list[ClosureRow]:
    return [ClosureRow(e.i, e.j, 1.0 / length_scale if e.group == "translation" else 1.0,
                       e.target) for e in eqs]


def generated_rows(joint_type: str, length_scale: float) -> list[ClosureRow]:
    """Closure rows of the generated equations, position rows scaled by 1/length_scale."""
    return _rows(generated_equations(joint_type), length_scale)


def full_rows(joint_type: str, length_scale: float) -> list[ClosureRow]:
    """Rows without spurious roots (for least-squares assembly): the generated rows plus
    the diagonal/axis entries that exclude flipped axes."""
    return _rows(get(joint_type).full, length_scale)


def spurious(joint_type: str, e: np.ndarray) -> np.ndarray:
    """True where a solution of the generated equations is a spurious root (flipped axes).

    ``e``: (N, 4, 4) relative marker poses. Returns (N,) bool.
    """
    return get(joint_type).is_spurious(e)

"""Loop-closure constraint equations of each pair type, in well-conditioned forms.

For a loop-closing pair the relative pose of its joint markers is ``E = inv(A) · B``
(A: lower marker in Ground, B: upper marker in Ground). The pair is closed when E lies in
the joint's motion set. The *generated* equations are entries of E whose Jacobian has full
rank at the solution (``E[0,2] = E[1,2] = 0`` for aligned z-axes, never ``E[2,2] = 1``,
which is a double root). Those forms admit spurious roots (an axis flipped by pi), which
:func:`spurious` detects after solving. The *full* forms add the entries that exclude the
spurious roots; they are used for the least-squares assembly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from linkc.compiler.kinematics import ClosureRow

_POS = {0: "x", 1: "y", 2: "z"}


@dataclass(frozen=True)
class Equation:
    """One generated closure equation ``E[i, j] = 0``: ``group`` is ``"rotation"`` or
    ``"translation"``, ``label`` a short human description."""

    i: int
    j: int
    group: str
    label: str


def _pos(*axes: int) -> list[Equation]:
    return [Equation(a, 3, "translation", f"marker origins coincide along {_POS[a]}")
            for a in axes]


_ZAXIS = [
    Equation(0, 2, "rotation", "z-axes aligned (x component)"),
    Equation(1, 2, "rotation", "z-axes aligned (y component)"),
]
_NOROT = [
    Equation(0, 1, "rotation", "no relative rotation (xy)"),
    Equation(0, 2, "rotation", "no relative rotation (xz)"),
    Equation(1, 2, "rotation", "no relative rotation (yz)"),
]

#: generated equations of each pair type (6 minus the joint's freedoms)
GENERATED: dict[str, list[Equation]] = {
    "rotational": _pos(0, 1, 2) + _ZAXIS,
    "translational": _pos(0, 1) + _NOROT,
    "cylindrical": _pos(0, 1) + _ZAXIS,
    "universal": _pos(0, 1, 2)
    + [Equation(2, 0, "rotation", "upper x-axis perpendicular to lower z-axis")],
    "spherical": _pos(0, 1, 2),
    "planar": _pos(2) + _ZAXIS,
    "fixed": _pos(0, 1, 2) + _NOROT,
}


def generated_rows(joint_type: str, length_scale: float) -> list[ClosureRow]:
    """Closure rows of the generated equations, position rows scaled by 1/length_scale."""
    return [
        ClosureRow(e.i, e.j, 1.0 / length_scale if e.group == "translation" else 1.0)
        for e in GENERATED[joint_type]
    ]


def full_rows(joint_type: str, length_scale: float) -> list[ClosureRow]:
    """Rows without spurious roots (for least-squares assembly): the generated rows plus
    the diagonal/axis entries that exclude flipped axes."""
    rows = generated_rows(joint_type, length_scale)
    if joint_type in ("rotational", "cylindrical", "planar"):
        rows.append(ClosureRow(2, 2, 1.0, 1.0))
    elif joint_type in ("translational", "fixed"):
        rows += [ClosureRow(1, 0), ClosureRow(2, 0), ClosureRow(2, 1)]
        rows += [ClosureRow(k, k, 1.0, 1.0) for k in range(3)]
    return rows


def spurious(joint_type: str, e: np.ndarray) -> np.ndarray:
    """True where a solution of the generated equations is a spurious root (flipped axes).

    ``e``: (N, 4, 4) relative marker poses. Returns (N,) bool.
    """
    if joint_type in ("rotational", "cylindrical", "planar"):
        return e[:, 2, 2] < 0.0
    if joint_type in ("translational", "fixed"):
        return np.any(np.diagonal(e[:, :3, :3], axis1=1, axis2=2) < 0.0, axis=1)
    return np.zeros(e.shape[0], dtype=bool)

"""Joint transforms by joint-type name, for the compiler and the analyses.

A joint transform ``J(q)`` maps the upper joint marker's frame into the lower one's; the
pair transform is ``T_lower_upper = M_lower · J(q) · inv(M_upper)``. Every joint is a
product of *elementary motions* (a rotation or translation about/along one axis of the
current frame, by a coefficient times one joint variable), which is what the kinematic
kernels and the twist Jacobians work with. What each type is made of lives in its record
in :mod:`linkc.joint_types`. Angles in radians, lengths in model units.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from linkc.joint_types import Motion, get, numeric_motion, symbolic_motion

if TYPE_CHECKING:
    import numpy as np
    import sympy

__all__ = ["Motion", "joint_values_from_transform", "numeric_motion", "symbolic_joint",
           "symbolic_motion"]


def symbolic_joint(joint_type: str, values: list[sympy.Expr]) -> sympy.Matrix:
    """``J(q)`` of ``joint_type`` as a 4x4 sympy matrix (one value per freedom)."""
    return get(joint_type).transform(values)


def joint_values_from_transform(joint_type: str, e: np.ndarray) -> np.ndarray:
    """Joint variable values reproducing a relative marker transform ``e`` (…, 4, 4).

    Used for loop-closing pairs, whose own variables are not unknowns of the solve:
    once the loop is closed, ``e = inv(M_lower-frame) · M_upper-frame`` equals ``J(q)``.
    Returns shape (…, number of joint variables); an unknown type is an error.
    """
    return get(joint_type).values_from_transform(e)

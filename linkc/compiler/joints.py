"""Joint transforms of the seven pair types, symbolic and numeric.

A joint transform ``J(q)`` maps the upper joint marker's frame into the lower one's; the
pair transform is ``T_lower_upper = M_lower · J(q) · inv(M_upper)``. Every joint is a
product of *elementary motions* (a rotation or translation about/along one axis of the
current frame), which is what the kinematic kernels and the twist Jacobians work with.
Angles in radians, lengths in model units.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np
    import sympy


@dataclass(frozen=True)
class Motion:
    """An elementary motion: ``kind`` is ``"R"`` (rotation) or ``"T"`` (translation) about or
    along ``axis`` (0 = x, 1 = y, 2 = z) of the frame it acts in."""

    kind: str
    axis: int


#: elementary motions of each joint type, in the order of the joint's variables
JOINT_MOTIONS: dict[str, tuple[Motion, ...]] = {
    "rotational": (Motion("R", 2),),
    "translational": (Motion("T", 2),),
    "cylindrical": (Motion("R", 2), Motion("T", 2)),
    "universal": (Motion("R", 2), Motion("R", 0)),
    "spherical": (Motion("R", 2), Motion("R", 0), Motion("R", 2)),
    "planar": (Motion("T", 0), Motion("T", 1), Motion("R", 2)),
    "fixed": (),
}

#: (rotational, translational) freedoms of each joint type
JOINT_DOF: dict[str, tuple[int, int]] = {
    name: (sum(m.kind == "R" for m in ms), sum(m.kind == "T" for m in ms))
    for name, ms in JOINT_MOTIONS.items()
}


def symbolic_motion(motion: Motion, value: sympy.Expr) -> sympy.Matrix:
    """4x4 sympy matrix of one elementary motion by ``value``."""
    import sympy

    m = sympy.eye(4)
    if motion.kind == "T":
        m[motion.axis, 3] = value
        return m
    c, s = sympy.cos(value), sympy.sin(value)
    i, j = [(1, 2), (2, 0), (0, 1)][motion.axis]
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def symbolic_joint(joint_type: str, values: list[sympy.Expr]) -> sympy.Matrix:
    """``J(q)`` of ``joint_type`` as a 4x4 sympy matrix."""
    import sympy

    m = sympy.eye(4)
    for motion, value in zip(JOINT_MOTIONS[joint_type], values, strict=True):
        m = m * symbolic_motion(motion, value)
    return m


def numeric_motion(motion: Motion, value: np.ndarray) -> np.ndarray:
    """Batched elementary motion: ``value`` shape (N,) -> (N, 4, 4)."""
    import numpy as np

    n = value.shape[0]
    m = np.zeros((n, 4, 4))
    m[:, 0, 0] = m[:, 1, 1] = m[:, 2, 2] = m[:, 3, 3] = 1.0
    if motion.kind == "T":
        m[:, motion.axis, 3] = value
        return m
    c, s = np.cos(value), np.sin(value)
    i, j = [(1, 2), (2, 0), (0, 1)][motion.axis]
    m[:, i, i] = c
    m[:, i, j] = -s
    m[:, j, i] = s
    m[:, j, j] = c
    return m


def joint_values_from_transform(joint_type: str, e: np.ndarray) -> np.ndarray:
    """Joint variable values reproducing a relative marker transform ``e`` (…, 4, 4).

    Used for loop-closing pairs, whose own variables are not unknowns of the solve:
    once the loop is closed, ``e = inv(M_lower-frame) · M_upper-frame`` equals ``J(q)``.
    Returns shape (…, number of joint variables).
    """
    import numpy as np

    r, p = e[..., :3, :3], e[..., :3, 3]
    if joint_type == "rotational":
        out = [np.arctan2(r[..., 1, 0], r[..., 0, 0])]
    elif joint_type == "translational":
        out = [p[..., 2]]
    elif joint_type == "cylindrical":
        out = [np.arctan2(r[..., 1, 0], r[..., 0, 0]), p[..., 2]]
    elif joint_type == "universal":
        # R = Rz(a) Rx(b): first column (cos a, sin a, 0), last row (0, sin b, cos b)
        out = [np.arctan2(r[..., 1, 0], r[..., 0, 0]), np.arctan2(r[..., 2, 1], r[..., 2, 2])]
    elif joint_type == "spherical":
        # R = Rz(a) Rx(b) Rz(c): R[2,2] = cos b, R[0,2] = sin a sin b, R[1,2] = -cos a sin b,
        # R[2,0] = sin b sin c, R[2,1] = sin b cos c
        b = np.arccos(np.clip(r[..., 2, 2], -1.0, 1.0))
        sb = np.sin(b)
        a = np.where(
            sb > 1e-12,
            np.arctan2(r[..., 0, 2], -r[..., 1, 2]),
            np.arctan2(r[..., 1, 0], r[..., 0, 0]),
        )
        c = np.where(sb > 1e-12, np.arctan2(r[..., 2, 0], r[..., 2, 1]), 0.0)
        out = [a, b, c]
    elif joint_type == "planar":
        out = [p[..., 0], p[..., 1], np.arctan2(r[..., 1, 0], r[..., 0, 0])]
    else:
        out = []
    return np.stack(out, axis=-1) if out else np.zeros(e.shape[:-2] + (0,))

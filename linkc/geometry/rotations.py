"""Rotation conversions used by the exporters (vectorised over frames).

Quaternions are ``(x, y, z, w)`` (glTF order), unit length; angles are radians.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover - typing only
    from numpy import ndarray


def quaternions_from_matrices(rotations: ndarray) -> ndarray:
    """(N, 4) xyzw unit quaternions of (N, 3, 3) rotation matrices (Shepperd's method)."""
    import numpy as np

    r = np.asarray(rotations, dtype=float).reshape(-1, 3, 3)
    m00, m11, m22 = r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]
    trace = m00 + m11 + m22
    # four candidate (unnormalised) quaternions, pick the best-conditioned one per row
    cand = np.empty((len(r), 4, 4))
    cand[:, 0] = np.stack(
        [r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1], 1 + trace],
        axis=1,
    )
    cand[:, 1] = np.stack(
        [1 + m00 - m11 - m22, r[:, 0, 1] + r[:, 1, 0], r[:, 0, 2] + r[:, 2, 0],
         r[:, 2, 1] - r[:, 1, 2]],
        axis=1,
    )
    cand[:, 2] = np.stack(
        [r[:, 0, 1] + r[:, 1, 0], 1 - m00 + m11 - m22, r[:, 1, 2] + r[:, 2, 1],
         r[:, 0, 2] - r[:, 2, 0]],
        axis=1,
    )
    cand[:, 3] = np.stack(
        [r[:, 0, 2] + r[:, 2, 0], r[:, 1, 2] + r[:, 2, 1], 1 - m00 - m11 + m22,
         r[:, 1, 0] - r[:, 0, 1]],
        axis=1,
    )
    choice = np.argmax(np.stack([trace, m00, m11, m22], axis=1), axis=1)
    q = cand[np.arange(len(r)), choice]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 3] < 0] *= -1.0
    return q


def _sign_chain(d: ndarray) -> ndarray:
    """Signs (m,) of a chain of vectors each turned to face its turned predecessor:
    ``sign[j] = sign[j-1] * sign(d[j])``, where ``d[j]`` is the dot product of vector j
    with the unturned vector j - 1 (``sign[-1] = 1``); a zero (or NaN) dot product leaves
    vector j as it is (sign +1), as a comparison ``dot < 0`` would."""
    import numpy as np

    flips = np.cumsum(d < 0)
    keep = ~(d < 0) & ~(d > 0)
    last = np.maximum.accumulate(np.where(keep, np.arange(len(d)), -1))
    base = np.where(last >= 0, flips[np.maximum(last, 0)], 0)
    return np.where((flips - base) % 2 == 1, -1.0, 1.0)


def continuous_signs(quaternions: ndarray) -> ndarray:
    """A copy of (N, 4) quaternions with signs flipped so consecutive ones have dot >= 0."""
    import numpy as np

    q = np.array(quaternions, dtype=float)
    if len(q) > 1:
        d = np.einsum("ij,ij->i", q[1:], q[:-1])
        q[1:] *= _sign_chain(d)[:, None]
    return q


def angle_between(q0: ndarray, q1: ndarray) -> float:
    """The rotation angle (0..pi) of the relative rotation between two unit quaternions."""
    d = min(1.0, abs(float(q0 @ q1)))
    return 2.0 * math.acos(d)


def slerp(q0: ndarray, q1: ndarray, t: float) -> ndarray:
    """Spherical linear interpolation along the shortest path, ``t`` in 0..1."""
    import numpy as np

    d = float(q0 @ q1)
    if d < 0.0:
        q1, d = -q1, -d
    if d > 0.9999995:
        q = q0 + t * (q1 - q0)
    else:
        theta = math.acos(d)
        q = (math.sin((1 - t) * theta) * q0 + math.sin(t * theta) * q1) / math.sin(theta)
    return q / np.linalg.norm(q)


def axis_angles(quaternions: ndarray) -> ndarray:
    """(N, 4) rows ``(ax, ay, az, angle)`` of (N, 4) continuous quaternions.

    The axis keeps its direction from row to row (flipping the angle's sign instead) and
    is carried over where the rotation is the identity, so axis-angle values are
    continuous too (the first row's axis faces +z).
    """
    import numpy as np

    q = np.asarray(quaternions, dtype=float).reshape((-1, 4))
    v = q[:, :3]
    s = np.sqrt(np.einsum("ij,ij->i", v, v))
    out = np.empty((len(q), 4))
    out[:, 3] = 2.0 * np.arctan2(s, q[:, 3])
    turns = np.flatnonzero(s >= 1e-12)  # rows that are not the identity
    axis = v[turns] / s[turns, None]
    d = np.einsum("ij,ij->i", axis, np.vstack([[0.0, 0.0, 1.0], axis[:-1]]))
    sign = _sign_chain(d)
    axis *= sign[:, None]
    out[turns, 3] *= sign
    # every row takes the axis of the last turning row up to it (+z before the first)
    last = np.maximum.accumulate(np.where(s >= 1e-12, np.arange(len(q)), -1))
    where = np.searchsorted(turns, last)
    out[:, :3] = np.where((last >= 0)[:, None], axis[np.minimum(where, len(turns) - 1)]
                          if len(turns) else 0.0, [0.0, 0.0, 1.0])
    return out


def look_at(eye: ndarray, target: ndarray, up: ndarray) -> ndarray:
    """The 3x3 camera rotation looking from ``eye`` to ``target`` (camera -z forward,
    +y up, the VRML Viewpoint convention)."""
    import numpy as np

    forward = np.asarray(target, float) - np.asarray(eye, float)
    z = -forward / np.linalg.norm(forward)
    x = np.cross(up, z)
    if np.linalg.norm(x) < 1e-9:
        x = np.cross([0.0, 1.0, 0.0] if abs(z[1]) < 0.9 else [1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])

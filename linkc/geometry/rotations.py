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


def continuous_signs(quaternions: ndarray) -> ndarray:
    """A copy of (N, 4) quaternions with signs flipped so consecutive ones have dot >= 0."""
    import numpy as np

    q = np.array(quaternions, dtype=float)
    for k in range(1, len(q)):
        if float(q[k] @ q[k - 1]) < 0.0:
            q[k] = -q[k]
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
    continuous too.
    """
    import numpy as np

    q = np.asarray(quaternions, dtype=float)
    out = np.empty((len(q), 4))
    previous = np.array([0.0, 0.0, 1.0])
    for k, (x, y, z, w) in enumerate(q):
        v = np.array([x, y, z])
        s = float(np.linalg.norm(v))
        angle = 2.0 * math.atan2(s, w)
        if s < 1e-12:  # identity (angle 0 or 2 pi): keep the previous axis
            axis = previous
        else:
            axis = v / s
            if float(axis @ previous) < 0.0:
                axis, angle = -axis, -angle
        out[k, :3], out[k, 3] = axis, angle
        previous = axis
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

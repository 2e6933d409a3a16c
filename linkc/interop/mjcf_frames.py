"""Frames of MJCF elements: ``pos`` and the orientation forms (``quat``, ``axisangle``,
``euler`` with the compiler's ``eulerseq``, ``xyaxes``, ``zaxis``, ``fromto``) as 4x4
numbers, and their linkc transform text."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from linkc.errors import SchemaError
from linkc.interop.document import as_transform, numbers, rpy_of, translate_rotate
from linkc.interop.xml_tree import Element

_ORIENTATIONS = ("quat", "axisangle", "euler", "xyaxes", "zaxis")


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _matrix_quat(r: np.ndarray) -> tuple[float, float, float, float]:
    """(w, x, y, z), w >= 0, of a rotation matrix (Shepperd's method)."""
    tr = float(np.trace(r))
    k = int(np.argmax([tr, r[0, 0], r[1, 1], r[2, 2]]))
    if k == 0:
        s = math.sqrt(1 + tr) * 2
        q = (s / 4, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s)
    elif k == 1:
        s = math.sqrt(1 + r[0, 0] - r[1, 1] - r[2, 2]) * 2
        q = ((r[2, 1] - r[1, 2]) / s, s / 4, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s)
    elif k == 2:
        s = math.sqrt(1 + r[1, 1] - r[0, 0] - r[2, 2]) * 2
        q = ((r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, s / 4, (r[1, 2] + r[2, 1]) / s)
    else:
        s = math.sqrt(1 + r[2, 2] - r[0, 0] - r[1, 1]) * 2
        q = ((r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, s / 4)
    q = np.array(q, dtype=float)
    q /= np.linalg.norm(q)
    return tuple(-q if q[0] < 0 else q)


def z_to(z: np.ndarray) -> np.ndarray:
    """The smallest rotation taking (0, 0, 1) onto ``z`` (MJCF ``zaxis``)."""
    z = z / np.linalg.norm(z)
    c = float(z[2])
    v = np.cross([0.0, 0.0, 1.0], z)
    s = float(np.linalg.norm(v))
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    return _axis_rotation(v, math.atan2(s, c))


def rotation(el: Element, angle_unit: float, eulerseq: str) -> np.ndarray:
    """The orientation of ``el`` (identity when it gives none)."""
    given = [k for k in _ORIENTATIONS if el.get(k) is not None]
    if len(given) > 1:
        raise SchemaError(f"<{el.tag}> gives its orientation twice ({', '.join(given)})",
                          el.location)
    if not given:
        return np.eye(3)
    kind = given[0]
    if kind == "quat":
        q = np.array(numbers(el, "quat", 4))
        if np.linalg.norm(q) < 1e-12:
            raise SchemaError("quat has no length", el.location)
        return _quat_matrix(q)
    if kind == "axisangle":
        a = numbers(el, "axisangle", 4)
        return _axis_rotation(np.array(a[:3]), a[3] * angle_unit)
    if kind == "euler":
        angles = [v * angle_unit for v in numbers(el, "euler", 3)]
        out = np.eye(3)
        for axis, angle in zip(eulerseq, angles, strict=True):
            r = _axis_rotation(np.eye(3)["xyz".index(axis.lower())], angle)
            out = out @ r if axis.islower() else r @ out
        return out
    if kind == "xyaxes":
        v = numbers(el, "xyaxes", 6)
        x = np.array(v[:3]) / np.linalg.norm(v[:3])
        y = np.array(v[3:]) - (np.array(v[3:]) @ x) * x
        y /= np.linalg.norm(y)
        return np.column_stack([x, y, np.cross(x, y)])
    return z_to(np.array(numbers(el, "zaxis", 3)))


def frame(el: Element, angle_unit: float, eulerseq: str) -> np.ndarray:
    """``T_parent_el`` from ``pos`` and the orientation."""
    t = np.eye(4)
    t[:3, :3] = rotation(el, angle_unit, eulerseq)
    t[:3, 3] = numbers(el, "pos", 3, [0, 0, 0])
    return t


def fromto_frame(values: list[float]) -> tuple[np.ndarray, float]:
    """The frame (origin at the middle, z along the segment) and the length of a
    ``fromto`` segment."""
    a, b = np.array(values[:3]), np.array(values[3:])
    t = np.eye(4)
    t[:3, :3] = z_to(b - a) if np.linalg.norm(b - a) > 0 else np.eye(3)
    t[:3, 3] = (a + b) / 2
    return t, float(np.linalg.norm(b - a))


def transform_text(t: np.ndarray) -> Any:
    """A 4x4 rigid transform as model-file steps: a translation, then rotations about z,
    y and x (roll, pitch, yaw), zero steps left out; None for the identity."""
    offset = np.where(np.abs(t[:3, 3]) < 1e-15, 0.0, t[:3, 3])
    angles = [0.0 if abs(a) < 1e-15 else a for a in rpy_of(t[:3, :3].tolist())]
    return as_transform(translate_rotate([float(v) for v in offset], angles))

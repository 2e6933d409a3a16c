"""Numbers, rotations and XML text shared by the robot description writers.

Numbers are written as the shortest text that reads back to the same float (values within
:data:`SNAP` of zero as 0), so exports are deterministic and lose nothing.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Iterable

import numpy as np

#: magnitudes below this are written as 0 (rounding noise of products of rotations)
SNAP = 1e-15


def num(x: float) -> str:
    """The shortest round-tripping text of ``x`` (``0`` for noise, no ``-0``)."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"cannot write the non-finite number {x}")
    if abs(x) < SNAP:
        return "0"
    text = repr(x)
    return text[:-2] if text.endswith(".0") else text


def vec(values: Iterable[float]) -> str:
    """Space-separated numbers."""
    return " ".join(num(v) for v in values)


def quat_wxyz(r: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z), w >= 0, of a 3x3 rotation."""
    from linkc.geometry.rotations import quaternions_from_matrices

    x, y, z, w = quaternions_from_matrices(r[None])[0]
    return np.array([w, x, y, z])


def rpy(r: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (URDF/SDFormat: ``R = Rz(yaw) Ry(pitch) Rx(roll)``) of a rotation."""
    pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
    if math.hypot(r[0, 0], r[1, 0]) < 1e-12:  # gimbal lock: put all of it into roll
        return np.array([math.atan2(-r[1, 2], r[1, 1]), pitch, 0.0])
    return np.array([math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])])


def rpy_matrix(angles: Iterable[float]) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)`` of (roll, pitch, yaw)."""
    a, b, c = angles
    ca, sa, cb, sb, cc, sc = (math.cos(a), math.sin(a), math.cos(b), math.sin(b),
                              math.cos(c), math.sin(c))
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rz = np.array([[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]])
    return rz @ ry @ rx


def unit(v: np.ndarray) -> np.ndarray:
    """``v`` with exactly zero entries where rounding left noise, normalised."""
    v = np.where(np.abs(v) < 1e-14, 0.0, v)
    return v / np.linalg.norm(v)


def sub(parent: ET.Element, tag: str, **attrs: str) -> ET.Element:
    """A child element with attributes in the given order (``class_`` writes ``class``)."""
    return ET.SubElement(parent, tag, {k.rstrip("_"): v for k, v in attrs.items()})


def text_element(parent: ET.Element, tag: str, text: str, **attrs: str) -> ET.Element:
    element = sub(parent, tag, **attrs)
    element.text = text
    return element


def xml_text(root: ET.Element, comment: str = "") -> str:
    """The document as indented UTF-8 text with an XML declaration."""
    ET.indent(root, space="  ")
    body = ET.tostring(root, encoding="unicode")
    head = '<?xml version="1.0" encoding="utf-8"?>\n'
    if comment:
        head += f"<!-- {comment.replace('--', '- -')} -->\n"
    return head + body + "\n"

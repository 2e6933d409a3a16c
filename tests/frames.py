"""Homogeneous transforms written out in numpy for the tests' independent forward kinematics
(4x4, radians)."""

from __future__ import annotations

import math

import numpy as np


def rot(axis: str, angle: float) -> np.ndarray:
    """Rotation by ``angle`` about the x, y or z axis."""
    c, s = math.cos(angle), math.sin(angle)
    m = np.eye(4)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def trans(x: float, y: float, z: float) -> np.ndarray:
    """Translation by (x, y, z)."""
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m

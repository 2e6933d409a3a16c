"""A triangle mesh as two numpy arrays: what the primitives build and the exporters read.

``vertices`` (V, 3) float64 and ``faces`` (F, 3) int64, counter-clockwise seen from outside.
The primitives and the default pictures need nothing more, so scenes of primitives never
import trimesh (about a second of start-up); trimesh parses mesh files only.

The arithmetic is trimesh's (4.x/5.x ``Trimesh`` with ``process=False``): the same vertex
transform, winding flip under a mirror, and angle-weighted vertex normals (Thuerrner and
Wuethrich 1998), operation for operation, so outputs are the ones trimesh gave;
``tests/test_mesh.py`` compares against trimesh.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - typing only
    from numpy import ndarray

#: below this, a vector has no direction (trimesh's ``TOL_ZERO``)
_ZERO = np.finfo(np.float64).resolution * 100
#: a triangle with an angle below this is degenerate (trimesh's ``tol.merge``)
_MERGE = 1e-8


def _unitize(vectors: ndarray) -> tuple[ndarray, ndarray]:
    """Rows of ``vectors`` (n, 3) scaled to unit length (zero rows kept) and which were
    non-zero."""
    norm = np.sqrt(np.dot(vectors * vectors, [1.0] * vectors.shape[1]))
    valid = norm > _ZERO
    norm[valid] **= -1
    return vectors * norm.reshape((-1, 1)), valid


def _row_dot(a: ndarray, b: ndarray) -> ndarray:
    return np.dot(a * b, [1.0] * a.shape[1])


@dataclass(eq=False)
class Mesh:
    """A triangle mesh in some frame (model length units): ``vertices`` (V, 3) float64,
    ``faces`` (F, 3) int64 indices into them, counter-clockwise seen from outside."""

    vertices: ndarray
    faces: ndarray

    def __post_init__(self) -> None:
        self.vertices = np.ascontiguousarray(self.vertices, dtype=np.float64).reshape((-1, 3))
        self.faces = np.ascontiguousarray(self.faces, dtype=np.int64).reshape((-1, 3))

    def copy(self) -> Mesh:
        return Mesh(self.vertices.copy(), self.faces.copy())

    def apply_transform(self, matrix: ndarray) -> Mesh:
        """Transform in place by the 4x4 ``matrix``; a mirror (negative determinant)
        reverses every face so they stay counter-clockwise seen from outside."""
        matrix = np.asarray(matrix, dtype=np.float64)
        if np.abs(matrix - np.eye(4)).max() < 1e-8 or len(self.vertices) == 0:
            return self
        stack = np.column_stack((self.vertices, np.ones(len(self.vertices))))
        vertices = np.dot(matrix, stack.T).T[:, :3]
        rotates = np.abs(matrix[:3, :3] - np.eye(3)).max() >= 1e-6
        if rotates and np.linalg.det(matrix[:3, :3]) < 0.0:
            self.faces = np.ascontiguousarray(np.fliplr(self.faces))
        self.vertices = np.ascontiguousarray(vertices)
        return self

    def apply_scale(self, scale: float | ndarray) -> Mesh:
        """Scale in place about the origin (a number, or one factor per axis)."""
        matrix = np.eye(4)
        matrix[:3, :3] *= np.asarray(scale, dtype=np.float64)
        return self.apply_transform(matrix)

    @property
    def triangles(self) -> ndarray:
        """(F, 3, 3) corner positions of every face."""
        return self.vertices[self.faces]

    @property
    def bounds(self) -> ndarray:
        """(2, 3): the smallest and largest coordinates of the vertices."""
        return np.array([self.vertices.min(axis=0), self.vertices.max(axis=0)])

    @property
    def face_normals(self) -> ndarray:
        """(F, 3) unit normal of every face (zero for a face without area)."""
        tri = self.triangles
        edges = tri[:, 1:, :] - tri[:, :2, :]
        unit, valid = _unitize(np.cross(edges[:, 0], edges[:, 1]))
        padded = np.zeros((len(tri), 3))
        padded[valid] = unit[valid]
        return padded

    @property
    def face_angles(self) -> ndarray:
        """(F, 3) angle at each corner of every face (radians; zeros for a degenerate
        face)."""
        tri = self.triangles
        u = _unitize(tri[:, 1] - tri[:, 0])[0]
        v = _unitize(tri[:, 2] - tri[:, 0])[0]
        w = _unitize(tri[:, 2] - tri[:, 1])[0]
        result = np.zeros((len(tri), 3))
        result[:, 0] = np.arccos(np.clip(_row_dot(u, v), -1, 1))
        result[:, 1] = np.arccos(np.clip(_row_dot(-u, w), -1, 1))
        result[:, 2] = np.pi - result[:, 0] - result[:, 1]
        result[(result < _MERGE).any(axis=1), :] = 0.0
        return result

    @property
    def vertex_normals(self) -> ndarray:
        """(V, 3) unit normal at every vertex: the normals of the faces around it weighted
        by their corner angles there (zero for a vertex no face uses)."""
        faces, normals, angles = self.faces, self.face_normals, self.face_angles
        ok = _row_dot(normals, normals) > 0.5
        if not ok.all():
            faces, normals, angles = faces[ok], normals[ok], angles[ok]
        count = len(self.vertices)
        if not angles.all():  # thin faces: equal weights where a vertex has no other
            weight = np.bincount(faces.ravel(), weights=angles.ravel(), minlength=count)
            angles = np.where(weight[faces] > 0.0, angles, 1.0)
        summed = np.zeros((count, 3))
        corner_faces = np.repeat(np.arange(len(faces)), 3)
        np.add.at(summed, faces.ravel(), angles.ravel()[:, None] * normals[corner_faces])
        return _unitize(summed)[0]

    @property
    def area(self) -> float:
        """Total area of the faces (model length units squared)."""
        tri = self.triangles
        cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        return float(np.linalg.norm(cross, axis=1).sum() / 2.0)

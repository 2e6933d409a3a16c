"""The icosphere of the ``sphere:`` primitive (320 triangles): an icosahedron subdivided twice,
each time every edge split at its midpoint and the vertices moved out to the radius.

The same vertices, faces and floating-point operations as ``trimesh.creation.icosphere(2,
radius)`` (so outputs did not change when the primitives stopped importing trimesh): the
icosahedron's 12 vertices and 20 faces are trimesh's, and so is the order in which a
subdivision appends the new midpoints; ``tests/test_mesh.py`` compares against trimesh.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover - typing only
    from numpy import ndarray

A = 0.5257311121191336  # the icosahedron's vertices: cyclic (0, +-A, +-B), unit length
B = 0.85065080835204
VERTICES = (
    (-A, B, 0.0), (A, B, 0.0), (-A, -B, 0.0), (A, -B, 0.0), (0.0, -A, B), (0.0, A, B),
    (0.0, -A, -B), (0.0, A, -B), (B, 0.0, -A), (B, 0.0, A), (-B, 0.0, -A), (-B, 0.0, A),
)
FACES = (
    (0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
    (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
    (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1),
)


def icosphere(radius: float) -> tuple[ndarray, ndarray]:
    """(vertices (162, 3), faces (320, 3)) of the icosphere of ``radius`` about the origin,
    faces counter-clockwise seen from outside."""
    import numpy as np

    vertices = np.array(VERTICES, dtype=np.float64)
    faces = np.array(FACES, dtype=np.int64)
    for _ in range(2):
        edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape((-1, 2)), axis=1)
        # one midpoint per edge, numbered by (larger vertex, smaller vertex), as trimesh's
        # grouping of the edge rows numbers them
        pairs = sorted({(int(p), int(q)) for p, q in edges}, key=lambda e: (e[1], e[0]))
        index = {pair: k for k, pair in enumerate(pairs)}
        mid = np.array([index[(int(p), int(q))] for p, q in edges], dtype=np.int64)
        mid = mid.reshape((-1, 3)) + len(vertices)
        faces = np.column_stack([faces[:, 0], mid[:, 0], mid[:, 2], mid[:, 0], faces[:, 1],
                                 mid[:, 1], mid[:, 2], mid[:, 1], faces[:, 2], mid[:, 0],
                                 mid[:, 1], mid[:, 2]]).reshape((-1, 3))
        vertices = np.vstack((vertices, vertices[np.array(pairs)].mean(axis=1)))
        scalar = np.sqrt(np.dot(vertices**2, [1, 1, 1]))
        unit = vertices / scalar.reshape((-1, 1))
        vertices += unit * (radius - scalar).reshape((-1, 1))
    return vertices, faces

"""Triangle meshes of the geometry primitives, in their own frame (model length units).

Vertices are laid out for shading: flat faces get their own vertices, smooth surfaces
(round ends, cylinder sides, spheres) share them, so per-vertex normals look right.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from linkc.geometry.mesh import Mesh

if TYPE_CHECKING:  # pragma: no cover - typing only
    from numpy import ndarray

#: Segments of a full circle (cylinders, link-shape ends).
CIRCLE_SEGMENTS = 32


def _mesh(vertices: ndarray, faces: ndarray) -> Mesh:
    return Mesh(vertices, faces)


def convex_hull_2d(points: ndarray) -> ndarray:
    """The convex hull of (N, 2) points, counter-clockwise, without repeated points."""
    import numpy as np

    pts = sorted({(round(float(x), 12), round(float(y), 12)) for x, y in points})
    if len(pts) < 3:
        return np.asarray(pts, dtype=float)

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.asarray(lower[:-1] + upper[:-1], dtype=float)


def prism(outline: ndarray, z0: float, z1: float) -> Mesh:
    """Extrude a convex counter-clockwise (N, 2) outline from z0 to z1 (smooth sides)."""
    import numpy as np

    n = len(outline)
    ring0 = np.column_stack([outline, np.full(n, z0)])
    ring1 = np.column_stack([outline, np.full(n, z1)])
    # caps: own vertices (flat normals); sides: shared ring vertices (smooth normals)
    vertices = np.vstack([ring0, ring1, ring0, ring1])
    i = np.arange(n)
    j = (i + 1) % n
    fan = np.arange(1, n - 1)
    bottom = np.column_stack([np.zeros(n - 2, int), fan + 1, fan])
    top = np.column_stack([np.full(n - 2, n), n + fan, n + fan + 1])
    b_i, b_j, t_i, t_j = 2 * n + i, 2 * n + j, 3 * n + i, 3 * n + j
    sides = np.vstack([np.column_stack([b_i, b_j, t_j]), np.column_stack([b_i, t_j, t_i])])
    return _mesh(vertices, np.vstack([bottom, top, sides]))


def circle(center: tuple[float, float], radius: float, segments: int) -> ndarray:
    """(segments, 2) points on a circle, counter-clockwise from angle 0."""
    import numpy as np

    angles = np.arange(segments) * (2.0 * math.pi / segments)
    return np.column_stack(
        [center[0] + radius * np.cos(angles), center[1] + radius * np.sin(angles)]
    )


def link_shape(length: float, r1: float, r2: float, width: float) -> Mesh:
    """The manual's LinkShape[l, r1, r2, w]: a bar along +x from 0 to ``length``.

    Rounded ends of radius ``r1`` (at x = 0) and ``r2`` (at x = length); thickness
    ``width`` along z, centred on z = 0.
    """
    import numpy as np

    outline = convex_hull_2d(
        np.vstack(
            [
                circle((0.0, 0.0), r1, CIRCLE_SEGMENTS),
                circle((length, 0.0), r2, CIRCLE_SEGMENTS),
            ]
        )
    )
    return prism(outline, -0.5 * width, 0.5 * width)


def box(size: tuple[float, float, float]) -> Mesh:
    """A box of edge lengths ``size`` centred on the origin (flat faces)."""
    import numpy as np

    sx, sy, sz = (0.5 * s for s in size)
    corners = np.array(
        [[x, y, z] for x in (-sx, sx) for y in (-sy, sy) for z in (-sz, sz)], dtype=float
    )
    # corner index = 4*ix + 2*iy + iz; each face as two CCW (outward) triangles
    quads = [
        (0, 1, 3, 2),  # -x
        (4, 6, 7, 5),  # +x
        (0, 4, 5, 1),  # -y
        (2, 3, 7, 6),  # +y
        (0, 2, 6, 4),  # -z
        (1, 5, 7, 3),  # +z
    ]
    vertices = []
    faces = []
    for q in quads:
        base = len(vertices)
        vertices.extend(corners[list(q)])
        faces.append([base, base + 1, base + 2])
        faces.append([base, base + 2, base + 3])
    return _mesh(np.asarray(vertices), np.asarray(faces))


def cylinder(radius: float, height: float) -> Mesh:
    """A cylinder of ``radius`` along z, centred on the origin (z from -h/2 to h/2)."""
    return prism(circle((0.0, 0.0), radius, CIRCLE_SEGMENTS), -0.5 * height, 0.5 * height)


def sphere(radius: float) -> Mesh:
    """An icosphere of ``radius`` centred on the origin (320 triangles)."""
    from linkc.geometry.icosphere import icosphere

    return Mesh(*icosphere(radius))


#: Sides of a tube's cross-section.
TUBE_SEGMENTS = 16


def tube(points: ndarray, radius: float) -> Mesh | None:
    """A tube of ``radius`` along the polyline through (K, 3) ``points``: a cylinder per
    segment (``TUBE_SEGMENTS`` sides) and a sphere at every inner point, so bends are round.
    Segments of no length are skipped; None when every segment has none."""
    import numpy as np

    pts = np.asarray(points, dtype=float)
    parts: list[Mesh] = []
    kept: list[int] = []
    for k in range(len(pts) - 1):
        a, b = pts[k], pts[k + 1]
        length = float(np.linalg.norm(b - a))
        if length <= 1e-12 * max(1.0, float(np.abs(pts).max())):
            continue
        placement = np.eye(4)
        placement[:3, :3] = _frame_along((b - a) / length)
        placement[:3, 3] = 0.5 * (a + b)
        ring = prism(circle((0.0, 0.0), radius, TUBE_SEGMENTS), -0.5 * length, 0.5 * length)
        parts.append(ring.apply_transform(placement))
        kept.append(k)
    if not parts:
        return None
    for k in kept[1:]:  # where a segment meets the one before it
        ball = sphere(radius)
        ball.vertices = ball.vertices + pts[k]
        parts.append(ball)
    offsets = np.cumsum([0] + [len(m.vertices) for m in parts[:-1]])
    return Mesh(np.vstack([m.vertices for m in parts]),
                np.vstack([m.faces + o for m, o in zip(parts, offsets, strict=True)]))


def _frame_along(z: ndarray) -> ndarray:
    """A rotation (3, 3) whose third column is the unit vector ``z``."""
    import numpy as np

    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def polygon(points: ndarray) -> Mesh | None:
    """A flat polygon through (K, 3) points (ear clipping in its best-fit plane).

    Returns None when the polygon has no area.
    """
    import numpy as np

    pts = np.asarray(points, dtype=float)
    # Newell's method: the normal of a (possibly non-convex) polygon
    nxt = np.roll(pts, -1, axis=0)
    normal = np.array(
        [
            np.sum((pts[:, 1] - nxt[:, 1]) * (pts[:, 2] + nxt[:, 2])),
            np.sum((pts[:, 2] - nxt[:, 2]) * (pts[:, 0] + nxt[:, 0])),
            np.sum((pts[:, 0] - nxt[:, 0]) * (pts[:, 1] + nxt[:, 1])),
        ]
    )
    norm = float(np.linalg.norm(normal))
    scale = float(np.ptp(pts, axis=0).max()) or 1.0
    if norm < 1e-12 * scale * scale:
        return None
    normal /= norm
    u = np.cross(normal, [1.0, 0.0, 0.0])
    if np.linalg.norm(u) < 0.5:
        u = np.cross(normal, [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    flat = np.column_stack([pts @ u, pts @ v])  # counter-clockwise seen along +normal
    faces = _ear_clip(flat)
    if not faces:
        return None
    return _mesh(pts, np.asarray(faces, dtype=int))


def _ear_clip(flat: ndarray) -> list[list[int]]:
    """Triangles of a simple counter-clockwise 2D polygon (O(K^2) ear clipping)."""
    remaining = list(range(len(flat)))
    triangles: list[list[int]] = []

    def area2(a: int, b: int, c: int) -> float:
        (ax, ay), (bx, by), (cx, cy) = flat[a], flat[b], flat[c]
        return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)

    def inside(p: int, a: int, b: int, c: int) -> bool:
        return area2(a, b, p) >= 0 and area2(b, c, p) >= 0 and area2(c, a, p) >= 0

    guard = 0
    while len(remaining) > 3 and guard < 10 * len(flat) ** 2:
        guard += 1
        k = len(remaining)
        for idx in range(k):
            a, b, c = remaining[idx - 1], remaining[idx], remaining[(idx + 1) % k]
            if area2(a, b, c) <= 0:
                continue
            if any(inside(p, a, b, c) for p in remaining if p not in (a, b, c)):
                continue
            triangles.append([a, b, c])
            remaining.pop(idx)
            break
        else:  # no ear (self-intersecting input): fan the rest
            break
    if len(remaining) >= 3:
        first = remaining[0]
        for b, c in zip(remaining[1:-1], remaining[2:], strict=True):
            if abs(area2(first, b, c)) > 0:
                triangles.append([first, b, c])
    return triangles

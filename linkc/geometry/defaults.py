"""The default picture of a link without ``geometry:``, drawn from the model itself.

A link meets its kinematic pairs at joint markers (:class:`JointSite`, in its LLRF). The
default is a flat bar (the manual's LinkShape) along every edge of the shortest tree
joining the link's joint points, a small cylinder on each rotational axis, a box on each
slider (a long rail on the lower link, a short block on the upper one), a sphere on each
spherical joint. ``size`` (model length units) sets every thickness: bars are ``size``
wide, cylinders have radius ``0.8 * size``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from linkc.geometry import primitives
from linkc.geometry.shapes import Shape

if TYPE_CHECKING:  # pragma: no cover - typing only
    from numpy import ndarray

#: Colours of the links' default bars, by link (a qualitative palette, cycled).
PALETTE: tuple[tuple[float, float, float], ...] = (
    (0.122, 0.467, 0.706),
    (1.000, 0.498, 0.055),
    (0.173, 0.627, 0.173),
    (0.839, 0.153, 0.157),
    (0.580, 0.404, 0.741),
    (0.549, 0.337, 0.294),
    (0.890, 0.467, 0.761),
    (0.737, 0.741, 0.133),
    (0.090, 0.745, 0.812),
)
#: Colour of the default bars of the ground and the workbench.
FRAME_COLOR = (0.62, 0.62, 0.62)
#: Colour of the joint glyphs (cylinders, boxes, spheres).
JOINT_COLOR = (0.30, 0.30, 0.33)


@dataclass(frozen=True)
class JointSite:
    """Where a pair meets the link: ``frame`` (4, 4), the joint marker in the link's LLRF;
    ``glyph``: ``"R"`` (a rotation about the frame's z-axis; ``axis`` names another axis:
    0 = x, 1 = y), ``"T"`` (a slide along ``axis``), ``"S"`` (spherical), ``""`` (none, a
    fixed pair: only its point joins the bars); ``lower``: the link is the pair's lower
    link (rails are drawn on the lower link, blocks on the upper)."""

    frame: ndarray
    glyph: str = ""
    axis: int = 2
    lower: bool = True


def glyphs_of_motions(kinds: Sequence[tuple[str, int]], lower: bool) -> tuple[str, int]:
    """The glyph of a joint seen from one side, from its elementary motions ``kinds``
    ((``"R"``/``"T"``, axis) in product order): spherical with three rotations, else the
    first motion on the lower link and the last on the upper one."""
    if not kinds:
        return "", 2
    if sum(k == "R" for k, _ in kinds) >= 3:
        return "S", 2
    kind, axis = kinds[0] if lower else kinds[-1]
    return kind, axis


def default_link_shapes(sites: Sequence[JointSite], size: float,
                        color: tuple[float, float, float]) -> tuple[Shape, ...]:
    """Bars joining the sites' origins (their shortest tree) in ``color`` and one glyph per
    site; () when there is no site. ``size`` > 0 in model length units."""
    if not sites or not size > 0:
        return ()
    points = _distinct([np.asarray(s.frame, float)[:3, 3] for s in sites], 1e-6 * size)
    shapes: list[Shape] = []
    for a, b in _shortest_tree(points):
        normal = _bar_normal(points[a], points[b], sites)
        shapes.append(_bar(points[a], points[b], normal, size, color))
    for site in sites:
        glyph = _glyph(site, size)
        if glyph is not None:
            shapes.append(glyph)
    if len(points) == 1 and not any(s.glyph for s in sites):
        sphere = primitives.sphere(0.6 * size)
        sphere.apply_translation(points[0])
        shapes.append(Shape(kind="mesh", mesh=sphere, color=color))
    return tuple(shapes)


def _distinct(points: list[ndarray], tol: float) -> list[ndarray]:
    out: list[ndarray] = []
    for p in points:
        if all(float(np.linalg.norm(p - q)) > tol for q in out):
            out.append(p)
    return out


def _shortest_tree(points: list[ndarray]) -> list[tuple[int, int]]:
    """Edges (i, j) of the Euclidean minimum spanning tree of ``points`` (Prim, from the
    first point; ties to the lower index, so the result is deterministic)."""
    n = len(points)
    if n < 2:
        return []
    inside = [0]
    edges = []
    while len(inside) < n:
        best = None
        for i in inside:
            for j in range(n):
                if j in inside:
                    continue
                d = float(np.linalg.norm(points[i] - points[j]))
                if best is None or d < best[0] - 1e-12:
                    best = (d, i, j)
        assert best is not None
        edges.append((best[1], best[2]))
        inside.append(best[2])
    return edges


def _bar_normal(a: ndarray, b: ndarray, sites: Sequence[JointSite]) -> ndarray:
    """The thickness direction of the bar from ``a`` to ``b``: the rotational axis of a
    site at one of its ends when it is across the bar (a planar link lies in its plane),
    else any direction across the bar."""
    direction = (b - a) / np.linalg.norm(b - a)
    for site in sites:
        frame = np.asarray(site.frame, float)
        at_end = min(np.linalg.norm(frame[:3, 3] - a), np.linalg.norm(frame[:3, 3] - b))
        if site.glyph == "R" and at_end < 1e-6 * max(1.0, float(np.linalg.norm(b - a))):
            axis = frame[:3, site.axis]
            across = axis - direction * float(axis @ direction)
            if np.linalg.norm(across) > 0.5:
                return across / np.linalg.norm(across)
    for guess in (np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])):
        across = guess - direction * float(guess @ direction)
        if np.linalg.norm(across) > 0.3:
            return across / np.linalg.norm(across)
    return np.array([1.0, 0.0, 0.0])


def _bar(a: ndarray, b: ndarray, normal: ndarray, size: float,
         color: tuple[float, float, float]) -> Shape:
    """A LinkShape from ``a`` to ``b`` (rounded ends of radius ``0.5 * size``), ``0.5 *
    size`` thick along ``normal``."""
    x = (b - a) / np.linalg.norm(b - a)
    z = normal
    y = np.cross(z, x)
    placement = np.eye(4)
    placement[:3, 0], placement[:3, 1], placement[:3, 2], placement[:3, 3] = x, y, z, a
    mesh = primitives.link_shape(float(np.linalg.norm(b - a)), 0.5 * size, 0.5 * size,
                                 0.5 * size)
    mesh.apply_transform(placement)
    return Shape(kind="mesh", mesh=mesh, color=color)


def _glyph(site: JointSite, size: float) -> Shape | None:
    """The joint glyph of ``site``: a cylinder about its rotational axis, a rail or block
    along its sliding axis, a sphere; None for a fixed pair."""
    frame = np.asarray(site.frame, float)
    if site.glyph == "R":
        mesh = primitives.cylinder(0.8 * size, (2.2 if site.lower else 1.6) * size)
    elif site.glyph == "T":
        long = 8.0 * size if site.lower else 2.4 * size
        wide = 0.7 * size if site.lower else 1.6 * size
        mesh = primitives.box((wide, wide, long))
    elif site.glyph == "S":
        mesh = primitives.sphere(0.9 * size)
    else:
        return None
    along = np.eye(4)
    if site.glyph in ("R", "T") and site.axis != 2:  # turn the primitive's z onto the axis
        along = _z_onto(site.axis)
    mesh.apply_transform(frame @ along)
    return Shape(kind="mesh", mesh=mesh, color=JOINT_COLOR)


def _z_onto(axis: int) -> ndarray:
    """A rotation taking z onto the x- (``axis`` 0) or y-axis (1)."""
    half = 0.5 * math.pi
    c, s = math.cos(half), math.sin(half)
    if axis == 0:  # about y by +90 deg: z -> x
        return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]], float)
    return np.array([[1, 0, 0, 0], [0, c, s, 0], [0, -s, c, 0], [0, 0, 0, 1]], float)


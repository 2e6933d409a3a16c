"""Visuals and placeholder inertias of the bodies of robot description formats.

A link's ``geometry:`` items become :class:`Visual` records in the link's frame (output
lengths, see :mod:`linkc.export.robot_tree`): a box, cylinder or sphere placed by a rigid
transform stays that primitive; everything else (``link_shape``, ``polygon``, meshes, or a
primitive under a shearing or mirroring transform) becomes a triangle mesh written as a
binary STL file beside the output, referenced by a relative path. Polylines and marker
triads have no solid form and are left out.

Masses are placeholders (no model has masses yet): a solid box of density 1 (mass per
output length cubed) filling the bounding box of the link's geometry, or of its joint
markers when it has none, at least :data:`MIN_THICKNESS` of the linkage's length scale
thick in every direction.
"""

from __future__ import annotations

import re
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from linkc.export.robot_tree import RobotTree, rigid_inverse
from linkc.geometry.mesh import Mesh

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage
    from linkc.compiler.resolved import GeometryItem

#: thinnest placeholder inertia box, relative to the linkage's length scale
MIN_THICKNESS = 0.05
#: thickness of an exported polygon, relative to its largest extent
POLYGON_THICKNESS = 0.01
#: mass and inertia of intermediate bodies relative to the lightest link (formats that
#: reject massless moving bodies, as MuJoCo does, get this instead of zero)
NEGLIGIBLE = 1e-6
_PRIMITIVES = ("box", "cylinder", "sphere")


@dataclass(frozen=True, eq=False)
class Visual:
    """One solid of a link: ``kind`` ``box`` / ``cylinder`` / ``sphere`` (``size``: full
    edge lengths; radius and height; radius) or ``mesh`` (``mesh`` in the visual's frame,
    ``file`` its STL name beside the output, ``mesh_scale`` per axis), placed by
    ``origin`` (4x4 in the body frame); ``rgba`` colour (None: the item gives none)."""

    name: str
    kind: str
    origin: np.ndarray
    rgba: tuple[float, float, float, float] | None
    size: tuple[float, ...] = ()
    mesh: Mesh | None = None
    file: str = ""
    mesh_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class Inertial:
    """A placeholder inertia: ``mass``, centre of mass ``com`` (body frame) and principal
    moments ``diagonal`` about axes parallel to the body's."""

    mass: float
    com: np.ndarray
    diagonal: np.ndarray


def _is_rigid(m: np.ndarray) -> bool:
    r = m[:3, :3]
    return bool(np.allclose(r.T @ r, np.eye(3), atol=1e-12) and np.linalg.det(r) > 0)


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)


def mesh_file(output: Path, link: str, k: int) -> str:
    """The STL file name (beside ``output``) of geometry item ``k`` of ``link``."""
    return f"{output.stem}_{_safe(link)}_{k}.stl"


def _scale_of(item: GeometryItem, values: dict[str, float]) -> np.ndarray:
    from linkc.geometry.numbers import evaluate_number, evaluate_vector

    spec = item.data.get("scale", 1)
    if isinstance(spec, list | tuple):
        return np.array(evaluate_vector(spec, values, item.location, "scale"))
    return np.full(3, evaluate_number(spec, values, item.location, "scale"))


def _bare(item: GeometryItem) -> GeometryItem:
    """``item`` without its transform and scale."""
    from linkc.compiler.resolved import GeometryItem as Item

    data = {k: v for k, v in item.data.items() if k not in ("transform", "scale")}
    return Item(item.kind, data, item.location, item.base_dir)


def item_visual(item: GeometryItem, k: int, link: str, values: dict[str, float],
                scale: float, output: Path) -> Visual | None:
    """The visual of geometry item ``k`` of ``link`` (None for lines and markers; a tube,
    a polyline with a radius, is a mesh)."""
    from linkc.geometry import build_shape
    from linkc.geometry.numbers import evaluate_transform, evaluate_vector

    tube = item.kind == "polyline" and "radius" in item.data.get("polyline", {})
    if item.kind in ("marker", "") or (item.kind == "polyline" and not tube):
        return None
    placement = evaluate_transform(item.data.get("transform", []), values, item.location)
    factors = _scale_of(item, values)
    bare = build_shape(_bare(item), values)
    rgba = ((*bare.color, bare.opacity) if "color" in item.data or "opacity" in item.data
            else None)
    origin = placement.copy()
    origin[:3, 3] *= scale
    name = f"{link}_{k}"
    rigid = _is_rigid(placement) and bool(np.all(factors > 0))
    if rigid and item.kind in _PRIMITIVES:
        spec = item.data[item.kind]
        if item.kind == "box":
            size = evaluate_vector(spec["size"], values, item.location, "box size")
            return Visual(name, "box", origin, rgba, tuple(np.array(size) * factors * scale))
        if item.kind == "sphere" and np.ptp(factors) == 0:
            radius = _number(spec["radius"], values, item)
            return Visual(name, "sphere", origin, rgba, (radius * factors[0] * scale,))
        if item.kind == "cylinder" and factors[0] == factors[1]:
            radius, height = _number(spec["radius"], values, item), _number(
                spec["height"], values, item)
            return Visual(name, "cylinder", origin, rgba,
                          (radius * factors[0] * scale, height * factors[2] * scale))
    mesh = bare.mesh.copy() if item.kind != "polygon" else thin_prism(
        bare.mesh, POLYGON_THICKNESS * _extent(bare.mesh))
    if not rigid:
        mesh.apply_transform(placement @ np.diag([*factors, 1.0]))
        origin, factors = np.eye(4), np.ones(3)
    mesh.apply_scale(scale)
    return Visual(name, "mesh", origin, rgba, (), mesh, mesh_file(output, link, k),
                  (float(factors[0]), float(factors[1]), float(factors[2])))


def _extent(mesh: Mesh) -> float:
    return float(np.ptp(np.asarray(mesh.vertices), axis=0).max())


def thin_prism(mesh: Mesh, thickness: float) -> Mesh:
    """A flat mesh (a polygon) extruded by ``thickness`` along its normal, centred on its
    plane: robot formats want solids."""
    v = np.asarray(mesh.vertices, dtype=float)
    f = np.asarray(mesh.faces, dtype=np.int64)
    normal = np.cross(v[f[0, 1]] - v[f[0, 0]], v[f[0, 2]] - v[f[0, 0]])
    normal = normal / np.linalg.norm(normal) * thickness / 2
    k = len(v)
    edges = [(int(a), int(b)) for tri in f for a, b in zip(tri, np.roll(tri, -1), strict=True)]
    once = [e for e in edges if (e[1], e[0]) not in set(edges)]
    sides = [[a, b, b + k] for a, b in once] + [[a, b + k, a + k] for a, b in once]
    faces = np.vstack([f[:, ::-1], f + k, np.array(sides, dtype=np.int64).reshape(-1, 3)])
    return Mesh(np.vstack([v - normal, v + normal]), faces)


def _number(value, values: dict[str, float], item: GeometryItem) -> float:
    from linkc.geometry.numbers import evaluate_number

    return evaluate_number(value, values, item.location)


def link_visuals(linkage: Linkage, tree: RobotTree, output: Path) -> dict[str, list[Visual]]:
    """Visuals per body name (a body carries its link's; Ground's go to the root)."""
    values = linkage.expression_values()
    out: dict[str, list[Visual]] = {}
    for link, items in linkage.geometry.items():
        if link not in tree.link_body:
            continue
        body = tree.bodies[tree.link_body[link]].name
        for k, item in enumerate(items):
            visual = item_visual(item, k, link, values, tree.scale, output)
            if visual is not None:
                out.setdefault(body, []).append(visual)
    return out


def _visual_points(visual: Visual) -> np.ndarray:
    from linkc.geometry import primitives

    if visual.kind == "mesh":
        pts = np.asarray(visual.mesh.vertices) * np.array(visual.mesh_scale)
    elif visual.kind == "box":
        pts = np.asarray(primitives.box(visual.size).vertices)
    elif visual.kind == "cylinder":
        pts = np.asarray(primitives.cylinder(*visual.size).vertices)
    else:
        pts = np.asarray(primitives.sphere(visual.size[0]).vertices)
    return pts @ visual.origin[:3, :3].T + visual.origin[:3, 3]


def _marker_points(linkage: Linkage, tree: RobotTree, body: str) -> list[np.ndarray]:
    """Joint-marker origins of the pairs on ``body``'s link, in the body frame."""
    pts = [np.zeros(3)]
    frame = tree.bodies[tree.index(body)].frame
    for b in tree.bodies:
        if b.joint is not None and tree.bodies[b.parent].name == body:
            rel = rigid_inverse(frame) @ b.frame
            pts.append(rel[:3, :3] @ b.joint.point + rel[:3, 3])
        if b.name == body and b.joint is not None:
            pts.append(b.joint.point)
    for c in tree.closures:
        if c.lower == body:
            pts.append(c.lower_marker[:3, 3])
        if c.upper == body:
            pts.append(c.upper_marker[:3, 3])
    return pts


def inertials(linkage: Linkage, tree: RobotTree,
              visuals: dict[str, list[Visual]]) -> dict[str, Inertial]:
    """A placeholder :class:`Inertial` per link body (not for the root)."""
    thick = MIN_THICKNESS * linkage.length_scale * tree.scale
    out: dict[str, Inertial] = {}
    for body in tree.bodies[1:]:
        if body.link is None:
            continue
        own = visuals.get(body.name, [])
        pts = (np.vstack([_visual_points(v) for v in own]) if own
               else np.array(_marker_points(linkage, tree, body.name)))
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre = (lo + hi) / 2
        size = np.maximum(hi - lo, thick)
        mass = float(np.prod(size))
        a, b, c = size ** 2
        out[body.name] = Inertial(mass, centre, mass / 12 * np.array([b + c, a + c, a + b]))
    return out


def negligible(inertia: dict[str, Inertial]) -> Inertial:
    """The stand-in inertia of massless intermediate bodies."""
    mass = NEGLIGIBLE * min((i.mass for i in inertia.values()), default=1.0)
    moment = NEGLIGIBLE * min((float(i.diagonal.min()) for i in inertia.values()), default=1.0)
    return Inertial(max(mass, 1e-12), np.zeros(3), np.full(3, max(moment, 1e-12)))


def stl_bytes(mesh: Mesh) -> bytes:
    """Binary STL of ``mesh`` (deterministic: fixed header, float32 little endian)."""
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.divide(n, length, out=np.zeros_like(n), where=length > 0)
    record = np.zeros(len(f), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    record["n"] = n
    record["v"] = tri
    header = b"binary STL written by linkc".ljust(80, b" ")
    return header + struct.pack("<I", len(f)) + record.tobytes()


def mesh_files(visuals: dict[str, list[Visual]]) -> list[tuple[str, bytes]]:
    """(file name, STL bytes) of every mesh visual, in body order."""
    return [(v.file, stl_bytes(v.mesh)) for vs in visuals.values() for v in vs
            if v.kind == "mesh"]

"""MJCF (MuJoCo) export of a linkage at one pose, loops closed by ``<equality>``.

The body tree is :mod:`linkc.export.robot_tree`'s, written at the exported (assembled)
pose: each body's ``pos``/``quat`` is its placement there, each joint's ``ref`` the joint
variable's value there, so ``qpos`` is linkc's joint variable (radians, output lengths).
Loops are cut at pairs MJCF can close (ALGORITHMS.md, "Robot formats"): a spherical pair is
one ``connect`` of two sites at its marker origins; a rotational pair one ``connect`` at its
origin plus, unless the tree already keeps the two axes aligned, a second ``connect`` one
length scale along the axis (``<pair>_axis``); a fixed pair a ``weld`` of the two marker
sites. A loop closed by another type (prismatic, cylindrical, universal, planar) is cut at
another pair of that loop. Site equalities hold from any pose. Each driving variable gets
a position actuator named after it. Masses are placeholders (:mod:`robot_visuals`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from linkc.errors import LinkcError
from linkc.export.registry import ExportRequest, RenderedFiles
from linkc.export.robot_tree import Body, Closure, RobotTree, build_tree
from linkc.export.robot_visuals import (
    Inertial,
    Visual,
    inertials,
    link_visuals,
    mesh_files,
    negligible,
)
from linkc.export.robot_xml import num, quat_wxyz, sub, vec, xml_text

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage, PairInfo

#: pair types MJCF closes, in the order a replacement cut is chosen
CLOSABLE = ("spherical", "rotational", "fixed")
#: MuJoCo's name of the world body: a workbench of that name is the world body itself, any
#: other workbench a static body of its own name in it (so that every site is on a body)
WORLD = "world"
#: simulation time step (s) and the equalities' constraint time constant (MuJoCo's
#: ``solref``, at least twice the step): stiffer than MuJoCo's defaults (2 ms, 20 ms) so
#: that driven loops stay closed to about 1e-4
TIMESTEP = 0.001
SOLREF = "0.004 1"
#: natural frequency (rad/s) the position actuators' gain is chosen for
ACTUATOR_OMEGA = 2 * np.pi * 5.0
_RANK_TOL = 1e-9


def closable(pair: PairInfo) -> bool:
    return pair.type in CLOSABLE


def render(request: ExportRequest, path: Path) -> RenderedFiles:
    """The MJCF document of ``request.linkage`` at ``request.state`` and its STL meshes."""
    linkage = request.linkage
    tree = build_tree(linkage, request.state, closable=closable, prefer=CLOSABLE, fmt="MJCF",
                      merge=linkage.workbench == WORLD)
    visuals = link_visuals(linkage, tree, path)
    inertia = inertials(linkage, tree, visuals)
    root = ET.Element("mujoco", model=linkage.name)
    sub(root, "compiler", angle="radian", autolimits="true", inertiafromgeom="false")
    sub(root, "option", timestep=num(TIMESTEP), integrator="implicitfast")
    _assets(root, visuals)
    sites = _sites(tree, linkage)
    world = sub(root, "worldbody")
    _write_body(world, tree, 0, visuals, inertia, sites)
    equality = _equalities(tree, sites)
    if len(equality):
        root.append(equality)
    _actuators(root, tree, inertia)
    _check_unique(linkage, root)
    unit = tree.unit or linkage.length_unit + " (the model's numbers)"
    comment = (f"{linkage.name}: written by linkc at an assembled pose; lengths in {unit}; "
               "masses are placeholders (density 1 in the bounding box of each link)")
    return RenderedFiles(xml_text(root, comment), tuple(mesh_files(visuals)))


def _check_unique(linkage: Linkage, root: ET.Element) -> None:
    """MuJoCo names each kind of element apart: a pair named like a name this export
    derives (``<pair>_axis``, ``<variable>_couple``) is a model error, not a file MuJoCo
    refuses."""
    seen: set[tuple[str, str]] = set()
    for element in root.iter():
        name = element.get("name")
        if name is None or element is root:
            continue
        kind = "equality" if element.tag in ("connect", "weld", "joint") and \
            element.get("site1", element.get("joint1")) is not None else element.tag
        if (kind, name) in seen:
            raise LinkcError(f"MJCF {kind} name {name!r} is used twice: a pair is named like "
                             "a name the MJCF export derives (<pair>_axis, "
                             "<variable>_couple); rename it", linkage.location_of("name"))
        seen.add((kind, name))


# ----------------------------------------------------------------------------- bodies
def _frame_attrs(t: np.ndarray) -> dict[str, str]:
    attrs = {}
    if np.any(np.abs(t[:3, 3]) > 0):
        attrs["pos"] = vec(t[:3, 3])
    q = quat_wxyz(t[:3, :3])
    if not np.allclose(q, [1, 0, 0, 0], atol=1e-16, rtol=0):
        attrs["quat"] = vec(q)
    return attrs


def _write_body(parent_el: ET.Element, tree: RobotTree, index: int,
                visuals: dict[str, list[Visual]], inertia: dict[str, Inertial],
                sites: dict[str, list[tuple[str, np.ndarray]]]) -> None:
    body = tree.bodies[index]
    if index == 0:
        element = parent_el
    else:
        rel = body.relative(tree.bodies[body.parent])
        element = sub(parent_el, "body", name=body_name(tree, body.name), **_frame_attrs(rel))
        own = inertia.get(body.name) or negligible(inertia)
        sub(element, "inertial", pos=vec(own.com), mass=num(own.mass),
            diaginertia=vec(own.diagonal))
        if body.joint is not None:
            _joint(element, body)
    for visual in visuals.get(body.name, []):
        _geom(element, visual)
    for name, frame in sites.get(body.name, []):
        sub(element, "site", name=name, **_frame_attrs(frame))
    for child in tree.children(index):
        _write_body(element, tree, child, visuals, inertia, sites)


def body_name(tree: RobotTree, name: str) -> str:
    """The MJCF name of body ``name``: its own, but for a link named ``world`` that is not
    the world body (MuJoCo's name of the world body): ``world_link`` (``_2``, ... while a
    body has that name)."""
    if name != WORLD:
        return name
    taken = {b.name for b in tree.bodies}
    candidate, k = f"{WORLD}_link", 1
    while candidate in taken:
        k += 1
        candidate = f"{WORLD}_link_{k}"
    return candidate


def _joint(element: ET.Element, body: Body) -> None:
    j = body.joint
    attrs = {"name": j.name, "type": "hinge" if j.kind == "R" else "slide"}
    if j.kind == "R" and np.any(np.abs(j.point) > 0):
        attrs["pos"] = vec(j.point)
    attrs["axis"] = vec(j.axis)
    if j.value != 0:
        attrs["ref"] = num(j.value)
    if j.limits is not None:
        attrs["limited"] = "true"
        attrs["range"] = vec(j.limits)
    sub(element, "joint", **attrs)


def _geom(element: ET.Element, visual: Visual) -> None:
    attrs = {"name": visual.name}
    if visual.kind == "mesh":
        attrs.update(type="mesh", mesh=visual.name)
    elif visual.kind == "box":
        attrs.update(type="box", size=vec(np.array(visual.size) / 2))
    elif visual.kind == "cylinder":
        attrs.update(type="cylinder", size=vec([visual.size[0], visual.size[1] / 2]))
    else:
        attrs.update(type="sphere", size=num(visual.size[0]))
    attrs.update(_frame_attrs(visual.origin))
    if visual.rgba is not None:
        attrs["rgba"] = vec(visual.rgba)
    attrs.update(contype="0", conaffinity="0", group="1")
    sub(element, "geom", **attrs)


def _assets(root: ET.Element, visuals: dict[str, list[Visual]]) -> None:
    meshes = [v for vs in visuals.values() for v in vs if v.kind == "mesh"]
    if not meshes:
        return
    asset = sub(root, "asset")
    for v in meshes:
        attrs = {"name": v.name, "file": v.file}
        if v.mesh_scale != (1.0, 1.0, 1.0):
            attrs["scale"] = vec(v.mesh_scale)
        sub(asset, "mesh", **attrs)


# ----------------------------------------------------------------------------- loops
def _axis_point(marker: np.ndarray, length: float) -> np.ndarray:
    out = marker.copy()
    out[:3, 3] = marker[:3, 3] + length * marker[:3, 2]
    out[:3, :3] = np.eye(3)
    return out


def _point_only(marker: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = marker[:3, 3]
    return out


def _sites(tree: RobotTree, linkage: Linkage) -> dict[str, list[tuple[str, np.ndarray]]]:
    """Sites per body name: ``<pair>_lower``/``<pair>_upper`` at each cut's marker origins
    (the marker frames for a weld) and ``..._axis`` along a rotational cut's axis."""
    out: dict[str, list[tuple[str, np.ndarray]]] = {}
    length = linkage.length_scale * tree.scale
    axis_cuts = _axis_connects(tree, length)
    for c in tree.closures:
        lo, up = c.lower_marker, c.upper_marker
        if c.type != "fixed":
            lo, up = _point_only(lo), _point_only(up)
        out.setdefault(c.lower, []).append((f"{c.pair}_lower", lo))
        out.setdefault(c.upper, []).append((f"{c.pair}_upper", up))
        if c.pair in axis_cuts:
            out[c.lower].append((f"{c.pair}_lower_axis", _axis_point(c.lower_marker, length)))
            out[c.upper].append((f"{c.pair}_upper_axis", _axis_point(c.upper_marker, length)))
    return out


def _equalities(tree: RobotTree, sites: dict[str, list[tuple[str, np.ndarray]]]
                ) -> ET.Element:
    names = {n for entries in sites.values() for n, _ in entries}
    equality = ET.Element("equality")
    for j in tree.joints():
        if j.mimics:
            sub(equality, "joint", name=f"{j.name}_couple", joint1=j.name, joint2=j.mimics,
                polycoef="0 1 0 0 0", solref=SOLREF)
    for c in tree.closures:
        kind = "weld" if c.type == "fixed" else "connect"
        sub(equality, kind, name=c.pair, site1=f"{c.pair}_lower", site2=f"{c.pair}_upper",
            solref=SOLREF)
        if f"{c.pair}_lower_axis" in names:
            sub(equality, "connect", name=f"{c.pair}_axis", site1=f"{c.pair}_lower_axis",
                site2=f"{c.pair}_upper_axis", solref=SOLREF)
    return equality


def _point_rows(tree: RobotTree, c: Closure, local_lower: np.ndarray) -> np.ndarray:
    """(3, joints) Jacobian of (upper point - lower point) for the point ``local_lower``
    (lower body coordinates) of cut ``c``, in the tree's joint order."""
    lower, upper = tree.index(c.lower), tree.index(c.upper)
    x = tree.bodies[lower].frame @ np.append(local_lower, 1.0)
    joints = [i for i, b in enumerate(tree.bodies) if b.joint is not None]
    up, lo = set(tree.path(upper)), set(tree.path(lower))
    cols = []
    for i in joints:
        b = tree.bodies[i]
        sign = (i in up) - (i in lo)
        axis = b.frame[:3, :3] @ b.joint.axis
        if sign == 0:
            cols.append(np.zeros(3))
        elif b.joint.kind == "T":
            cols.append(sign * axis)
        else:
            point = b.frame[:3, :3] @ b.joint.point + b.frame[:3, 3]
            cols.append(sign * np.cross(axis, x[:3] - point))
    return np.array(cols).T if cols else np.zeros((3, 0))


def _rank(rows: list[np.ndarray]) -> int:
    if not rows or rows[0].shape[1] == 0:
        return 0
    m = np.vstack(rows)
    s = np.linalg.svd(m, compute_uv=False)
    return int(np.sum(s > _RANK_TOL * max(1.0, s[0])))


def _axis_connects(tree: RobotTree, length: float) -> set[str]:
    """Rotational cuts that need their second ``connect``: those whose axis rows raise
    the rank of every cut's rows at the exported pose (the tree does not keep the axes
    aligned by itself)."""
    rows: dict[str, list[np.ndarray]] = {}
    for c in tree.closures:
        rows[c.pair] = [_point_rows(tree, c, c.lower_marker[:3, 3])]
        if c.type == "rotational":
            tip = c.lower_marker[:3, 3] + length * c.lower_marker[:3, 2]
            rows[c.pair].append(_point_rows(tree, c, tip))
    full = _rank([r for rs in rows.values() for r in rs])
    needed = set()
    for c in tree.closures:
        if c.type != "rotational":
            continue
        trial = [r for name, rs in rows.items() for k, r in enumerate(rs)
                 if not (name == c.pair and k == 1)]
        if _rank(trial) < full:
            needed.add(c.pair)
        else:
            rows[c.pair] = rows[c.pair][:1]
    return needed


# ----------------------------------------------------------------------------- actuators
def _actuators(root: ET.Element, tree: RobotTree, inertia: dict[str, Inertial]) -> None:
    """A position actuator per driving variable, its gain for :data:`ACTUATOR_OMEGA`
    with the whole mechanism's placeholder inertia about (or mass along) the joint."""
    joints = {b.joint.name: b for b in tree.bodies if b.joint is not None}  # first joints
    drivers = [d for d in tree.drivers if d in joints]
    if not drivers:
        return
    actuator = sub(root, "actuator")
    for name in drivers:
        body = joints[name]
        j = body.joint
        axis = body.frame[:3, :3] @ j.axis
        point = body.frame[:3, :3] @ j.point + body.frame[:3, 3]
        effective = 0.0
        for b in tree.bodies[1:]:
            own = inertia.get(b.name)
            if own is None:
                continue
            if j.kind == "T":
                effective += own.mass
                continue
            com = b.frame[:3, :3] @ own.com + b.frame[:3, 3]
            r = np.cross(axis, com - point)
            effective += own.mass * float(r @ r) + float(own.diagonal.max())
        kp = effective * ACTUATOR_OMEGA ** 2
        kv = 2 * effective * ACTUATOR_OMEGA
        sub(actuator, "position", name=name, joint=name, kp=num(kp), kv=num(kv))

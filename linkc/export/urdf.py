"""URDF export of a linkage: its spanning tree, each loop cut with two closing frames.

URDF describes trees only. The body tree of :mod:`linkc.export.robot_tree` becomes links and
joints (a joint's ``origin`` is the child frame at joint value 0, so URDF joint values are
linkc's joint variables); each loop-closing pair becomes two frames, ``closing_<pair>_1`` on
its lower link at the lower joint marker and ``closing_<pair>_2`` on its upper link at the
upper marker, each a massless link on a fixed joint of the same name (the convention of
onshape-to-robot): they coincide as the pair's type demands (origins, axes) at every
assembled pose, for a solver to pin together. A joint whose axis does not pass through its
link's origin hangs the link on a massless ``<pair>__<variable>`` link at the joint, by a
fixed joint ``<pair>__<variable>__offset``. Pairs sharing one variable are coupled by
``<mimic>``. URDF has no unlimited prismatic joint and wants effort and velocity limits:
those are written as :data:`UNBOUNDED` (placeholders).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from linkc.errors import LinkcError
from linkc.export.registry import ExportRequest, RenderedFiles
from linkc.export.robot_tree import Body, RobotTree, build_tree, rigid_inverse, screw
from linkc.export.robot_visuals import Inertial, Visual, inertials, link_visuals, mesh_files
from linkc.export.robot_xml import num, rpy, sub, vec, xml_text

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage

#: stands for "no limit" where URDF requires one (prismatic range, effort, velocity)
UNBOUNDED = 1e6
_ON_AXIS_TOL = 1e-12


def render(request: ExportRequest, path: Path) -> RenderedFiles:
    """The URDF document of ``request.linkage`` at ``request.state`` and its STL meshes."""
    linkage = request.linkage
    tree = build_tree(linkage, request.state)
    visuals = link_visuals(linkage, tree, path)
    inertia = inertials(linkage, tree, visuals)
    robot = ET.Element("robot", name=linkage.name)
    links: list[ET.Element] = []
    joints: list[ET.Element] = []
    order = {p.name: k for k, p in enumerate(linkage.pairs)}
    for body in tree.bodies:
        links.append(_link(body.name, visuals.get(body.name, []), inertia.get(body.name)))
    # joints in pair definition order (a pair's several joints in chain order)
    for body in sorted(tree.bodies[1:], key=lambda b: order[b.pair]):
        _joint(tree, body, links, joints)
    for c in tree.closures:
        for k, (owner, marker) in enumerate(((c.lower, c.lower_marker),
                                             (c.upper, c.upper_marker)), start=1):
            name = f"closing_{c.pair}_{k}"
            links.append(ET.Element("link", name=name))
            joints.append(_fixed(name, owner, name, marker))
    _check_unique(linkage, links, "link")
    _check_unique(linkage, joints, "joint")
    robot.extend(links + joints)
    unit = tree.unit or linkage.length_unit + " (the model's numbers)"
    comment = (f"{linkage.name}: written by linkc; lengths in {unit}; loops cut, closing "
               "frames closing_<pair>_1/_2 coincide at every assembled pose; masses are "
               "placeholders (density 1 in the bounding box of each link)")
    return RenderedFiles(xml_text(robot, comment), tuple(mesh_files(visuals)))


def _check_unique(linkage: Linkage, elements: list[ET.Element], kind: str) -> None:
    """A URDF names its links (and its joints) apart: a model link or pair named like a
    frame this export adds (``closing_<pair>_1``/``_2``, ``<pair>__<variable>`` with its
    ``__offset`` joint) is a model error, not a file URDF tools refuse."""
    names = [e.get("name") for e in elements]
    clash = sorted({n for n in names if names.count(n) > 1})
    if clash:
        raise LinkcError(f"URDF {kind} name {clash[0]!r} is used twice: a link or pair is "
                         "named like a frame the URDF export adds (closing_<pair>_1/_2 of a "
                         "loop, <pair>__<variable> of a joint off its link's origin); rename "
                         "it", linkage.location_of("name"))


def _origin(parent: ET.Element, t: np.ndarray) -> None:
    attrs = {}
    if np.any(np.abs(t[:3, 3]) > 0):
        attrs["xyz"] = vec(t[:3, 3])
    angles = rpy(t[:3, :3])
    if np.any(np.abs(angles) > 0):
        attrs["rpy"] = vec(angles)
    if attrs:
        sub(parent, "origin", **attrs)


def _link(name: str, visuals: list[Visual], inertia: Inertial | None) -> ET.Element:
    link = ET.Element("link", name=name)
    if inertia is not None:
        el = sub(link, "inertial")
        if np.any(np.abs(inertia.com) > 0):
            sub(el, "origin", xyz=vec(inertia.com))
        sub(el, "mass", value=num(inertia.mass))
        d = inertia.diagonal
        sub(el, "inertia", ixx=num(d[0]), ixy="0", ixz="0", iyy=num(d[1]), iyz="0",
            izz=num(d[2]))
    for v in visuals:
        el = sub(link, "visual", name=v.name)
        _origin(el, v.origin)
        geometry = sub(el, "geometry")
        if v.kind == "mesh":
            attrs = {"filename": v.file}
            if v.mesh_scale != (1.0, 1.0, 1.0):
                attrs["scale"] = vec(v.mesh_scale)
            sub(geometry, "mesh", **attrs)
        elif v.kind == "box":
            sub(geometry, "box", size=vec(v.size))
        elif v.kind == "cylinder":
            sub(geometry, "cylinder", radius=num(v.size[0]), length=num(v.size[1]))
        else:
            sub(geometry, "sphere", radius=num(v.size[0]))
        if v.rgba is not None:
            material = sub(el, "material", name=v.name)
            sub(material, "color", rgba=vec(v.rgba))
    return link


def _fixed(name: str, parent: str, child: str, origin: np.ndarray) -> ET.Element:
    joint = ET.Element("joint", name=name, type="fixed")
    sub(joint, "parent", link=parent)
    sub(joint, "child", link=child)
    _origin(joint, origin)
    return joint


def _joint(tree: RobotTree, body: Body, links: list[ET.Element],
           joints: list[ET.Element]) -> None:
    """The joint (and, for an axis off the link's origin, the offset link) of ``body``."""
    parent = tree.bodies[body.parent]
    rel = body.relative(parent)
    j = body.joint
    if j is None:
        joints.append(_fixed(body.pair, parent.name, body.name, rel))
        return
    child, offset = body.name, None
    off_axis = j.point - (j.point @ j.axis) * j.axis
    if j.kind == "R" and np.linalg.norm(off_axis) > _ON_AXIS_TOL * max(1.0, np.abs(
            j.point).max()):
        child = f"{j.pair}__{j.variable or j.name}"
        shift = np.eye(4)
        shift[:3, 3] = j.point
        rel, offset = rel @ shift, rigid_inverse(shift)
        links.append(ET.Element("link", name=child))
        origin = rel @ screw(j.kind, np.zeros(3), j.axis, -j.value)
    else:
        origin = rel @ screw(j.kind, j.point, j.axis, -j.value)
    kind = "prismatic" if j.kind == "T" else ("revolute" if j.limits else "continuous")
    joint = ET.Element("joint", name=j.name, type=kind)
    sub(joint, "parent", link=parent.name)
    sub(joint, "child", link=child)
    _origin(joint, origin)
    sub(joint, "axis", xyz=vec(j.axis))
    if kind != "continuous":
        lower, upper = j.limits or (-UNBOUNDED, UNBOUNDED)
        sub(joint, "limit", lower=num(lower), upper=num(upper), effort=num(UNBOUNDED),
            velocity=num(UNBOUNDED))
    if j.mimics:
        sub(joint, "mimic", joint=j.mimics, multiplier="1", offset="0")
    joints.append(joint)
    if offset is not None:
        joints.append(_fixed(f"{child}__offset", child, body.name, offset))

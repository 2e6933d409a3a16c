"""SDFormat 1.9 export of a linkage: a kinematic graph, loops closed by their own joints.

SDFormat allows joints to form loops, so every pair is written as its joints: the spanning
tree of :mod:`linkc.export.robot_tree` and each loop-closing pair (lower link parent, upper
link child, intermediate ``<pair>__<variable>`` links for several freedoms). Link poses are
those of the exported (assembled) pose, relative to the model frame; a joint's frame is at
its axis, relative to its child link, the axis expressed in it. SDFormat measures joint
positions from the pose written, so limits are shifted by the exported values (SDFormat 1.9
has no initial joint position nor mimic joints: pairs sharing one variable are independent
joints here). The root link is fixed to the world. Masses are placeholders.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from linkc.export.registry import ExportRequest, RenderedFiles
from linkc.export.robot_tree import Body, Joint, build_tree
from linkc.export.robot_visuals import (
    Inertial,
    Visual,
    inertials,
    link_visuals,
    mesh_files,
    negligible,
)
from linkc.export.robot_xml import rpy, sub, text_element, vec, xml_text

VERSION = "1.9"
#: the frame SDFormat reserves for the world (no link may be named so)
WORLD = "world"


def frame_names(links: list[str], joints: list[str]) -> tuple[dict[str, str], dict[str, str]]:
    """SDFormat names of ``links`` and ``joints`` (one namespace: a model's links, joints
    and frames must all differ, and ``world`` and names ``__like_this__`` are reserved):
    links keep theirs unless reserved (then ``<name>_link``), a joint whose name is taken
    becomes ``<name>_joint`` (``_2``, ``_3``... while that is taken too)."""
    taken: set[str] = set()

    def pick(name: str, suffix: str) -> str:
        reserved = name == WORLD or (name.startswith("__") and name.endswith("__"))
        if not reserved and name not in taken:
            taken.add(name)
            return name
        base = candidate = f"{name}{suffix}"
        k = 1
        while candidate in taken:
            k += 1
            candidate = f"{base}_{k}"
        taken.add(candidate)
        return candidate

    link_names = {n: pick(n, "_link") for n in links}
    return link_names, {n: pick(n, "_joint") for n in joints}


def render(request: ExportRequest, path: Path) -> RenderedFiles:
    """The SDFormat document of ``request.linkage`` at ``request.state`` and its meshes."""
    linkage = request.linkage
    tree = build_tree(linkage, request.state)
    visuals = link_visuals(linkage, tree, path)
    inertia = inertials(linkage, tree, visuals)
    light = negligible(inertia)
    sdf = ET.Element("sdf", version=VERSION)
    model = sub(sdf, "model", name=linkage.name)
    chains = [b for c in tree.closures for b in c.chain[:-1]]
    bodies = list(tree.bodies) + chains
    root = tree.bodies[0].name
    moved = list(tree.bodies[1:]) + [b for c in tree.closures for b in c.chain]
    links, joints = frame_names([b.name for b in bodies], [f"{root}__world"] + [
        b.joint.name if b.joint is not None else b.pair for b in moved])
    for body in bodies:
        _link(model, links[body.name], body, visuals.get(body.name, []),
              inertia.get(body.name) or (None if body.parent == -1 else light))
    fixed = sub(model, "joint", name=joints[f"{root}__world"], type="fixed")
    text_element(fixed, "parent", WORLD)
    text_element(fixed, "child", links[root])
    for body in tree.bodies[1:]:
        _joint(model, links[tree.bodies[body.parent].name], links[body.name], joints, body)
    for c in tree.closures:
        parent = c.lower
        for body in c.chain:
            _joint(model, links[parent], links[body.name], joints, body)
            parent = body.name
    unit = tree.unit or linkage.length_unit + " (the model's numbers)"
    comment = (f"{linkage.name}: written by linkc at an assembled pose (joint positions 0 "
               f"there); lengths in {unit}; masses are placeholders (density 1 in the "
               "bounding box of each link)")
    return RenderedFiles(xml_text(sdf, comment), tuple(mesh_files(visuals)))


def _pose(parent: ET.Element, t: np.ndarray, **attrs: str) -> None:
    values = np.concatenate([t[:3, 3], rpy(t[:3, :3])])
    if np.any(np.abs(values) > 0) or attrs:
        text_element(parent, "pose", vec(values), **attrs)


def _link(model: ET.Element, name: str, body: Body, visuals: list[Visual],
          inertia: Inertial | None) -> None:
    link = sub(model, "link", name=name)
    _pose(link, body.frame)
    if inertia is not None:
        el = sub(link, "inertial")
        com = np.eye(4)
        com[:3, 3] = inertia.com
        _pose(el, com)
        text_element(el, "mass", vec([inertia.mass]))
        moments = sub(el, "inertia")
        for key, value in zip(("ixx", "ixy", "ixz", "iyy", "iyz", "izz"),
                              (inertia.diagonal[0], 0, 0, inertia.diagonal[1], 0,
                               inertia.diagonal[2]), strict=True):
            text_element(moments, key, vec([value]))
    for v in visuals:
        el = sub(link, "visual", name=v.name)
        _pose(el, v.origin)
        geometry = sub(el, "geometry")
        if v.kind == "mesh":
            mesh = sub(geometry, "mesh")
            text_element(mesh, "uri", v.file)
            if v.mesh_scale != (1.0, 1.0, 1.0):
                text_element(mesh, "scale", vec(v.mesh_scale))
        elif v.kind == "box":
            text_element(sub(geometry, "box"), "size", vec(v.size))
        elif v.kind == "cylinder":
            cyl = sub(geometry, "cylinder")
            text_element(cyl, "radius", vec(v.size[:1]))
            text_element(cyl, "length", vec(v.size[1:]))
        else:
            text_element(sub(geometry, "sphere"), "radius", vec(v.size))
        if v.rgba is not None:
            material = sub(el, "material")
            text_element(material, "ambient", vec(v.rgba))
            text_element(material, "diffuse", vec(v.rgba))


def _joint(model: ET.Element, parent: str, child: str, names: dict[str, str],
           body: Body) -> None:
    """The joint moving ``body`` (SDFormat link ``child``) on link ``parent``; ``names``:
    the SDFormat names of the joints (:func:`frame_names`)."""
    j: Joint | None = body.joint
    name = names[j.name if j is not None else body.pair]
    kind = "fixed" if j is None else ("prismatic" if j.kind == "T" else "revolute")
    joint = sub(model, "joint", name=name, type=kind)
    text_element(joint, "parent", parent)
    text_element(joint, "child", child)
    if j is None:
        return
    frame = np.eye(4)
    if j.kind == "R":
        frame[:3, 3] = j.point
    _pose(joint, frame)
    axis = sub(joint, "axis")
    text_element(axis, "xyz", vec(j.axis))
    if j.limits is not None:
        limit = sub(axis, "limit")
        text_element(limit, "lower", vec([j.limits[0] - j.value]))
        text_element(limit, "upper", vec([j.limits[1] - j.value]))

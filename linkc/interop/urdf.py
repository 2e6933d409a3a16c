"""URDF import: a robot description (a tree) as a format v1 document.

Links keep their names (made valid linkc names where needed), the root link is the
workbench. Each joint becomes one pair named after it, with one variable of the joint's
name: revolute and continuous -> rotational, prismatic -> translational, fixed -> fixed
(floating and planar joints are refused). The joint's ``origin`` is the lower marker on the
parent; an axis other than z is a marker rotation ``{origin: [0, 0, 0], z: axis}`` on both
sides, so the child link's frame is the URDF child frame. Limits are carried over
(continuous joints have none). Visuals (box, cylinder, sphere, mesh) become geometry items;
``package://`` mesh paths are looked up in the URDF's folder and the folders above it, and
a mesh of a type linkc cannot read is replaced by the link's collision geometry, with a
warning. Lengths are metres.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from linkc.errors import SchemaError, SemanticError, SourceError
from linkc.interop.document import (
    MESH_SUFFIXES,
    Imported,
    as_transform,
    axis_frame,
    clean,
    link_name,
    mesh_reference,
    number,
    numbers,
    pair_names_taken,
    resolve_mesh,
    translate_rotate,
    variable_name,
)
from linkc.interop.xml_tree import Element, parse_xml_file

JOINT_TYPES = {"revolute": "rotational", "continuous": "rotational",
               "prismatic": "translational", "fixed": "fixed"}
REFUSED = {"floating": "a floating joint (6 freedoms) has no linkc pair",
           "planar": "a URDF planar joint (motion in the plane normal to its axis) has no "
                     "linkc pair"}


def import_urdf(path: str | os.PathLike[str], output_folder: str | os.PathLike[str] = ".",
                stem: str = "model") -> Imported:
    """The format v1 document of the URDF file at ``path``; mesh paths are written
    relative to ``output_folder`` (where the model file ``stem``.yaml will be), meshes
    outside it copied beside it."""
    root = parse_xml_file(path)
    return _Reader(root, Path(path), Path(output_folder), stem).run()


class _Reader:
    def __init__(self, root: Element, path: Path, output_folder: Path, stem: str) -> None:
        self.root, self.path, self.out, self.stem = root, path, output_folder, stem
        self.folder = path.resolve().parent
        self.result = Imported({})
        self.links: dict[str, str] = {}  # URDF link name -> linkc link name
        self.link_elements: dict[str, Element] = {}
        self.materials: dict[str, list[float]] = {}

    def run(self) -> Imported:
        if self.root.tag != "robot":
            raise SchemaError(f"a URDF file has a <robot> root element, not <{self.root.tag}>",
                              self.root.location)
        self._read_links()
        for m in self.root.findall("material"):
            rgba = self._color(m)
            if m.get("name") and rgba is not None:
                self.materials[m.get("name")] = rgba
        joints = self.root.findall("joint")
        base = self._tree(joints)
        taken_links = set(self.links.values())
        ground = link_name("Ground", set(taken_links))
        doc: dict[str, Any] = {"linkc": 1, "name": link_name(self.root.get("name") or "robot",
                                                             set()),
                               "units": {"length": "m"}}
        if ground != "Ground":
            doc["ground"] = ground
        doc["workbench"] = self.links[base]
        pairs, drive = self._pairs(joints)
        doc["pairs"] = pairs
        if drive:
            doc["drive"] = drive
        geometry = {self.links[n]: items for n in self.links
                    if (items := self._visuals(self.link_elements[n]))}
        if geometry:
            doc["geometry"] = geometry
        doc["expect"] = {"mobility": sum(len(p.get("variables", ())) for p in pairs), "loops": 0}
        self.result.document = doc
        return self.result

    # ------------------------------------------------------------------ structure
    def _read_links(self) -> None:
        taken: set[str] = set()
        for el in self.root.findall("link"):
            raw = el.get("name")
            if not raw:
                raise SchemaError("<link> needs a name", el.location)
            if raw in self.links:
                raise SemanticError(f"link {raw!r} is defined twice", el.location)
            name = link_name(raw, taken)
            if name != raw:
                self.result.warn(f"link {raw!r} is named {name!r} (a linkc link name)",
                                 el.location)
            self.links[raw] = name
            self.link_elements[raw] = el
        if not self.links:
            raise SemanticError("the robot has no <link>", self.root.location)

    def _end(self, joint: Element, side: str) -> str:
        el = joint.find(side)
        if el is None or not el.get("link"):
            raise SchemaError(f"joint {joint.get('name')!r} needs <{side} link=...>",
                              (el or joint).location)
        if el.get("link") not in self.links:
            raise SemanticError(f"joint {joint.get('name')!r}: no link named "
                                f"{el.get('link')!r} (its {side})", el.location)
        return el.get("link")

    def _tree(self, joints: list[Element]) -> str:
        """Check the joints form a tree; its root link."""
        parent_of: dict[str, Element] = {}
        names: set[str] = set()
        for j in joints:
            name = j.get("name")
            if not name:
                raise SchemaError("<joint> needs a name", j.location)
            if name in names:
                raise SemanticError(f"joint {name!r} is defined twice", j.location)
            names.add(name)
            kind = j.get("type")
            if kind in REFUSED:
                raise SemanticError(f"joint {name!r}: {REFUSED[kind]}", j.location)
            if kind not in JOINT_TYPES:
                raise SemanticError(f"joint {name!r}: unknown joint type {kind!r} (URDF "
                                    f"types: {', '.join([*JOINT_TYPES, *REFUSED])})",
                                    j.location)
            parent, child = self._end(j, "parent"), self._end(j, "child")
            if child in parent_of:
                raise SemanticError(f"joint {name!r}: link {child!r} already has the parent "
                                    f"joint {parent_of[child].get('name')!r} (URDF is a "
                                    "tree)", j.location)
            if child == parent:
                raise SemanticError(f"joint {name!r} joins link {child!r} to itself",
                                    j.location)
            parent_of[child] = j
        roots = [n for n in self.links if n not in parent_of]
        if not roots:
            first = joints[0]
            raise SemanticError("the joints form a cycle: every link has a parent, so there "
                                "is no root link", first.location)
        reach, stack = {roots[0]}, [roots[0]]
        children: dict[str, list[str]] = {}
        for child, j in parent_of.items():
            children.setdefault(self._end(j, "parent"), []).append(child)
        while stack:
            for c in children.get(stack.pop(), []):
                if c not in reach:
                    reach.add(c)
                    stack.append(c)
        for n in self.links:
            if n not in reach:
                if n in parent_of and n not in roots:
                    raise SemanticError(f"joint {parent_of[n].get('name')!r} is on a cycle of "
                                        "joints (URDF is a tree)", parent_of[n].location)
                raise SemanticError(f"link {n!r} is not connected to the root link "
                                    f"{roots[0]!r}", self.link_elements[n].location)
        return roots[0]

    def _pairs(self, joints: list[Element]) -> tuple[list[dict[str, Any]], dict[str, Any]]:
        pairs, drive = [], {}
        variables: set[str] = set()
        pair_names = pair_names_taken()
        for j in joints:
            raw = j.get("name")
            kind = JOINT_TYPES[j.get("type")]
            origin = j.find("origin")
            xyz = numbers(origin, "xyz", 3, [0, 0, 0]) if origin is not None else [0, 0, 0]
            rpy = numbers(origin, "rpy", 3, [0, 0, 0]) if origin is not None else [0, 0, 0]
            steps = translate_rotate(xyz, rpy)
            pair: dict[str, Any] = {"type": kind}
            upper_marker = None
            if kind == "fixed":
                pair["name"] = link_name(raw, pair_names)
            else:  # pair and variable named alike (exports name joints after variables)
                var = variable_name(raw, variables)
                if var != raw:
                    self.result.warn(f"joint {raw!r}: its variable is named {var!r} (a linkc "
                                     "name)", j.location)
                pair["name"] = link_name(var, pair_names)
                pair["variables"] = [var]
                axis_el = j.find("axis")
                axis = numbers(axis_el, "xyz", 3, [1, 0, 0]) if axis_el is not None else [
                    1.0, 0.0, 0.0]
                frame = axis_frame(axis, (axis_el or j).location)
                steps.extend(frame)
                upper_marker = as_transform(frame)
                self._limits(j, pair, var, drive)
                if j.find("mimic") is not None:
                    self.result.warn(f"joint {raw!r} mimics another joint: linkc imports it as "
                                     "an independent variable", j.find("mimic").location)
            lower = self.links[self._end(j, "parent")]
            upper = self.links[self._end(j, "child")]
            marker = as_transform(steps)
            pair["lower"] = {"link": lower, "marker": marker} if marker else lower
            pair["upper"] = {"link": upper, "marker": upper_marker} if upper_marker else upper
            if "limits" in pair:
                pair["limits"] = pair.pop("limits")
            pairs.append(pair)
        return pairs, drive

    def _limits(self, j: Element, pair: dict[str, Any], var: str, drive: dict) -> None:
        if j.get("type") == "continuous":
            return
        limit = j.find("limit")
        if limit is None:
            raise SchemaError(f"joint {j.get('name')!r}: a {j.get('type')} joint needs "
                              "<limit>", j.location)
        lo, hi = number(limit, "lower", 0.0), number(limit, "upper", 0.0)
        if lo > hi:
            raise SemanticError(f"joint {j.get('name')!r}: lower limit {lo:g} above the upper "
                                f"limit {hi:g}", limit.location)
        pair["limits"] = {var: [clean(lo), clean(hi)]}
        if not lo <= 0.0 <= hi:
            drive[var] = clean((lo + hi) / 2)

    # ------------------------------------------------------------------ visuals
    def _color(self, material: Element | None) -> list[float] | None:
        if material is None:
            return None
        color = material.find("color")
        if color is not None:
            rgba = numbers(color, "rgba", 4)
            if not all(0 <= c <= 1 for c in rgba):
                raise SemanticError(f"colour {rgba} outside 0..1", color.location)
            return rgba
        return self.materials.get(material.get("name") or "")

    def _visuals(self, link: Element) -> list[dict[str, Any]]:
        items = []
        for visual in link.findall("visual"):
            item = self._item(visual)
            if item is not None:
                items.append(item)
            else:
                where = visual.location
                fallback = [i for c in link.findall("collision")
                            if (i := self._item(c, quiet=True)) is not None]
                if fallback:
                    self.result.warn(f"link {link.get('name')!r}: a visual mesh of a type "
                                     f"linkc does not read ({', '.join(MESH_SUFFIXES)}); "
                                     "its collision geometry stands in", where)
                    for f in fallback:
                        color = self._color(visual.find("material"))
                        self._paint(f, color)
                    items.extend(fallback)
                else:
                    self.result.warn(f"link {link.get('name')!r}: a visual linkc cannot "
                                     "read is left out", where)
        return items

    def _paint(self, item: dict[str, Any], rgba: list[float] | None) -> None:
        if rgba is None:
            return
        item["color"] = [clean(c) for c in rgba[:3]]
        if rgba[3] < 1:
            item["opacity"] = clean(rgba[3])

    def _item(self, visual: Element, quiet: bool = False) -> dict[str, Any] | None:
        geometry = visual.find("geometry")
        if geometry is None or not geometry.children:
            raise SchemaError(f"<{visual.tag}> needs a <geometry>", visual.location)
        shape = geometry.children[0]
        item: dict[str, Any]
        if shape.tag == "box":
            item = {"box": {"size": [clean(v) for v in numbers(shape, "size", 3)]}}
        elif shape.tag == "cylinder":
            item = {"cylinder": {"radius": clean(number(shape, "radius")),
                                 "height": clean(number(shape, "length"))}}
        elif shape.tag == "sphere":
            item = {"sphere": {"radius": clean(number(shape, "radius"))}}
        elif shape.tag == "mesh":
            filename = shape.get("filename")
            if not filename:
                raise SchemaError("<mesh> needs a filename", shape.location)
            found = resolve_mesh(filename, self.folder, shape.location)
            if found.suffix.lower() not in MESH_SUFFIXES:
                return None
            item = {"mesh": mesh_reference(found, self.out, self.stem, self.result)}
            scale = numbers(shape, "scale", 3, [1, 1, 1])
            if scale != [1, 1, 1]:
                item["scale"] = [clean(s) for s in scale]
        else:
            if quiet:
                return None
            raise SourceError(f"unknown geometry <{shape.tag}> (URDF has box, cylinder, "
                              "sphere, mesh)", shape.location)
        origin = visual.find("origin")
        if origin is not None:
            steps = translate_rotate(numbers(origin, "xyz", 3, [0, 0, 0]),
                                     numbers(origin, "rpy", 3, [0, 0, 0]))
            if steps:
                item["transform"] = as_transform(steps)
        if visual.tag == "visual":
            self._paint(item, self._color(visual.find("material")))
        return item


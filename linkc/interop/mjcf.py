"""MJCF (MuJoCo) import: a body tree with loops closed by equalities, as a format v1
document.

The world body is the workbench ``world``; each body is a link of its name. A body's joints
(hinge -> rotational, slide -> translational, ball -> spherical; a free joint is refused)
become pairs named after them, in order, through intermediate links ``<body>__<joint>``
when a body has several; a body without joints is fixed to its parent. Joint markers carry
the joint's position and axis and its ``ref`` (the model is written at ``qpos = ref``, the
``drive:`` pose), so a joint variable is MuJoCo's ``qpos``. Equalities close the loops:
``connect`` -> a spherical pair (two connects ``N`` and ``N_axis`` on the same bodies, as
linkc writes a rotational cut -> a rotational pair ``N``), ``weld`` -> a fixed pair; joint
couplings are left out with a warning. Geoms become geometry (box, sphere, cylinder,
capsule as a cylinder and two spheres, meshes). ``<default>`` classes, ``<compiler
angle eulerseq meshdir assetdir autolimits>`` are honoured; ``<include>``, ``<frame>`` and
``<replicate>`` are refused. Lengths are metres.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from linkc.errors import SchemaError, SemanticError
from linkc.interop.document import (
    MESH_SUFFIXES,
    Imported,
    clean,
    link_name,
    mesh_reference,
    number,
    numbers,
    pair_names_taken,
    resolve_mesh,
    variable_name,
)
from linkc.interop.mjcf_frames import frame, fromto_frame, transform_text, z_to
from linkc.interop.xml_tree import Element, parse_xml_file

WORLD = "world"
_REFUSED = {"include": "<include> (merge the files first)",
            "frame": "<frame> elements", "replicate": "<replicate> elements"}


def import_mjcf(path: str | os.PathLike[str], output_folder: str | os.PathLike[str] = ".",
                stem: str = "model") -> Imported:
    """The format v1 document of the MJCF file at ``path`` (see the module docstring)."""
    return _Reader(parse_xml_file(path), Path(path), Path(output_folder), stem).run()


def _marker(t: np.ndarray) -> Any:
    return transform_text(t)


def _end(link: str, t: np.ndarray | None) -> Any:
    spec = None if t is None else _marker(t)
    return {"link": link, "marker": spec} if spec else link


class _Reader:
    def __init__(self, root: Element, path: Path, out: Path, stem: str) -> None:
        self.root, self.path, self.out, self.stem = root, path, out, stem
        self.folder = path.resolve().parent
        self.result = Imported({})
        self.pairs: list[dict[str, Any]] = []
        self.drive: dict[str, Any] = {}
        self.geometry: dict[str, list[dict[str, Any]]] = {}
        self.frames: dict[str, np.ndarray] = {WORLD: np.eye(4)}  # T_world_body at qpos0
        self.sites: dict[str, tuple[str, np.ndarray]] = {}
        self.links: set[str] = {WORLD}
        self.variables: set[str] = set()
        self.pair_names = pair_names_taken()
        self.defaults: dict[str, dict[str, dict[str, str]]] = {}
        self.parent_class: dict[str, str | None] = {}

    # ------------------------------------------------------------------ setup
    def run(self) -> Imported:
        if self.root.tag != "mujoco":
            raise SchemaError(f"an MJCF file has a <mujoco> root element, not "
                              f"<{self.root.tag}>", self.root.location)
        for el in self.root.iter():
            if el.tag in _REFUSED:
                raise SemanticError(f"linkc does not import {_REFUSED[el.tag]}", el.location)
        compiler = self.root.find("compiler") or Element("compiler", {}, self.root.location)
        self.angle = math.pi / 180 if compiler.get("angle", "degree") == "degree" else 1.0
        self.eulerseq = compiler.get("eulerseq", "xyz")
        self.autolimits = compiler.get("autolimits", "true") == "true"
        self.meshdir = self.folder / compiler.get("meshdir", compiler.get("assetdir", ""))
        for d in self.root.findall("default"):
            self._read_defaults(d, None)
        self.meshes = self._assets()
        world = self.root.find("worldbody")
        if world is None:
            raise SchemaError("the MJCF file has no <worldbody>", self.root.location)
        self._geoms(world, WORLD, None)
        self._sites(world, WORLD, None)
        for body in world.findall("body"):
            self._body(body, WORLD, None)
        self._equalities()
        if not self.pairs:
            raise SemanticError("the MJCF file has no body", world.location)
        doc: dict[str, Any] = {"linkc": 1, "name": link_name(self.root.get("model") or
                                                             "mujoco", set()),
                               "units": {"length": "m"}}
        ground = link_name("Ground", set(self.links))
        if ground != "Ground":
            doc["ground"] = ground
        doc["workbench"] = WORLD
        doc["pairs"] = self.pairs
        if self.drive:
            doc["drive"] = self.drive
        if self.geometry:
            doc["geometry"] = self.geometry
        self.result.document = doc
        return self.result

    def _read_defaults(self, el: Element, parent: str | None) -> None:
        name = el.get("class", "main")
        self.parent_class[name] = parent
        self.defaults[name] = {c.tag: dict(c.attrib) for c in el.children if c.tag != "default"}
        for child in el.findall("default"):
            self._read_defaults(child, name)

    def attrs(self, el: Element, childclass: str | None) -> dict[str, str]:
        """``el``'s attributes over its class's defaults (and their parents')."""
        cls = el.get("class") or childclass or "main"
        if el.get("class") and cls not in self.defaults:
            raise SemanticError(f"no default class {cls!r}", el.location)
        chain = []
        while cls is not None and cls in self.defaults:
            chain.append(self.defaults[cls].get(el.tag, {}))
            cls = self.parent_class.get(cls)
        merged: dict[str, str] = {}
        for layer in reversed(chain):
            merged.update(layer)
        merged.update(el.attrib)
        return merged

    def resolved(self, el: Element, childclass: str | None) -> Element:
        return Element(el.tag, self.attrs(el, childclass), el.location, el.children, el.text)

    def _assets(self) -> dict[str, tuple[str, list[float]] | None]:
        out: dict[str, tuple[str, list[float]] | None] = {}
        for asset in self.root.findall("asset"):
            for m in asset.findall("mesh"):
                m = self.resolved(m, None)
                file = m.get("file")
                name = m.get("name") or (Path(file).stem if file else None)
                if not file or not name:
                    out[name or ""] = None
                    continue
                found = resolve_mesh(file, self.meshdir, m.location)
                scale = numbers(m, "scale", 3, [1, 1, 1])
                out[name] = ((mesh_reference(found, self.out, self.stem, self.result), scale)
                             if found.suffix.lower() in MESH_SUFFIXES else None)
        return out

    # ------------------------------------------------------------------ bodies
    def _body(self, el: Element, parent: str, childclass: str | None) -> None:
        raw = el.get("name") or f"body{len(self.links)}"
        name = link_name(raw, self.links)
        childclass = el.get("childclass") or childclass
        t0 = frame(el, self.angle, self.eulerseq)
        self.frames[name] = self.frames[parent] @ t0
        joints = [self.resolved(j, childclass) for j in el.children
                  if j.tag in ("joint", "freejoint")]
        lower, lower_frame = parent, t0
        for k, j in enumerate(joints):
            upper = name if k == len(joints) - 1 else link_name(f"{name}__{j.get('name') or k}",
                                                                self.links)
            self._joint(j, name, lower, upper, lower_frame)
            lower, lower_frame = upper, np.eye(4)
        if not joints:
            self.pairs.append({"type": "fixed", "name": link_name(f"{name}_fixed",
                                                                  self.pair_names),
                               "lower": _end(parent, t0), "upper": name})
        self._geoms(el, name, childclass)
        self._sites(el, name, childclass)
        for child in el.findall("body"):
            self._body(child, name, childclass)

    def _joint(self, j: Element, body: str, lower: str, upper: str, before: np.ndarray
               ) -> None:
        kind = "free" if j.tag == "freejoint" else j.get("type", "hinge")
        if kind == "free":
            raise SemanticError(f"body {body!r}: a free joint has no linkc pair", j.location)
        if kind not in ("hinge", "slide", "ball"):
            raise SemanticError(f"body {body!r}: unknown joint type {kind!r} (MJCF: hinge, "
                                "slide, ball, free)", j.location)
        raw = j.get("name") or f"{body}_joint"
        var = variable_name(raw, self.variables)
        if var != raw:
            self.result.warn(f"joint {raw!r}: its variable is named {var!r} (a linkc name)",
                             j.location)
        axis_frame = np.eye(4)
        axis_frame[:3, 3] = numbers(j, "pos", 3, [0, 0, 0])
        if kind != "ball":
            axis = np.array(numbers(j, "axis", 3, [0, 0, 1]))
            if np.linalg.norm(axis) < 1e-12:
                raise SemanticError(f"joint {raw!r}: its axis has no direction", j.location)
            axis_frame[:3, :3] = z_to(axis)
        unit = self.angle if kind == "hinge" else 1.0
        ref = number(j, "ref", 0.0) * unit if kind != "ball" else 0.0
        shift = np.eye(4)
        if kind == "hinge":
            shift[:2, :2] = [[math.cos(-ref), -math.sin(-ref)], [math.sin(-ref), math.cos(-ref)]]
        elif kind == "slide":
            shift[2, 3] = -ref
        pair: dict[str, Any] = {
            "type": {"hinge": "rotational", "slide": "translational", "ball": "spherical"}[kind],
            "name": link_name(var, self.pair_names)}
        if kind == "ball":
            names = [variable_name(f"{var}_{k}", self.variables) for k in (1, 2, 3)]
            pair["variables"] = names
        else:
            pair["variables"] = [var]
            if ref:
                self.drive[var] = clean(ref)
            self._limits(j, pair, var, unit)
        pair["lower"] = _end(lower, before @ axis_frame @ shift)
        pair["upper"] = _end(upper, axis_frame)
        if "limits" in pair:
            pair["limits"] = pair.pop("limits")
        self.pairs.append(pair)

    def _limits(self, j: Element, pair: dict[str, Any], var: str, unit: float) -> None:
        limited = j.get("limited", "auto")
        if j.get("range") is None or limited == "false" or (limited == "auto"
                                                            and not self.autolimits):
            return
        lo, hi = (v * unit for v in numbers(j, "range", 2))
        if lo > hi:
            raise SemanticError(f"joint range {lo:g} > {hi:g}", j.location)
        pair["limits"] = {var: [clean(lo), clean(hi)]}

    # ------------------------------------------------------------------ geoms, sites
    def _sites(self, el: Element, body: str, childclass: str | None) -> None:
        for s in el.findall("site"):
            s = self.resolved(s, childclass)
            if s.get("name"):
                self.sites[s.get("name")] = (body, frame(s, self.angle, self.eulerseq))

    def _geoms(self, el: Element, body: str, childclass: str | None) -> None:
        for g in el.findall("geom"):
            g = self.resolved(g, childclass)
            items = self._geom(g)
            if items:
                self.geometry.setdefault(body, []).extend(items)

    def _geom(self, g: Element) -> list[dict[str, Any]]:
        kind = g.get("type", "sphere")
        size = [float(v) for v in (g.get("size") or "").split()]
        place = frame(g, self.angle, self.eulerseq)
        length = None
        if g.get("fromto") is not None and kind in ("capsule", "cylinder"):
            place, length = fromto_frame(numbers(g, "fromto", 6))
        color = self._color(g)
        if kind == "box" and len(size) >= 3:
            items = [{"box": {"size": [clean(2 * s) for s in size[:3]]}}]
        elif kind == "sphere" and size:
            items = [{"sphere": {"radius": clean(size[0])}}]
        elif kind in ("cylinder", "capsule") and size:
            half = length / 2 if length is not None else size[1] if len(size) > 1 else 0.0
            items = [{"cylinder": {"radius": clean(size[0]), "height": clean(2 * half)}}]
            if kind == "capsule":
                for z in (-half, half):
                    end = np.eye(4)
                    end[2, 3] = z
                    items.append({"sphere": {"radius": clean(size[0])},
                                  "transform": transform_text(place @ end)})
        elif kind == "mesh" and self.meshes.get(g.get("mesh", "")):
            file, scale = self.meshes[g.get("mesh")]
            items = [{"mesh": file}]
            if scale != [1, 1, 1]:
                items[0]["scale"] = [clean(s) for s in scale]
        else:
            self.result.warn(f"a {kind} geom linkc does not draw is left out", g.location)
            return []
        spec = transform_text(place)
        for item in items:
            if "transform" not in item and spec:
                item["transform"] = spec
            elif "transform" in item and item["transform"] is None:
                del item["transform"]
            if color is not None:
                item["color"] = [clean(c) for c in color[:3]]
                if color[3] < 1:
                    item["opacity"] = clean(color[3])
        return items

    def _color(self, g: Element) -> list[float] | None:
        if g.get("rgba") is not None:
            return numbers(g, "rgba", 4)
        name = g.get("material")
        for asset in self.root.findall("asset"):
            for m in asset.findall("material"):
                if m.get("name") == name and m.get("rgba") is not None:
                    return numbers(m, "rgba", 4)
        return None

    # ------------------------------------------------------------------ loops
    def _point(self, eq: Element, side: int) -> tuple[str, np.ndarray]:
        """(body, frame in it) of one side of an equality: a site, or body/anchor."""
        site = eq.get(f"site{side}")
        if site is not None:
            if site not in self.sites:
                raise SemanticError(f"no site named {site!r}", eq.location)
            return self.sites[site]
        b1 = eq.get("body1")
        if b1 is None:
            raise SchemaError(f"<{eq.tag}> needs site1/site2 or body1", eq.location)
        anchor = np.eye(4)
        anchor[:3, 3] = numbers(eq, "anchor", 3, [0, 0, 0])
        if side == 1:
            return self._body_name(b1, eq), anchor
        b2 = self._body_name(eq.get("body2", WORLD), eq)
        world = self.frames[self._body_name(b1, eq)] @ anchor
        return b2, np.linalg.inv(self.frames[b2]) @ world

    def _body_name(self, raw: str, eq: Element) -> str:
        if raw not in self.frames:
            raise SemanticError(f"no body named {raw!r}", eq.location)
        return raw

    def _equalities(self) -> None:
        eqs = [e for section in self.root.findall("equality") for e in section.children]
        names = {e.get("name") for e in eqs if e.tag == "connect"}
        for k, eq in enumerate(eqs):
            name = eq.get("name") or f"{eq.tag}{k}"
            if eq.tag == "connect" and name.endswith("_axis") and name[:-5] in names:
                continue  # the second point of a rotational cut, read with its first
            if eq.tag not in ("connect", "weld"):
                self.result.warn(f"a {eq.tag} equality is left out (linkc closes loops with "
                                 "connect and weld)", eq.location)
                continue
            (b1, f1), (b2, f2) = self._point(eq, 1), self._point(eq, 2)
            pair: dict[str, Any] = {"name": link_name(name, self.pair_names)}
            axis = next((e for e in eqs if e.tag == "connect"
                         and e.get("name") == f"{name}_axis"), None)
            if eq.tag == "weld":
                pair.update(type="fixed")
                if eq.get("site1") is None and eq.get("relpose") is not None:
                    rel = numbers(eq, "relpose", 7)
                    f1 = f1 @ frame(Element("weld", {"pos": " ".join(map(str, rel[:3])),
                                                     "quat": " ".join(map(str, rel[3:]))},
                                            eq.location), 1.0, "xyz")
                elif eq.get("site1") is None:
                    f2 = np.linalg.inv(self.frames[b2]) @ self.frames[b1]
            elif axis is not None:
                (_, a1), (_, a2) = self._point(axis, 1), self._point(axis, 2)
                f1 = self._axis_marker(f1, a1)
                f2 = self._axis_marker(f2, a2)
                pair.update(type="rotational", variables=[variable_name(name, self.variables)])
            else:
                f1, f2 = _origin_only(f1), _origin_only(f2)
                pair.update(type="spherical", variables=[
                    variable_name(f"{name}_{i}", self.variables) for i in (1, 2, 3)])
            pair["lower"], pair["upper"] = _end(b1, f1), _end(b2, f2)
            self.pairs.append(pair)

    @staticmethod
    def _axis_marker(origin: np.ndarray, tip: np.ndarray) -> np.ndarray:
        t = np.eye(4)
        t[:3, 3] = origin[:3, 3]
        t[:3, :3] = _frame_from_z(tip[:3, 3] - origin[:3, 3])
        return t


def _origin_only(t: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = t[:3, 3]
    return out


def _frame_from_z(z: np.ndarray) -> np.ndarray:
    """linkc's ``{origin, z}`` frame: x = normalize(e_z x z), or e_x when z is along e_z."""
    z = z / np.linalg.norm(z)
    x = np.cross([0.0, 0.0, 1.0], z)
    x = x / np.linalg.norm(x) if np.linalg.norm(x) > 1e-12 else np.array([1.0, 0.0, 0.0])
    return np.column_stack([x, np.cross(z, x), z])

"""VRML97 export of a :class:`~linkc.export.scene.Scene` (pose or animation).

The world is in model length units (as LinkageDesigner wrote it). A single frame is a
static pose; more frames animate every moving link with one ``TimeSensor`` and, per link,
one ``PositionInterpolator`` and one ``OrientationInterpolator``. Orientation keys are
inserted so that consecutive key orientations differ by at most ``MAX_ORIENTATION_STEP``
(< pi), so viewers never flip the interpolation to the other way round. The text is
deterministic: definition order, ``%.6g`` numbers, no dates. The world is lit by the
viewer's headlight and a sun (a ``DirectionalLight`` from above, :data:`SUN_DIRECTION`);
surfaces have a soft specular highlight; the first viewpoint frames the whole motion.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from linkc.export.atomic import write_text_atomic
from linkc.export.scene import AXIS_COLORS, Scene, Shape, has_geometry

if TYPE_CHECKING:  # pragma: no cover - typing only
    from numpy import ndarray

    from linkc.export.registry import ExportRequest

#: Largest rotation between consecutive orientation keys (radians); below pi.
MAX_ORIENTATION_STEP = math.pi / 2
#: Default vertical field of view of viewpoints (radians).
FIELD_OF_VIEW = math.pi / 4
#: Automatic sizes, as fractions of the scene's bounding radius.
AUTO_TEXT_FRACTION = 0.05
AUTO_MARKER_FRACTION = 0.1
#: Direction the sun shines in (Ground frame, as the glTF export's).
SUN_DIRECTION = (0.35, 0.55, -1.0)


@dataclass(frozen=True)
class Viewpoint:
    """A named camera: at ``position`` looking at ``target`` with ``up`` (model units)."""

    position: tuple[float, float, float]
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    description: str = "User"
    field_of_view: float = FIELD_OF_VIEW


def fmt(x: float) -> str:
    """One number as VRML text: ``%.6g`` without negative zero or rounding noise."""
    if abs(x) < 1e-12:
        return "0"
    text = f"{x:.6g}"
    return "0" if text in ("-0", "0") else text


def _cleaned(values: ndarray) -> list:
    """``values`` as Python floats, with what :func:`fmt` writes as 0 made +0.0 (so that
    ``%.6g`` of each is its :func:`fmt`, without a call per number)."""
    import numpy as np

    v = np.asarray(values, dtype=float)
    return (np.where(np.abs(v) < 1e-12, 0.0, v) + 0.0).tolist()


def _numbers(values: ndarray) -> str:
    import numpy as np

    flat = _cleaned(np.ravel(values))
    return " ".join(["%.6g"] * len(flat)) % tuple(flat)


def _rows(values: ndarray, per_line: int = 1, indent: str = "") -> str:
    """Rows of a 2D array as ``a b c, d e f, ...`` with ``per_line`` rows per line."""
    import numpy as np

    cleaned = _cleaned(values)
    row = " ".join(["%.6g"] * (np.shape(values)[1] if len(cleaned) else 0))
    rows = [row % tuple(r) for r in cleaned]
    lines = [", ".join(rows[i : i + per_line]) for i in range(0, len(rows), per_line)]
    return (",\n" + indent).join(lines)


def vrml_string(text: str) -> str:
    """A quoted VRML SFString (backslash and quote escaped, control characters dropped)."""
    clean = "".join(c for c in text if c >= " " and c != "\x7f")
    return '"' + clean.replace("\\", "\\\\").replace('"', '\\"') + '"'


_ID_BAD = re.compile(r"[^A-Za-z0-9_]")


#: the DEF names of the animation: the clock, and the interpolators of a link ``<id>``
CLOCK = "Clock"
INTERPOLATOR_SUFFIXES = ("_Position", "_Orientation")


def def_names(names: Sequence[str], prefix: str = "", used: set[str] | None = None,
              suffixes: Sequence[str] = ()) -> list[str]:
    """Valid VRML DEF identifiers for ``names`` (same order), unique among themselves and
    ``used`` (which they join, each with its ``suffixes`` forms: the names derived from it)."""
    used = set() if used is None else used
    result = []
    for name in names:
        base = prefix + _ID_BAD.sub("_", name)
        if not base or base[0].isdigit():
            base = "N_" + base
        candidate, n = base, 2
        while any(candidate + s in used for s in ("", *suffixes)):
            candidate, n = f"{base}_{n}", n + 1
        used.update(candidate + s for s in ("", *suffixes))
        result.append(candidate)
    return result


def scene_bounds(scene: Scene) -> tuple[ndarray, ndarray]:
    """(lower, upper) corners of the box holding every shape over every frame (Ground)."""
    import numpy as np

    poses = np.asarray(scene.poses, dtype=float)
    chunks = []
    for i, link in enumerate(scene.links):
        local = [np.zeros((1, 3))]
        for shape in link.shapes:
            if shape.kind == "mesh" and shape.mesh is not None:
                lo, hi = shape.mesh.bounds
                local.append(np.array([[x, y, z] for x in (lo[0], hi[0])
                                       for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]))
            elif shape.points is not None and (shape.kind == "polyline" or shape.size > 0):
                local.append(np.asarray(shape.points, dtype=float))
            elif shape.points is not None:
                local.append(np.asarray(shape.points, dtype=float)[:1])
        pts = np.vstack(local)
        world = np.einsum("fij,kj->fki", poses[:, i, :3, :3], pts) + poses[:, i, None, :3, 3]
        chunks.append(world.reshape(-1, 3))
    for trace in scene.traces:
        chunks.append(np.asarray(trace.points, dtype=float))
    if not chunks:
        return np.zeros(3), np.zeros(3)
    allpts = np.vstack(chunks)
    return allpts.min(axis=0), allpts.max(axis=0)


def default_viewpoints(scene: Scene) -> list[Viewpoint]:
    """Viewpoints framing the whole motion: a top (xy) view first for a flat mechanism,
    else an isometric view first; then the others."""
    import numpy as np

    lo, hi = scene_bounds(scene)
    center = 0.5 * (lo + hi)
    extent = hi - lo
    radius = max(0.5 * float(np.linalg.norm(extent)), 1e-6)
    distance = 1.1 * radius / math.sin(0.5 * FIELD_OF_VIEW)
    c = tuple(float(v) for v in center)

    def at(direction: tuple[float, float, float], up: tuple[float, float, float], name: str):
        d = np.asarray(direction, float)
        eye = center + distance * d / np.linalg.norm(d)
        return Viewpoint(tuple(float(v) for v in eye), c, up, name)

    top = at((0, 0, 1), (0, 1, 0), "Top (xy)")
    iso = at((1, -1, 1), (0, 0, 1), "Isometric")
    front = at((0, -1, 0), (0, 0, 1), "Front (xz)")
    side = at((1, 0, 0), (0, 0, 1), "Side (yz)")
    flat = extent[2] <= 0.2 * max(float(extent.max()), 1e-12)
    return [top, iso, front, side] if flat else [iso, top, front, side]


def _viewpoint_node(vp: Viewpoint) -> str:
    import numpy as np

    from linkc.geometry.rotations import axis_angles, look_at, quaternions_from_matrices

    eye = np.asarray(vp.position, float)
    target = np.asarray(vp.target, float)
    if np.linalg.norm(target - eye) < 1e-12:
        target = eye - np.array([0.0, 0.0, 1.0])
    rot = look_at(eye, target, np.asarray(vp.up, float))
    aa = axis_angles(quaternions_from_matrices(rot[None]))[0]
    return (
        f"Viewpoint {{\n  position {_numbers(eye)}\n  orientation {_numbers(aa)}\n"
        f"  fieldOfView {fmt(vp.field_of_view)}\n  description {vrml_string(vp.description)}\n}}"
    )


class _Writer:
    """Builds the VRML text of one scene."""

    def __init__(self, scene: Scene) -> None:
        import numpy as np

        self.scene = scene
        lo, hi = scene_bounds(scene)
        self.radius = max(0.5 * float(np.linalg.norm(hi - lo)), 1e-6)
        self.parts: list[str] = []

    def _appearance(self, color: tuple[float, float, float], opacity: float, lines: bool) -> str:
        rgb = " ".join(fmt(c) for c in color)
        transparency = fmt(1.0 - opacity)
        if lines:
            mat = f"diffuseColor 0 0 0 emissiveColor {rgb} transparency {transparency}"
        else:
            mat = (f"diffuseColor {rgb} specularColor 0.25 0.25 0.25 shininess 0.3 "
                   f"transparency {transparency}")
        return f"appearance Appearance {{ material Material {{ {mat} }} }}"

    def shape(self, shape: Shape, indent: str) -> str:
        import numpy as np

        inner = indent + "  "
        if shape.kind == "mesh":
            mesh = shape.mesh
            faces = np.column_stack([mesh.faces, np.full(len(mesh.faces), -1)])
            return (
                f"{indent}Shape {{\n{inner}{self._appearance(shape.color, shape.opacity, False)}\n"
                f"{inner}geometry IndexedFaceSet {{\n{inner}  solid FALSE\n"
                f"{inner}  creaseAngle 0.5\n"
                f"{inner}  coord Coordinate {{ point [\n{inner}    "
                f"{_rows(np.asarray(mesh.vertices), 4, inner + '    ')}\n{inner}  ] }}\n"
                f"{inner}  coordIndex [\n{inner}    "
                f"{_index_rows(faces, 8, inner + '    ')}\n{inner}  ]\n"
                f"{inner}}}\n{indent}}}"
            )
        if shape.kind == "polyline":
            return self._lines(np.asarray(shape.points), shape.color, shape.opacity, indent)
        if shape.kind == "marker":
            pts = np.asarray(shape.points, dtype=float)
            if shape.size <= 0:  # automatic size: rescale the axes about the origin
                scale = AUTO_MARKER_FRACTION * self.radius
                pts = pts[:1] + (pts - pts[:1]) * scale
            colors = _rows(np.asarray(AXIS_COLORS), 3)
            return (
                f"{indent}Shape {{\n{inner}geometry IndexedLineSet {{\n"
                f"{inner}  coord Coordinate {{ point [ {_rows(pts, 4)} ] }}\n"
                f"{inner}  coordIndex [ 0 1 -1 0 2 -1 0 3 -1 ]\n"
                f"{inner}  colorPerVertex FALSE\n"
                f"{inner}  color Color {{ color [ {colors} ] }}\n"
                f"{inner}}}\n{indent}}}"
            )
        # text, facing the viewer
        size = shape.size if shape.size > 0 else AUTO_TEXT_FRACTION * self.radius
        anchor = np.asarray(shape.points, dtype=float)[0]
        return (
            f"{indent}Transform {{\n{inner}translation {_numbers(anchor)}\n"
            f"{inner}children Billboard {{\n{inner}  axisOfRotation 0 0 0\n"
            f"{inner}  children Shape {{\n"
            f"{inner}    {self._appearance(shape.color, shape.opacity, False)}\n"
            f"{inner}    geometry Text {{\n"
            f"{inner}      string [ {vrml_string(shape.text or '')} ]\n"
            f"{inner}      fontStyle FontStyle {{ size {fmt(size)} "
            f'justify [ "MIDDLE" "MIDDLE" ] }}\n'
            f"{inner}    }}\n{inner}  }}\n{inner}}}\n{indent}}}"
        )

    def _lines(self, points: ndarray, color, opacity: float, indent: str) -> str:
        inner = indent + "  "
        index = " ".join(str(i) for i in range(len(points)))
        return (
            f"{indent}Shape {{\n{inner}{self._appearance(color, opacity, True)}\n"
            f"{inner}geometry IndexedLineSet {{\n"
            f"{inner}  coord Coordinate {{ point [\n{inner}    "
            f"{_rows(points, 4, inner + '    ')}\n{inner}  ] }}\n"
            f"{inner}  coordIndex [ {index} -1 ]\n{inner}}}\n{indent}}}"
        )


def _index_rows(values: ndarray, per_line: int, indent: str) -> str:
    rows = [" ".join(str(int(v)) for v in row) for row in values]
    lines = [" ".join(rows[i : i + per_line]) for i in range(0, len(rows), per_line)]
    return ("\n" + indent).join(lines)


def orientation_keys(
    fractions: ndarray, quaternions: ndarray, max_step: float = MAX_ORIENTATION_STEP
) -> tuple[ndarray, ndarray]:
    """Keys and xyzw quaternions with keys inserted (slerp) wherever consecutive
    orientations differ by more than ``max_step`` radians."""
    import numpy as np

    from linkc.geometry.rotations import angle_between, continuous_signs, slerp

    q = continuous_signs(quaternions)
    fractions = np.asarray(fractions, dtype=float)
    wide = [k for k in np.flatnonzero(_steps(q) > max_step) + 1
            if math.ceil(angle_between(q[k - 1], q[k]) / max_step - 1e-9) > 1]
    if not wide:
        return fractions.copy(), q
    keys, values, start = [fractions[:1]], [q[:1]], 1
    for k in wide:
        keys.append(fractions[start:k])
        values.append(q[start:k])
        pieces = math.ceil(angle_between(q[k - 1], q[k]) / max_step - 1e-9)
        for j in range(1, pieces):
            t = j / pieces
            keys.append([float(fractions[k - 1] + t * (fractions[k] - fractions[k - 1]))])
            values.append(slerp(q[k - 1], q[k], t)[None])
        start = k
    keys.append(fractions[start:])
    values.append(q[start:])
    return np.concatenate(keys), continuous_signs(np.vstack(values))


def _steps(q: ndarray) -> ndarray:
    """(N-1,) rotation angles between consecutive unit quaternions, slightly overestimated
    (a filter: the exact angle decides)."""
    import numpy as np

    d = np.minimum(1.0, np.abs(np.einsum("ij,ij->i", q[1:], q[:-1])))
    return 2.0 * np.arccos(d) * (1.0 + 1e-9) + 1e-12


def _interpolators(scene: Scene, poses, ids: list[str], moving: list[int]) -> list[str]:
    """The clock, a position and an orientation interpolator per moving link, and the
    routes between them."""
    import numpy as np

    from linkc.geometry.rotations import axis_angles, continuous_signs, quaternions_from_matrices

    fractions = np.clip(np.asarray(scene.times, float) / scene.cycle_time, 0.0, 1.0)
    out = [f"DEF {CLOCK} TimeSensor {{ cycleInterval {fmt(scene.cycle_time)} "
           f"loop {'TRUE' if scene.loop else 'FALSE'} }}"]
    routes = []
    for i in moving:
        name = ids[i]
        translations = poses[:, i, :3, 3]
        out.append(
            f"DEF {name}_Position PositionInterpolator {{\n"
            f"  key [ {_numbers(fractions)} ]\n"
            f"  keyValue [\n    {_rows(translations, 4, '    ')}\n  ]\n}}"
        )
        quats = continuous_signs(quaternions_from_matrices(poses[:, i, :3, :3]))
        keys, values = orientation_keys(fractions, quats)
        out.append(
            f"DEF {name}_Orientation OrientationInterpolator {{\n"
            f"  key [ {_numbers(keys)} ]\n"
            f"  keyValue [\n    {_rows(axis_angles(values), 4, '    ')}\n  ]\n}}"
        )
        routes += [
            f"ROUTE {CLOCK}.fraction_changed TO {name}_Position.set_fraction",
            f"ROUTE {CLOCK}.fraction_changed TO {name}_Orientation.set_fraction",
            f"ROUTE {name}_Position.value_changed TO {name}.set_translation",
            f"ROUTE {name}_Orientation.value_changed TO {name}.set_rotation",
        ]
    return out + routes


def vrml_text(scene: Scene, *, viewpoint: Viewpoint | Sequence[Viewpoint] | None = None) -> str:
    """The VRML97 text of ``scene``; ``viewpoint`` (one or several) comes before the
    default viewpoints and is the one bound at start."""
    import numpy as np

    from linkc.geometry import default_shapes
    from linkc.geometry.rotations import axis_angles, quaternions_from_matrices

    scene.check()
    w = _Writer(scene)
    poses = np.asarray(scene.poses, dtype=float)
    frames = scene.frame_count
    out: list[str] = [
        "#VRML V2.0 utf8",
        f"# {scene.name}: written by linkc; lengths in {scene.length_unit}",
        "",
        "WorldInfo {",
        f"  title {vrml_string(scene.name)}",
        f'  info [ "written by linkc" {vrml_string("length unit: " + scene.length_unit)} '
        f"{vrml_string(f'frames: {frames}')} ]",
        "}",
        f'NavigationInfo {{ type [ "EXAMINE" "ANY" ] headlight TRUE '
        f"avatarSize [ {fmt(0.01 * w.radius)} {fmt(0.016 * w.radius)} "
        f"{fmt(0.0075 * w.radius)} ] speed {fmt(0.2 * w.radius)} }}",
        "Background { skyColor [ 1 1 1 ] }",
        f"DirectionalLight {{ direction {_numbers(np.asarray(SUN_DIRECTION))} "
        "intensity 0.7 ambientIntensity 0.25 }",
    ]
    user: list[Viewpoint] = []
    if isinstance(viewpoint, Viewpoint):
        user = [viewpoint]
    elif viewpoint is not None:
        user = list(viewpoint)
    for vp in user + default_viewpoints(scene):
        out.append(_viewpoint_node(vp))

    used = {CLOCK}  # one namespace: links, their interpolators, traces and the clock
    ids = def_names([link.name for link in scene.links], used=used,
                    suffixes=INTERPOLATOR_SUFFIXES)
    moving = set(scene.moving_links())
    for i, link in enumerate(scene.links):
        shapes = list(link.shapes)
        if not has_geometry(link):
            shapes = [s for s in default_shapes(link.name) if s.kind == "text"] + shapes
        pose = poses[0, i]
        aa = axis_angles(quaternions_from_matrices(pose[None, :3, :3]))[0]
        children = ",\n".join(w.shape(s, "    ") for s in shapes)
        out.append(
            f"# link {link.name}\nDEF {ids[i]} Transform {{\n"
            f"  translation {_numbers(pose[:3, 3])}\n  rotation {_numbers(aa)}\n"
            f"  children [\n{children}\n  ]\n}}"
        )

    trace_ids = def_names([t.name for t in scene.traces], "Trace_", used)
    for tid, trace in zip(trace_ids, scene.traces, strict=True):
        out.append(f"# trace {trace.name}\nDEF {tid} Group {{ children [\n"
                   f"{w._lines(np.asarray(trace.points, float), trace.color, 1.0, '  ')}\n] }}")

    if frames > 1 and moving:
        out.extend(_interpolators(scene, poses, ids, sorted(moving)))
    return "\n".join(out) + "\n"


def write_vrml(
    scene: Scene,
    path: str | Path,
    *,
    viewpoint: Viewpoint | Sequence[Viewpoint] | None = None,
) -> None:
    """Write ``scene`` as a VRML97 file at ``path`` (atomically)."""
    write_text_atomic(path, vrml_text(scene, viewpoint=viewpoint))


def render(request: ExportRequest, path: Path) -> str:
    """The registry's VRML97 renderer: the request's scene with its viewpoints."""
    return vrml_text(request.scene, viewpoint=list(request.viewpoints) or None)

"""glTF 2.0 export of a :class:`~linkc.export.scene.Scene` (``.glb`` or ``.gltf``).

Layout: one root node named after the scene turns linkc's z-up Ground frame into glTF's
y-up frame (-90 deg about x); under it, one node per link (``T_ground_link`` as translation
and xyzw rotation, one mesh with a primitive per shape) and one node per trace. For more
than one frame, one animation has a LINEAR translation and rotation sampler per moving
link, times in seconds. Lengths are converted to metres. Text shapes are not exported
(glTF has no text); links without any shape get a small axis triad. Surfaces are shaded
(PBR, slightly rough), lines unlit (``KHR_materials_unlit``); the root also holds a sun
(a ``KHR_lights_punctual`` directional light from above and behind the default view) and
a perspective camera framing the whole motion (the VRML export's first default
viewpoint). Output bytes depend only on the scene.
"""

from __future__ import annotations

import base64
import math
from pathlib import Path
from typing import TYPE_CHECKING

from linkc.errors import ArgumentError, Location
from linkc.export.atomic import write_bytes_atomic, write_text_atomic
from linkc.export.scene import AXIS_COLORS, Scene, Shape

if TYPE_CHECKING:  # pragma: no cover - typing only
    import pygltflib
    from numpy import ndarray

    from linkc.export.registry import ExportRequest

#: Rotation of the root node: Ground z-up to glTF y-up (-90 deg about x), xyzw.
Z_UP_TO_Y_UP = (-math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))
#: Automatic marker size as a fraction of the scene's bounding radius.
AUTO_MARKER_FRACTION = 0.1
#: Direction the sun shines in (Ground frame, from above, behind the viewer's left).
SUN_DIRECTION = (0.35, 0.55, -1.0)
#: Intensity of the sun (lux, KHR_lights_punctual).
SUN_INTENSITY = 3.0
LIGHTS = "KHR_lights_punctual"
UNLIT = "KHR_materials_unlit"

_FLOAT, _USHORT, _UINT = 5126, 5123, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_LINES, _LINE_STRIP, _TRIANGLES = 1, 3, 4


def srgb_to_linear(c: float) -> float:
    """One sRGB colour component (0..1) in linear light, as glTF factors are."""
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


class _Builder:
    """Accumulates the binary buffer, accessors and materials of one glTF asset."""

    def __init__(self) -> None:
        import pygltflib

        self.g = pygltflib
        self.blob = bytearray()
        self.views: list[pygltflib.BufferView] = []
        self.accessors: list[pygltflib.Accessor] = []
        self.materials: list[pygltflib.Material] = []
        self._material_index: dict[tuple, int] = {}
        self.used: set[str] = set()  # extensions used

    def accessor(
        self, data: ndarray, kind: str, target: int | None = None, minmax: bool = False
    ) -> int:
        """Append ``data`` (float32 or integer indices) and return its accessor index."""
        import numpy as np

        if kind == "SCALAR" and data.dtype.kind in "ui":
            ctype = _USHORT if int(data.max(initial=0)) < 65535 else _UINT
            arr = data.astype(np.uint16 if ctype == _USHORT else np.uint32)
        else:
            ctype = _FLOAT
            arr = np.ascontiguousarray(data, dtype="<f4")
        raw = arr.tobytes()
        offset = len(self.blob)
        self.blob += raw
        self.blob += b"\x00" * (-len(self.blob) % 4)
        self.views.append(
            self.g.BufferView(buffer=0, byteOffset=offset, byteLength=len(raw), target=target)
        )
        count = arr.shape[0] if arr.ndim > 0 else 1
        acc = self.g.Accessor(
            bufferView=len(self.views) - 1, componentType=ctype, count=int(count), type=kind
        )
        if minmax:
            flat = arr.reshape(count, -1)
            acc.min = [_json_number(v) for v in flat.min(axis=0)]
            acc.max = [_json_number(v) for v in flat.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def material(self, color: tuple[float, float, float], opacity: float, unlit: bool) -> int:
        """Index of a (deduplicated) material of sRGB ``color`` and ``opacity``."""
        key = (tuple(round(c, 9) for c in color), round(opacity, 9), unlit)
        if key in self._material_index:
            return self._material_index[key]
        rgba = [_json_number(srgb_to_linear(c)) for c in color] + [_json_number(opacity)]
        mat = self.g.Material(
            name=f"material_{len(self.materials)}",
            pbrMetallicRoughness=self.g.PbrMetallicRoughness(
                baseColorFactor=rgba, metallicFactor=0.0 if unlit else 0.1,
                roughnessFactor=1.0 if unlit else 0.55,
            ),
            doubleSided=True,
            alphaMode="BLEND" if opacity < 1.0 else "OPAQUE",
        )
        if unlit:
            mat.extensions = {UNLIT: {}}
            self.used.add(UNLIT)
        self.materials.append(mat)
        self._material_index[key] = len(self.materials) - 1
        return len(self.materials) - 1


def _json_number(v: float) -> float:
    """A float for JSON: float32 values kept exactly, negative zero dropped."""
    x = float(v)
    return 0.0 if x == 0.0 else x


def _mesh_primitive(b: _Builder, shape: Shape, metres: float) -> pygltflib.Primitive:
    import numpy as np

    mesh = shape.mesh
    positions = np.asarray(mesh.vertices, dtype=float) * metres
    normals = np.array(mesh.vertex_normals, dtype=float)
    length = np.linalg.norm(normals, axis=1)
    bad = ~np.isfinite(length) | (length < 1e-9)
    normals[bad] = [0.0, 0.0, 1.0]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    attrs = b.g.Attributes(
        POSITION=b.accessor(positions, "VEC3", _ARRAY_BUFFER, minmax=True),
        NORMAL=b.accessor(normals, "VEC3", _ARRAY_BUFFER),
    )
    indices = b.accessor(
        np.asarray(mesh.faces, dtype=np.int64).ravel(), "SCALAR", _ELEMENT_ARRAY_BUFFER
    )
    return b.g.Primitive(
        attributes=attrs,
        indices=indices,
        material=b.material(shape.color, shape.opacity, False),
        mode=_TRIANGLES,
    )


def _line_primitive(
    b: _Builder, points: ndarray, mode: int, color: tuple[float, float, float], opacity: float
) -> pygltflib.Primitive:
    attrs = b.g.Attributes(POSITION=b.accessor(points, "VEC3", _ARRAY_BUFFER, minmax=True))
    return b.g.Primitive(attributes=attrs, material=b.material(color, opacity, True), mode=mode)


def _link_primitives(
    b: _Builder, shapes: list[Shape], metres: float, auto_marker: float
) -> list[pygltflib.Primitive]:
    import numpy as np

    prims = []
    for shape in shapes:
        if shape.kind == "mesh":
            prims.append(_mesh_primitive(b, shape, metres))
        elif shape.kind == "polyline":
            pts = np.asarray(shape.points, dtype=float) * metres
            prims.append(_line_primitive(b, pts, _LINE_STRIP, shape.color, shape.opacity))
        elif shape.kind == "marker":
            pts = np.asarray(shape.points, dtype=float)
            if shape.size <= 0:
                pts = pts[:1] + (pts - pts[:1]) * auto_marker
            pts = pts * metres
            for axis, color in enumerate(AXIS_COLORS):
                segment = np.vstack([pts[0], pts[axis + 1]])
                prims.append(_line_primitive(b, segment, _LINES, color, 1.0))
        # text: glTF has no text primitive
    return prims


def _strictly_increasing(times: ndarray) -> ndarray:
    """Indices of the frames to keep so that float32 times strictly increase (last wins)."""
    import numpy as np

    t32 = np.asarray(times, dtype="<f4")
    keep = [len(t32) - 1]
    for k in range(len(t32) - 2, -1, -1):
        if t32[k] < t32[keep[-1]]:
            keep.append(k)
    return np.asarray(keep[::-1])


def build_gltf(scene: Scene) -> pygltflib.GLTF2:
    """The glTF asset of ``scene``, with its binary blob set (``buffers[0]`` has no uri)."""
    import numpy as np
    import pygltflib as g

    from linkc.export.vrml import scene_bounds
    from linkc.geometry import default_shapes
    from linkc.geometry.rotations import quaternions_from_matrices

    scene.check()
    metres = scene.metres_per_unit
    b = _Builder()
    poses = np.asarray(scene.poses, dtype=float)
    lo, hi = scene_bounds(scene)
    auto_marker = AUTO_MARKER_FRACTION * max(0.5 * float(np.linalg.norm(hi - lo)), 1e-6)

    nodes: list[g.Node] = [g.Node(name=scene.name, rotation=list(Z_UP_TO_Y_UP), children=[])]
    meshes: list[g.Mesh] = []
    link_nodes: list[int] = []
    for i, link in enumerate(scene.links):
        pose = poses[0, i]
        quat = quaternions_from_matrices(pose[None, :3, :3])[0]
        node = g.Node(
            name=link.name,
            translation=[_json_number(v) for v in np.float32(pose[:3, 3] * metres)],
            rotation=[_json_number(v) for v in np.float32(quat)],
        )
        prims = _link_primitives(b, list(link.shapes), metres, auto_marker)
        if not prims:  # no drawable geometry: a small axis triad at the LLRF origin
            defaults = [s for s in default_shapes(link.name) if s.kind == "marker"]
            prims = _link_primitives(b, defaults, metres, auto_marker)
        if prims:
            meshes.append(g.Mesh(name=link.name, primitives=prims))
            node.mesh = len(meshes) - 1
        nodes.append(node)
        link_nodes.append(len(nodes) - 1)
    for trace in scene.traces:
        pts = np.asarray(trace.points, dtype=float) * metres
        meshes.append(
            g.Mesh(name=f"trace {trace.name}",
                   primitives=[_line_primitive(b, pts, _LINE_STRIP, trace.color, 1.0)])
        )
        nodes.append(g.Node(name=f"trace {trace.name}", mesh=len(meshes) - 1))
    nodes += _sun_and_camera(scene, metres)
    nodes[0].children = list(range(1, len(nodes)))

    animations = _animations(b, scene, poses, link_nodes, metres)

    asset = g.GLTF2(
        asset=g.Asset(version="2.0", generator="linkc"),
        scene=0,
        scenes=[g.Scene(name=scene.name, nodes=[0])],
        nodes=nodes,
        meshes=meshes,
        materials=b.materials,
        accessors=b.accessors,
        bufferViews=b.views,
        buffers=[g.Buffer(byteLength=len(b.blob))],
        animations=animations,
        cameras=[_camera(scene)],
        extensionsUsed=sorted(b.used | {LIGHTS}),
        extensions={LIGHTS: {"lights": [{"type": "directional", "name": "sun",
                                         "color": [1.0, 1.0, 1.0],
                                         "intensity": SUN_INTENSITY}]}},
    )
    asset.set_binary_blob(bytes(b.blob))
    return asset


def _rotation_node(name: str, rotation: ndarray, position: ndarray) -> pygltflib.Node:
    """A node at ``position`` (metres) turned by the 3x3 ``rotation`` (xyzw quaternion)."""
    import numpy as np
    import pygltflib as g

    from linkc.geometry.rotations import quaternions_from_matrices

    quat = quaternions_from_matrices(np.asarray(rotation, float)[None])[0]
    return g.Node(name=name, rotation=[_json_number(v) for v in np.float32(quat)],
                  translation=[_json_number(v) for v in np.float32(position)])


def _sun_and_camera(scene: Scene, metres: float) -> list[pygltflib.Node]:
    """The sun's node (its -z shines along :data:`SUN_DIRECTION`) at the centre of the
    motion, and the camera's node at the first default viewpoint (Ground frame)."""
    import numpy as np

    from linkc.export.vrml import default_viewpoints
    from linkc.geometry.rotations import look_at

    view = default_viewpoints(scene)[0]
    target = np.asarray(view.target, float)
    shine = np.asarray(SUN_DIRECTION, float)
    sun = _rotation_node("sun", look_at(target - shine, target, np.array([0.0, 0.0, 1.0])),
                         target * metres)
    sun.extensions = {LIGHTS: {"light": 0}}
    eye = np.asarray(view.position, float)
    camera = _rotation_node("camera", look_at(eye, target, np.asarray(view.up, float)),
                            eye * metres)
    camera.camera = 0
    return [sun, camera]


def _camera(scene: Scene) -> pygltflib.Camera:
    """The perspective camera of the default viewpoint (its field of view; near and far
    planes about the scene's distance)."""
    import numpy as np
    import pygltflib as g

    from linkc.export.vrml import default_viewpoints

    view = default_viewpoints(scene)[0]
    distance = float(np.linalg.norm(np.asarray(view.position) - np.asarray(view.target)))
    distance = max(distance * scene.metres_per_unit, 1e-6)
    return g.Camera(type="perspective", name="default view", perspective=g.Perspective(
        yfov=_json_number(np.float32(view.field_of_view)),
        znear=_json_number(np.float32(distance / 100)),
        zfar=_json_number(np.float32(distance * 100))))


def _animations(b: _Builder, scene: Scene, poses, link_nodes: list[int], metres: float
                ) -> list[pygltflib.Animation]:
    """One linear animation of the moving links' translations and rotations (none for a
    single frame)."""
    import numpy as np
    import pygltflib as g

    from linkc.geometry.rotations import continuous_signs, quaternions_from_matrices

    moving = scene.moving_links()
    if scene.frame_count <= 1 or not moving:
        return []
    keep = _strictly_increasing(scene.times)
    times = np.asarray(scene.times, dtype=float)[keep]
    time_acc = b.accessor(times, "SCALAR", minmax=True)
    samplers: list[g.AnimationSampler] = []
    channels: list[g.AnimationChannel] = []
    for i in moving:
        translations = poses[keep, i, :3, 3] * metres
        quats = continuous_signs(quaternions_from_matrices(poses[keep, i, :3, :3]))
        for path, values in (("translation", translations), ("rotation", quats)):
            out = b.accessor(values, "VEC3" if path == "translation" else "VEC4")
            samplers.append(g.AnimationSampler(input=time_acc, output=out,
                                               interpolation="LINEAR"))
            channels.append(g.AnimationChannel(
                sampler=len(samplers) - 1,
                target=g.AnimationChannelTarget(node=link_nodes[i], path=path)))
    return [g.Animation(name="motion", samplers=samplers, channels=channels)]


def gltf_bytes(scene: Scene, binary: bool = True) -> bytes:
    """The ``.glb`` bytes (``binary``) or the ``.gltf`` JSON text (embedded base64 buffer)."""
    asset = build_gltf(scene)
    if binary:
        return b"".join(asset.save_to_bytes())
    blob = asset.binary_blob() or b""
    asset.buffers[0].uri = "data:application/octet-stream;base64," + base64.b64encode(
        blob
    ).decode("ascii")
    asset._glb_data = None
    return (asset.gltf_to_json(separators=(",", ":"), indent=None) + "\n").encode("utf-8")


def write_gltf(scene: Scene, path: str | Path) -> None:
    """Write ``scene`` to ``path`` (atomically): binary for ``.glb``, JSON for ``.gltf``."""
    target = Path(path)
    suffix = target.suffix.lower()
    if suffix == ".glb":
        write_bytes_atomic(target, gltf_bytes(scene, binary=True))
    elif suffix == ".gltf":
        write_text_atomic(target, gltf_bytes(scene, binary=False).decode("utf-8"))
    else:
        raise ArgumentError(
            f"glTF output must end in .glb or .gltf, got {target.name!r}", Location(str(target))
        )


def render(request: ExportRequest, path: Path) -> str | bytes:
    """The registry's glTF renderer: binary for ``.glb``, JSON text for ``.gltf``."""
    suffix = path.suffix.lower()
    if suffix not in (".glb", ".gltf"):
        raise ArgumentError(f"glTF output must end in .glb or .gltf, got {path.name!r}",
                            Location(str(path)))
    data = gltf_bytes(request.scene, binary=suffix == ".glb")
    return data if suffix == ".glb" else data.decode("utf-8")

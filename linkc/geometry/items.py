"""Resolved geometry items of a link turned into exporter shapes (LLRF, model units)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from linkc import budgets
from linkc.errors import Location, SchemaError, SemanticError, SourceError, quote
from linkc.geometry import primitives
from linkc.geometry.colors import parse_color
from linkc.geometry.numbers import (
    evaluate_number,
    evaluate_points,
    evaluate_transform,
    evaluate_vector,
)
from linkc.geometry.shapes import Shape

if TYPE_CHECKING:  # pragma: no cover - typing only
    from numpy import ndarray

    from linkc.compiler.resolved import GeometryItem
    from linkc.geometry.mesh import Mesh

MESH_SUFFIXES = (".stl", ".obj", ".ply", ".glb")

DEFAULT_SURFACE_COLOR = (0.8, 0.8, 0.8)
DEFAULT_LINE_COLOR = (0.0, 0.0, 0.0)
DEFAULT_TEXT_COLOR = (0.0, 0.0, 0.0)

Values = Mapping[str, float]


def marker_shape(size: float, transform: ndarray | None = None) -> Shape:
    """An x/y/z axis triad (drawn red, green, blue) of axis length ``size``.

    ``transform`` (4x4, in the LLRF) places the triad; ``size`` <= 0 means automatic.
    """
    import numpy as np

    s = size if size > 0 else 1.0
    local = np.array([[0, 0, 0, 1], [s, 0, 0, 1], [0, s, 0, 1], [0, 0, s, 1]], dtype=float)
    if transform is not None:
        local = local @ np.asarray(transform, dtype=float).T
    return Shape(kind="marker", points=local[:, :3].copy(), size=float(size))


def default_shapes(link_name: str) -> tuple[Shape, ...]:
    """The default visual of a link without geometry: its name as text (used by VRML)
    and a small axis triad (used by glTF), both of automatic size at the LLRF origin."""
    import numpy as np

    text = Shape(
        kind="text",
        points=np.zeros((1, 3)),
        text=link_name,
        color=DEFAULT_TEXT_COLOR,
        size=0.0,
    )
    return (text, marker_shape(0.0))


def build_shapes(items: Sequence[GeometryItem], values: Values,
                 budget: budgets.SceneBudget | None = None) -> tuple[Shape, ...]:
    """Shapes of a link's resolved geometry items, in its LLRF; ``values`` gives the numbers
    of the parameters their expressions use; ``budget`` counts the triangles of the whole
    scene (a new one for these items alone when not given)."""
    budget = budget if budget is not None else budgets.SceneBudget()
    return tuple(build_shape(item, values, budget) for item in items)


def build_shape(item: GeometryItem, values: Values,
                budget: budgets.SceneBudget | None = None) -> Shape:
    """The shape of one resolved geometry item (its primitive plus options; its triangles
    counted in ``budget``)."""
    location, kind, data = item.location, item.kind, item.data
    placement = evaluate_transform(data.get("transform", []), values, location)
    placement = placement @ _scale_matrix(data.get("scale", 1), values, location)
    opacity = 1.0
    if "opacity" in data:
        opacity = evaluate_number(data["opacity"], values, location, "opacity")
        if not 0.0 <= opacity <= 1.0:
            raise SemanticError(f"opacity must lie in 0..1, got {opacity:g}", location)
    tube = kind == "polyline" and isinstance(data[kind], Mapping) and "radius" in data[kind]
    line_like = kind == "marker" or (kind == "polyline" and not tube)
    default = DEFAULT_LINE_COLOR if line_like else DEFAULT_SURFACE_COLOR
    color = parse_color(data["color"], values, location) if "color" in data else default
    spec = data[kind]

    if kind == "marker":
        size = _sized(spec, ("size",), values, location, kind)["size"]
        return marker_shape(size, placement)
    if kind == "polyline" and not tube:
        points = _points_of(spec, values, location, kind, 2)
        return Shape(
            kind="polyline", points=_apply(placement, points), color=color, opacity=opacity
        )
    budget = budget if budget is not None else budgets.SceneBudget()
    mesh = _mesh_of(kind, spec, values, Path(item.base_dir), location, budget)
    budget.add(len(mesh.faces), location)
    mesh.apply_transform(placement)  # a mirror re-orients the faces
    return Shape(kind="mesh", mesh=mesh, color=color, opacity=opacity)


def _mesh_of(
    kind: str, spec: Any, values: Values, base_dir: Path, location: Location,
    budget: budgets.SceneBudget,
) -> Mesh:
    if kind == "link_shape":
        p = _sized(spec, ("length", "r1", "r2", "width"), values, location, kind,
                   zero_ok=("length",))
        return primitives.link_shape(p["length"], p["r1"], p["r2"], p["width"])
    if kind == "box":
        p = _fields(spec, ("size",), location, kind)
        size = evaluate_vector(p["size"], values, location, "box size")
        if min(size) <= 0:
            raise SemanticError(f"box size must be positive, got {size}", location)
        return primitives.box((size[0], size[1], size[2]))
    if kind == "cylinder":
        p = _sized(spec, ("radius", "height"), values, location, kind)
        return primitives.cylinder(p["radius"], p["height"])
    if kind == "sphere":
        p = _sized(spec, ("radius",), values, location, kind)
        return primitives.sphere(p["radius"])
    if kind == "polyline":  # with a radius: a tube
        raw = _fields(spec, ("points", "radius"), location, kind)
        points = evaluate_points(raw["points"], values, location, "polyline points", 2)
        radius = _sized({"radius": raw["radius"]}, ("radius",), values, location,
                        "polyline")["radius"]
        mesh = primitives.tube(points, radius)
        if mesh is None:
            raise SemanticError("polyline tube has no length (its points coincide)", location)
        return mesh
    if kind == "polygon":
        points = _points_of(spec, values, location, kind, 3)
        mesh = primitives.polygon(points)
        if mesh is None:
            raise SemanticError("polygon has no area (its points are collinear)", location)
        return mesh
    return load_mesh(spec, base_dir, location, budget)


def load_mesh(spec: Any, base_dir: Path, location: Location,
              budget: budgets.SceneBudget | None = None) -> Mesh:
    """Load an STL/OBJ/PLY/GLB file (path relative to ``base_dir``) as one mesh.

    The file is read only when it is a regular file within the size budget
    (:data:`linkc.budgets.MESH_BYTES`), and parsed only when the triangles its header
    declares fit the scene's ``budget``; every failure is a located error."""
    from linkc.files import NotRegularFile, read_regular

    if not isinstance(spec, str) or not spec.strip():
        raise SchemaError(f"mesh must be a file path, got {quote(spec)}", location)
    shown = quote(spec)
    try:
        path = (Path(base_dir) / spec).resolve()
    except (OSError, ValueError, RuntimeError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise SourceError(f"mesh {shown} cannot be used: {reason}", location) from None
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise SchemaError(
            f"mesh {shown}: unsupported file type (use {', '.join(MESH_SUFFIXES)})", location
        )
    budget = budget if budget is not None else budgets.SceneBudget()
    cached = budget.meshes.get(str(path))
    if cached is None:
        limit = budgets.MESH_BYTES.value
        try:
            data = read_regular(path, limit + 1)
        except NotRegularFile as exc:
            raise SourceError(f"mesh {shown} is {exc.kind}, not a regular file",
                              location) from None
        except (OSError, ValueError) as exc:
            reason = getattr(exc, "strerror", None) or str(exc)
            raise SourceError(f"mesh {shown}: cannot read it: {reason}", location) from None
        if len(data) > limit:
            raise SourceError(budgets.MESH_BYTES.exceeded(None, f"mesh {shown} is too large"),
                              location)
        declared = _declared_faces(data, suffix, shown, location)
        if declared is not None and declared > budget.remaining():
            raise SourceError(budgets.SCENE_FACES.exceeded(
                budget.faces + declared, f"the geometry has too many triangles with mesh {shown}"
                f" ({declared:,})"), location)
        cached = budget.meshes[str(path)] = _parse_mesh(data, suffix, shown, location)
    return cached.copy()


def _parse_mesh(data: bytes, suffix: str, shown: str, location: Location) -> Mesh:
    import io

    import numpy as np
    import trimesh

    try:
        loaded = trimesh.load(io.BytesIO(data), file_type=suffix[1:], force="mesh",
                              process=False)
    except ImportError:  # trimesh reaches for an optional text-encoding detector
        raise SourceError(f"mesh {shown} is not a valid {suffix[1:].upper()} file",
                          location) from None
    except Exception as exc:  # noqa: BLE001 - trimesh raises many types for bad files
        raise SourceError(f"mesh {shown}: cannot load it: {quote(exc, 120)}",
                          location) from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise SourceError(f"mesh {shown} contains no triangles", location)
    if not np.all(np.isfinite(loaded.vertices)):
        raise SourceError(f"mesh {shown} has non-finite vertices", location)
    from linkc.geometry.mesh import Mesh

    return Mesh(np.asarray(loaded.vertices, dtype=float),
                np.asarray(loaded.faces, dtype=np.int64))


def _declared_faces(data: bytes, suffix: str, shown: str, location: Location) -> int | None:
    """Triangles a mesh file declares before it is parsed (a lower bound for OBJ; None when
    the format does not say cheaply); malformed files are located errors."""
    import re

    if suffix == ".stl":
        if len(data) >= 84:
            count = int.from_bytes(data[80:84], "little")
            if 84 + 50 * count == len(data):
                return count  # binary STL
        if not _is_text(data) or not data.lstrip()[:5].lower() == b"solid":
            raise SourceError(f"mesh {shown} is not a valid STL file (neither binary STL, "
                              "whose size must match its triangle count, nor ASCII STL)",
                              location)
        return data.count(b"endfacet")
    if suffix == ".obj":
        if not _is_text(data):
            raise SourceError(f"mesh {shown} is not a valid OBJ file (not UTF-8 text)",
                              location)
        return data.count(b"\nf ") + int(data.startswith(b"f "))
    if suffix == ".ply":
        header = data[: data.find(b"end_header")] if b"end_header" in data[:65536] else b""
        if not data.startswith(b"ply") or not header:
            raise SourceError(f"mesh {shown} is not a valid PLY file", location)
        match = re.search(rb"element\s+face\s+([0-9]{1,18})", header)
        return int(match.group(1)) if match else None
    if not data.startswith(b"glTF"):
        raise SourceError(f"mesh {shown} is not a valid GLB file", location)
    return None


def _is_text(data: bytes) -> bool:
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        return False
    return b"\0" not in data


def _fields(spec: Any, names: tuple[str, ...], location: Location, kind: str) -> dict:
    if not isinstance(spec, Mapping):
        raise SchemaError(f"{kind} must be a mapping with {', '.join(names)}", location)
    missing = [n for n in names if n not in spec]
    extra = sorted(str(k) for k in spec if k not in names)
    if missing:
        raise SchemaError(f"{kind} is missing {missing[0]!r}", location)
    if extra:
        raise SchemaError(f"{kind} has unknown key {extra[0]!r}", location)
    return dict(spec)


def _sized(
    spec: Any,
    names: tuple[str, ...],
    values: Values,
    location: Location,
    kind: str,
    zero_ok: tuple[str, ...] = (),
) -> dict[str, float]:
    """Evaluate the named sizes of a primitive; each must be positive (or >= 0)."""
    raw = _fields(spec, names, location, kind)
    result = {}
    for name in names:
        number = evaluate_number(raw[name], values, location, f"{kind} {name}")
        if number < 0 or (number == 0 and name not in zero_ok):
            raise SemanticError(f"{kind} {name} must be positive, got {number:g}", location)
        result[name] = number
    return result


def _points_of(spec: Any, values: Values, location: Location, kind: str, minimum: int):
    """Points of a polygon/polyline: ``{points: [...]}`` or the list itself."""
    raw = _fields(spec, ("points",), location, kind)["points"] if isinstance(
        spec, Mapping
    ) else spec
    return evaluate_points(raw, values, location, f"{kind} points", minimum)


def _scale_matrix(spec: Any, values: Values, location: Location) -> ndarray:
    import numpy as np

    if isinstance(spec, list | tuple):
        factors = evaluate_vector(spec, values, location, "scale")
    else:
        factors = [evaluate_number(spec, values, location, "scale")] * 3
    if any(f == 0 for f in factors):
        raise SemanticError("scale factors must not be zero", location)
    return np.diag(factors + [1.0])


def _apply(matrix: ndarray, points: ndarray) -> ndarray:
    import numpy as np

    homogeneous = np.column_stack([points, np.ones(len(points))])
    return (homogeneous @ np.asarray(matrix).T)[:, :3].copy()

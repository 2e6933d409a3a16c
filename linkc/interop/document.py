"""Building format v1 documents from robot descriptions: numbers and names read from XML
attributes (each failure located), transforms in the model file's vocabulary, mesh paths,
and the YAML text of the result.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from linkc.errors import Diagnostic, Location, SchemaError, SemanticError, SourceError
from linkc.interop.xml_tree import Element

#: mesh file types linkc reads (linkc.geometry loads them)
MESH_SUFFIXES = (".stl", ".obj", ".ply", ".glb")
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_LINK = re.compile(r"[A-Za-z_][A-Za-z0-9_.\-]*")
_MAX_NAME = 100


@dataclass
class Imported:
    """An imported model: the format v1 ``document`` (plain data, file order kept) and
    the warnings met on the way (dropped visuals, renamed names, ignored features)."""

    document: dict[str, Any]
    warnings: list[Diagnostic] = field(default_factory=list)
    #: meshes outside the model's folder, copied beside the model file: (name, source)
    copies: list[tuple[str, Path]] = field(default_factory=list)

    def warn(self, message: str, where: Location) -> None:
        self.warnings.append(Diagnostic(message, where, "warning"))


# ----------------------------------------------------------------------------- numbers
def numbers(element: Element, attribute: str, count: int, default: list[float] | None = None
            ) -> list[float]:
    """``count`` finite numbers from a space-separated attribute (``default`` if absent)."""
    text = element.get(attribute)
    if text is None:
        if default is None:
            raise SchemaError(f"<{element.tag}> needs the attribute {attribute!r}",
                              element.location)
        return list(default)
    parts = text.split()
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != count or not all(math.isfinite(v) for v in values):
        what = "a number" if count == 1 else f"{count} numbers"
        raise SchemaError(f"<{element.tag} {attribute}={text!r}>: expected {what}",
                          element.location)
    return values


def number(element: Element, attribute: str, default: float | None = None) -> float:
    return numbers(element, attribute, 1, None if default is None else [default])[0]


def clean(value: float) -> float | int:
    """``value`` as written in the model file: integers without ``.0``, -0 as 0."""
    if value == 0:
        return 0
    return int(value) if float(value).is_integer() and abs(value) < 1e15 else float(value)


# ----------------------------------------------------------------------------- names
#: pair names a model may not use (the compiler's placement pair, ``PLACEMENT_PAIR``): an
#: imported joint of that name (a linkc export of a placed model writes one) is renamed
RESERVED_PAIR_NAMES = frozenset({"Base-0"})


def pair_names_taken() -> set[str]:
    """The starting set of taken pair names of an importer."""
    return set(RESERVED_PAIR_NAMES)


def sanitized(raw: str, pattern: re.Pattern[str], taken: set[str]) -> str:
    """``raw`` made a valid name of ``pattern`` (other characters become ``_``, no ``__``
    in an identifier, a leading ``_`` before a digit), unique among ``taken`` (which it joins)."""
    name = re.sub(r"[^A-Za-z0-9_.\-]" if pattern is _LINK else r"[^A-Za-z0-9_]", "_", raw)
    if pattern is _IDENTIFIER:  # variables and parameters may not contain "__"
        name = re.sub(r"_{2,}", "_", name)
    name = name[:_MAX_NAME] or "_"
    if not pattern.fullmatch(name):
        name = f"_{name}"[:_MAX_NAME]
    base, k = name, 1
    while name in taken:
        k += 1
        name = f"{base}_{k}"
    taken.add(name)
    return name


def link_name(raw: str, taken: set[str]) -> str:
    return sanitized(raw, _LINK, taken)


def variable_name(raw: str, taken: set[str]) -> str:
    return sanitized(raw, _IDENTIFIER, taken)


# ----------------------------------------------------------------------------- transforms
def translate_rotate(xyz: list[float], rpy: list[float]) -> list[dict[str, Any]]:
    """The transform ``Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll)`` as a list of steps (zero
    steps left out)."""
    steps: list[dict[str, Any]] = []
    if any(xyz):
        steps.append({"translate": [clean(v) for v in xyz]})
    for axis, angle in (("z", rpy[2]), ("y", rpy[1]), ("x", rpy[0])):
        if angle:
            steps.append({"rotate": {"axis": axis, "angle": clean(angle)}})
    return steps


def rpy_of(r: Any) -> list[float]:
    """(roll, pitch, yaw) with ``r = Rz(yaw) Ry(pitch) Rx(roll)`` (3x3 nested lists or an
    array)."""
    pitch = math.atan2(-r[2][0], math.hypot(r[0][0], r[1][0]))
    if math.hypot(r[0][0], r[1][0]) < 1e-12:
        return [math.atan2(-r[1][2], r[1][1]), pitch, 0.0]
    return [math.atan2(r[2][1], r[2][2]), pitch, math.atan2(r[1][0], r[0][0])]


def frame_from_z(axis: list[float]) -> list[list[float]]:
    """linkc's ``{origin, z}`` rotation: z = axis, x = normalize(e_z x z) (e_x when z is
    along e_z), y = z x x; columns x, y, z as rows of a nested list (r[i][j])."""
    length = math.sqrt(sum(a * a for a in axis))
    z = [a / length for a in axis]
    x = [-z[1], z[0], 0.0]
    n = math.hypot(x[0], x[1])
    x = [x[0] / n, x[1] / n, 0.0] if n > 1e-12 else [1.0, 0.0, 0.0]
    y = [z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]]
    return [[x[i], y[i], z[i]] for i in range(3)]


def axis_frame(axis: list[float], where: Location) -> list[dict[str, Any]]:
    """The marker rotation taking z onto ``axis`` (no steps when it is z): a principal
    axis as ``{origin: [0, 0, 0], z: axis}``, any other as rotations about z, y, x (no
    square roots of long decimals for the compiler to take)."""
    length = math.sqrt(sum(a * a for a in axis))
    if length < 1e-12:
        raise SemanticError(f"joint axis {axis} has no direction", where)
    unit = [a / length for a in axis]
    if unit == [0.0, 0.0, 1.0]:
        return []
    if sorted(abs(a) for a in unit) == [0.0, 0.0, 1.0]:
        return [{"origin": [0, 0, 0], "z": [clean(a) for a in unit]}]
    return translate_rotate([0, 0, 0], rpy_of(frame_from_z(unit)))


def as_transform(steps: list[dict[str, Any]]) -> dict[str, Any] | list[dict[str, Any]] | None:
    """One step as a mapping, several as a list, none as None."""
    if not steps:
        return None
    return steps[0] if len(steps) == 1 else steps


# ----------------------------------------------------------------------------- meshes
def resolve_mesh(filename: str, folder: Path, where: Location) -> Path:
    """The file a mesh reference names: ``package://PKG/REST`` is looked for as
    ``PKG/REST`` in the description's folder and each folder above it (or ``REST`` in a
    folder named PKG); ``file://PATH`` is a path; anything else is relative to
    ``folder``. An unresolvable or missing file is a located error."""
    if filename.startswith("package://"):
        rest = filename[len("package://"):]
        package, _, tail = rest.partition("/")
        if not package or not tail:
            raise SourceError(f"mesh {filename!r}: a package:// path needs a package and a "
                              "file", where)
        for base in [folder, *folder.parents]:
            for candidate in (base / package / tail, base / tail if base.name == package
                              else None):
                if candidate is not None and candidate.is_file():
                    return candidate
        raise SourceError(f"mesh {filename!r}: package {package!r} not found in "
                          f"{folder} or a folder above it", where)
    path = Path(filename[len("file://"):] if filename.startswith("file://") else filename)
    path = path if path.is_absolute() else folder / path
    if not path.is_file():
        raise SourceError(f"mesh {filename!r}: no such file {path}", where)
    return path


def mesh_reference(path: Path, output_folder: Path, stem: str, imported: Imported) -> str:
    """The model's path of mesh ``path``: relative to the model's folder when it is inside
    it (model files may not reach outside their folder), else the name of a copy beside
    the model file, ``<stem>_<file name>`` (recorded in ``imported.copies``)."""
    source, base = path.resolve(), output_folder.resolve()
    if base in source.parents:
        return Path(os.path.relpath(source, base)).as_posix()
    for name, copied in imported.copies:
        if copied == source:
            return name
    taken = {name for name, _ in imported.copies}
    name, k = f"{stem}_{source.name}", 1
    while name in taken:
        k += 1
        name = f"{stem}_{source.stem}_{k}{source.suffix}"
    imported.copies.append((name, source))
    return name


# ----------------------------------------------------------------------------- text
def yaml_text(document: dict[str, Any], source: str) -> str:
    """The model file text of ``document`` (block style, keys in insertion order)."""
    import yaml

    class _Dumper(yaml.SafeDumper):
        def ignore_aliases(self, data: Any) -> bool:  # no anchors: every value written out
            return True

    body = yaml.dump(document, Dumper=_Dumper, sort_keys=False, default_flow_style=None,
                     width=100, allow_unicode=True)
    head = (f"# Imported by linkc from {Path(source).name}: links, joints (one variable "
            "each, named after\n# the joint), origins, axes, limits and visuals; lengths "
            "in metres.\n")
    return head + body

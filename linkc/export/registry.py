"""Every export format, found by file suffix (or by name): one :class:`Exporter` line each.

An exporter renders an :class:`ExportRequest` (what the caller has: a compiled linkage, a
solved pose or motion, the resolved model, an IK solution, scene options) to the text or
bytes of one file. Adding a format is one module with a ``render(request, path)`` function
plus one line in :data:`EXPORTERS`; callers (the command line) find it with
:func:`exporter_for` and write with :func:`write_all`, which renders every output before it
writes any, so a failure while rendering leaves every target untouched.

Robot descriptions (``.xml``/``.mjcf``, ``.urdf``, ``.sdf``) need ``("linkage",)`` and read
:attr:`ExportRequest.state`; they render a :class:`RenderedFiles` (the description and
its STL meshes). A self-contained viewer page (``.html``) needs ``("linkage", "motion")``.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

from linkc.errors import ArgumentError
from linkc.export.streamed import StreamedText

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage, State
    from linkc.compiler.resolved import ResolvedModel
    from linkc.export.scene import Scene
    from linkc.export.vrml import Viewpoint
    from linkc.numeric.motion import Motion, TracePoint
    from linkc.numeric.pose import Pose



@dataclass(frozen=True)
class RenderedFiles:
    """What an exporter of several files renders: the ``main`` file's content and its
    ``companions`` (file name beside the main file, bytes), e.g. the STL meshes a robot
    description refers to by relative paths. All are written, or none."""

    main: str | bytes
    companions: tuple[tuple[str, bytes], ...] = ()


#: What an exporter renders: text (UTF-8, ``\n`` line ends), bytes, several files, or text
#: made piece by piece while it is written.
Rendered = str | bytes | RenderedFiles | StreamedText


@dataclass(frozen=True, eq=False)
class ExportRequest:
    """The inputs of exporters. ``pose`` (one solved pose) or ``motion`` (solved frames,
    preferred by scene exporters when both are given) of ``linkage``; ``model``: the
    resolved model (graphs need no compile); ``ik``: a closed-form IK solution. Scene
    options: ``markers`` (``"all"`` or link names), ``marker_size`` (model units, <= 0:
    automatic), extra ``traces``, VRML ``viewpoints``. ``extra``: top-level entries added
    to JSON documents. ``closed_form``: the linkage's resolved closed form
    (:class:`linkc.symbolic.closed_form.ClosedFormLinkage`), for exact poses in a page."""

    linkage: Linkage | None = None
    pose: Pose | None = None
    motion: Motion | None = None
    model: ResolvedModel | None = None
    ik: Any = None
    markers: str | Sequence[str] | None = None
    marker_size: float = 0.0
    traces: Sequence[TracePoint] = ()
    viewpoints: Sequence[Viewpoint] = ()
    extra: Mapping[str, Any] = field(default_factory=dict)
    closed_form: Any = None

    @property
    def state(self) -> State:
        """The pose's state, else the linkage's reference (assembled) state."""
        if self.pose is not None:
            return self.pose.state
        if self.linkage is None:
            raise ArgumentError("`request` has neither a pose nor a linkage")
        return self.linkage.reference

    @cached_property
    def scene(self) -> Scene:
        """The scene of the motion (every frame) or of the pose, built once."""
        from linkc.export.build_scene import motion_scene, pose_scene

        if self.motion is not None:
            return motion_scene(self.motion, markers=self.markers,
                                marker_size=self.marker_size, traces=self.traces)
        if self.linkage is None or self.pose is None:
            raise ArgumentError("`request` needs a motion, or a linkage and a pose, for a scene")
        return pose_scene(self.linkage, self.pose, markers=self.markers,
                          marker_size=self.marker_size, traces=self.traces)


@dataclass(frozen=True)
class Exporter:
    """One format: its ``name`` (``--format``-style), a ``description``, the file
    ``suffixes`` it is found by (lower case, first = usual), what it ``needs`` (request
    fields, each required; ``"pose|motion"``: one of them) and its ``renderer``
    (``"module:function"``, imported when used, called as ``function(request, path)``)."""

    name: str
    description: str
    suffixes: tuple[str, ...]
    needs: tuple[str, ...]
    renderer: str

    def check(self, request: ExportRequest) -> None:
        """An :class:`ArgumentError` naming what ``request`` lacks for this format."""
        for need in self.needs:
            options = need.split("|")
            if all(getattr(request, n) is None for n in options):
                raise ArgumentError(f"`request`: the {self.description} exporter needs "
                                    f"{' or '.join(f'a {n}' for n in options)}")

    def render(self, request: ExportRequest, path: str | Path) -> Rendered:
        """The content of ``path`` in this format."""
        self.check(request)
        module, _, function = self.renderer.partition(":")
        render: Callable[[ExportRequest, Path], Rendered] = getattr(
            importlib.import_module(module), function)
        return render(request, Path(path))

    def write(self, request: ExportRequest, path: str | Path) -> None:
        """Render and write ``path`` atomically (``-``: standard output, text only)."""
        write_all(request, [(self, path)])


#: Every format. Order matters only for listings.
EXPORTERS: tuple[Exporter, ...] = (
    Exporter("vrml", "VRML97 world", (".wrl",), ("linkage", "pose|motion"),
             "linkc.export.vrml:render"),
    Exporter("gltf", "glTF 2.0 (binary .glb, JSON .gltf)", (".glb", ".gltf"),
             ("linkage", "pose|motion"), "linkc.export.gltf:render"),
    Exporter("json", "pose or motion JSON", (".json",), ("linkage", "pose|motion"),
             "linkc.export.json_out:render"),
    Exporter("csv", "motion table (CSV, one row per frame)", (".csv",), ("linkage", "motion"),
             "linkc.export.motion_csv:render"),
    Exporter("python", "closed-form IK Python module", (".py",), ("linkage", "ik"),
             "linkc.export.python_module:render"),
    Exporter("html", "viewer page (self-contained HTML)", (".html", ".htm"), ("linkage",),
             "linkc.export.html:render"),
    Exporter("dot", "kinematic graph (Graphviz DOT)", (".dot", ".gv"), ("model",),
             "linkc.export.graph:render_dot"),
    Exporter("mermaid", "kinematic graph (Mermaid)", (".mmd", ".mermaid"), ("model",),
             "linkc.export.graph:render_mermaid"),
    Exporter("mjcf", "MJCF (MuJoCo) robot description", (".xml", ".mjcf"), ("linkage",),
             "linkc.export.mjcf:render"),
    Exporter("urdf", "URDF robot description", (".urdf",), ("linkage",),
             "linkc.export.urdf:render"),
    Exporter("sdf", "SDFormat 1.9 robot description", (".sdf",), ("linkage",),
             "linkc.export.sdf:render"),
)


def known_suffixes(exporters: Sequence[Exporter] = EXPORTERS) -> list[str]:
    """Every suffix of ``exporters``, sorted."""
    return sorted({s for e in exporters for s in e.suffixes})


def exporter_for(path: str | Path, format: str | None = None,
                 exporters: Sequence[Exporter] = EXPORTERS) -> Exporter:
    """The exporter named ``format``, else the one of ``path``'s suffix (case-insensitive).
    Unknown names and suffixes are ArgumentErrors listing the known ones."""
    if format is not None:
        for e in exporters:
            if e.name == format:
                return e
        raise ArgumentError(f"`format` {format!r} is not an export format (formats: "
                            f"{', '.join(e.name for e in exporters)})")
    suffix = Path(path).suffix.lower()
    for e in exporters:
        if suffix in e.suffixes:
            return e
    what = f"suffix {suffix!r}" if suffix else "no suffix"
    raise ArgumentError(f"`path` {str(path)!r}: no export format has {what} (known "
                        f"suffixes: {', '.join(known_suffixes(exporters))})")


def write_all(request: ExportRequest, outputs: Sequence[tuple[Exporter, str | Path]],
              extra: Sequence[tuple[str | Path, bytes]] = ()) -> None:
    """Render every output, then write them all as one transaction (every temporary file
    first, then the renames; nothing replaced when one fails; ``-``: text to standard
    output). The companions of a :class:`RenderedFiles` (meshes) go beside its main file,
    and the ``extra`` files already rendered (a plot), in the same transaction."""
    write_rendered([(path, exporter.render(request, path)) for exporter, path in outputs],
                   extra)


def write_rendered(rendered: Sequence[tuple[str | Path, Rendered]],
                   extra: Sequence[tuple[str | Path, bytes]] = ()) -> None:
    """Write contents already rendered (``(path, content)``) and the ``extra`` files as one
    transaction, as :func:`write_all` does."""
    from linkc.export.atomic import OutputSet

    for path, content in rendered:
        if isinstance(content, RenderedFiles) and str(path) == "-":
            raise ArgumentError("`path`: this format writes several files; give a file "
                                "name, not '-'")
    with OutputSet() as files:
        for path, content in rendered:
            if isinstance(content, RenderedFiles):
                add_rendered_files(files, Path(path), content)
            elif str(path) == "-" and isinstance(content, str):
                sys.stdout.write(content)
            elif str(path) == "-" and isinstance(content, StreamedText):
                for piece in content.pieces():
                    sys.stdout.write(piece)
            elif isinstance(content, StreamedText):
                files.write_text(path, content.text())
            elif isinstance(content, bytes):
                files.write_bytes(path, content)
            else:
                files.write_text(path, content)
        for path, data in extra:
            files.write_bytes(path, data)


def add_rendered_files(files, path: Path, rendered: RenderedFiles) -> None:
    """Stage ``rendered`` into the :class:`~linkc.export.atomic.OutputSet` ``files``: the
    companions beside ``path``, then the main file at ``path``."""
    for name, data in (*((path.parent / n, d) for n, d in rendered.companions),
                       (path, rendered.main)):
        if isinstance(data, bytes):
            files.write_bytes(name, data)
        else:
            files.write_text(name, data)


def write_set(path: Path, rendered: RenderedFiles) -> None:
    """Write ``rendered`` (the main file at ``path``, companions beside it): all or nothing."""
    from linkc.export.atomic import OutputSet

    with OutputSet() as files:
        add_rendered_files(files, path, rendered)

"""Build the exporters' :class:`~linkc.export.scene.Scene` from a compiled linkage and
solved poses: link geometry from the model's ``geometry:`` (sizes evaluated with the
linkage's parameter values, meshes relative to the model file), marker triads, traces.

Poses are ``T_ground_link`` (F, L, 4, 4) in ``linkage.links`` order; lengths in model units.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from linkc.budgets import SceneBudget
from linkc.compiler.kinematics import rigid_inverse
from linkc.compiler.model import Linkage, State
from linkc.errors import (
    ArgumentError,
    Diagnostic,
    LinkcError,
    Location,
    SemanticError,
    SolveError,
)
from linkc.export.scene import LinkVisual, Scene, Shape, Trace

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.geometry.defaults import JointSite
    from linkc.numeric.motion import Motion, TracePoint
    from linkc.numeric.pose import Pose

#: Colour of trace curves (magenta, as LinkageDesigner's default trace style).
TRACE_COLOR = (1.0, 0.0, 1.0)
#: Thickness of default link pictures, as a fraction of the extent of the joint markers.
DEFAULT_SIZE_FRACTION = 0.025


def marker_links(linkage: Linkage, markers: str | Sequence[str] | None) -> list[str]:
    """``"all"`` (every link but Ground), one link name or a sequence of link names ->
    link names; unknown names are ArgumentErrors with a did-you-mean hint."""
    if markers is None:
        return []
    if isinstance(markers, str):
        if markers == "all":
            return [n for n in linkage.links if n != linkage.ground]
        markers = [markers]
    out = []
    for name in markers:
        if name not in linkage.link_index:
            close = difflib.get_close_matches(name, linkage.links, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ArgumentError(f"`markers`: {name!r} is not a link of {linkage.name}{hint}")
        if name not in out:
            out.append(name)
    return out


def link_shapes(linkage: Linkage, state: State | None = None) -> dict[str, tuple[Shape, ...]]:
    """Shapes of every link (LLRF, model units) at ``state`` (default: the reference): its
    ``geometry:`` (an attached model's own geometry included), else the default drawn from
    its joint markers (:mod:`linkc.geometry.defaults`). A link with neither is left out."""
    from linkc.geometry import build_shapes

    same_parameters = state is None or np.array_equal(state.p, linkage.reference.p)
    geometry = linkage.geometry_values() if same_parameters else None
    if geometry is None:  # other parameters, or an expression that does not evaluate
        from linkc.compiler.attach import attached_geometry

        geometry = attached_geometry(linkage.resolved)
    values = linkage.expression_values(state)
    budget = SceneBudget()  # the triangles of the whole scene
    out: dict[str, tuple[Shape, ...]] = {}
    for link, items in geometry.items():
        if link not in linkage.link_index:
            close = difflib.get_close_matches(link, linkage.links, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise SemanticError(f"geometry for {link!r}, which is not a link of "
                                f"{linkage.name}{hint}", linkage.location_of(f"geometry.{link}"))
        out[link] = build_shapes(items, values, budget)
    missing = [n for n in linkage.links if n not in out]
    if missing:
        out.update(default_shapes_of(linkage, missing, state or linkage.reference, values))
    return out


def joint_sites(linkage: Linkage, state: State, values: Mapping[str, float]
                ) -> dict[str, list[JointSite]]:
    """Every link's joint markers (LLRF, model units, at ``state``) with the glyph of its
    pair. Denavit-Hartenberg pairs meet the lower link at its LLRF and the upper one where
    that frame is at ``state``."""
    from linkc.geometry.defaults import JointSite, glyphs_of_motions
    from linkc.joint_types import get

    t = linkage.link_transforms(state)
    index = linkage.link_index
    sites: dict[str, list[JointSite]] = {}
    pairs = None
    if np.array_equal(state.p, linkage.reference.p):
        try:
            pairs = linkage.marker_values()  # numbers (pickled with the linkage)
        except LinkcError:  # a marker naming a joint variable: evaluated at ``state``
            pairs = None
    if pairs is None:
        pairs = tuple((pair.type, pair.lower, pair.upper, pair.dh is not None,
                       _matrix(pair.lower_marker, values, pair.location),
                       _matrix(pair.upper_marker, values, pair.location))
                      for pair in linkage.resolved.pairs)
    for kind, lower_link, upper_link, dh, lower, upper in pairs:
        kinds = [(m.kind, m.axis) for _, m in get(kind).motions]
        if dh:
            lower = np.eye(4)
            upper = rigid_inverse(t[index[upper_link]]) @ t[index[lower_link]]
        for link, frame, is_lower in ((lower_link, lower, True), (upper_link, upper, False)):
            glyph, axis = glyphs_of_motions(kinds, is_lower)
            sites.setdefault(link, []).append(JointSite(frame, glyph, axis, is_lower))
    return sites


def default_shapes_of(linkage: Linkage, links: Sequence[str], state: State,
                      values: Mapping[str, float]) -> dict[str, tuple[Shape, ...]]:
    """The default shapes of ``links`` (those with joint markers), sized from the extent of
    every joint marker of the linkage at ``state``; the ground, the workbench and the links
    fixed to them in grey, the others coloured in turn."""
    from linkc.geometry.defaults import FRAME_COLOR, PALETTE, default_link_shapes

    sites = joint_sites(linkage, state, values)
    t = linkage.link_transforms(state)
    world = [t[linkage.link_index[k]] @ s.frame[:, 3] for k, ss in sites.items() for s in ss]
    extent = float(np.ptp(np.array(world)[:, :3], axis=0).max()) if world else 0.0
    size = DEFAULT_SIZE_FRACTION * (extent if extent > 0 else linkage.length_scale)
    frame = frame_links(linkage)
    out: dict[str, tuple[Shape, ...]] = {}
    for k, name in enumerate(linkage.links):
        if name not in links or not sites.get(name):
            continue
        color = FRAME_COLOR if name in frame else PALETTE[k % len(PALETTE)]
        shapes = default_link_shapes(sites[name], size, color)
        if shapes:
            out[name] = shapes
    return out


def frame_links(linkage: Linkage) -> set[str]:
    """The ground, the workbench and every link fixed to them by fixed pairs."""
    out = {linkage.ground, linkage.workbench}
    grew = True
    while grew:
        grew = False
        for pair in linkage.pairs:
            if pair.type == "fixed" and (pair.lower in out) != (pair.upper in out):
                out |= {pair.lower, pair.upper}
                grew = True
    return out


def _matrix(m: Any, values: Mapping[str, float], where: Location) -> np.ndarray:
    """A 4x4 sympy matrix of the model evaluated with ``values``."""
    from linkc.geometry.numbers import evaluate_number

    rows = [[evaluate_number(m[i, j], values, where, "joint marker") for j in range(4)]
            for i in range(4)]
    return np.array(rows, dtype=float)


def _trace_name(trace: TracePoint) -> str:
    from linkc.export.vrml import fmt

    return f"{trace.link} ({', '.join(fmt(v) for v in trace.point)})"


def build_scene(
    linkage: Linkage,
    poses: np.ndarray,
    times: np.ndarray,
    *,
    cycle_time: float = 10.0,
    markers: str | Sequence[str] | None = None,
    marker_size: float = 0.0,
    traces: Sequence[TracePoint] = (),
    loop: bool = True,
    state: State | None = None,
) -> Scene:
    """The scene of ``poses`` (F, L, 4, 4) at ``times`` (F,), shapes sized at ``state``
    (default: the reference state; its parameters are the poses'). Links without geometry
    get the default drawn from their joint markers (:func:`link_shapes`); a link without
    either keeps no shapes, so each exporter draws its own default (name text in VRML, a
    small triad in glTF); Ground is left out unless it has shapes or a marker. ``markers`` adds axis
    triads of ``marker_size`` (<= 0: automatic). With several frames each trace point is
    drawn as its curve; with one frame, as a triad at the point."""
    from linkc.geometry import marker_shape

    if not np.isfinite(marker_size) or abs(marker_size) > MAX_COORDINATE:
        raise ArgumentError(f"`marker_size` must be a finite length of at most "
                            f"{MAX_COORDINATE:g}, got {marker_size:g}")
    poses = np.asarray(poses, dtype=float)
    shapes = link_shapes(linkage, state)
    with_marker = set(marker_links(linkage, markers))
    single = poses.shape[0] == 1
    extra: dict[str, list[Shape]] = {}
    if single:
        for tr in traces:
            placement = np.eye(4)
            placement[:3, 3] = tr.point
            extra.setdefault(tr.link, []).append(marker_shape(marker_size, placement))
    keep, visuals = [], []
    for i, name in enumerate(linkage.links):
        own = list(shapes.get(name, ()))
        if name in with_marker:
            own.append(marker_shape(marker_size))
        own += extra.get(name, [])
        if name == linkage.ground and not own:
            continue
        keep.append(i)
        visuals.append(LinkVisual(name, tuple(own)))
    scene_traces = []
    if not single:
        for tr in traces:
            t = poses[:, linkage.link_index[tr.link]]
            points = t[:, :3, :3] @ np.asarray(tr.point, dtype=float) + t[:, :3, 3]
            scene_traces.append(Trace(_trace_name(tr), points, TRACE_COLOR))
    scene = Scene(
        name=linkage.name,
        length_unit=linkage.length_unit,
        links=tuple(visuals),
        poses=poses[:, keep],
        times=np.asarray(times, dtype=float),
        traces=tuple(scene_traces),
        cycle_time=float(cycle_time),
        loop=loop,
    )
    scene.check()
    _check_coordinates(scene, Location(linkage.path))
    return scene


#: largest coordinate an exporter writes (glTF stores 32-bit floats, at most ~3.4e38)
MAX_COORDINATE = 1e30


def _check_coordinates(scene: Scene, where: Location) -> None:
    """Every coordinate of ``scene`` finite and within :data:`MAX_COORDINATE`, else a located
    error: VRML would print ``inf`` and glTF could not be written at all."""
    arrays = [scene.poses, *(t.points for t in scene.traces)]
    for link in scene.links:
        for shape in link.shapes:
            arrays.append(shape.mesh.vertices if shape.mesh is not None else shape.points)
    for values in arrays:
        values = np.asarray(values, dtype=float)
        if values.size and not (np.all(np.isfinite(values))
                                and float(np.max(np.abs(values))) <= MAX_COORDINATE):
            raise SolveError(f"the scene has coordinates that are not finite or beyond "
                             f"{MAX_COORDINATE:g} model units (is a size, a point or a pose "
                             "too large?)", where)


def motion_scene(
    motion: Motion,
    *,
    markers: str | Sequence[str] | None = None,
    marker_size: float = 0.0,
    traces: Sequence[TracePoint] = (),
) -> Scene:
    """The scene of a solved motion: the motion's own ``trace:`` points plus ``traces``."""
    return build_scene(
        motion.linkage,
        motion.link_transforms,
        motion.times,
        cycle_time=motion.cycle_time,
        markers=markers,
        marker_size=marker_size,
        traces=tuple(motion.spec.traces) + tuple(traces),
        state=motion.frames[0] if motion.frame_count else None,
    )


def pose_scene(
    linkage: Linkage,
    pose: Pose,
    *,
    markers: str | Sequence[str] | None = None,
    marker_size: float = 0.0,
    traces: Sequence[TracePoint] = (),
) -> Scene:
    """The scene of one solved pose (a static world)."""
    return build_scene(linkage, pose.links[None], np.zeros(1), markers=markers,
                       marker_size=marker_size, traces=traces, state=pose.state)


def interpolation_warnings(motion: Motion) -> list[Diagnostic]:
    """One warning per joint angle that changes by half a turn or more between two
    consecutive frames of ``motion``: VRML's OrientationInterpolator and glTF's rotation
    samplers turn a link the shorter way between keyframes, so such a step plays backwards
    (or, at exactly half a turn, either way); more frames fix it."""
    import math

    lk, x = motion.linkage, motion.x
    out: list[Diagnostic] = []
    if x.shape[0] < 2:
        return out
    for c, kind in enumerate(lk.coordinate_kinds):
        if kind != "R":
            continue
        step = np.abs(np.diff(x[:, c]))
        big = np.flatnonzero(step >= math.pi - 1e-9)
        if big.size == 0:
            continue
        f = int(big[0])
        more = f" (and {big.size - 1} more steps)" if big.size > 1 else ""
        out.append(Diagnostic(
            f"{lk.coordinates[c]} turns {math.degrees(float(step[f])):.4g}deg between frames "
            f"{f + 1} and {f + 2}{more}: VRML and glTF viewers turn a link the shorter way "
            "between keyframes, so it plays backwards there; use more frames (--frames or "
            "--resolution)", Location(lk.path), "warning"))
    return out

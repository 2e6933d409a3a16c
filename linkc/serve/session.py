"""The model behind ``linkc serve``: compiled once per saved version, posed on request.

A :class:`Session` holds the current compiled linkage of one model file (recompiled by
:meth:`Session.reload` when the file changes; a version that does not compile keeps the
last good linkage and reports its error), its page, and answers pose requests: driver
values and simple parameters reached by continuation from the page's last pose, so the
assembly branch is kept. Angles in radians, lengths in model units.
"""

from __future__ import annotations

import math
import os
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from linkc.errors import ArgumentError, LinkcError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage, State
    from linkc.numeric.motion import Motion, MotionSpec

#: Largest scaled residual of a page's pose that continuation may start from.
START_TOL = 1e-8
#: Frames of the motion whose traces the page draws.
TABLE_FRAMES = 361


class RequestError(ValueError):
    """A malformed request (HTTP 400): a message for the page."""


@dataclass(frozen=True)
class Version:
    """One compiled version of the model: the ``linkage`` (None until one compiles), its
    played ``motion`` spec, its ``page`` HTML, the ``error`` of the last reload (None when
    it compiled) and a ``number`` that grows with every reload."""

    number: int
    linkage: Linkage | None
    spec: MotionSpec | None
    page: str
    error: str | None


def _error_text(error: LinkcError) -> str:
    return "\n".join(str(d) for d in error.diagnostics)


class Session:
    """One served model file. ``compile_model(path) -> Linkage`` compiles it (the command
    line's, with its ``--param`` overrides); ``motion(linkage) -> MotionSpec | None`` picks
    the motion the page plays."""

    def __init__(self, path: str, compile_model: Callable[[str], Linkage],
                 motion: Callable[[Linkage], MotionSpec | None]) -> None:
        self.path = path
        self._compile = compile_model
        self._motion = motion
        self._lock = threading.Lock()
        self.mtime = self._stamp()
        self.version = Version(0, None, None, "", None)
        self.reload(first=True)

    # ------------------------------------------------------------------ versions
    def _stamp(self) -> float | None:
        try:
            return os.stat(self.path).st_mtime_ns
        except OSError:
            return None

    def changed(self) -> bool:
        """Whether the file's modification time differs from the one last compiled."""
        return self._stamp() != self.mtime

    def reload(self, first: bool = False) -> Version:
        """Compile the file again: a new version with its page, or with the error and the
        last good linkage. On the first load an error is raised (nothing to serve)."""
        self.mtime = self._stamp()
        old = self.version
        try:
            linkage = self._compile(self.path)
            spec = self._motion(linkage)
            motion = self._solve_table(linkage, spec, linkage.reference)
            page = self._page(linkage, linkage.reference, motion, old.number + 1, None)
            new = Version(old.number + 1, linkage, spec, page, None)
        except LinkcError as error:
            if first:
                raise
            page = old.page
            if old.linkage is not None:
                page = self._page(old.linkage, old.linkage.reference,
                                  self._solve_table(old.linkage, old.spec, old.linkage.reference),
                                  old.number + 1, _error_text(error))
            new = Version(old.number + 1, old.linkage, old.spec, page, _error_text(error))
        with self._lock:
            self.version = new
        return new

    def _solve_table(self, linkage: Linkage, spec: MotionSpec | None, state: State
                     ) -> Motion | None:
        """The played motion at ``state``'s parameters (its frames draw the traces), or None
        where it cannot be solved there."""
        from linkc.numeric.motion import solve_motion

        if spec is None:
            return None
        try:
            return solve_motion(replace(linkage, reference=state), spec)
        except LinkcError:
            return None

    def _page(self, linkage: Linkage, state: State, motion: Motion | None, number: int,
              error: str | None) -> str:
        from linkc.export.html import gltf_base64, page_html, page_scenes
        from linkc.export.html_data import page_data

        traces = tuple(motion.spec.traces) if motion is not None else ()
        whole, single = page_scenes(linkage, state, motion, traces)
        data, functions = page_data(linkage, state, scene=whole, motion=motion, server=True,
                                    traces=traces, gltf=gltf_base64(single))
        data.update(version=number, error=error, tracesShown=bool(traces), markersShown=False)
        return page_html(data, functions, connect="'self'")

    # ------------------------------------------------------------------ poses
    def pose(self, request: Mapping[str, Any]) -> dict[str, Any]:
        """Answer one pose request (see :func:`parse_request`): ``{"ok": true, "x": ...,
        "links": ..., "parameters": ...}`` plus, with ``"scene": true``, what the page
        redraws from (``chain``, ``constants``, ``markers``, ``table``, ``gltf``); or
        ``{"ok": false, "message": ...}`` where the linkage cannot close."""
        from linkc.numeric.pose import solve_pose

        version = self.version
        linkage = version.linkage
        if linkage is None:
            return {"ok": False, "message": version.error or "the model did not compile"}
        values, parameters, start, scene = parse_request(linkage, request)
        try:
            with self._lock:
                pose = solve_pose(linkage, values, parameters, start=start)
        except LinkcError as error:
            return {"ok": False, "message": _error_text(error)}
        answer: dict[str, Any] = {
            "ok": True,
            "x": [float(v) for v in pose.state.x],
            "links": np.asarray(pose.links, dtype=float).tolist(),
            "parameters": linkage.parameter_values(pose.state),
            "residual": pose.residual,
        }
        if scene:
            answer.update(self._scene(linkage, version.spec, pose.state))
        return answer

    def _scene(self, linkage: Linkage, spec: MotionSpec | None, state: State) -> dict[str, Any]:
        from linkc.export.html import gltf_base64, page_scenes
        from linkc.export.html_data import chain_data, constants_of, marker_data, table_data

        with self._lock:
            motion = self._solve_table(linkage, spec, state)
        _, single = page_scenes(linkage, state, motion)
        return {"chain": chain_data(linkage, state.p), "constants": constants_of(linkage, state),
                "markers": marker_data(linkage, state), "table": table_data(motion),
                "gltf": gltf_base64(single)}


def _number_map(value: Any, what: str) -> dict[str, float]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise RequestError(f"{what} must be an object of numbers")
    out = {}
    for name, v in value.items():
        if not isinstance(name, str) or isinstance(v, bool) or not isinstance(v, int | float) \
                or not math.isfinite(v):
            raise RequestError(f"{what}: {name!r} must be a finite number")
        out[name] = float(v)
    return out


def parse_request(linkage: Linkage, request: Mapping[str, Any]
                  ) -> tuple[dict[str, float], dict[str, float], State, bool]:
    """``(values, parameters, start, scene)`` of a pose request ``{"values": {driver:
    number}, "parameters": {name: number}, "from": [x...], "fromParameters": {...},
    "scene": bool}``. ``from`` is the page's last pose: continuation starts there when it
    is one (its parameters: ``fromParameters``, else ``parameters``), else at the linkage's
    reference state. Unknown names are :class:`RequestError`."""
    from linkc.compiler.model import State
    from linkc.numeric.pose import check_values, parameter_vector

    if not isinstance(request, Mapping):
        raise RequestError("the request must be a JSON object")
    values = _number_map(request.get("values"), "values")
    parameters = _number_map(request.get("parameters"), "parameters")
    before = _number_map(request.get("fromParameters"), "fromParameters") or parameters
    try:
        check_values(linkage, values)
        parameter_vector(linkage, parameters)
        p0 = parameter_vector(linkage, before)
    except ArgumentError as error:
        raise RequestError(error.message) from None
    start = linkage.reference
    x = request.get("from")
    if isinstance(x, list) and len(x) == len(linkage.coordinates) and all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            for v in x):
        candidate = State(np.array(x, dtype=float), p0)
        f, _ = linkage.system(p0)(candidate.x[None])
        if f.size == 0 or float(np.max(np.abs(f))) < START_TOL:
            start = candidate
    return values, parameters, start, bool(request.get("scene"))

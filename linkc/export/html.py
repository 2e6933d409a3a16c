"""The viewer page (``linkc view``, ``linkc serve``): one self-contained HTML file.

The page holds three.js with its glTF loader and orbit controls (``vendor/``, MIT), the
drawn links as an embedded glTF (base64 glb), the page data of
:mod:`linkc.export.html_data` (JSON), the closed forms as JavaScript and the viewer
(``page/viewer.js``). Its Content-Security-Policy forbids every request (``linkc serve``'s
page may ask its own server only). Output depends only on the inputs.
"""

from __future__ import annotations

import base64
import html
import json
from dataclasses import replace
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage, State
    from linkc.export.registry import ExportRequest
    from linkc.export.scene import Scene
    from linkc.numeric.motion import Motion, TracePoint

HERE = Path(__file__).resolve().parent
VENDOR = HERE / "vendor" / "three-viewer.min.js"
PAGE = HERE / "page"


@cache
def asset(path: Path) -> str:
    """The text of one packaged page file."""
    return path.read_text(encoding="utf-8")


def page_scenes(linkage: Linkage, state: State, motion: Motion | None,
                traces: tuple[TracePoint, ...] = ()) -> tuple[Scene, Scene]:
    """(the scene of the whole motion, for its extent; the scene of ``state`` alone, the
    drawn links). Shapes are sized at ``state``."""
    from linkc.export.build_scene import build_scene

    if motion is not None and motion.frame_count > 1:
        poses, times = motion.link_transforms, motion.times
    else:
        poses, times = linkage.link_transforms(state)[None], np.zeros(1)
    whole = build_scene(linkage, poses, times, state=state, traces=traces,
                        cycle_time=motion.cycle_time if motion is not None else 10.0)
    keep = [linkage.link_index[v.name] for v in whole.links]
    single = replace(whole, poses=linkage.link_transforms(state)[None][:, keep],
                     times=np.zeros(1), traces=())
    return whole, single


def gltf_base64(scene: Scene) -> str:
    """The binary glTF of ``scene`` as base64 text."""
    from linkc.export.gltf import gltf_bytes

    return base64.b64encode(gltf_bytes(scene, binary=True)).decode("ascii")


def _script_safe(text: str) -> str:
    """``text`` safe inside a ``<script>`` element (``</`` escaped; only JSON strings and
    the emitted code's string literals can hold it)."""
    return text.replace("</", "<\\/")


def page_html(data: dict[str, Any], functions: list[str], *, connect: str = "'none'") -> str:
    """The page of ``data`` (:func:`linkc.export.html_data.page_data`) and the closed-form
    ``functions``; ``connect``: the CSP ``connect-src`` (``'self'`` under ``linkc serve``)."""
    payload = json.dumps(data, separators=(",", ":"), sort_keys=True, allow_nan=False)
    parts = {
        "@CONNECT@": connect,
        "@TITLE@": html.escape(f"{data['name']} - linkc"),
        "@STYLE@": asset(PAGE / "viewer.css"),
        "@THREE@": asset(VENDOR),
        "@DATA@": _script_safe(payload),
        "@LOOPS@": _script_safe(",\n".join(functions)),
        "@VIEWER@": asset(PAGE / "viewer.js"),
    }
    out = asset(PAGE / "page.html")
    # fill the small placeholders first: the big parts may contain any text
    for key in ("@CONNECT@", "@TITLE@", "@STYLE@"):
        out = out.replace(key, parts[key])
    head, _, rest = out.partition("@THREE@")
    rest = _fill(rest, parts, ("@DATA@", "@LOOPS@", "@VIEWER@"))
    return head + parts["@THREE@"] + rest


def _fill(text: str, parts: dict[str, str], keys: tuple[str, ...]) -> str:
    """Replace each key once, in order, never looking into what was put in."""
    out = ""
    for key in keys:
        before, _, text = text.partition(key)
        out += before + parts[key]
    return out + text


def static_page(linkage: Linkage, state: State, *, motion: Motion | None,
                table: Motion | None = None, closed_form: Any = None,
                traces: tuple[TracePoint, ...] = (), markers: bool = False) -> str:
    """The self-contained page of ``linkc view``: poses from the closed form where there is
    one, else Newton from the last pose predicted from ``table`` (or ``motion``)."""
    from linkc.export.html_data import page_data

    all_traces = tuple(motion.spec.traces if motion is not None else ()) + tuple(traces)
    whole, single = page_scenes(linkage, state, motion, all_traces)
    data, functions = page_data(linkage, state, scene=whole, motion=motion, table=table,
                                closed_form=closed_form, traces=all_traces,
                                gltf=gltf_base64(single))
    data["markersShown"] = bool(markers)
    data["tracesShown"] = bool(all_traces)
    return page_html(data, functions)


def render(request: ExportRequest, path: Path) -> str:
    """The registry's page renderer: the request's motion (played; its frames are the table)
    and closed form, starting at the request's pose (else the linkage's reference)."""
    linkage = request.linkage
    state = request.pose.state if request.pose is not None else linkage.reference
    markers = request.markers is not None
    return static_page(linkage, state, motion=request.motion, table=request.motion,
                       closed_form=request.closed_form, traces=tuple(request.traces),
                       markers=markers)

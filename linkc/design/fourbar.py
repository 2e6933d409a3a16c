"""The Grashof class of a planar four-bar linkage (four revolute pairs in one loop)."""

from __future__ import annotations

import numpy as np

from linkc.compiler.model import Linkage, State
from linkc.design.params import parameter_function


def link_lengths(linkage: Linkage, state: State) -> dict[str, float]:
    """Distance between the two joints of each link of a four-bar at ``state``, seen along
    the joint axes (links stacked at other heights along them keep their planar lengths).
    Empty unless the four joint axes are parallel (a planar four-bar: a spherical or
    spatial loop of revolute pairs has no Grashof class)."""
    pairs = list(linkage.resolved.pairs)
    t = linkage.link_transforms(state)
    exprs = [m[i, j] for p in pairs for m in (p.lower_marker, p.upper_marker)
             for j in (3, 2) for i in range(3)]
    values = parameter_function(linkage, exprs)(state.p[None])[0].reshape(len(pairs), 2, 2, 3)
    joints: dict[str, list[np.ndarray]] = {}
    axes = []
    for p, ends in zip(pairs, values, strict=True):
        for link, (o, _axis) in ((p.lower, ends[0]), (p.upper, ends[1])):
            tl = t[linkage.link_index[link]]
            joints.setdefault(link, []).append(tl[:3, :3] @ o + tl[:3, 3])
        tl = t[linkage.link_index[p.lower]]
        axes.append(tl[:3, :3] @ ends[0][1])
    axis = axes[0] / np.linalg.norm(axes[0])
    if any(np.linalg.norm(np.cross(axis, a)) > 1e-9 * np.linalg.norm(a) for a in axes):
        return {}
    out = {}
    for link, js in joints.items():
        if len(js) == 2:
            d = js[0] - js[1]
            out[link] = float(np.linalg.norm(d - np.dot(d, axis) * axis))
    return out


def four_bar_class(linkage: Linkage, state: State) -> str:
    """``crank-rocker``, ``double-crank``, ``double-rocker``, ``rocker-crank`` (Grashof,
    named by the shortest link relative to the ground link), ``triple-rocker``
    (non-Grashof) or ``change point`` (s + l = p + q); with the link lengths. Empty when the
    linkage is not a four-bar loop driven at a ground pivot."""
    lengths = link_lengths(linkage, state)
    if len(lengths) != 4:
        return ""
    ground = linkage.workbench
    driver = linkage.driving_variables[0] if linkage.driving_variables else ""
    pair = next((p for p in linkage.resolved.pairs if driver in p.variables), None)
    if ground not in lengths or pair is None or ground not in (pair.lower, pair.upper):
        return ""
    crank = pair.upper if pair.lower == ground else pair.lower
    opposite = [lk for lk in lengths if lk not in (ground, crank) and not any(
        {ground, lk} == {p.lower, p.upper} for p in linkage.resolved.pairs)]
    values = sorted(lengths.values())
    s, big = values[0], values[-1]
    total = s + big - (values[1] + values[2])
    text = ", ".join(f"{k} {v:.6g}" for k, v in lengths.items())
    tol = 1e-9 * big
    if abs(total) <= tol:
        return f"change point (s + l = p + q; {text})"
    if total > 0:
        return f"triple-rocker (non-Grashof; {text})"
    shortest = min(lengths, key=lambda k: lengths[k])
    if shortest == ground:
        kind = "double-crank"
    elif shortest == crank:
        kind = "crank-rocker"
    elif opposite and shortest == opposite[0]:
        kind = "double-rocker"
    else:
        kind = "rocker-crank"
    return f"{kind} (Grashof; {text})"

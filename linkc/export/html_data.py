"""What the viewer page knows of a linkage: a JSON-ready mapping read by ``page/viewer.js``.

Everything is in model units (radians, model lengths) and the Ground frame unless named
otherwise; 4x4 matrices are flat row-major lists of 16 numbers. The page poses the links
itself from

- ``chain``: the forward kinematics of the spanning tree (the compiled kernel's steps: a
  constant matrix, or an elementary rotation/translation of a coordinate, per factor) with
  its constants at the page's parameters;
- ``solver``: ``"tree"`` (no loop), ``"closed-form"`` (each loop's branch program, emitted
  as JavaScript by :mod:`linkc.export.javascript`, on the model's assembly branch),
  ``"numeric"`` (Newton on the loops' selected closure rows from the previous pose,
  predicted from ``table``), ``"table"`` (interpolation of ``table`` only: models with
  implicit equations) or ``"server"`` (``linkc serve`` answers every pose);
- ``table``: the dense solved motion (coordinates per frame), ``motion``: what play runs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage, State
    from linkc.export.scene import Scene
    from linkc.numeric.motion import Motion, TracePoint

#: Sliders of angles without a motion range or limits span this many radians each way.
ANGLE_SPAN = math.pi


def flat(m: np.ndarray) -> list[float]:
    """A 4x4 matrix as 16 row-major floats."""
    return [float(v) for v in np.asarray(m, dtype=float).reshape(16)]


def chain_data(linkage: Linkage, p: np.ndarray) -> dict[str, Any]:
    """The spanning tree's forward kinematics at parameters ``p``: ``mats`` (constant
    matrices), ``scalars`` (joint pose offsets) and ``steps`` (``parent``, ``child`` link
    indices and ``factors``: ``{"m": k}`` a constant, ``{"r"|"t": axis, "c": coordinate,
    "k": coefficient * sign, "o": offset index or -1}`` a motion)."""
    mats, scalars = linkage.kernel.constants(p)
    steps = []
    for s in linkage.kernel.steps:
        factors: list[dict[str, Any]] = []
        for f in s.factors:
            if f.motion is None:
                factors.append({"m": int(f.const)})
            else:
                factors.append({"r" if f.motion.kind == "R" else "t": int(f.motion.axis),
                                "c": int(f.coord), "k": float(f.motion.coefficient * f.sign),
                                "o": int(f.offset)})
        steps.append({"parent": int(s.parent), "child": int(s.child), "factors": factors})
    return {"mats": [flat(m) for m in mats], "scalars": [float(v) for v in scalars],
            "steps": steps, "nLinks": int(linkage.kernel.n_links)}


def loops_data(linkage: Linkage) -> list[dict[str, Any]]:
    """Per loop: the lower/upper link indices, their joint-marker constants and the
    selected closure rows ``[i, j, scale, target]`` of ``E = inv(T_lower M_lower) T_upper
    M_upper``."""
    out = []
    for lk, rows in zip(linkage.kernel.loops, linkage.rows, strict=True):
        out.append({"lower": int(lk.lower), "upper": int(lk.upper),
                    "lowerMarker": int(lk.lower_marker), "upperMarker": int(lk.upper_marker),
                    "rows": [[int(r.i), int(r.j), float(r.scale), float(r.target)]
                             for r in rows]})
    return out


def driver_ranges(linkage: Linkage, motion: Motion | None, x: np.ndarray
                  ) -> list[dict[str, Any]]:
    """One slider per driving variable: ``name``, ``kind`` (``"R"`` angle, ``"T"`` length),
    initial ``value`` (from the coordinates ``x``) and ``min``/``max``: the motion's range
    where it moves the variable, else the pair's limits, else +-pi (angles) or +-half the
    length scale (lengths) about the value."""
    limits: dict[str, tuple[float, float]] = {}
    for pair in linkage.pairs:
        limits.update({k: (float(a), float(b)) for k, (a, b) in pair.limits.items()})
    out = []
    for k, name in enumerate(linkage.driving_variables):
        i = linkage.index[name]
        kind = "R" if linkage.coordinate_kinds[i] == "R" else "T"
        value = float(x[i])
        lo = hi = value
        if motion is not None and motion.frame_count > 1:
            lo, hi = float(motion.drivers[:, k].min()), float(motion.drivers[:, k].max())
        if hi - lo <= 1e-12 * max(1.0, abs(value)):
            if name in limits:
                lo, hi = limits[name]
            else:
                span = ANGLE_SPAN if kind == "R" else 0.5 * linkage.length_scale
                lo, hi = value - span, value + span
        out.append({"name": name, "kind": kind, "value": value,
                    "min": min(lo, value), "max": max(hi, value)})
    return out


def parameter_ranges(linkage: Linkage, p: np.ndarray) -> list[dict[str, Any]]:
    """One slider per simple parameter: ``name``, ``value`` and a ``min``/``max`` from a
    tenth to twice it (+-1 about zero)."""
    out = []
    for name, value in zip(linkage.parameter_names, map(float, p), strict=True):
        lo, hi = sorted((0.1 * value, 2.0 * value)) if value != 0 else (-1.0, 1.0)
        out.append({"name": name, "value": value, "min": lo, "max": hi})
    return out


def constants_of(linkage: Linkage, state: State) -> dict[str, float]:
    """Simple and derived parameter values at ``state`` (the closed forms' inputs)."""
    values = linkage.expression_values(state)
    names = [*linkage.parameter_names, *linkage.derived]
    return {n: float(values[n]) for n in names}


def closed_form_data(closed_form: Any) -> tuple[list[dict[str, Any]], list[str]]:
    """Per unit of a :class:`~linkc.symbolic.closed_form.ClosedFormLinkage` that is
    available, in evaluation order: the coordinates it solves (``unknowns``, the first
    outputs of its program), which are angles, and its branch in the model's assembly mode;
    and the JavaScript function of each unit's program."""
    from linkc.export.javascript import emit_function

    lk = closed_form.linkage
    reference = closed_form.reference_branch
    chosen = closed_form.branches[reference if reference is not None else 0]
    units, functions = [], []
    for unit, branch in zip(closed_form.units, chosen, strict=True):
        n = len(unit.unknowns)
        units.append({"unknowns": [int(lk.index[v]) for v in unit.unknowns],
                      "angles": [bool(a) for a in unit.angles[:n]], "branch": int(branch)})
        functions.append(emit_function(unit.program))
    return units, functions


def marker_data(linkage: Linkage, state: State) -> list[dict[str, Any]]:
    """Every joint marker: the ``link`` it is on, its ``pair`` and its ``frame`` in the
    link's LLRF."""
    from linkc.export.build_scene import joint_sites

    sites = joint_sites(linkage, state, linkage.expression_values(state))
    return [{"link": link, "frame": flat(s.frame), "lower": bool(s.lower)}
            for link in linkage.links for s in sites.get(link, ())]


def trace_data(linkage: Linkage, traces: Sequence[TracePoint]) -> list[dict[str, Any]]:
    """The traced points: ``name``, ``link`` index and ``point`` in its LLRF."""
    from linkc.export.build_scene import _trace_name

    return [{"name": _trace_name(t), "link": int(linkage.link_index[t.link]),
             "point": [float(v) for v in t.point]} for t in traces]


def motion_data(motion: Motion | None) -> dict[str, Any] | None:
    """What play runs: ``name``, ``cycleTime`` (s), ``times`` (F,) and ``drivers`` (F, m)."""
    if motion is None or motion.frame_count < 2:
        return None
    return {"name": motion.spec.name, "cycleTime": float(motion.cycle_time),
            "times": [float(t) for t in motion.times],
            "drivers": [[float(v) for v in row] for row in motion.drivers]}


def table_data(motion: Motion | None) -> dict[str, Any] | None:
    """The solved motion as a table: ``drivers`` (F, m) and coordinates ``x`` (F, n)."""
    if motion is None or motion.frame_count < 2:
        return None
    return {"drivers": [[float(v) for v in row] for row in motion.drivers],
            "x": [[float(v) for v in row] for row in motion.x]}


def bounds_data(scene: Scene) -> dict[str, Any]:
    """The box of the whole motion: ``center`` and ``radius`` (half its diagonal)."""
    from linkc.export.vrml import scene_bounds

    lo, hi = scene_bounds(scene)
    return {"center": [float(v) for v in 0.5 * (lo + hi)],
            "radius": max(0.5 * float(np.linalg.norm(hi - lo)), 1e-9),
            "min": [float(v) for v in lo], "max": [float(v) for v in hi]}


def solver_of(linkage: Linkage, closed_form: Any, server: bool) -> str:
    """How the page poses the linkage (see the module docstring)."""
    if server:
        return "server"
    if not linkage.loops and linkage.implicit is None:
        return "tree"
    if closed_form is not None and getattr(closed_form, "available", False):
        return "closed-form"
    return "numeric" if linkage.implicit is None else "table"


def page_data(linkage: Linkage, state: State, *, scene: Scene, motion: Motion | None,
              table: Motion | None = None, closed_form: Any = None, server: bool = False,
              traces: Sequence[TracePoint] = (), gltf: str = ""
              ) -> tuple[dict[str, Any], list[str]]:
    """The page's data mapping and the JavaScript functions of its closed forms (empty
    unless the solver is ``"closed-form"``). ``state``: the pose shown first (its
    parameters are the page's); ``scene``: the scene of the motion (its links are what is
    drawn, its extent frames the camera); ``gltf``: the base64 glb of the drawn links."""
    from linkc.export.scene import METRES_PER_UNIT

    solver = solver_of(linkage, closed_form, server)
    loops, functions = closed_form_data(closed_form) if solver == "closed-form" else ([], [])
    data = {
        "format": "linkc-page-1",
        "name": linkage.name,
        "unit": linkage.length_unit,
        "metresPerUnit": METRES_PER_UNIT[linkage.length_unit],
        "mobility": linkage.mobility,
        "solver": solver,
        "links": list(linkage.links),
        "drawn": [v.name for v in scene.links],
        "coordinates": list(linkage.coordinates),
        "kinds": list(linkage.coordinate_kinds),
        "drivers": driver_ranges(linkage, motion, state.x),
        "driverIndex": [int(i) for i in linkage.driving_index],
        "unknownIndex": [int(i) for i in linkage.unknown_index],
        "colScale": [float(v) for v in linkage.col_scale],
        "lengthScale": float(linkage.length_scale),
        "parameters": parameter_ranges(linkage, state.p) if server else [],
        "x0": [float(v) for v in state.x],
        "constants": constants_of(linkage, state),
        "chain": chain_data(linkage, state.p),
        "loops": loops_data(linkage),
        "closedForm": loops,
        "markers": marker_data(linkage, state),
        "traces": trace_data(linkage, traces),
        "motion": motion_data(motion),
        "table": table_data(table if table is not None else motion),
        "bounds": bounds_data(scene),
        "gltf": gltf,
    }
    return data, functions


"""The measures of a batch of designs from the closed form (the fast path of a sweep).

Same measures and columns as :mod:`linkc.design.evaluate` (the numeric path), computed from
the reference branch's closed form over designs x frames (:mod:`linkc.design.closed_frames`):
``assembles`` (the branch is real at the driving values), ``full_rotation:VAR`` (no blocked
interval over a full turn of VAR: the motion when it is one, else a turn from the driving
value), ``dead_points:VAR`` (where the branch stops turning VAR either way), ranges and user
expressions as whole-array reductions over the reached frames; traced points, transmission
angles and ``mobility`` through the generated kernels at the closed-form states.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from linkc.design.closed import ClosedModel, coordinate_env, parameter_env
from linkc.design.closed_frames import (
    ClosedFrames,
    ClosedStates,
    closed_frames,
    reference_states,
)
from linkc.design.closed_paths import blocked_intervals, reach, stop_point
from linkc.design.measures import Measure

TWO_PI = 2.0 * np.pi
#: samples per turn of a driving variable (``dead_points``, ``full_rotation`` off the motion)
TURN_SAMPLES = 72


def motion_variables(plan: Any) -> set[str]:
    """The variables the plan's motion measures read, frame by frame."""
    from linkc.expr import free_names

    out: set[str] = set()
    lk = plan.linkage
    names = set(lk.variables)
    for m in plan.measures:
        if m.kind == "range":
            out.add(m.arg)
        elif m.kind == "expression":
            for _, expr in m.aggregates.values():
                out |= free_names(expr) & names
        elif m.kind in ("trace", "transmission"):
            out |= set(lk.coordinates)
    return out


def covers(model: ClosedModel, plan: Any) -> bool:
    """The closed form gives every variable the plan reads (closing variables of a loop
    solved by a template from the loop pose at the closed-form states)."""
    lk = model.lk
    return all(v in model.provided or v in lk.index or v in model.from_pose
               for v in motion_variables(plan))


def evaluate_closed(plan: Any, P: np.ndarray) -> dict[str, np.ndarray]:
    """The measure columns (name -> (R,)) of the designs ``P`` (R, P)."""
    from linkc.design.turns import covers_turn, motion_turns, turn_columns, wants_dead_points
    from linkc.numeric.motion import driver_frames

    model: ClosedModel = plan.closed
    lk = plan.linkage
    wanted = motion_variables(plan)
    if wanted & set(model.from_pose):
        wanted |= set(model.unknowns)
    kernel = any(m.kind in ("trace", "transmission", "mobility") for m in plan.measures)
    ref = reference_states(model, P, wanted | (set(model.unknowns) if kernel else set()))
    out: dict[str, np.ndarray] = {}
    frames = None
    motion = [m for m in plan.measures if m.needs_motion]
    if motion or motion_turns(plan):
        drivers, _ = driver_frames(lk, plan.spec)
        frames = closed_frames(model, P, ref, drivers, wanted)
        out.update(_motion_columns(plan, P, frames, motion, drivers))
    turns: dict[str, dict[str, np.ndarray]] = {}
    for m in plan.measures:
        if m.kind == "assembles":
            out[m.text] = ref.ok.astype(float)
        elif m.kind == "mobility":
            out[m.text] = _mobility(plan, P, ref)
        elif m.kind in ("full_rotation", "dead_points"):
            both = wants_dead_points(plan, m.arg)
            covered = frames is not None and covers_turn(lk, plan.spec, m.arg)
            if m.arg not in turns:
                turns[m.arg] = _turn(model, P, ref, m.arg, both, frames if covered else None)
            turn_columns(out, m, turns[m.arg])
    return {c: out[c] for c in plan.columns}


# ----------------------------------------------------------------------------- turns
def _turn(model: ClosedModel, P: np.ndarray, ref: ClosedStates, var: str, both: bool,
          frames: ClosedFrames | None) -> dict[str, np.ndarray]:
    """As the numeric ``_turn``: ``full``, and with ``both`` the dead points either way."""
    rows = P.shape[0]
    ok = ref.ok
    full = np.where(ok, 0.0, np.nan)
    lo, hi = np.full(rows, np.nan), np.full(rows, np.nan)
    todo = ok.copy()
    if frames is not None:
        turned = ok & ~frames.locked_up & ~frames.locked_down
        full[turned] = 1.0
        todo = ok & ~turned if both else np.zeros(rows, dtype=bool)
    sel = np.nonzero(todo)[0]
    if sel.size:
        up, down, at_up, at_down = _turn_walk(model, P[sel], var, both)
        full[sel] = (~up).astype(float)
        if both:
            hi[sel[up]] = at_up[up]
            lo[sel[down]] = at_down[down]
    count = np.where(ok, np.isfinite(lo).astype(float) + np.isfinite(hi), np.nan)
    return {"full": full, "lo": lo, "hi": hi, "count": count}


def _turn_walk(model: ClosedModel, P: np.ndarray, var: str, both: bool):
    """Turn ``var`` a full turn up (and down, with ``both``) from the driving values:
    (locked up (r,), locked down, ``var`` where it stops up, where it stops down)."""
    from linkc.design.closed_frames import _driver_env, path_env

    lk = model.lk
    k = lk.driving_variables.index(var)
    d0 = lk.reference.x[lk.driving_index]
    n = TURN_SAMPLES
    offsets = np.arange(-n if both else 0, n + 1) * (TWO_PI / n)
    nodes = np.tile(d0, (offsets.size, 1))
    nodes[:, k] += offsets
    centre = n if both else 0
    params = parameter_env(lk, P)
    env_at = path_env(lk, params, nodes)
    ev = model.evaluate(_driver_env(lk, {**coordinate_env(lk), **params}, nodes))
    rows = P.shape[0]
    active = np.ones(rows, dtype=bool)
    blocked, dip = blocked_intervals(model, ev, (rows, offsets.size), env_at, active)
    first, last = reach(blocked, centre)
    up = last < offsets.size - 1
    down = first > 0 if both else np.zeros(rows, dtype=bool)
    at_up, at_down = np.full(rows, np.nan), np.full(rows, np.nan)
    for flags, ends, way, target in ((up, last, 1, at_up), (down, first, -1, at_down)):
        r = np.nonzero(flags)[0]
        if r.size:
            t = stop_point(model, env_at, dip, r, ends[r], way)
            target[r] = d0[k] + (t - centre) * (TWO_PI / n)
    return up, down, at_up, at_down


# ----------------------------------------------------------------------------- motion
def _motion_columns(plan: Any, P: np.ndarray, frames: ClosedFrames, motion: list[Measure],
                    drivers: np.ndarray) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    kernel = [m for m in motion if m.kind in ("trace", "transmission")]
    for m in motion:
        if m.kind == "range":
            lo, hi = _min_max(frames.values[m.arg], frames.reached)
            out[m.columns[0]], out[m.columns[1]] = lo, hi
        elif m.kind == "expression":
            out[m.text] = _expression(plan, P, frames, m)
    if kernel:
        out.update(_kernel_measures(plan, P, frames, kernel, drivers))
    return out


def _min_max(v: np.ndarray, reached: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    seen = reached.any(axis=1)
    lo = np.where(reached, v, np.inf).min(axis=1)
    hi = np.where(reached, v, -np.inf).max(axis=1)
    return np.where(seen, lo, np.nan), np.where(seen, hi, np.nan)


def _expression(plan: Any, P: np.ndarray, frames: ClosedFrames, m: Measure) -> np.ndarray:
    """A user measure: aggregates over the reached frames, as the numeric accumulator
    (NaN values are left out of min, max and the sum; the mean divides by the frames)."""
    from linkc.design.params import expression_function
    from linkc.expr import free_names

    lk = plan.linkage
    rows = P.shape[0]
    params = parameter_env(lk, P)
    reached = frames.reached
    count = reached.sum(axis=1)
    nf = reached.shape[1]
    index = np.arange(nf)
    first_f = np.where(reached, index, nf).min(axis=1)
    last_f = np.where(reached, index, -1).max(axis=1)
    values: dict[str, np.ndarray] = {}
    for name, (agg, expr) in m.aggregates.items():
        names = sorted(free_names(expr))
        args = [frames.values[n] if n in frames.values else params[n] for n in names]
        v = expression_function(names, expr)(*args) if names else np.asarray(
            float(expr))
        v = np.broadcast_to(v, reached.shape)
        use = reached & np.isfinite(v)
        if agg in ("min", "max"):
            values[name] = _min_max(v, use)[0 if agg == "min" else 1]
        elif agg == "mean":
            total = np.where(use, v, 0.0).sum(axis=1)
            with np.errstate(all="ignore"):
                values[name] = np.where(count > 0, total / count, np.nan)
        else:
            f = first_f if agg == "first" else last_f
            pick = np.clip(f, 0, nf - 1)
            values[name] = np.where(count > 0, v[np.arange(rows), pick], np.nan)
    flat = parameter_env(lk, P, column=False)
    names = sorted(free_names(m.outer))
    args = [values[n] if n in values else flat[n] for n in names]
    outer = expression_function(names, m.outer)(*args) if names else np.full(
        rows, float(m.outer))
    return np.where(count > 0, np.broadcast_to(outer, (rows,)), np.nan)


def _states(lk: Any, frames: ClosedFrames, drivers: np.ndarray, f: int) -> np.ndarray:
    """Coordinates (R, n) at frame ``f`` (reference values for coordinates not solved)."""
    rows = frames.reached.shape[0]
    x = np.tile(lk.reference.x, (rows, 1))
    x[:, lk.driving_index] = drivers[f]
    for name in lk.coordinates:
        if name in frames.values:
            x[:, lk.index[name]] = frames.values[name][:, f]
    return x


def _kernel_measures(plan: Any, P: np.ndarray, frames: ClosedFrames, measures: list[Measure],
                     drivers: np.ndarray) -> dict[str, np.ndarray]:
    """Traced points and transmission angles: the numeric accumulators fed with the
    closed-form frames (forward from the start frame, then backward)."""
    from linkc.design.accumulate import accumulators
    from linkc.design.batch import Bound
    from linkc.design.frames import FrameData

    lk = plan.linkage
    bound = Bound(lk, P)
    accs = accumulators(bound, measures, P)
    nf = frames.reached.shape[1]
    f0 = frames.start
    for direction, order in ((1, range(f0, nf)), (-1, range(f0 - 1, -1, -1))):
        for f in order:
            rows = np.nonzero(frames.reached[:, f])[0]
            if rows.size == 0:
                break
            x = _states(lk, frames, drivers, f)[rows]
            t, _ = bound.forward(x, rows)
            fd = FrameData(f, rows, x, t, {}, direction)
            for a in accs:
                a.update(fd)
    out: dict[str, np.ndarray] = {}
    for a in accs:
        out.update(a.columns(P.shape[0]))
    return out


def _mobility(plan: Any, P: np.ndarray, ref: ClosedStates) -> np.ndarray:
    from linkc.design.batch import Bound
    from linkc.design.mobility import mobility

    lk = plan.linkage
    x = np.tile(lk.reference.x, (P.shape[0], 1))
    for name in lk.coordinates:
        if name in ref.values:
            x[:, lk.index[name]] = ref.values[name]
    return mobility(Bound(lk, P), x, ref.ok)

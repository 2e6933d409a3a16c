"""The motion of many designs from the closed form: designs x frames as whole arrays.

The same definitions as the numeric continuation (:mod:`linkc.design.frames`):

- a design's reference state is its reference branch at the model's driving values;
  angles are unwrapped along the straight path of parameters from the model's
  (:data:`PARAM_SAMPLES` samples), as the parameter continuation carries them;
- the motion starts at the frame nearest the driving values (reached from them along a
  straight segment of :data:`SEGMENT_SAMPLES` samples) and goes forward to the last frame
  and backward to the first; it stops before the first interval between frames that is
  blocked (:mod:`linkc.design.closed_paths`: the branch is not real at a frame or a margin
  dips below zero between two frames), so that a lock between sampled frames is found as
  the march finds it;
- angles are unwrapped frame to frame from the start frame (loop-closing angles start in
  (-pi, pi] as the loop pose gives them, less the pair's pose offset).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from linkc.design.closed import ClosedModel, coordinate_env, parameter_env
from linkc.design.closed_paths import blocked_intervals, reach

TWO_PI = 2.0 * np.pi
#: samples of the straight parameter path from the model's parameters to a design's
PARAM_SAMPLES = 8
#: samples of the segment from the driving values to the motion's start frame
SEGMENT_SAMPLES = 8
#: designs evaluated together over the frames (the intermediates stay in cache)
BLOCK = 128


@dataclass
class ClosedStates:
    """Designs at the model's driving values: ``ok`` (R,) the branch is real there,
    ``values`` (name -> (R,)) of the outputs asked for, angles unwrapped as the parameter
    continuation carries them."""

    ok: np.ndarray
    values: dict[str, np.ndarray]


@dataclass
class ClosedFrames:
    """The motion: ``values`` (name -> (R, F), unwrapped along the motion), ``reached``
    (R, F), ``start`` frame, ``locked_up`` / ``locked_down`` (R,) (the motion stopped
    before its last / first frame)."""

    values: dict[str, np.ndarray]
    reached: np.ndarray
    start: int
    locked_up: np.ndarray
    locked_down: np.ndarray


def _nearest(v: Any, target: Any) -> Any:
    """``v`` shifted by whole turns to the nearest of ``target``."""
    return v + TWO_PI * np.round((target - v) / TWO_PI)


def reference_states(model: ClosedModel, P: np.ndarray, wanted: set[str]) -> ClosedStates:
    """The designs ``P`` (R, P) at the model's driving values (see the module docstring)."""
    lk = model.lk
    p0 = lk.reference.p
    base = coordinate_env(lk)
    names = [v for v in wanted if v in model.provided]
    angles = [v for v in names if model.is_angle[v] and v in lk.index]
    prev = {v: base[v] for v in angles}
    for j in range(1 if angles else PARAM_SAMPLES, PARAM_SAMPLES + 1):
        Pj = P if j == PARAM_SAMPLES else p0 + (j / PARAM_SAMPLES) * (P - p0)
        ev = model.evaluate({**base, **parameter_env(lk, Pj, column=False)},
                            angles if j < PARAM_SAMPLES else names)
        for v in angles:
            got = np.broadcast_to(ev.values[v], (P.shape[0],))
            prev[v] = np.where(np.isfinite(got), _nearest(got, prev[v]), prev[v])
    ok = np.broadcast_to(ev.ok, (P.shape[0],)).copy()
    values = {}
    for v in names:
        got = prev[v] if v in prev else np.broadcast_to(ev.values[v], (P.shape[0],))
        values[v] = np.where(ok, got, np.nan)
    return ClosedStates(ok, values)


def start_frame(lk: Any, drivers: np.ndarray) -> int:
    """The frame of ``drivers`` (F, m) nearest the model's drive values (scaled)."""
    di = lk.driving_index
    dist = np.max(np.abs((drivers - lk.reference.x[di]) / lk.col_scale[di]), axis=1,
                  initial=0.0)
    return int(np.argmin(dist))


def _driver_env(lk: Any, base: dict[str, Any], drivers: np.ndarray) -> dict[str, Any]:
    """``base`` with the driving variables set to rows (1, K) of ``drivers`` (K, m)."""
    env = dict(base)
    for k, name in enumerate(lk.driving_variables):
        col = drivers[:, k]
        env[name] = float(col[0]) if np.all(col == col[0]) else col[None, :]
    return env


def path_env(lk: Any, params: dict[str, Any], nodes: np.ndarray):
    """``env_at(rows, t)`` of the piecewise-linear driver path through ``nodes`` (K, m)."""
    base = coordinate_env(lk)

    def env_at(rows: np.ndarray, t: np.ndarray) -> dict[str, Any]:
        k = np.clip(np.floor(t).astype(np.intp), 0, nodes.shape[0] - 2)
        s = (t - k)[:, None]
        d = nodes[k] + s * (nodes[k + 1] - nodes[k])
        env = dict(base)
        for name, v in params.items():
            env[name] = v[rows, 0] if isinstance(v, np.ndarray) else v
        for j, name in enumerate(lk.driving_variables):
            env[name] = d[:, j]
        return env

    return env_at


def _walk(model: ClosedModel, params: dict[str, Any], nodes: np.ndarray, rows: int,
          active: np.ndarray, wanted: list[str]):
    """Evaluate the path through ``nodes`` (K + 1, m): (evaluation, blocked, dip)."""
    lk = model.lk
    ev = model.evaluate(_driver_env(lk, {**coordinate_env(lk), **params}, nodes), wanted,
                        BLOCK)
    shape = (rows, nodes.shape[0])
    blocked, dip = blocked_intervals(model, ev, shape, path_env(lk, params, nodes), active)
    return ev, blocked, dip


def _segment(model: ClosedModel, params: dict[str, Any], ref: ClosedStates,
             target: np.ndarray, wanted: list[str]) -> tuple[np.ndarray, dict[str, Any]]:
    """Reach ``target`` (m,) from the driving values: (rows that do, start values)."""
    lk = model.lk
    d0 = lk.reference.x[lk.driving_index]
    if np.array_equal(target, d0):
        return ref.ok.copy(), dict(ref.values)
    t = (np.arange(SEGMENT_SAMPLES + 1) / SEGMENT_SAMPLES)[:, None]
    nodes = d0 + t * (target - d0)
    rows = ref.ok.shape[0]
    ev, blocked, _ = _walk(model, params, nodes, rows, ref.ok, wanted)
    ok = ref.ok & ~blocked.any(axis=1)
    values = {}
    for v in wanted:
        prev = ref.values[v]
        if model.is_angle[v] and v in lk.index:
            got = np.broadcast_to(ev.values[v], (rows, nodes.shape[0]))
            for j in range(1, nodes.shape[0]):
                prev = _nearest(got[:, j], prev)
        else:
            prev = np.broadcast_to(ev.values[v], (rows, nodes.shape[0]))[:, -1]
        values[v] = prev
    return ok, values


def closed_frames(model: ClosedModel, P: np.ndarray, ref: ClosedStates, drivers: np.ndarray,
                  wanted: set[str]) -> ClosedFrames:
    """The motion ``drivers`` (F, m) of the designs ``P`` from their states ``ref``."""
    lk = model.lk
    rows, nf = P.shape[0], drivers.shape[0]
    names = [v for v in wanted if v in model.provided]
    params = parameter_env(lk, P)
    f0 = start_frame(lk, drivers)
    active, start = _segment(model, params, ref, drivers[f0], names)
    ev, blocked, _ = _walk(model, params, drivers, rows, active, names)
    lo, hi = reach(blocked, f0)
    f = np.arange(nf)
    reached = active[:, None] & (f >= lo[:, None]) & (f <= hi[:, None])
    values: dict[str, np.ndarray] = {}
    for v in wanted:
        if v in model.provided:
            raw = np.broadcast_to(ev.values[v], (rows, nf))
            if model.is_angle[v]:
                # whole turns away from the start frame's value removed first: an angle that
                # stays within half a turn of it needs no unwrapping then
                raw = raw - TWO_PI * np.round((raw - raw[:, f0:f0 + 1]) / TWO_PI)
                turns = _turns(raw, reached)
                if v in lk.index:  # carried continuously by the march: large steps refined
                    _refine_turns(model, path_env(lk, params, drivers), v, raw, reached, turns,
                                  _driver_steps(lk, drivers))
                raw = _unwrapped(model, v, raw, start[v], f0, turns)
            values[v] = raw
        elif v in model.from_pose:
            continue
        elif v in lk.driving_variables:
            values[v] = np.broadcast_to(drivers[:, lk.driving_variables.index(v)], (rows, nf))
        else:
            values[v] = np.full((rows, nf), float(lk.reference.x[lk.index[v]]))
    pose = [v for v in wanted if v in model.from_pose]
    if pose:
        values.update(_pose_values(model, P, values, drivers, reached, pose, f0))
    stuck = ref.ok & ~active  # the start frame is out of reach: locked both ways
    return ClosedFrames(values, reached, f0, stuck | (active & (hi < nf - 1)),
                        stuck | (active & (lo > 0)))


def _pose_values(model: ClosedModel, P: np.ndarray, values: dict[str, np.ndarray],
                 drivers: np.ndarray, reached: np.ndarray, names: list[str], f0: int
                 ) -> dict[str, np.ndarray]:
    """Loop-closing variables ``names`` (R, F) from the loop poses at the reached states
    (the generated forward kinematics), unwrapped along the motion."""
    from linkc.design.batch import Bound

    lk = model.lk
    rows, nf = reached.shape
    r, f = np.nonzero(reached)
    x = np.tile(lk.reference.x, (r.size, 1))
    x[:, lk.driving_index] = drivers[f]
    for name in model.unknowns:
        x[:, lk.index[name]] = values[name][r, f]
    out = {n: np.full((rows, nf), np.nan) for n in names}
    if r.size:
        bound = Bound(lk, P)
        _, es = bound.forward(x, r)
        got = bound.variables(x, es)
        for n in names:
            out[n][r, f] = got[n]
    for n in names:
        if model.from_pose[n]:
            out[n] = _carried(out[n], f0)
    return out


def _carried(raw: np.ndarray, f0: int) -> np.ndarray:
    """Angles (R, F) unwrapped frame to frame from their value at the start frame."""
    return _apply_turns(raw, _turns(raw, np.isfinite(raw)), f0, raw[:, f0])


def _turns(raw: np.ndarray, reached: np.ndarray) -> np.ndarray:
    """Whole turns (R, F - 1) to add going from each frame to the next so that angles move
    by at most half a turn between reached frames (0 elsewhere)."""
    step = raw[:, :-1] - raw[:, 1:]
    turns = np.zeros(step.shape)
    jumps = np.nonzero(np.any(np.abs(step) > np.pi, axis=1))[0]  # NaN: not reached
    if jumps.size:
        both = reached[jumps, :-1] & reached[jumps, 1:]
        turns[jumps] = np.where(both, np.round(step[jumps] / TWO_PI), 0.0)
    return turns


#: a tree angle moving more than this (rad) between two frames, or frames further apart
#: than :data:`FAR` (scaled driver step), is followed through sub-steps of at most
#: :data:`SUB_STEP` (as the continuation carries it continuously)
LARGE_STEP = 0.5 * np.pi
FAR = 0.25
SUB_STEP = 0.05


def _driver_steps(lk: Any, drivers: np.ndarray) -> np.ndarray:
    """Largest scaled driver change (F - 1,) between consecutive frames."""
    d = np.abs(np.diff(drivers, axis=0)) / lk.col_scale[lk.driving_index]
    return np.max(d, axis=1, initial=0.0)


def _refine_turns(model: ClosedModel, env_at, name: str, raw: np.ndarray,
                  reached: np.ndarray, turns: np.ndarray, steps: np.ndarray) -> None:
    """Correct ``turns`` in place where ``name`` may wind between two reached frames (see
    :data:`LARGE_STEP`): the change summed over sub-steps of the interval."""
    from linkc.symbolic.closed_form import wrap_angles

    step = raw[:, 1:] - raw[:, :-1]
    with np.errstate(invalid="ignore"):
        r, k = np.nonzero(np.abs(step) > LARGE_STEP)  # |wrapped step| <= |step|
        keep = np.abs(wrap_angles(step[r, k])) > LARGE_STEP
    r, k = r[keep], k[keep]
    far = np.nonzero(steps > FAR)[0]
    if far.size:
        rf, kf = np.nonzero(np.ones((raw.shape[0], far.size), dtype=bool))
        r, k = np.concatenate([r, rf]), np.concatenate([k, far[kf]])
    both = reached[r, k] & reached[r, k + 1]
    r, k = r[both], k[both]
    if r.size == 0:
        return
    n = max(4, int(np.ceil(float(np.max(steps[k])) / SUB_STEP)))
    prev = raw[r, k]
    moved = np.zeros(r.size)
    for j in range(1, n + 1):
        v = raw[r, k + 1] if j == n else np.broadcast_to(
            model.evaluate(env_at(r, k + j / n), [name]).values[name], r.shape)
        moved += wrap_angles(v - prev)
        prev = v
    turns[r, k] = np.round((moved - step[r, k]) / TWO_PI)


def _apply_turns(raw: np.ndarray, turns: np.ndarray, f0: int, first: np.ndarray
                 ) -> np.ndarray:
    """``raw`` (R, F) plus the whole turns accumulated from the start frame ``f0``,
    shifted so that the start frame holds ``first``."""
    if not np.any(turns):
        return raw + (first - raw[:, f0])[:, None]
    total = np.concatenate([np.zeros((raw.shape[0], 1)), np.cumsum(turns, axis=1)], axis=1)
    total -= total[:, f0:f0 + 1]
    return raw + TWO_PI * total + (first - raw[:, f0])[:, None]


def _closing_offset(lk: Any, name: str) -> float:
    for lp in lk.loops:
        if name in lp.closing_variables:
            return float(lk.pairs[lp.pair_index].pose.get(name, 0.0))
    return 0.0


def _unwrapped(model: ClosedModel, name: str, raw: np.ndarray, start: np.ndarray,
               f0: int, turns: np.ndarray) -> np.ndarray:
    """``raw`` angles (R, F) unwrapped from the start frame ``f0`` by ``turns``."""
    from linkc.symbolic.closed_form import wrap_angles

    lk = model.lk
    if name in lk.index:  # a tree coordinate: where the continuation carries it
        first = _nearest(raw[:, f0], start)
    else:  # a loop-closing angle: as the loop pose gives it at the start frame
        off = _closing_offset(lk, name)
        first = wrap_angles(raw[:, f0] + off) - off
    return _apply_turns(raw, turns, f0, first)

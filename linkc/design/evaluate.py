"""Evaluating the measures of a batch of designs (one row each): the work of one chunk.

:func:`evaluate_designs` assembles every design (parameter continuation from the model's
reference), solves the motion of the designs that assemble when a measure needs it
(:mod:`linkc.design.frames`), turns the driving variables of ``full_rotation`` and
``dead_points`` a full turn either way when the motion does not already tell, and fills
every measure's columns. Columns are float arrays (R,), NaN where a measure does not apply.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from linkc.compiler.model import Linkage
from linkc.design.accumulate import accumulators
from linkc.design.batch import Bound
from linkc.design.frames import Frames, solve_frames, visit
from linkc.design.march import assemble, dead_point, march
from linkc.design.measures import Measure
from linkc.design.mobility import mobility as _mobility
from linkc.design.turns import covers_turn as _covers_turn
from linkc.design.turns import motion_turns as _motion_turns
from linkc.design.turns import turn_columns, wants_dead_points
from linkc.numeric.core import single_threaded_blas
from linkc.numeric.motion import MotionSpec, driver_frames

TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class Plan:
    """What to evaluate for designs of ``linkage``: the ``measures`` and the motion
    ``spec`` they are measured over (None when no measure needs a motion); ``closed``,
    the reference branch's :class:`~linkc.design.closed.ClosedModel` when the designs
    are evaluated from the closed form (None: numeric continuation)."""

    linkage: Linkage
    measures: tuple[Measure, ...]
    spec: MotionSpec | None = None
    closed: Any = None

    @property
    def columns(self) -> tuple[str, ...]:
        return tuple(c for m in self.measures for c in m.columns)


def evaluate_designs(plan: Plan, P: np.ndarray) -> dict[str, np.ndarray]:
    """The measure columns (name -> (R,) floats) of the designs ``P`` (R, P)."""
    with single_threaded_blas():
        if plan.closed is not None:
            from linkc.design.closed_eval import evaluate_closed

            return evaluate_closed(plan, np.asarray(P, dtype=float))
        return _evaluate(plan, np.asarray(P, dtype=float))


def _evaluate(plan: Plan, P: np.ndarray) -> dict[str, np.ndarray]:
    lk = plan.linkage
    rows = P.shape[0]
    x_ref, ok = assemble(lk, P)
    bound = Bound(lk, P)
    ids = np.arange(rows)
    if ok.any():
        _, es = bound.forward(x_ref[ok], ids[ok])
        ok[ok] = ~bound.invalid(x_ref[ok], ids[ok], es)
    out: dict[str, np.ndarray] = {}
    frames = None
    if any(m.needs_motion for m in plan.measures) or _motion_turns(plan):
        if plan.spec is None:
            raise ValueError("a measure needs a motion but the plan has none")
        drivers, _ = driver_frames(lk, plan.spec)
        frames = solve_frames(bound, x_ref, ok, drivers)
        motion_measures = [m for m in plan.measures if m.needs_motion]
        if motion_measures:
            accs = accumulators(bound, motion_measures, P)
            need_vars = any(a.needs_variables for a in accs)
            visit(bound, frames, lambda fd: [a.update(fd) for a in accs], need_vars)
            for a in accs:
                out.update(a.columns(rows))
    turns: dict[str, dict[str, np.ndarray]] = {}
    for m in plan.measures:
        if m.kind == "assembles":
            out[m.text] = ok.astype(float)
        elif m.kind == "mobility":
            out[m.text] = _mobility(bound, x_ref, ok)
        elif m.kind in ("full_rotation", "dead_points"):
            both = wants_dead_points(plan, m.arg)
            if m.arg not in turns:
                turns[m.arg] = _turn(bound, x_ref, ok, m.arg, both, frames, plan.spec)
            turn_columns(out, m, turns[m.arg])
    return {c: out[c] for c in plan.columns}


# ----------------------------------------------------------------------------- turns
def _turn(bound: Bound, x_ref: np.ndarray, ok: np.ndarray, var: str, both: bool,
          frames: Frames | None, spec: MotionSpec | None) -> dict[str, np.ndarray]:
    """``full`` (1 where ``var`` turns fully), and with ``both`` the dead points either way
    of a turn (``count``, ``lo``, ``hi``: ``var`` at the dead points, NaN if none)."""
    lk = bound.lk
    rows = x_ref.shape[0]
    k = lk.driving_variables.index(var)
    col = lk.index[var]
    e = np.zeros(lk.mobility)
    e[k] = 1.0
    full = np.where(ok, 0.0, np.nan)
    lo, hi = np.full(rows, np.nan), np.full(rows, np.nan)
    todo = ok.copy()
    if frames is not None and spec is not None and _covers_turn(lk, spec, var):
        turned = ok & ~frames.locked_up & ~frames.locked_down
        full[turned] = 1.0
        todo = ok & ~turned if both else np.zeros(rows, dtype=bool)
    sel = np.nonzero(todo)[0]
    if sel.size:
        d0 = lk.reference.x[lk.driving_index]
        ways = (1.0, -1.0) if both else (1.0,)
        nodes = np.concatenate([np.broadcast_to(np.stack([d0, d0 + w * TWO_PI * e]),
                                                (sel.size, 2, e.size)) for w in ways])
        w = march(bound, np.tile(x_ref[sel], (len(ways), 1)), np.tile(sel, len(ways)),
                  np.ascontiguousarray(nodes), np.ones(len(ways) * sel.size, int))
        locked_up = w.locked[: sel.size]
        full[sel] = (~locked_up).astype(float)
        for j, way in enumerate(ways):
            part = slice(j * sel.size, (j + 1) * sel.size)
            stuck = w.locked[part]
            if not both or not stuck.any():
                continue
            y, good = dead_point(bound, w.lock_x[part][stuck], sel[stuck], way * e)
            target = hi if way > 0 else lo
            rows_dp = sel[stuck][good]
            target[rows_dp] = y[good, col]
    count = np.where(ok, np.isfinite(lo).astype(float) + np.isfinite(hi), np.nan)
    return {"full": full, "lo": lo, "hi": hi, "count": count}

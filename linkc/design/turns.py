"""Whether a sweep's motion is a full turn of a driving variable (then the motion itself
tells which designs turn fully; both evaluation paths use this rule)."""

from __future__ import annotations

from typing import Any

import numpy as np

from linkc.compiler.model import Linkage
from linkc.numeric.motion import MotionSpec, driver_frames

TWO_PI = 2.0 * np.pi


def motion_turns(plan: Any) -> bool:
    """Whether the plan's motion is a full turn of a ``full_rotation`` variable (then it
    is solved anyway and tells which designs turn fully)."""
    if plan.spec is None:
        return False
    return any(m.kind == "full_rotation" and covers_turn(plan.linkage, plan.spec, m.arg)
               for m in plan.measures) and any(m.needs_motion for m in plan.measures)


def covers_turn(lk: Linkage, spec: MotionSpec, var: str) -> bool:
    """The motion drives ``var`` alone, monotonically, over at least a full turn."""
    drivers, _ = driver_frames(lk, spec)
    k = lk.driving_variables.index(var)
    others = np.delete(drivers, k, axis=1)
    ref = np.delete(lk.reference.x[lk.driving_index], k)
    col = drivers[:, k]
    steps = np.diff(col)
    monotone = bool(np.all(steps >= 0) or np.all(steps <= 0))
    return bool(np.all(others == ref) and monotone and abs(col[-1] - col[0]) >= TWO_PI - 1e-9)


def wants_dead_points(plan: Any, var: str) -> bool:
    """Whether the plan also measures ``dead_points:var`` (the turn walk then records them)."""
    return any(q.kind == "dead_points" and q.arg == var for q in plan.measures)


def turn_columns(out: dict[str, np.ndarray], m: Any, res: dict[str, np.ndarray]) -> None:
    """Write a turn walk's result ``res`` into the columns of measure ``m``:
    ``full_rotation`` one column, ``dead_points`` its count, ``:min`` and ``:max``."""
    if m.kind == "full_rotation":
        out[m.text] = res["full"]
    else:
        out[m.text], out[f"{m.text}:min"], out[f"{m.text}:max"] = (
            res["count"], res["lo"], res["hi"])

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

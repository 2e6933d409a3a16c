"""``--time A..B``: the motion of a model whose ``drive:`` uses the time t (animate)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from linkc.errors import UsageError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage
    from linkc.numeric.motion import MotionSpec


def time_spec(linkage: Linkage, text: str, values: Mapping[str, float], frames: int | None,
              resolution: int | None, cycle_time: float | None) -> MotionSpec:
    """``--time A..B`` of a model whose drive: uses t: ``frames`` times evenly from A to B
    (default 51), the driving values from the time functions; the animation lasts B - A
    seconds unless ``--cycle-time``."""
    import numpy as np

    from linkc.cli.ranges import parse_time_range
    from linkc.numeric.frames import DEFAULT_FRAMES
    from linkc.numeric.rates import driver_law, time_motion

    law = driver_law(linkage)
    if not law.timed:
        raise UsageError("--time needs a model whose drive: values use the time t (e.g. "
                         "drive: {q1: omega*t}); use --drive VAR=A..B")
    if resolution is not None:
        raise UsageError("--resolution is for keyframes; give --frames N with --time")
    start, end = parse_time_range(text, values)
    if not end > start:
        raise UsageError(f"--time A..B needs B > A, got {text!r}")
    count = frames or DEFAULT_FRAMES
    if count < 2:
        raise UsageError(f"--frames must be at least 2 with --time, got {count}")
    from linkc.budgets import check_frames

    check_frames(count, usage=True)  # before the times are made
    return time_motion(linkage, law, np.linspace(start, end, count), cycle_time)

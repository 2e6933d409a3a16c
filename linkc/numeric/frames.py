"""Choosing the frames to solve: the motion spec of an animation (a model's motion, drives
or keyframes) and the frames of a kinematic analysis (one pose, a drive, a motion or a time
range of a time-driven model) with the abscissa they are reported against.

Values in radians and model lengths, times in seconds; abscissas of angles in degrees.
Bad values are :class:`ArgumentError` naming the parameter.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from linkc.compiler.model import Linkage, State
from linkc.errors import ArgumentError, Diagnostic
from linkc.numeric.motion import MotionSpec
from linkc.numeric.rates import DriverLaw

#: Frames of a drive or a time range when no count is given.
DEFAULT_FRAMES = 51


class Drive(NamedTuple):
    """Drive ``variable`` from ``start`` to ``end`` (radians or model lengths)."""

    variable: str
    start: float
    end: float


def check_timing(*, frames: int | None = None, resolution: int | None = None,
                 cycle_time: float | None = None) -> None:
    """The frame count (at least 2), resolution (at least 1, not with ``frames``) and
    cycle time (positive, seconds) of an animation."""
    if frames is not None and resolution is not None:
        raise ArgumentError("`frames` and `resolution` cannot be combined; choose one")
    if frames is not None and frames < 2:
        raise ArgumentError(f"`frames` must be at least 2, got {frames}")
    if resolution is not None and resolution < 1:
        raise ArgumentError(f"`resolution` must be at least 1, got {resolution}")
    if cycle_time is not None and not cycle_time > 0:
        raise ArgumentError(f"`cycle_time` must be positive, got {cycle_time:g}")


def motion_spec(
    linkage: Linkage,
    *,
    motion: str | None = None,
    drives: Sequence[Drive] = (),
    keyframes: Sequence[Mapping[str, float]] = (),
    frames: int | None = None,
    resolution: int | None = None,
    cycle_time: float | None = None,
) -> MotionSpec:
    """The motion of exactly one of: the model's motion ``motion``, ``drives`` (every
    variable together from its start to its end: two keyframes) or ``keyframes``;
    ``frames``/``resolution``/``cycle_time`` override the defaults (see
    :func:`check_timing`)."""
    from linkc.numeric import motion as mo

    given = [n for n, v in (("`motion`", motion), ("`drives`", drives),
                            ("`keyframes`", keyframes)) if v]
    if len(given) != 1:
        raise ArgumentError(f"give one of `motion`, `drives` or `keyframes` (got "
                            f"{', '.join(given) or 'none'})")
    check_timing(frames=frames, resolution=resolution, cycle_time=cycle_time)
    if motion:
        return mo.motion_from_document(linkage, motion, resolution=resolution, frames=frames,
                                       cycle_time=cycle_time)
    if drives:
        start = {d.variable: d.start for d in drives}
        end = {d.variable: d.end for d in drives}
        keyframes = [start, end]
    return mo.motion_from_keyframes(linkage, keyframes, resolution=resolution, frames=frames,
                                    cycle_time=cycle_time)


def time_motion(linkage: Linkage, time: tuple[float, float], *, frames: int | None = None,
                cycle_time: float | None = None) -> MotionSpec:
    """The motion of a linkage driven by the time t (``drive: {q1: omega*t}``) from
    ``time`` = (A, B) seconds: ``frames`` (default :data:`DEFAULT_FRAMES`) evenly spaced
    times, the driving values of the time functions there (drivers without one keep the
    model's; :func:`linkc.numeric.rates.time_motion`), played in B - A seconds unless
    ``cycle_time`` (so an animation's time is t - A)."""
    from linkc.budgets import check_frames
    from linkc.numeric.rates import driver_law
    from linkc.numeric.rates import time_motion as through_times

    law = driver_law(linkage)
    if not law.timed:
        raise ArgumentError("`time` needs a model whose drive: values use the time t (e.g. "
                            "drive: {q1: omega*t})")
    start, end = (float(v) for v in time)
    if not end > start:
        raise ArgumentError(f"`time` must run forwards (B > A), got {start:g}..{end:g}")
    check_timing(frames=frames, cycle_time=cycle_time)
    count = DEFAULT_FRAMES if frames is None else frames
    if count < 2:
        raise ArgumentError(f"`time` needs at least 2 frames, got {count}")
    check_frames(count, usage=True, what=f"`frames` {count}")  # before the times are made
    return through_times(linkage, law, np.linspace(start, end, count), cycle_time)


@dataclass(frozen=True, eq=False)
class AnalysisFrames:
    """Solved ``states`` (N), their ``times`` (N,) in seconds or None (not time-driven),
    the abscissa ``axis`` (N,) they are reported against and its ``axis_label`` (a
    changing driving variable, in degrees for angles; the time; or the frame number), and
    the ``warnings`` of the solve."""

    states: list[State]
    times: np.ndarray | None
    axis_label: str
    axis: np.ndarray
    warnings: tuple[Diagnostic, ...] = ()


def driver_axis(linkage: Linkage, name: str) -> tuple[str, float]:
    """Label and factor of the abscissa of driving variable ``name``: degrees for angles,
    model lengths otherwise."""
    if linkage.coordinate_kinds[linkage.index[name]] == "R":
        return f"{name} (deg)", 180.0 / math.pi
    return f"{name} ({linkage.length_unit})", 1.0


def analysis_frames(
    linkage: Linkage,
    law: DriverLaw,
    *,
    values: Mapping[str, float] | None = None,
    drive: Drive | None = None,
    motion: str | None = None,
    time: tuple[float, float] | None = None,
    frames: int | None = None,
) -> AnalysisFrames:
    """The frames of a kinematic analysis of ``linkage`` moving by ``law``, from at most
    one of: ``values`` (one pose; for a time-driven law, ``{"t": seconds}``, default 0), a
    ``drive``, the model's ``motion``, or a ``time`` range (A, B) in seconds (time-driven
    laws only). ``frames``: how many (default :data:`DEFAULT_FRAMES` for drives and time
    ranges, the motion's own otherwise)."""
    given = [n for n, v in (("`values`", values), ("`drive`", drive), ("`motion`", motion),
                            ("`time`", time)) if v]
    if len(given) > 1:
        raise ArgumentError(f"give one of `values`, `drive`, `motion`, `time` (got "
                            f"{', '.join(given)})")
    if frames is not None and frames < 1:
        raise ArgumentError(f"`frames` must be at least 1, got {frames}")
    if law.timed:
        return _time_frames(linkage, law, values or {}, drive, motion, time, frames)
    if time:
        raise ArgumentError("`time` needs a model whose drive: values use the time t "
                            "(e.g. drive: {q1: omega*t})")
    return _driver_frames(linkage, values or {}, drive, motion, frames)


def _time_frames(linkage: Linkage, law: DriverLaw, values: Mapping[str, float], drive: Drive | None,
                 motion: str | None, time: tuple[float, float] | None, frames: int | None
                 ) -> AnalysisFrames:
    """Frames of a time-driven model: a time range, or one time ``values["t"]`` (0)."""
    from linkc.numeric import rates

    if drive or motion:
        raise ArgumentError("this model is driven by the time t (drive: uses t): give a "
                            "`time` range or `values` {t: ...}, not a drive or a motion")
    if time:
        count = frames or DEFAULT_FRAMES
        lo, hi = time
        times = np.linspace(lo, hi, count) if count > 1 else np.array([lo])
    else:
        extra = sorted(set(values) - {"t"})
        if extra:
            raise ArgumentError(f"`values` {extra[0]}: in a time-driven model only t can be "
                                "set (t is the only driver)")
        times = np.array([values.get("t", 0.0)])
    states = rates.solve_time_frames(linkage, law, times)
    return AnalysisFrames(states, times, "time t (s)", times)


def _driver_frames(linkage: Linkage, values: Mapping[str, float], drive: Drive | None,
                   motion: str | None, frames: int | None) -> AnalysisFrames:
    """Frames of a model driven by its driving variables: one pose, a drive or a motion."""
    from linkc.numeric.motion import motion_from_document, motion_from_keyframes, solve_motion
    from linkc.numeric.pose import solve_pose

    if drive:
        spec = motion_from_keyframes(linkage, [{drive.variable: drive.start},
                                               {drive.variable: drive.end}],
                                     frames=frames or DEFAULT_FRAMES)
    elif motion:
        spec = motion_from_document(linkage, motion, frames=frames)
    else:
        state = solve_pose(linkage, values).state
        name = next(iter(values), linkage.driving_variables[0] if linkage.mobility else None)
        if name is None:
            return AnalysisFrames([state], None, "frame", np.zeros(1))
        label, factor = driver_axis(linkage, name)
        return AnalysisFrames([state], None, label,
                              np.array([state.x[linkage.index[name]] * factor]))
    solved = solve_motion(linkage, spec)
    changing = np.ptp(solved.drivers, axis=0) > 0 if len(solved.drivers) > 1 else []
    idx = [k for k, c in enumerate(changing) if c]
    if not idx:
        return AnalysisFrames(solved.frames, None, "frame",
                              np.arange(len(solved.frames), dtype=float), solved.warnings)
    label, factor = driver_axis(linkage, linkage.driving_variables[idx[0]])
    return AnalysisFrames(solved.frames, None, label, solved.drivers[:, idx[0]] * factor,
                          solved.warnings)

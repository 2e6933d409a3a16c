"""What ``pose`` and ``animate`` start from and what drives them: an assembly mode
(``--mode K``), a target placement (``--target``, ``--target-keyframe``: the inverse
linkage), the closed form of a target (``--branch K``). Calls the library; no mathematics."""

from __future__ import annotations

import sys
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from linkc.cli.options import parse_target
from linkc.errors import UsageError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage, State
    from linkc.numeric.motion import Motion
    from linkc.numeric.pose import Pose


def start_state(linkage: Linkage, values: Mapping[str, float], mode: int | None
                ) -> State | None:
    """The state a target is reached from: mode ``mode`` at ``values``, the pose at
    ``values`` (continued from the model's), or None (the model's own pose)."""
    if mode is not None:
        from linkc.numeric.modes import mode_pose

        return mode_pose(linkage, mode, values).state
    if values:
        from linkc.numeric.pose import solve_pose

        return solve_pose(linkage, values).state
    return None


def target_pose(linkage: Linkage, text: str, base: str | None, *,
                values: Mapping[str, float], mode: int | None, branch: int | None,
                strict: bool) -> tuple[Pose, dict[str, Any]]:
    """The pose that puts ``--target``'s link where it says, and the JSON entries that
    describe it (``target``; ``closed_form`` with ``--branch``)."""
    from linkc.numeric.target import solve_target, target_document

    target = parse_target(text, linkage, linkage.expression_values(), "--target", base)
    start = start_state(linkage, values, mode)
    pose = None
    extra: dict[str, Any] = {}
    if branch is not None:
        from linkc.symbolic.inverse_linkage import closed_form_target

        pose, why = closed_form_target(linkage, target, branch, start=start, strict=strict)
        if pose is None:
            print(f"note: no closed form for the target of {target.link!r} ({why}); solving "
                  "numerically", file=sys.stderr)
        extra["closed_form"] = {"branch": branch, "used": pose is not None}
    if pose is None:
        pose = solve_target(linkage, target, start=start, strict=strict)
    extra["target"] = target_document(linkage, target, pose)
    return pose, extra


def mode_start(linkage: Linkage, mode: int | None, values: Mapping[str, float]) -> Linkage:
    """``linkage`` starting from mode ``mode`` at ``values`` (unchanged for None)."""
    if mode is None:
        return linkage
    from linkc.numeric.modes import mode_pose, starting_from

    return starting_from(linkage, mode_pose(linkage, mode, values))


def target_motion(linkage: Linkage, texts: list[str], base: str | None, *,
                  frames: int | None, resolution: int | None, cycle_time: float | None,
                  mode: int | None, allow_partial: bool) -> Motion:
    """``animate --target-keyframe`` (repeated): the Cartesian path through the targets."""
    from linkc.numeric import frames as fr
    from linkc.numeric.target import solve_target_motion, target_resolutions

    if len(texts) < 2:
        raise UsageError("--target-keyframe: give at least 2 (repeat the option)")
    fr.check_timing(frames=frames, resolution=resolution, cycle_time=cycle_time)
    known = linkage.expression_values()
    targets = [parse_target(t, linkage, known, "--target-keyframe", base) for t in texts]
    res = target_resolutions(targets, resolution, frames, linkage.length_scale)
    start = start_state(linkage, {}, mode)
    return solve_target_motion(linkage, targets, res, cycle_time=cycle_time or 10.0,
                               start=start, allow_partial=allow_partial)

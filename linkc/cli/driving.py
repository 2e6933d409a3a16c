"""What ``pose`` and ``animate`` start from and what drives them: an assembly mode
(``--mode K``), a target placement (``--target``, ``--target-keyframe``: the inverse
linkage; their grammar is here, next to its only users), the closed form of a target
(``--branch K``). Calls the library; no mathematics."""

from __future__ import annotations

import sys
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from linkc.cli.grammar import split_top_level, transform_from_text
from linkc.errors import LinkcError, Location, UsageError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage, State
    from linkc.numeric.motion import Motion
    from linkc.numeric.pose import Pose
    from linkc.numeric.target import Target


def parse_target(text: str, linkage: Linkage, values: Mapping[str, float], what: str,
                 base: str | None = None) -> Target:
    """``LINK=x,y,z`` (the link origin's position), ``LINK=x,y,z,rx,ry,rz`` or ``LINK=``
    16 numbers (a full placement, as ``linkc ik --target``) in the frame of ``base``
    (default: the model's ``drive_by:`` base, else the Ground); ``LINK=`` may be left out
    when the model has ``drive_by:``."""
    from linkc.errors import did_you_mean
    from linkc.numeric.target import Target

    drive_by = linkage.resolved.drive_by
    link, sep, spec = text.partition("=")
    if not sep:
        if drive_by is None:
            raise UsageError(f"{what} expects LINK=x,y,z | LINK=x,y,z,rx,ry,rz | LINK=16 "
                             f"numbers (or the model's drive_by: link), got {text!r}")
        link, spec = drive_by.link, text
    link = link.strip()
    if link not in linkage.link_index:
        raise UsageError(f"{what}: {link!r} is not a link of {linkage.name}"
                         + did_you_mean(link, linkage.links))
    if base is None:
        base = drive_by.base if drive_by is not None and drive_by.link == link else \
            linkage.ground
    if base not in linkage.link_index:
        raise UsageError(f"--target-base: {base!r} is not a link of {linkage.name}"
                         + did_you_mean(base, linkage.links))
    label = f"{what} {link}"
    try:
        matrix = transform_from_text(spec, values, label)
    except UsageError:
        raise
    except LinkcError as error:  # a bad expression in an option is a usage error
        raise UsageError(diagnostics=error.diagnostics) from None
    where = drive_by.location if drive_by is not None and not sep else Location(f"<{label}>")
    return Target(link, base, matrix, position_only=len(split_top_level(spec)) == 3,
                  location=where)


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

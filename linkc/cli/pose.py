"""``linkc pose``: solve the linkage at given driving values; a table, JSON or scene files."""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Any

import typer

from linkc.cli.app import app
from linkc.cli.grammar import (
    parse_assignments,
    parse_markers,
    parse_trace,
    parse_viewpoint,
)
from linkc.cli.lengths import length_variables
from linkc.cli.linkage import closed_form, compile_model
from linkc.cli.options import (
    AllowNumericOpt,
    BranchOpt,
    ForceOpt,
    GltfOpt,
    MarkerSizeOpt,
    MarkersOpt,
    ModelArg,
    ModeOpt,
    ParamOpt,
    PlacementOpt,
    RelativeOpt,
    TargetBaseOpt,
    TraceOpt,
    ViewpointOpt,
    VrmlOpt,
)
from linkc.cli.run import check_distinct_outputs, check_gltf_path, run, warn, write_exports
from linkc.errors import UsageError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage
    from linkc.numeric.pose import Pose

#: the option of each library parameter an error may name
OPTIONS = {"branch": "--branch", "markers": "--markers", "mode": "--mode",
           "target": "--target", "starts": "--starts", "marker_size": "--marker-size"}

TargetOpt = Annotated[
    str | None,
    typer.Option("--target", help="Drive the linkage by a link's placement (the inverse "
                 "linkage): LINK=x,y,z (its origin), LINK=x,y,z,rx,ry,rz (rotation Rz Ry Rx) "
                 "or LINK=16 numbers (4x4 row-major); LINK= may be left out with drive_by:."),
]


@app.command("pose")
def pose_command(
    model: ModelArg,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="Set a driving variable: VAR=EXPR (repeatable, '45deg')."),
    ] = None,
    param: ParamOpt = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the pose as JSON.")] = False,
    from_guess: Annotated[
        bool,
        typer.Option("--from-guess", help="Solve directly from the model's pose, without "
                     "continuation (the assembly branch may change)."),
    ] = False,
    strict: Annotated[
        bool, typer.Option("--strict", help="Joint limits violated are errors, not warnings.")
    ] = False,
    placement: PlacementOpt = None,
    relative: RelativeOpt = False,
    vrml: VrmlOpt = None,
    gltf: GltfOpt = None,
    markers: MarkersOpt = None,
    marker_size: MarkerSizeOpt = 0.0,
    trace: TraceOpt = None,
    viewpoint: ViewpointOpt = None,
    branch: BranchOpt = None,
    allow_numeric: AllowNumericOpt = False,
    mode: ModeOpt = None,
    target: TargetOpt = None,
    target_base: TargetBaseOpt = None,
    sets: Annotated[
        str | None,
        typer.Option("--sets", help="Solve one pose per row of a CSV file (columns: driving "
                     "variables and simple parameters), by continuation in row order; JSON "
                     "lines out, or -o F.csv / F.jsonl."),
    ] = None,
    output: Annotated[
        str | None, typer.Option("-o", "--output", help="With --sets: write F.csv or F.jsonl.")
    ] = None,
    force: ForceOpt = False,
) -> None:
    """Solve the linkage at given driving values (or a target placement); print the pose."""

    def action() -> int:
        from linkc.export.registry import ExportRequest

        check_distinct_outputs([("--vrml", vrml), ("--gltf", gltf),
                                ("--json", "-" if as_json else None)])
        linkage = compile_model(model, param, placement=placement, relative=relative)
        assigned = parse_assignments(set_, "--set", linkage.parameter_values(),
                                     length_variables(linkage))
        if sets is not None or output is not None:
            _check_sets_options(sets, output, vrml, gltf, as_json, branch, mode, target,
                                from_guess)
            from linkc.cli.pose_sets import pose_sets_command

            pose_sets_command(linkage, sets, assigned, output, strict)  # t: per row
            return 0
        values = at_time(linkage, assigned)
        pose, extra = _solve(linkage, values, branch=branch, mode=mode, target=target,
                             target_base=target_base, from_guess=from_guess, strict=strict,
                             allow_numeric=allow_numeric)
        warn(pose.warnings)
        traces, views = [], []
        if vrml or gltf:  # export: scene options (issue 4)
            known = linkage.expression_values()
            traces = [parse_trace(t, linkage, known) for t in trace or []]
            views = [parse_viewpoint(v, known, k) for k, v in enumerate(viewpoint or [])]
            if gltf:
                check_gltf_path(gltf, located=True)
        request = ExportRequest(linkage, pose=pose, markers=parse_markers(markers),
                                marker_size=marker_size, traces=traces, viewpoints=views,
                                extra=extra)
        write_exports(request, [("vrml", vrml), ("gltf", gltf),
                                ("json", "-" if as_json else None)])
        if not (as_json or vrml or gltf):
            from linkc.export.tables import print_pose

            print_pose(linkage, pose)
        return 0

    run(action, OPTIONS, force=force)


def at_time(linkage: Linkage, values: dict[str, float]) -> dict[str, float]:
    """``--set t=EXPR`` on a model whose ``drive:`` uses the time t: the driving values of
    its time functions at that time (as ``linkc kinematics --set t=EXPR``)."""
    if "t" not in values or "t" in linkage.driving_variables \
            or "t" in linkage.parameter_names:
        return values
    import numpy as np

    from linkc.numeric import rates

    law = rates.driver_law(linkage)
    if not law.timed:
        return values  # solve_pose says t is not a driving variable
    rest = {k: v for k, v in values.items() if k != "t"}
    timed = rates.time_values(law, np.array([values["t"]]))[0]
    clash = sorted(set(rest) & set(timed))
    if clash:
        raise UsageError(f"--set {clash[0]}: {clash[0]!r} is a function of the time t in "
                         "drive:; set t instead")
    return {**rest, **timed}


def _check_sets_options(sets: str | None, output: str | None, *others: object) -> None:
    """``--sets`` stands alone: -o needs it; scene files, --json, --branch, --mode,
    --target and --from-guess do not combine with it."""
    if sets is None:
        raise UsageError("-o writes the poses of --sets; give --sets FILE.csv (or use --json, "
                         "--vrml, --gltf for one pose)")
    if any(o not in (None, False) for o in others):
        raise UsageError("--sets cannot be combined with --vrml, --gltf, --json, --branch, "
                         "--mode, --target or --from-guess")


def _solve(linkage: Linkage, values: dict[str, float], *, branch: int | None,
           mode: int | None, target: str | None, target_base: str | None, from_guess: bool,
           strict: bool, allow_numeric: bool = False) -> tuple[Pose, dict[str, Any]]:
    """The pose and its extra JSON entries: by target, by mode, closed form or numeric."""
    from linkc.numeric.pose import check_values, finish_pose, solve_pose

    if target is not None:
        from linkc.cli.driving import target_pose

        return target_pose(linkage, target, target_base, values=values, mode=mode,
                           branch=branch, strict=strict)
    if target_base is not None:
        raise UsageError("--target-base is the frame of --target; give --target too")
    if mode is not None:
        from linkc.numeric.modes import mode_pose

        if branch is not None:
            raise UsageError("--mode and --branch cannot be combined; choose one")
        found = mode_pose(linkage, mode, values)
        return finish_pose(linkage, found.state, strict=strict), {"mode": mode}
    cf = closed_form(linkage, branch, allow_numeric) if branch is not None else None
    if cf is not None:  # closed form, no Newton iteration (issue 5)
        check_values(linkage, values)
        pose = cf.pose(values, branch=branch, strict=strict)
    else:
        pose = solve_pose(linkage, values, from_guess=from_guess, strict=strict)
    extra = {"closed_form": {"branch": branch, "used": cf is not None}} if (
        branch is not None) else {}
    return pose, extra

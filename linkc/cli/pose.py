"""``linkc pose``: solve the linkage at given driving values; a table, JSON or scene files."""

from __future__ import annotations

from typing import Annotated

import typer

from linkc.cli.app import app
from linkc.cli.grammar import parse_assignments, parse_markers, parse_trace, parse_viewpoint
from linkc.cli.linkage import closed_form, compile_model
from linkc.cli.options import (
    AllowNumericOpt,
    BranchOpt,
    GltfOpt,
    MarkerSizeOpt,
    MarkersOpt,
    ModelArg,
    ParamOpt,
    PlacementOpt,
    RelativeOpt,
    TraceOpt,
    ViewpointOpt,
    VrmlOpt,
)
from linkc.cli.run import check_gltf_path, run, warn, write_exports

#: the option of each library parameter an error may name
OPTIONS = {"branch": "--branch", "markers": "--markers"}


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
) -> None:
    """Solve the linkage at given driving values and print the pose."""

    def action() -> int:
        from linkc.export.registry import ExportRequest
        from linkc.numeric.pose import check_values, solve_pose

        linkage = compile_model(model, param, placement=placement, relative=relative)
        values = parse_assignments(set_, "--set", linkage.parameter_values())
        cf = closed_form(linkage, branch, allow_numeric) if branch is not None else None
        if cf is not None:  # closed form, no Newton iteration (issue 5)
            check_values(linkage, values)
            pose = cf.pose(values, branch=branch, strict=strict)
        else:
            pose = solve_pose(linkage, values, from_guess=from_guess, strict=strict)
        warn(pose.warnings)
        traces, views = [], []
        if vrml or gltf:  # export: scene options (issue 4)
            known = linkage.expression_values()
            traces = [parse_trace(t, linkage, known) for t in trace or []]
            views = [parse_viewpoint(v, known, k) for k, v in enumerate(viewpoint or [])]
            if gltf:
                check_gltf_path(gltf, located=True)
        extra = {"closed_form": {"branch": branch, "used": cf is not None}} if (
            branch is not None) else {}
        request = ExportRequest(linkage, pose=pose, markers=parse_markers(markers),
                                marker_size=marker_size, traces=traces, viewpoints=views,
                                extra=extra)
        write_exports(request, [("vrml", vrml), ("gltf", gltf),
                                ("json", "-" if as_json else None)])
        if not (as_json or vrml or gltf):
            from linkc.export.tables import print_pose

            print_pose(linkage, pose)
        return 0

    run(action, OPTIONS)

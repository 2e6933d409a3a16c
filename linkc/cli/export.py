"""``linkc export``: the linkage as a robot description (MJCF, URDF, SDFormat) at a pose."""

from __future__ import annotations

import os
import sys
from typing import Annotated

import typer

from linkc.cli.app import app
from linkc.cli.grammar import parse_assignments
from linkc.cli.lengths import length_variables
from linkc.cli.linkage import compile_model, derived
from linkc.cli.options import ForceOpt, ModelArg, ModeOpt, ParamOpt
from linkc.cli.run import run

#: the option of each library parameter an error may name
OPTIONS = {"format": "--format", "path": "-o", "mode": "--mode"}
#: the robot description formats (export registry names)
ROBOT_FORMATS = ("mjcf", "urdf", "sdf")


@app.command("export")
def export_command(
    model: ModelArg,
    output: Annotated[
        str, typer.Option("-o", "--output", help="Output file: .xml or .mjcf (MJCF), .urdf, "
                          ".sdf (SDFormat 1.9). Meshes are written beside it as STL.")
    ],
    output_format: Annotated[
        str | None, typer.Option("--format", help="Force the format: mjcf, urdf or sdf.")
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="Export at this driving value: VAR=EXPR (repeatable); "
                     "default: the model's assembled drive: pose."),
    ] = None,
    param: ParamOpt = None,
    from_guess: Annotated[
        bool, typer.Option("--from-guess", help="Solve --set values directly from the model's "
                           "pose, without continuation (the assembly branch may change).")
    ] = False,
    mode: ModeOpt = None,
    force: ForceOpt = False,
) -> None:
    """Write the linkage as a robot description (MJCF, URDF, SDFormat), loops closed.

    MJCF equalities, URDF closing frames, SDFormat closing joints."""

    def action() -> int:
        from linkc.errors import UsageError
        from linkc.export.registry import ExportRequest, exporter_for, write_rendered

        if output_format is not None and output_format not in ROBOT_FORMATS:
            raise UsageError(f"--format must be one of {', '.join(ROBOT_FORMATS)}, "
                             f"not {output_format!r}")
        exporter = exporter_for(output, output_format)
        if exporter.name not in ROBOT_FORMATS:
            raise UsageError(f"-o {output!r}: linkc export writes robot descriptions "
                             "(.xml/.mjcf, .urdf, .sdf); use linkc pose or animate for "
                             f"{exporter.description}")
        linkage = compile_model(model, param)

        def build() -> tuple:
            pose = None
            from linkc.cli.pose import at_time

            values = at_time(linkage, parse_assignments(set_, "--set", linkage.parameter_values(),
                                                        length_variables(linkage)))
            if mode is not None:
                from linkc.numeric.modes import mode_pose
                from linkc.numeric.pose import finish_pose

                if from_guess:
                    raise UsageError("--mode and --from-guess cannot be combined; choose one")
                pose = finish_pose(linkage, mode_pose(linkage, mode, values).state)
            elif values:
                from linkc.numeric.pose import solve_pose

                pose = solve_pose(linkage, values, from_guess=from_guess)
            content = exporter.render(ExportRequest(linkage, pose=pose), output)
            return content, [str(w) for w in (pose.warnings if pose is not None else ())]

        # the content depends on the output's file name (mesh files are named after it)
        asked = ("export", exporter.name, os.path.basename(output), set_, from_guess, mode)
        content, notes = derived(model, param, asked, build)
        for note in notes:
            print(note, file=sys.stderr)
        write_rendered([(output, content)])
        if output != "-":
            print(f"wrote {output} ({exporter.description})", file=sys.stderr)
        return 0

    run(action, OPTIONS, force=force)

"""Shared options of the commands (typer ``Annotated`` aliases). The grammars that turn an
option's text into the typed value the library takes are in :mod:`linkc.cli.grammar`.
"""

from __future__ import annotations

from typing import Annotated

import typer

ModelArg = Annotated[str, typer.Argument(help="The model file.")]
#: the one option of every command that writes files
ForceOpt = Annotated[
    bool, typer.Option("--force", help="Replace output files even when they are read-only.")
]
ParamOpt = Annotated[
    list[str] | None,
    typer.Option("--param", help="Override a simple parameter: NAME=EXPR (repeatable)."),
]
PlacementOpt = Annotated[
    str | None,
    typer.Option("--placement", help="Place the linkage (PlaceLinkage): the Ground -> Workbench "
                 "transform, as YAML, e.g. '{rotate: {axis: z, angle: 30deg}, translate: "
                 "[0, 0, 10]}'."),
]
RelativeOpt = Annotated[
    bool,
    typer.Option("--relative-placement", help="Apply --placement on top of the model's "
                 "placement instead of replacing it."),
]
VrmlOpt = Annotated[str | None, typer.Option("--vrml", help="Write a VRML97 world (.wrl).")]
GltfOpt = Annotated[
    str | None, typer.Option("--gltf", help="Write glTF 2.0: binary .glb or JSON .gltf.")
]
MarkersOpt = Annotated[
    str | None,
    typer.Option("--markers", help="Draw LLRF axis triads: 'all' or LINK,LINK,..."),
]
MarkerSizeOpt = Annotated[
    float, typer.Option("--marker-size", help="Axis length of marker triads (model units; "
                        "0: automatic).")
]
TraceOpt = Annotated[
    list[str] | None,
    typer.Option("--trace", help="Trace a point of a link: LINK:x,y,z (repeatable)."),
]
ViewpointOpt = Annotated[
    list[str] | None,
    typer.Option("--viewpoint", help="A VRML viewpoint: x,y,z[:tx,ty,tz[:ux,uy,uz]] "
                 "(position, target, up; repeatable; the first is bound at start)."),
]
ModeOpt = Annotated[
    int | None,
    typer.Option("--mode", help="Start from assembly mode K at the driving values (as "
                 "`linkc modes` numbers them, from 0)."),
]
TargetBaseOpt = Annotated[
    str | None,
    typer.Option("--target-base", help="The link whose frame the target is given in "
                 "(default: the model's drive_by: base, else the Ground)."),
]
BranchOpt = Annotated[
    int | None,
    typer.Option("--branch", help="Use closed-form branch K of the loops (see compile "
                 "--closed-form): no Newton iteration. An error when a loop has no closed "
                 "form, unless --allow-numeric."),
]
AllowNumericOpt = Annotated[
    bool,
    typer.Option("--allow-numeric", help="With --branch: when a loop has no closed form, "
                 "solve numerically (with a note) instead of failing."),
]

"""``linkc modes``: the distinct assembly modes at given driving values."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Annotated

import typer

from linkc.cli.app import app
from linkc.cli.grammar import parse_assignments
from linkc.cli.lengths import length_variables
from linkc.cli.linkage import compile_model
from linkc.cli.options import ModelArg, ParamOpt
from linkc.cli.run import run

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.numeric.modes import Modes

#: the option of each library parameter an error may name
OPTIONS = {"starts": "--starts", "mode": "--mode"}

StartsOpt = Annotated[
    int, typer.Option("--starts", help="Seeded starts of the mode search (Halton points over "
                      "the loop variables' ranges).")
]
IgnoreLimitsOpt = Annotated[
    bool, typer.Option("--ignore-limits", help="Also list assemblies outside the joint "
                       "limits.")
]


def modes_document(found: Modes) -> dict:
    """``{"modes": [{"index", "variables", "residual", "links"}], "model_mode",
    "outside_limits", "starts"}``."""
    from linkc.export.json_out import pose_document

    return {
        "modes": [{"index": k, **pose_document(found.linkage, pose)}
                  for k, pose in enumerate(found.poses)],
        "model_mode": found.model_mode,
        "outside_limits": found.outside_limits,
        "singular": found.singular,
        "starts": found.starts,
    }


def print_modes(found: Modes) -> None:
    """One row per mode: its loop variables (degrees for angles) and residual."""
    import math

    from rich.console import Console
    from rich.table import Table

    lk = found.linkage
    names = [lk.coordinates[c] for c in sorted(lk.unknown_index)]
    table = Table(title=f"{lk.name}: {found.count} assembly mode"
                  f"{'' if found.count == 1 else 's'} at {found.where()}")
    for col in ("mode", "model", *names, "residual"):
        table.add_column(col, justify="right")
    for k, pose in enumerate(found.poses):
        cells = []
        for n in names:
            v = pose.variables[n]
            angle = lk.coordinate_kinds[lk.index[n]] == "R"
            cells.append(f"{math.degrees(v):.6f}deg" if angle else f"{v:.9g}")
        mark = "yes" if k == found.model_mode else ""
        table.add_row(str(k), mark, *cells, f"{pose.residual:.1e}")
    Console().print(table)
    if found.singular:
        print(f"note: {found.singular} singular assembl"
              f"{'y' if found.singular == 1 else 'ies'} (a dead point, or a degenerate "
              "branch such as two links folded onto each other) left out", file=sys.stderr)
    if found.outside_limits:
        print(f"note: {found.outside_limits} more assembl"
              f"{'y lies' if found.outside_limits == 1 else 'ies lie'} outside the joint "
              "limits (--ignore-limits lists them)", file=sys.stderr)


@app.command("modes")
def modes_command(
    model: ModelArg,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="Set a driving variable: VAR=EXPR (repeatable, '45deg')."),
    ] = None,
    param: ParamOpt = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the modes as JSON.")] = False,
    starts: StartsOpt = 128,
    ignore_limits: IgnoreLimitsOpt = False,
) -> None:
    """List the distinct assembly modes at the given driving values."""

    def action() -> int:
        from linkc.export.json_out import dumps
        from linkc.numeric.modes import find_modes

        linkage = compile_model(model, param)
        from linkc.cli.pose import at_time

        values = at_time(linkage, parse_assignments(set_, "--set", linkage.parameter_values(),
                                                     length_variables(linkage)))
        found = find_modes(linkage, values, starts=starts, limits=not ignore_limits)
        if as_json:
            sys.stdout.write(dumps(modes_document(found)))
        else:
            print_modes(found)
        return 0

    run(action, OPTIONS)

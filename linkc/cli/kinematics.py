"""``linkc kinematics``: velocities, accelerations and higher derivatives of a link
(GetLinkageDerivative) along one pose, a drive, a motion or a time range."""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Any

import typer

from linkc.cli.app import app
from linkc.cli.grammar import parse_assignments, parse_point, parse_quantity
from linkc.cli.lengths import length_variables
from linkc.cli.linkage import compile_model
from linkc.cli.options import ForceOpt, ModelArg, ParamOpt
from linkc.cli.ranges import parse_drive, parse_time_range
from linkc.cli.run import run, warn, write_output
from linkc.errors import UsageError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage
    from linkc.numeric.frames import AnalysisFrames
    from linkc.numeric.quantities import Column
    from linkc.numeric.rates import DriverLaw

#: the option of each library parameter an error may name
OPTIONS = {"frames": "--frames", "order": "--order", "overrides": "--rate", "values": "--set",
           "time": "--time", "quantities": "--quantity", "path": "--plot"}


@app.command("kinematics")
def kinematics_command(
    model: ModelArg,
    link: Annotated[str, typer.Option("--link", help="The link whose motion is reported.")],
    point: Annotated[
        str | None,
        typer.Option("--point", help="Point x,y,z in the link's LLRF, or the name of a pair "
                     "whose joint marker origin on the link is the point (default: origin)."),
    ] = None,
    order: Annotated[
        int, typer.Option("--order", help="Highest derivative: 1 velocity, 2 acceleration, "
                          "3 jerk, ...")
    ] = 1,
    frame: Annotated[
        str | None,
        typer.Option("--frame", help="Give vectors along this link's LLRF axes (default: "
                     "Ground)."),
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="One pose: VAR=EXPR (repeatable; t=EXPR for time-driven "
                     "models)."),
    ] = None,
    drive: Annotated[
        str | None, typer.Option("--drive", help="Sweep a driving variable: VAR=A..B.")
    ] = None,
    motion: Annotated[
        str | None, typer.Option("--motion", help="A motion of the model (motions:).")
    ] = None,
    time: Annotated[
        str | None,
        typer.Option("--time", help="Time range A..B in seconds (models whose drive: uses t)."),
    ] = None,
    frames: Annotated[
        int | None,
        typer.Option("--frames", help="Frames of --drive/--time (default 51) or --motion."),
    ] = None,
    rate: Annotated[
        list[str] | None,
        typer.Option("--rate", help="Driving velocity VAR=EXPR (repeatable; default: the "
                     "model's rates:, else 1)."),
    ] = None,
    param: ParamOpt = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the frames as JSON.")] = False,
    as_csv: Annotated[bool, typer.Option("--csv", help="Print one CSV row per frame.")] = False,
    output: Annotated[
        str, typer.Option("-o", "--output", help="Write --json/--csv output to this file.")
    ] = "-",
    plot: Annotated[
        str | None, typer.Option("--plot", help="Draw the quantities into F.png or F.svg.")
    ] = None,
    quantity: Annotated[
        list[str] | None,
        typer.Option("--quantity", help="NAME[:x|y|z|magnitude] (angular_velocity:y, "
                     "linear_acceleration, ...) or VAR' / VAR'' (a joint variable's rate); "
                     "repeatable; selects table and plot columns."),
    ] = None,
    method: Annotated[
        str, typer.Option("--method", help="numeric (default, fast) or symbolic (closed "
                          "form, as ToTimeDependentLinkage).")
    ] = "numeric",
    force: ForceOpt = False,
) -> None:
    """Velocities, accelerations and higher derivatives of a link (GetLinkageDerivative)."""

    def action() -> int:
        import numpy as np

        from linkc.numeric import rates as kin
        from linkc.numeric.quantities import quantity_columns

        if as_json and as_csv:
            raise UsageError("give --json or --csv, not both")
        chosen = [o for o, v in (("--set", set_), ("--drive", drive), ("--motion", motion),
                                 ("--time", time)) if v]
        if len(chosen) > 1:
            raise UsageError(f"give one of --set, --drive, --motion, --time (got "
                             f"{', '.join(chosen)})")
        if not 1 <= order <= kin.MAX_ORDER:
            raise UsageError(f"--order must be between 1 and {kin.MAX_ORDER}, got {order}")
        if method not in ("numeric", "symbolic"):
            raise UsageError(f"--method must be numeric or symbolic, not {method!r}")
        if frames is not None and frames < 1:
            raise UsageError(f"--frames must be at least 1, got {frames}")
        if frames is not None:  # the frames budget
            from linkc.budgets import check_frames

            check_frames(frames, usage=True, what=f"--frames {frames}")
        if plot is not None:
            from linkc.export.plot import plot_format

            plot_format(plot)
        linkage = compile_model(model, param)
        values = linkage.parameter_values()
        kin.link_number(linkage, link)
        if frame is not None:
            kin.link_number(linkage, frame)
        law = kin.driver_law(linkage, parse_assignments(rate, "--rate", values))
        chosen_frames = _frames(linkage, law, set_, drive, motion, time, frames, values)
        warn(chosen_frames.warnings)
        provider = None
        if method == "symbolic":
            from linkc.symbolic.derivatives import closed_form_rates as provider
        result = kin.analyse(linkage, chosen_frames.states, order, law=law,
                             time=chosen_frames.times, method=provider)
        where = parse_point(point, linkage, link, values)
        derivs = result.link(link, where, frame)
        records = kin.frame_records(result, derivs)
        columns = quantity_columns(linkage, result, [parse_quantity(q) for q in quantity or []])
        axis = (chosen_frames.axis_label, chosen_frames.axis)
        if as_json:
            from linkc.export.json_out import dumps

            write_output(output, dumps({
                "link": link, "point": [float(v) for v in where], "frame": derivs.frame,
                "order": order, "method": method, "length_unit": linkage.length_unit,
                "frames": records}))
        elif as_csv:
            write_output(output, kinematics_csv(records, axis, order))
        else:
            kinematics_table(linkage, link, derivs.frame, records, axis, columns)
        if plot is not None:
            from linkc.export.plot import Series, plot_series

            series = [Series(c.label, c.unit, np.array([c.value(r) for r in records]))
                      for c in columns]
            title = (f"{linkage.name}: {link}" + (f" at {tuple(float(v) for v in where)}"
                                                  if np.any(where) else "")
                     + f" (vectors in {derivs.frame})")
            plot_series(plot, np.asarray(axis[1], dtype=float), axis[0], series, title)
        return 0

    run(action, OPTIONS, force=force)


def _frames(linkage: Linkage, law: DriverLaw, set_: list[str] | None, drive: str | None,
            motion: str | None, time: str | None, frames: int | None,
            values: dict[str, float]) -> AnalysisFrames:
    """The frames chosen by --set, --drive, --motion or --time (usage errors when the
    option does not fit the model's drive law)."""
    from linkc.numeric.frames import analysis_frames

    if law.timed and (drive or motion):
        raise UsageError("this model is driven by the time t (drive: uses t): use "
                         "--time A..B or --set t=EXPR")
    if time and not law.timed:
        raise UsageError("--time needs a model whose drive: values use the time t "
                         "(e.g. drive: {q1: omega*t})")
    lengths = length_variables(linkage)
    one = parse_assignments(set_, "--set", values, lengths) if not time else None
    return analysis_frames(
        linkage, law, values=one,
        drive=parse_drive(drive, values, lengths) if drive else None, motion=motion,
        time=parse_time_range(time, values) if time else None, frames=frames)


def kinematics_csv(records: list[dict[str, Any]], axis: tuple[str, Any], order: int) -> str:
    """One CSV row per frame: the abscissa, the time, every vector quantity's components
    and magnitude, every joint variable and its rate (``repr`` floats)."""
    import csv
    import io

    from linkc.numeric import rates as kin

    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    names = kin.vector_quantities(order)
    variables = list(records[0]["variables"]) if records else []
    header = [axis[0], "time"]
    for q in names:
        header += [f"{q}_x", f"{q}_y", f"{q}_z", f"{q}_magnitude"]
    header += variables + [f"{v}'" for v in variables]
    writer.writerow(header)
    for x, rec in zip(axis[1], records, strict=True):
        row = [repr(float(x)), "" if rec["time"] is None else repr(rec["time"])]
        for q in names:
            row += [repr(v) for v in rec[q]] + [repr(rec[f"{q}_magnitude"])]
        row += [repr(rec["variables"][v]) for v in variables]
        row += [repr(rec["rates"][v]) for v in variables]
        writer.writerow(row)
    return buf.getvalue()


def kinematics_table(linkage: Linkage, link: str, frame: str, records: list[dict[str, Any]],
                     axis: tuple[str, Any], columns: list[Column]) -> None:
    """Rich tables: every quantity and joint variable of one frame, or one row per frame
    of the selected ``columns``."""
    from rich.console import Console
    from rich.table import Table

    from linkc.numeric import rates as kin

    console = Console(width=max(Console().width, 100))
    title = f"{linkage.name}: {link} (vectors in {frame})"
    if len(records) == 1:
        rec = records[0]
        table = Table(title=title)
        for col in ("quantity", "x", "y", "z", "magnitude", "unit"):
            table.add_column(col, justify="left" if col in ("quantity", "unit") else "right")
        for q in kin.vector_quantities(1 + len(rec.get("variable_derivatives", {}))):
            table.add_row(q.replace("_", " "), *(f"{v:.8g}" for v in rec[q]),
                          f"{rec[q + '_magnitude']:.8g}",
                          kin.quantity_unit(q, linkage.length_unit))
        console.print(table)
        var = Table(title="joint variables" + (f" at t = {rec['time']:.9g} s"
                                               if rec["time"] is not None else ""))
        var.add_column("variable")
        var.add_column("value", justify="right")
        var.add_column("rate (1/s)", justify="right")
        higher = sorted(rec.get("variable_derivatives", {}), key=int)
        for k in higher:
            var.add_column(f"derivative {k}", justify="right")
        for name, value in rec["variables"].items():
            var.add_row(name, f"{value:.9g}", f"{rec['rates'][name]:.9g}",
                        *(f"{rec['variable_derivatives'][k][name]:.9g}" for k in higher))
        console.print(var)
        return
    table = Table(title=title)
    table.add_column(axis[0], justify="right")
    for c in columns:
        table.add_column(f"{c.label} ({c.unit})", justify="right")
    for x, rec in zip(axis[1], records, strict=True):
        table.add_row(f"{float(x):.6g}", *(f"{c.value(rec):.9g}" for c in columns))
    console.print(table)

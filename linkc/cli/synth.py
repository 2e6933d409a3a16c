"""``linkc synth``: path synthesis, parameter values whose traced point passes through target
points, written as the model with those values and a report of the fit."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Annotated

import typer

from linkc.cli.app import app
from linkc.cli.grammar import parse_names
from linkc.cli.lengths import PARAMETER, length_parameters, length_variables
from linkc.cli.linkage import compile_model
from linkc.cli.options import ForceOpt, ModelArg, ParamOpt
from linkc.cli.ranges import parse_sweep_param
from linkc.cli.run import run
from linkc.cli.sweep import SchedulerOpt
from linkc.errors import UsageError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage
    from linkc.design.synth import Fit, Problem

OPTIONS = {"points": "--points", "trace": "--trace", "vary": "--vary", "bounds": "--bounds",
           "scheduler": "--scheduler", "parameters": "--vary", "frames": "--frames",
           "motion": "--motion", "drives": "--drive"}


def _bounds(linkage: Linkage, vary: list[str], items: list[str]) -> list[tuple[float, float]]:
    from linkc.design.space import Axis

    values = linkage.parameter_values()
    given: dict[str, tuple[float, float]] = {}
    for item in items:
        name, axis = parse_sweep_param(item, linkage.expression_values(),
                                       length_parameters(linkage))
        if not isinstance(axis, Axis) or axis.count:
            raise UsageError(f"--bounds expects NAME=A..B, got {item!r}")
        if name not in vary:
            raise UsageError(f"--bounds {name}: {name!r} is not in --vary")
        lo, hi = sorted((axis.start, axis.end))
        given[name] = (lo, hi)
    out = []
    for name in vary:
        v = values[name]
        out.append(given.get(name, (0.5 * v, 2.0 * v) if v > 0 else
                             (2.0 * v, 0.5 * v) if v < 0 else (-1.0, 1.0)))
    return out


def build_problem(model: str, param: list[str] | None, points: str, trace: str,
                  vary: str, bounds: list[str], *, timing: bool, seed: int, samples: int,
                  starts: int, drive: str | None, frames: int | None,
                  motion: str | None) -> tuple[Problem, Linkage]:
    import math
    import os

    from linkc.cli.grammar import parse_assignments
    from linkc.cli.ranges import parse_drive
    from linkc.design.job import file_digest, remember_linkage
    from linkc.design.measures import parse_trace_point
    from linkc.design.synth import Problem
    from linkc.design.targets import read_points
    from linkc.numeric import frames as fr

    linkage = compile_model(model, param)
    names = parse_names(vary)
    if not names:
        raise UsageError("--vary names the parameters to change: NAME,NAME,...")
    from linkc.numeric.pose import parameter_vector

    parameter_vector(linkage, {n: 0.0 for n in names})  # names checked
    for name in names:
        if f"parameters.{name}" not in linkage.locations:
            raise UsageError(f"--vary {name}: only parameters written in {model} can vary")
    parse_trace_point(trace, linkage, "--trace")
    if linkage.mobility < 1:
        raise UsageError(f"{linkage.name} has no driving variable to move")
    driver = linkage.driving_variables[0]
    values = linkage.expression_values()
    if drive:
        d = parse_drive(drive, values, length_variables(linkage))
        driver = d.variable
        spec = fr.motion_spec(linkage, drives=[d], frames=frames or 121)
    elif motion:
        spec = fr.motion_spec(linkage, motion=motion, frames=frames)
    else:
        ref = values[driver]
        spec = fr.motion_spec(linkage, drives=[fr.Drive(driver, ref - math.pi, ref + math.pi)],
                              frames=frames or 121)
    targets, times = read_points(points, driver if timing else None)
    if samples < 1 or starts < 1:
        raise UsageError("--samples and --starts must be at least 1")
    path = os.path.abspath(model)
    digest = file_digest(path)
    fixed = tuple(parse_assignments(param, "--param", linkage.parameter_values(),
                                    length_parameters(linkage), PARAMETER).items())
    remember_linkage(path, digest, fixed, linkage)
    problem = Problem(path, digest, tuple(names), tuple(_bounds(linkage, names, bounds)),
                      trace, tuple(map(tuple, targets.tolist())), driver, spec,
                      tuple(times.tolist()) if times is not None else None, fixed,
                      samples, seed, starts)
    return problem, linkage


def grashof(linkage: Linkage, x, p) -> str:
    """The Grashof class of a planar four-bar (one loop of four parallel revolute pairs)
    at coordinates ``x`` and parameters ``p``, else an empty string."""
    import numpy as np

    from linkc.compiler.model import State
    from linkc.design.fourbar import four_bar_class

    if len(linkage.resolved.pairs) != 4 or any(p.type != "rotational"
                                                for p in linkage.resolved.pairs):
        return ""
    st = State(np.asarray(x, dtype=float), np.asarray(p, dtype=float))
    return four_bar_class(linkage, st)


def print_report(linkage: Linkage, problem: Problem, fit: Fit, grashof_class: str) -> None:
    import math

    from rich.console import Console
    from rich.table import Table

    console = Console()
    table = Table(title=f"{linkage.name}: fit of {problem.trace} to {len(problem.targets)} "
                  f"points ({fit.samples} samples, {fit.starts} refined)")
    for col in ("point", "x", "y", "z", f"{problem.driver} (deg)", "distance"):
        table.add_column(col, justify="right")
    for j, (p, th, d) in enumerate(zip(problem.targets, fit.theta, fit.distances,
                                       strict=True)):
        table.add_row(str(j + 1), *(f"{v:.6g}" for v in p), f"{math.degrees(th):.4f}",
                      f"{d:.3e}")
    console.print(table)
    values = ", ".join(f"{n} = {v:.10g}" for n, v in zip(problem.vary, fit.values,
                                                         strict=True))
    console.print(f"parameters: {values}")
    scale = max(1.0, linkage.length_scale)
    console.print(f"max distance {float(fit.distances.max()):.3e} {linkage.length_unit} "
                  f"({float(fit.distances.max()) / scale:.2e} of the length scale "
                  f"{scale:g})")
    loops = ", ".join(f"{v} = {fit.x[linkage.index[v]]:.6g}"
                      for lp in linkage.loops for v in lp.loop_variables)
    console.print(f"branch: the model's assembly mode, continued from its drive pose "
                  f"({loops or 'no loop variables'}); every point on it")
    if grashof_class:
        console.print(f"Grashof class: {grashof_class}")


def _check_written(path: str, linkage: Linkage, fit: Fit, p) -> None:
    """Compile the written model: its parameters and assembly must be the fit's (else a
    warning: the drive: guess leads to another assembly mode)."""
    import numpy as np

    from linkc.api import compile_file

    written = compile_file(path)
    same_p = np.allclose(written.reference.p, p, rtol=0, atol=1e-12 * max(1.0, np.abs(p).max()))
    same_x = np.allclose(written.reference.x, fit.x, rtol=0, atol=1e-7)
    if not (same_p and same_x):
        print(f"{path}: warning: the written model assembles in another mode than the fit "
              "(check its drive: guesses)", file=sys.stderr)


def _report_text(linkage: Linkage, problem, fit: Fit, values: dict[str, float],
                 cls: str) -> str:
    """The fit report of ``--json``: parameters, targets, driver values, distances."""
    import json

    doc = {"parameters": values, "points": [list(p) for p in problem.targets],
           "driver": problem.driver, "driver_values": [float(t) for t in fit.theta],
           "distances": [float(d) for d in fit.distances],
           "max_distance": float(fit.distances.max()), "grashof": cls or None,
           "loop_variables": {v: float(fit.x[linkage.index[v]])
                              for lp in linkage.loops for v in lp.loop_variables}}
    return json.dumps(doc, indent=2) + "\n"


@app.command("synth")
def synth_command(
    model: ModelArg,
    points: Annotated[str, typer.Option("--points", help="Target points: a CSV file with "
                                        "columns x, y[, z] (and the driver with --timing).")],
    trace: Annotated[str, typer.Option("--trace", help="The traced point LINK:x,y,z.")],
    vary: Annotated[str, typer.Option("--vary", help="Parameters to change: NAME,NAME,...")],
    output: Annotated[str, typer.Option("-o", "--output", help="The best model (.yaml).")],
    bounds: Annotated[
        list[str] | None, typer.Option("--bounds", help="NAME=A..B (repeatable; default: "
                                       "half to twice the model's value).")
    ] = None,
    timing: Annotated[
        bool, typer.Option("--timing", help="The points CSV gives the driver's value at "
                           "each point (a column named after it).")
    ] = False,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the global search.")] = 0,
    samples: Annotated[
        int, typer.Option("--samples", help="Designs sampled by the global search.")
    ] = 2000,
    starts: Annotated[
        int, typer.Option("--starts", help="Best samples refined by least squares.")
    ] = 8,
    drive: Annotated[
        str | None, typer.Option("--drive", help="The driver's range of the global search "
                                 "VAR=A..B (default: a turn centred on its drive value).")
    ] = None,
    motion: Annotated[str | None, typer.Option("--motion", help="Or a motion of the model.")
                      ] = None,
    frames: Annotated[
        int | None, typer.Option("--frames", help="Frames of the global search's curves "
                                 "(default 121).")
    ] = None,
    report: Annotated[
        str | None, typer.Option("--json", help="Write the fit report as JSON.")
    ] = None,
    scheduler: SchedulerOpt = None,
    param: ParamOpt = None,
    force: ForceOpt = False,
) -> None:
    """Path synthesis: parameter values whose traced point passes through target points."""

    def action() -> int:
        from pathlib import Path

        from linkc.design.model_text import edited_model
        from linkc.design.schedulers import resolve
        from linkc.design.synth import synthesize
        from linkc.export.atomic import OutputSet

        if Path(output).suffix.lower() not in (".yaml", ".yml"):
            raise UsageError(f"-o must end in .yaml or .yml, got {output!r}")
        problem, linkage = build_problem(
            model, param, points, trace, vary, bounds or [], timing=timing, seed=seed,
            samples=samples, starts=starts, drive=drive, frames=frames, motion=motion)
        chosen = resolve(scheduler, problem.samples)
        fit = synthesize(problem, chosen)
        if fit.interrupted:
            print("note: interrupted: nothing written", file=sys.stderr)
            return 130
        values = dict(zip(problem.vary, map(float, fit.values), strict=True))
        guesses = {v: float(fit.x[linkage.index[v]]) for lp in linkage.loops
                   for v in lp.loop_variables if f"drive.{v}" in linkage.locations}
        text = edited_model(Path(model).read_text(), linkage, values, guesses)
        p_best = problem.parameters(fit.values[None])[0]
        cls = grashof(linkage, fit.x, p_best) if linkage.mobility == 1 else ""
        with OutputSet() as files:  # the model and the report: both or neither
            files.write_text(output, text)
            if report:
                files.write_text(report, _report_text(linkage, problem, fit, values, cls))
        _check_written(output, linkage, fit, p_best)
        print_report(linkage, problem, fit, cls)
        print(f"wrote {output}", file=sys.stderr)
        return 0

    run(action, OPTIONS, force=force)

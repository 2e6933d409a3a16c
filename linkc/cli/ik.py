"""``linkc ik``: closed-form inverse kinematics of a chain (template solver), verified on
random reachable targets; joint values at one target; the generated Python module."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Annotated

import typer

from linkc.cli.app import app
from linkc.cli.grammar import free_from_text, parse_names, transform_from_text
from linkc.cli.linkage import compile_model, derived
from linkc.cli.options import ForceOpt, ModelArg, ParamOpt
from linkc.cli.run import run
from linkc.errors import UsageError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.symbolic.ik import ModelIK
    from linkc.symbolic.ik_summary import IKSummary, TargetValues

#: the option of each library parameter an error may name
OPTIONS = {"base": "--base", "end": "--end", "unknowns": "--unknowns", "free": "--free"}


def print_ik(summary: IKSummary, target: TargetValues | None) -> None:
    """Rich tables: steps (template, unknowns, conditions), branches, target values."""
    import math

    import numpy as np
    from rich.console import Console
    from rich.table import Table

    console = Console()
    steps = Table(title=summary.steps_title)
    for col in ("step", "template", "unknowns", "branches", "conditions"):
        steps.add_column(col, justify="right" if col in ("step", "branches") else "left")
    for row in summary.steps_rows:
        steps.add_row(*row)
    console.print(steps)
    if summary.branches_title is not None:
        table = Table(title=summary.branches_title)
        for col in ("branch", "choices", "real", "max error", "verified"):
            table.add_column(col, justify="left" if col == "choices" else "right")
        for row in summary.branch_rows:
            table.add_row(*row)
        console.print(table)
    if target is not None:
        q, errors = target.q, target.errors
        table = Table(title="joint values for the target (angles in degrees)")
        for col in ("branch", *summary.unknowns, "FK error"):
            table.add_column(col, justify="right")
        for b in range(q.shape[0]):
            if np.isnan(q[b]).any():
                table.add_row(str(b), *(["-"] * q.shape[1]), "not real")
                continue
            vals = [f"{math.degrees(v):.4f}" if a else f"{v:.6g}"
                    for v, a in zip(q[b], summary.angle_unknowns, strict=True)]
            table.add_row(str(b), *vals, f"{errors[b]:.1e}")
        console.print(table)


@app.command("ik")
def ik_command(
    model: ModelArg,
    end: Annotated[str, typer.Option("--end", help="The end link (e.g. the tool).")],
    base: Annotated[str, typer.Option("--base", help="The base link the target is given in.")],
    end_marker: Annotated[str | None, typer.Option(
        "--end-marker", help="A frame on the end link: x,y,z[,rx,ry,rz] or 16 numbers.")] = None,
    base_marker: Annotated[str | None, typer.Option(
        "--base-marker", help="A frame on the base link: x,y,z[,rx,ry,rz] or 16 numbers."
    )] = None,
    unknowns: Annotated[str | None, typer.Option(
        "--unknowns", help="Unknowns a,b,... (default: the chain's joint variables).")] = None,
    exclude: Annotated[str | None, typer.Option(
        "--exclude", help="Symbols a,b,... used only when nothing else matches.")] = None,
    templates: Annotated[str | None, typer.Option(
        "--templates", help="A YAML file of user templates.")] = None,
    no_base_templates: Annotated[bool, typer.Option(
        "--no-base-templates", help="Do not use the base templates T1-T9, T12.")] = False,
    free: Annotated[str | None, typer.Option(
        "--free", help="Joints kept as inputs, a,b=EXPR,... (IKFast's free joints; default "
        "value: the model's).")] = None,
    method: Annotated[str, typer.Option(
        "--method", help="auto (templates, then subproblems), templates or subproblems."
    )] = "auto",
    budget: Annotated[int, typer.Option(
        "--budget", help="Template binding attempts allowed (a deterministic work limit)."
    )] = 2_000_000,
    samples: Annotated[int, typer.Option(
        "--samples", help="Random reachable targets each branch is verified on.")] = 1000,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the verification.")] = 0,
    as_json: Annotated[bool, typer.Option("--json", help="Print the solution as JSON.")] = False,
    target: Annotated[str | None, typer.Option(
        "--target", help="Evaluate every branch for one target: x,y,z,rx,ry,rz (rotation "
        "Rz(rz) Ry(ry) Rx(rx), angles accept deg) or 16 numbers (4x4 row-major).")] = None,
    emit: Annotated[str | None, typer.Option(
        "--emit", help="Write generated code: 'python' (a numpy-only module; needs -o).")] = None,
    output: Annotated[str | None, typer.Option("-o", "--output", help="Output file.")] = None,
    param: ParamOpt = None,
    position_only: Annotated[bool, typer.Option(
        "--position-only", help="Solve for the end marker's origin alone (x,y,z; IKFast's "
        "Translation3D), e.g. for a 3-joint arm.")] = False,
    force: ForceOpt = False,
) -> None:
    """Solve the inverse kinematics of a chain in closed form.

    Templates (PatternSolve) first; serial arms by subproblem decomposition."""

    def action() -> int:
        _check_options(method, budget, emit, output)
        linkage = compile_model(model, param)
        values = linkage.expression_values()
        markers = {what: transform_from_text(text, values, what) for what, text in (
            ("--base-marker", base_marker), ("--end-marker", end_marker)) if text is not None}
        free_values = free_from_text(free, values)

        def derive() -> tuple:
            from linkc.symbolic.ik import solve_model_ik

            user = None
            if templates:
                from linkc.source import load_source
                from linkc.symbolic.templates import load_templates

                user = load_templates(load_source(templates))
            found = solve_model_ik(
                linkage, base, end, base_marker=markers.get("--base-marker"),
                end_marker=markers.get("--end-marker"),
                unknowns=parse_names(unknowns) if unknowns else None, templates=user,
                use_base_templates=not no_base_templates, excluded=parse_names(exclude),
                samples=samples, seed=seed, free=free_values, method=method,
                budget=budget, position_only=position_only)
            return found.solution, found.locations

        from linkc.compiler.cache import file_digest

        asked = ("ik", base, end, base_marker, end_marker, unknowns, exclude,
                 templates and file_digest(templates), no_base_templates, free, method, budget,
                 samples, seed, position_only)

        def model_ik() -> ModelIK:
            from linkc.symbolic.ik import ModelIK

            return ModelIK(linkage, base, end, *derived(model, param, asked, derive))

        def summary_of() -> IKSummary:
            from linkc.symbolic.ik_report import summarize

            return summarize(model_ik())

        matrix = None if target is None else transform_from_text(target, values, "--target")
        summary = derived(model, param, ("ik summary", *asked[1:]), summary_of)
        return _report(summary, model_ik, matrix, output if emit else None, as_json)

    run(action, OPTIONS, force=force)


def _check_options(method: str, budget: int, emit: str | None, output: str | None) -> None:
    """Usage errors of ``ik``'s options that need no model."""
    from linkc.symbolic.ik_summary import METHODS

    if method not in METHODS:
        raise UsageError(f"--method must be one of {', '.join(METHODS)}, not {method!r}")
    if budget < 0:
        raise UsageError("--budget must be 0 or more")
    if emit is not None and emit != "python":
        raise UsageError(f"--emit supports 'python', not {emit!r}")
    if emit is not None and not output:
        raise UsageError("--emit python needs -o FILE.py")
    if output and emit is None:
        raise UsageError("-o is the output of --emit python")


def _report(summary: IKSummary, model_ik, matrix, emitted: str | None, as_json: bool) -> int:
    """Print what ``ik`` found (its JSON document, or tables), the joint values at the
    target ``matrix`` (4, 4) if given, and write the Python module to ``emitted`` if given;
    ``model_ik()`` gives the solution itself (read only for what the summary cannot say:
    why a target is out of reach, the generated module)."""
    from linkc.export.json_out import dumps

    doc = dict(summary.document)
    unsolved = summary.unsolved_error()
    if unsolved is not None:
        if as_json:
            sys.stdout.write(dumps(doc))
        raise unsolved
    for message in summary.warnings:
        print(f"warning: {message}", file=sys.stderr)
    at_target = None
    if matrix is not None:
        at_target = summary.target_values(matrix)
        if at_target is None:  # out of reach: the solution says why
            from linkc.symbolic import ik_report

            at_target = ik_report.target_values(model_ik(), matrix)
        doc["target"] = at_target.document(summary.unknowns)
    if emitted:
        from linkc.export.registry import ExportRequest, exporter_for

        model = model_ik()
        exporter_for(emitted, "python").write(ExportRequest(model.linkage, ik=model.solution),
                                              emitted)
        print(f"wrote {emitted}", file=sys.stderr)
    if as_json:
        sys.stdout.write(dumps(doc))
    elif not emitted or matrix is not None:
        print_ik(summary, at_target)
    return 0

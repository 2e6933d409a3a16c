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
    from linkc.symbolic.ik_report import TargetValues

#: the option of each library parameter an error may name
OPTIONS = {"base": "--base", "end": "--end", "unknowns": "--unknowns", "free": "--free"}


def print_ik(model_ik: ModelIK, target: TargetValues | None) -> None:
    """Rich tables: steps (template, unknowns, conditions), branches, target values."""
    import math

    import numpy as np
    from rich.console import Console
    from rich.table import Table

    from linkc.symbolic.ik import readable_condition, structure_text

    sol = model_ik.solution
    console = Console()
    steps = Table(title=f"{model_ik.linkage.name}: inverse kinematics of {model_ik.end} "
                  f"relative to {model_ik.base} ({structure_text(sol)})")
    for col in ("step", "template", "unknowns", "branches", "conditions"):
        steps.add_column(col, justify="right" if col in ("step", "branches") else "left")
    shown = [st for st in sol.steps if st.template != "let"]  # not the named intermediates
    for k, st in enumerate(shown, 1):
        conds = "\n".join(readable_condition(sol, c) for c in st.expanded_conditions())
        what = st.template + (f"\n{st.note.partition(': ')[2]}" if st.note else "")
        steps.add_row(str(k), what, ", ".join(u.name for u in st.unknowns),
                      str(len(st.branches)), conds)
    console.print(steps)
    ver = sol.verification
    if ver is not None:
        table = Table(title=f"branches (verified on {ver.samples} random reachable targets, "
                      f"tolerance {ver.tolerance:g}; generating values found for "
                      f"{ver.generating_found})")
        for col in ("branch", "choices", "real", "max error", "verified"):
            table.add_column(col, justify="left" if col == "choices" else "right")
        forks = [k for k, st in enumerate(sol.steps) if len(st.branches) > 1]
        for b, br in enumerate(sol.branches):
            table.add_row(str(b), " ".join(str(br.choices[k]) for k in forks), str(ver.real[b]),
                          f"{ver.max_error[b]:.1e}",
                          _verdict(model_ik, b))
        console.print(table)
    if target is not None:
        q, errors = target.q, target.errors
        table = Table(title="joint values for the target (angles in degrees)")
        for col in ("branch", *(u.name for u in sol.unknowns), "FK error"):
            table.add_column(col, justify="right")
        for b in range(q.shape[0]):
            if np.isnan(q[b]).any():
                table.add_row(str(b), *(["-"] * q.shape[1]), "not real")
                continue
            vals = [f"{math.degrees(v):.4f}" if a else f"{v:.6g}"
                    for v, a in zip(q[b], sol.angle_unknowns, strict=True)]
            table.add_row(str(b), *vals, f"{errors[b]:.1e}")
        console.print(table)


def _verdict(model_ik: ModelIK, b: int) -> str:
    """The branch table's "verified" cell: yes, selective (it reproduces the sampled
    targets it fits, the others fit another branch) or FAILED."""
    ver = model_ik.solution.verification
    if model_ik.verified[b]:
        return "yes"
    if ver is not None and ver.selective and ver.real[b] > ver.failures[b]:
        return f"[yellow]selective ({ver.real[b] - ver.failures[b]})[/yellow]"
    return "[red]FAILED[/red]"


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
        from linkc.export.json_out import dumps
        from linkc.export.registry import ExportRequest, exporter_for
        from linkc.symbolic import ik_report
        from linkc.symbolic.ik import METHODS, ModelIK, ik_document, solve_model_ik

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
        linkage = compile_model(model, param)
        values = linkage.expression_values()
        markers = {what: transform_from_text(text, values, what) for what, text in (
            ("--base-marker", base_marker), ("--end-marker", end_marker)) if text is not None}
        free_values = free_from_text(free, values)

        def derive() -> tuple:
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
        solution, locations = derived(model, param, asked, derive)
        result = ModelIK(linkage, base, end, solution, locations)
        doc = ik_document(result)
        unsolved = ik_report.unsolved_error(result)
        if unsolved is not None:
            if as_json:
                sys.stdout.write(dumps(doc))
            raise unsolved
        for message in ik_report.verification_warnings(result):
            print(f"warning: {message}", file=sys.stderr)
        at_target = None
        if target is not None:
            at_target = ik_report.target_values(
                result, transform_from_text(target, values, "--target"))
            doc["target"] = at_target.document(result)
        if emit == "python":
            exporter_for(output, "python").write(ExportRequest(linkage, ik=result.solution),
                                                 output)
            print(f"wrote {output}", file=sys.stderr)
        if as_json:
            sys.stdout.write(dumps(doc))
        elif emit is None or target is not None:
            print_ik(result, at_target)
        return 0

    run(action, OPTIONS, force=force)

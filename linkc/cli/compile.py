"""``linkc compile``: the compiled model as JSON (``--closed-form``: with its closed form)."""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from linkc.cli.app import app
from linkc.cli.linkage import compile_model, derived
from linkc.cli.options import ForceOpt, ModelArg, ParamOpt, PlacementOpt, RelativeOpt
from linkc.cli.run import run, write_output

#: the option of each library parameter an error may name
OPTIONS = {"name": "--name"}


@app.command("compile")
def compile_command(
    model: ModelArg,
    output: Annotated[str, typer.Option("-o", "--output", help="Output JSON file.")] = "-",
    param: ParamOpt = None,
    name: Annotated[str | None, typer.Option("--name", help="Rename the linkage.")] = None,
    placement: PlacementOpt = None,
    relative: RelativeOpt = False,
    closed_form: Annotated[bool, typer.Option(
        "--closed-form", help="Solve each loop in closed form (planar and spherical dyads, "
        "then templates) and record "
        "its structure and branches (loops\\[k].closed_form, closed_form).")] = False,
    force: ForceOpt = False,
) -> None:
    """Compile a model and print the resolved model as JSON."""

    def action() -> int:
        linkage = compile_model(model, param, name=name, placement=placement,
                                relative=relative)
        text, notes = derived(model, param, ("compile", closed_form),
                              lambda: _document(linkage, closed_form), name=name,
                              placement=placement, relative=relative)
        for note in notes:
            print(note, file=sys.stderr)
        write_output(output, text)
        return 0

    run(action, OPTIONS, force=force)


def _document(linkage, closed_form: bool) -> tuple[str, list[str]]:
    """The JSON text of the compiled model (with its closed form) and the notes to print;
    cached by :func:`~linkc.cli.linkage.derived` (a second call imports no sympy)."""
    from linkc.export.json_out import compile_document, dumps

    doc = compile_document(linkage)
    notes = []
    if closed_form:  # closed form (issue 5)
        from linkc.symbolic.closed_form import ClosedFormLinkage

        cf = ClosedFormLinkage(linkage)
        doc["closed_form"] = cf.document()
        for k, entry in enumerate(doc["loops"]):
            entry["closed_form"] = cf.loop_document(k)
        if not cf.available:
            notes.append(f"note: {linkage.name} has no closed form ({cf.reason}); poses are "
                         "solved numerically")
    return dumps(doc), notes

"""``linkc graph``: the kinematic graph as Mermaid or Graphviz DOT (export registry)."""

from __future__ import annotations

from typing import Annotated

import typer

from linkc.cli.app import app
from linkc.cli.options import ForceOpt, ModelArg
from linkc.cli.run import run
from linkc.errors import UsageError


@app.command("graph")
def graph_command(
    model: ModelArg,
    output_format: Annotated[
        str, typer.Option("--format", help="mermaid (renders on GitHub) or dot (Graphviz).")
    ] = "mermaid",
    output: Annotated[str, typer.Option("-o", "--output", help="Output file.")] = "-",
    force: ForceOpt = False,
) -> None:
    """Print the kinematic graph: links as nodes, pairs as edges (loop-closing ones dashed)."""

    def action() -> int:
        from linkc.export.graph import FORMATS

        if output_format not in FORMATS:
            raise UsageError(f"--format must be one of {', '.join(FORMATS)}, "
                             f"not {output_format!r}")
        from linkc.api import load
        from linkc.export.registry import ExportRequest, exporter_for

        exporter_for(output, output_format).write(ExportRequest(model=load(model)), output)
        return 0

    run(action, None, force=force)

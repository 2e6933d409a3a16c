"""``linkc check``: validate model files and their ``expect:`` assertions."""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from linkc.cli.app import app
from linkc.cli.run import run, settings


@app.command("check")
def check_command(
    paths: Annotated[
        list[str], typer.Argument(help="Model files or folders (searched for *.yaml/*.yml/*.json).")
    ],
    output_format: Annotated[
        str | None,
        typer.Option(
            "--format",
            help="text, json or github (default: github when GITHUB_ACTIONS=true, else text).",
        ),
    ] = None,
) -> None:
    """Validate model files and their expect: assertions."""

    def action() -> int:
        from linkc import check

        chosen = check.choose_format(output_format)
        results = check.check_paths(paths, check.default_compile_step(),
                                    cache=not settings.get("no_cache", False))
        if chosen == "json":
            sys.stdout.write(check.format_json(results))
        elif chosen == "github":
            sys.stdout.write(check.format_github(results))
        else:
            errors, line = check.format_text(results)
            sys.stderr.write(errors)
            sys.stdout.write(line)
        return 0 if all(r.ok for r in results) else 1

    run(action)
